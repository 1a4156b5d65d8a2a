/// @file batch_avx512vbmi.cpp  The batch kernels compiled for AVX-512 with VBMI (byte-lane bbs61 points; flags in noise/CMakeLists.txt).
#define VOXNOISE_SIMD_NS avx512vbmi
#define VOXNOISE_SIMD_NAME "AVX-512-VBMI"
#include "batch_kernels.inc"
