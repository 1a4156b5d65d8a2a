/// @file batch_kernels.inc  The SIMD kernels of the batch API, compiled once per target (see batch_kernels.h).
///
/// Written with GCC/Clang vector extensions on 16 x 32-bit lanes; the compiler maps them to one
/// zmm (AVX-512), two ymm (AVX2) or four xmm (SSE2) registers.  Every float operation is the
/// one modifiedRawDirect() (modified.h) performs, in the same order, and the build forbids FMA
/// contraction (voxnoise::strict_fp), so the lanes give the scalar path's bits:
///  - signedTerm(h, a, d) = bit a of h ? d : -d is a flip of the sign bit (exact in IEEE 754);
///  - dot = ((t_0 + t_1) + t_2) (+ t_3), corners blended by nested lerps a + s (b - a), axis 0 first;
///  - the result is scaled by float(2 / N).
/// Hashes are the integer permutations of hash.h, exactly (tests compare every input range used).
/// Include with VOXNOISE_SIMD_NS defined to the target's namespace name.
///
/// The kernels are split by family into parts included below, in this order (a part may use what
/// the parts before it define): kernels_common.inc (lane types, hashes on lanes, blends),
/// kernels_grid.inc, kernels_points.inc and kernels_gradients.inc (points on per-axis arrays),
/// kernels_points_fused.inc, kernels_points_vbmi.inc and kernels_gradients_fused.inc (points from
/// interleaved coordinates), kernels_fractal.inc (octave sums).  This file holds the dispatch by
/// hash and dimension and the target's kernel table.
#ifndef VOXNOISE_SIMD_NS
#error "define VOXNOISE_SIMD_NS before including batch_kernels.inc"
#endif

#include "batch_kernels.h"

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>

#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>  // intrinsics are always-inline: nothing from here is emitted out of line
#endif

namespace voxnoise::noise::simd::VOXNOISE_SIMD_NS {

namespace {

#include "kernels_common.inc"

#include "kernels_grid.inc"

#include "kernels_points.inc"

#include "kernels_gradients.inc"

/// Calls fn(HashT{}) with the registry's policy of the job's hash (hash.h).  batch.cpp's hashId()
/// refuses a hash with no row, so the trap is not reached: it stops the program rather than
/// run another hash's kernel.
template <class FnT>
inline void byHash(int hash, FnT&& fn)
{
    if (!withHash(Hash(hash), fn)) __builtin_trap();
}

template <template <class, int> class KernelT, class JobT>
void byHashDims(const JobT& job)
{
    byHash(job.hash, [&](auto h) {
        using LanesT = typename LanesOf<decltype(h)>::type;
        if (job.dims == 3) KernelT<LanesT, 3>::run(job);
        else KernelT<LanesT, 4>::run(job);
    });
}

template <class HashT, int N>
struct GridK {
    static void run(const GridJob& j)
    {
        if (j.rows) gridRows<HashT, N>(j);
        else gridDirect<HashT, N>(j);
    }
};
template <class HashT, int N>
struct PointsK {
    static void run(const PointJob& j)
    {
        if (j.rows) pointsDirect<HashT, N, true>(j);
        else pointsDirect<HashT, N, false>(j);
    }
};

template <class HashT, int N>
struct PointsGradK {
    static void run(const PointGradJob& j)
    {
        if (j.rows) pointsGradRun<HashT, N, true>(j);
        else pointsGradRun<HashT, N, false>(j);
    }
};

void gridEntry(const GridJob& job) { byHashDims<GridK>(job); }
void pointsGradEntry(const PointGradJob& job) { byHashDims<PointsGradK>(job); }
void pointsEntry(const PointJob& job) { byHashDims<PointsK>(job); }

#include "kernels_points_fused.inc"

#include "kernels_points_vbmi.inc"


__attribute__((flatten)) void pointsFusedEntry(const PointsFusedJob& job)
{
#if defined(__AVX512VBMI__)
    if (Hash(job.hash) == Hash::Bbs61) {
        if (job.dims == 3) bbs61PointsT<3>(job);
        else bbs61PointsT<4>(job);
        return;
    }
#endif
    byHash(job.hash, [&](auto h) {
        using HashT = decltype(h);
        using LanesT = typename LanesOf<HashT>::type;
        if (job.dims == 3) pointsFusedT<LanesT, 3, HashT::kRing>(job);
        else pointsFusedT<LanesT, 4, HashT::kRing>(job);
    });
}

#include "kernels_gradients_fused.inc"

#include "kernels_fractal.inc"

}  // namespace

const KernelTable kTable = {VOXNOISE_SIMD_NAME, &gridEntry, &pointsEntry, &accumulateEntry, &splitEntry,
                             &pointsFusedEntry, &pointsGradEntry, &pointsGradFusedEntry};

}  // namespace voxnoise::noise::simd::VOXNOISE_SIMD_NS
