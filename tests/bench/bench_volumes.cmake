# voxnoise_bench_volumes: the cloud fill (volumes/), included from tests/bench/CMakeLists.txt.
if(TARGET voxnoise::volumes)
  list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
  find_package(OpenVDB REQUIRED)  # the leaves of BM_LeafBlosc, read back from a frame's file
  add_executable(voxnoise_bench_volumes ${CMAKE_CURRENT_LIST_DIR}/bench_volumes.cpp)
  target_link_libraries(voxnoise_bench_volumes PRIVATE voxnoise::volumes voxnoise::noise benchmark::benchmark voxnoise::warnings
                        OpenVDB::openvdb)
  target_include_directories(voxnoise_bench_volumes PRIVATE ${PROJECT_SOURCE_DIR}/volumes/src)  # leaf_blosc.h
  target_compile_definitions(voxnoise_bench_volumes PRIVATE VOXNOISE_FAST_IO=$<BOOL:${VOXNOISE_FAST_IO_BUILT}>)
  voxnoise_use_tbbmalloc(voxnoise_bench_volumes)  # the allocator `voxnoise` runs on, so the fill is timed as there
endif()
