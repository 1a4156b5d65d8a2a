# voxnoise_bench: Google Benchmark over every registered variant, the batch API and the Debian peers.
find_package(benchmark REQUIRED)
find_path(LIBNOISE_INCLUDE_DIR libnoise/noise.h)
find_library(LIBNOISE_LIBRARY NAMES noise)
voxnoise_require(LIBNOISE_INCLUDE_DIR "libnoise (libnoise/noise.h), the benchmark's peer" libnoise-dev
                 VOXNOISE_BUILD_BENCHMARKS)
voxnoise_require(LIBNOISE_LIBRARY "libnoise (libnoise.a), the benchmark's peer" libnoise-dev
                 VOXNOISE_BUILD_BENCHMARKS)

add_executable(voxnoise_bench bench_noise.cpp)
target_include_directories(voxnoise_bench SYSTEM PRIVATE ${LIBNOISE_INCLUDE_DIR})
target_link_libraries(voxnoise_bench PRIVATE voxnoise::noise benchmark::benchmark ${LIBNOISE_LIBRARY}
                      voxnoise::warnings)
install(TARGETS voxnoise_bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_volumes.cmake OPTIONAL)
