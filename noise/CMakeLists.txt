# No dependency but the compiler: nothing in noise/ includes GLM (gpu/ does, privately).
add_library(voxnoise_noise STATIC
  src/noise.cpp
  src/perlin.cpp
  src/fractal.cpp
  src/batch.cpp
  src/options.cpp
)
add_library(voxnoise::noise ALIAS voxnoise_noise)
# Batch kernels, one copy per x86-64 level, picked at run time (noise/src/batch.cpp); only these
# three files get -m flags, so the binary still runs on any x86-64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(voxnoise_noise PRIVATE src/simd/batch_avx512.cpp src/simd/batch_avx2.cpp src/simd/batch_sse2.cpp
    src/simd/batch_avx512vbmi.cpp)
  # The same kernels with VBMI (vpermb / vpermi2b): bbs61 points hashed on byte lanes.
  set_source_files_properties(src/simd/batch_avx512vbmi.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx512vbmi;-mprefer-vector-width=512")
  set_source_files_properties(src/simd/batch_avx512.cpp PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mprefer-vector-width=512")
  # -Wno-psabi: the 64-byte vector types never cross these files' interface (batch_kernels.h).
  # -O2 for the AVX2 and SSE2 levels: the 0.01 frame runs as fast on each as at -O3 (docs/PERFORMANCE.md,
  # "Building and testing"), and they are the build's two slowest files (SSE2: 135 s at -O3, 87 s at -O2).
  set_source_files_properties(src/simd/batch_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-Wno-psabi;-O2")
  set_source_files_properties(src/simd/batch_sse2.cpp PROPERTIES COMPILE_OPTIONS "-Wno-psabi;-O2")
  target_compile_definitions(voxnoise_noise PRIVATE VOXNOISE_HAVE_X86_SIMD=1)
endif()
target_include_directories(voxnoise_noise PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(voxnoise_noise PUBLIC voxnoise::strict_fp PRIVATE voxnoise::warnings)
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/voxnoise/version.h @ONLY)
target_include_directories(voxnoise_noise PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
