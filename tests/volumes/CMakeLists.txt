# Tests of volumes/ and of `voxnoise cloud` / `voxnoise info`: they run the real command line on
# small scenes and read the files back with OpenVDB.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
voxnoise_add_test(test_volumes LABEL volumes
  SOURCES test_scene.cpp test_cloud_cli.cpp test_density.cpp test_writer.cpp test_serialize.cpp test_displace.cpp
          test_transfer.cpp test_look.cpp test_light.cpp test_leaf_blosc.cpp test_run.cpp
          test_grid_data.cpp test_grids.cpp
  LIBS voxnoise::volumes voxnoise::noise OpenVDB::openvdb ${BLOSC_LIBRARY})
target_include_directories(test_volumes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# What the build compiled (volumes/CMakeLists.txt): the white-box tests include vdb_serialize.h, and
# the back-end's tests expect what was compiled and found, not what was asked for.
target_compile_definitions(test_volumes PRIVATE VOXNOISE_FAST_IO=$<BOOL:${VOXNOISE_FAST_IO_BUILT}>)
# test_serialize.cpp and test_leaf_blosc.cpp are white-box tests of volumes/src/vdb_serialize.h and
# leaf_blosc.h (not public headers); the latter calls Blosc itself, as the reference.
target_include_directories(test_volumes PRIVATE ${PROJECT_SOURCE_DIR}/volumes/src)

# grid_io.h's tests: their own folder, whose LABELS add `robust` to `volumes` (ctest -L robust).
add_subdirectory(grid_io)

# displace.h's batch noise (atPoints, DisplacementVolume) against at(), without the command line.
voxnoise_add_test(test_displace_points LABEL volumes
  SOURCES test_displace_points.cpp
  LIBS voxnoise::volumes voxnoise::noise)

# velocity.h: the curl-noise velocity grid (scene keys, the file, curl, divergence, determinism).
voxnoise_add_test(test_velocity LABEL volumes
  SOURCES test_velocity.cpp
  LIBS voxnoise::volumes voxnoise::noise OpenVDB::openvdb)
target_include_directories(test_velocity PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The light bake's cost per active voxel at a voxel size (docs/PERFORMANCE.md); built, never run by ctest.
add_executable(light_bench light_bench.cpp)
target_link_libraries(light_bench PRIVATE voxnoise::volumes voxnoise::warnings)
