/// @file batch_avx2.cpp  The batch kernels compiled for AVX2 (flags in noise/CMakeLists.txt).
#define VOXNOISE_SIMD_NS avx2
#define VOXNOISE_SIMD_NAME "AVX2"
#include "batch_kernels.inc"
