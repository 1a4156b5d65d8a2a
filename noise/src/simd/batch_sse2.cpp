/// @file batch_sse2.cpp  The batch kernels compiled for SSE2 (flags in noise/CMakeLists.txt).
#define VOXNOISE_SIMD_NS sse2
#define VOXNOISE_SIMD_NAME "SSE2"
#include "batch_kernels.inc"
