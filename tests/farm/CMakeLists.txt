list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
voxnoise_add_test(test_farm LABEL farm
  SOURCES test_tiles.cpp test_slurm.cpp
  LIBS voxnoise::volumes OpenVDB::openvdb)
