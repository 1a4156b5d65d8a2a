list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
voxnoise_add_test(test_tiles LABEL farm
  SOURCES test_tiles.cpp
  LIBS voxnoise::volumes OpenVDB::openvdb)
# Each Slurm test starts its own local cluster on fixed ports (scripts/slurm-local.sh): never two at once.
voxnoise_add_test(test_slurm LABEL farm
  SOURCES test_slurm.cpp
  LIBS voxnoise::volumes OpenVDB::openvdb
  PROPERTIES RESOURCE_LOCK slurm)
