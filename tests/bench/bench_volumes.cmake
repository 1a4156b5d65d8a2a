# voxnoise_bench_volumes: the cloud fill (volumes/), included from tests/bench/CMakeLists.txt.
if(TARGET voxnoise::volumes)
  add_executable(voxnoise_bench_volumes ${CMAKE_CURRENT_LIST_DIR}/bench_volumes.cpp)
  target_link_libraries(voxnoise_bench_volumes PRIVATE voxnoise::volumes voxnoise::noise benchmark::benchmark voxnoise::warnings)
  voxnoise_use_tbbmalloc(voxnoise_bench_volumes)  # the allocator `voxnoise` runs on, so the fill is timed as there
endif()
