/// @file batch_avx512.cpp  The batch kernels compiled for AVX-512 (flags in noise/CMakeLists.txt).
#define VOXNOISE_SIMD_NS avx512
#define VOXNOISE_SIMD_NAME "AVX-512"
#include "batch_kernels.inc"
