# voxnoise_bench_volumes: the cloud fill (volumes/), included from tests/bench/CMakeLists.txt.
if(TARGET voxnoise::volumes)
  add_executable(voxnoise_bench_volumes ${CMAKE_CURRENT_LIST_DIR}/bench_volumes.cpp)
  target_link_libraries(voxnoise_bench_volumes PRIVATE voxnoise::volumes voxnoise::noise benchmark::benchmark voxnoise::warnings)
  # The allocator `voxnoise` runs on (tools/CMakeLists.txt), so that the fill is timed as it runs there.
  find_package(TBB REQUIRED COMPONENTS tbbmalloc_proxy)
  target_link_libraries(voxnoise_bench_volumes PRIVATE "-Wl,--push-state,--no-as-needed" TBB::tbbmalloc_proxy "-Wl,--pop-state")
endif()
