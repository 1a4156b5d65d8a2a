/// @file batch_kernels.h  Plain-data interface between batch.cpp (scalar set-up) and the per-target SIMD kernels.
///
/// The kernels live in batch_kernels.inc and the kernels_*.inc parts it includes, compiled once
/// per instruction set (batch_avx512vbmi.cpp, batch_avx512.cpp, batch_avx2.cpp, batch_sse2.cpp)
/// with that file's -m flags.  Everything there is in an
/// anonymous namespace and the one header function used (splitAxis) is inlined by `flatten`,
/// so that no out-of-line function compiled with -mavx512f exists for the linker to pick for
/// code that runs on a CPU without it (the ODR trap of per-file flags).  Check after a change:
///     nm -C --defined-only build/noise/CMakeFiles/voxnoise_noise.dir/src/simd/batch_*.o
/// must list kTable (D) and local (t, r, b, d) symbols only, no weak (W, V, u) ones.
#pragma once

#include <cstddef>
#include <cstdint>

namespace voxnoise::noise::simd {

/// Per-index data of one axis, as the scalar path computes it from splitAxis():
/// lattice corners i0, i1 (already reduced into the hash's ring), fraction f = float(split.f),
/// f - 1 and the quintic fade s(f), all in float exactly as modifiedRawDirect() forms them.
struct AxisData {
    const uint32_t* i0;
    const uint32_t* i1;
    const float* f;
    const float* fm1;
    const float* s;
};

/// One octave of modified noise (float, direct or by rows) on a regular grid, z fastest:
/// out[(i * n[1] + j) * n[2] + k] = (2/N) raw_N at corners/fractions (x[i], y[j], z[k], w[0]).
struct GridJob {
    int dims;           ///< 3 or 4
    int hash;           ///< int(Hash), a row of the hash registry (hash.h)
    bool rows;          ///< mode `rows` (modifiedRawRows' order), else direct
    int n[3];
    AxisData axis[4];   ///< axis[3] has one entry (the time slice) when dims == 4
    float* out;
    uint32_t* scratch;  ///< kScratchWords words, 64-byte aligned
};

/// n points, each axis's data indexed by point (AxisData arrays of length n).
struct PointJob {
    int dims;
    int hash;  ///< int(Hash)
    bool rows;  ///< mode rows (modifiedRawRows' operations), else direct
    size_t n;
    AxisData axis[4];
    float* out;
};

/// n points straight from their interleaved coordinates pts[i * dims + a], no axis period:
/// q = p (transform false, as Noise::eval gets it) or q = p * freq + off[a] (octaveCoordinate()
/// without a period, off[a] = double(index) * kOctaveOffset[a]).  Each q is split in the
/// kernel; out[i] = (2/N) raw_N, or 0 where a q is not finite (the point evaluator's rule).
struct PointsFusedJob {
    int dims;
    int hash;  ///< int(Hash)
    bool rows;  ///< mode rows (modifiedRawRows' operations), else direct
    size_t n;
    const double* pts;
    bool transform;
    double freq;
    double off[4];
    float* out;
};

/// n points of modified noise (float, direct) with the gradient, data per axis as PointJob:
/// value[i] = (2/N) raw_N and grad[a][i] = (2/N) d raw_N / d f_a, the operations of
/// modifiedRawDirectGrad() (derivative.h) in its order, so the same bits.
struct PointGradJob {
    int dims;
    int hash;  ///< int(Hash)
    bool rows;  ///< mode rows (modifiedRawRowsGrad's operations), else direct
    size_t n;
    AxisData axis[4];
    float* value;
    float* grad[4];
};

/// PointGradJob's values and gradients straight from interleaved coordinates, q = p or
/// q = p * freq + off[a] as PointsFusedJob (no axis period); a non-finite q gives 0 and a zero
/// gradient.
struct PointsGradFusedJob {
    int dims;
    int hash;  ///< int(Hash)
    bool rows;  ///< mode rows (modifiedRawRowsGrad's operations), else direct
    size_t n;
    const double* pts;
    bool transform;
    double freq;
    double off[4];
    float* value;
    float* grad[4];
};

/// Fractal accumulation of one octave of float values v into double sums (fractal.cpp order):
/// fbm: sum += weight * v; turbulence: sum += weight * |v|; ridged: Musgrave's step with prev.
struct AccumJob {
    int kind;           ///< 0 fbm/none, 1 turbulence, 2 ridged
    bool first;         ///< ridged: octave index 0 (weight 1)
    bool init;          ///< the first octave evaluated: sum = 0 + term (sum is not read)
    float* out;         ///< the last octave: also write float(sum) here (null otherwise)
    size_t n;
    const float* v;
    double* sum;
    double* prev;       ///< ridged: previous signal per point
    double weight, ridgeOffset, ridgeGain, ridgeNorm;
};

/// splitAxis(q[n], period, ring of hash) for n < count into the AxisData arrays (writable).
struct SplitJob {
    int hash;  ///< int(Hash)
    size_t count;
    const double* q;
    uint64_t period;
    uint32_t *i0, *i1;
    float *f, *fm1, *s;
};

struct KernelTable {
    const char* name;
    void (*grid)(const GridJob&);
    void (*points)(const PointJob&);
    void (*accumulate)(const AccumJob&);
    void (*split)(const SplitJob&);
    void (*pointsFused)(const PointsFusedJob&);
    void (*pointsGrad)(const PointGradJob&);
    void (*pointsGradFused)(const PointsGradFusedJob&);
};

/// Lanes of the yz plane set up at once, and the scratch that needs: 18 plane arrays plus the
/// per-corner cache of one x cell (4D: 16 corners x 4 arrays).
/// Arrays in the scratch are kArrayStride words apart, 17 cache lines: with a 1 KiB stride
/// the 82 arrays would fall into 4 of the 64 L1 sets and evict each other (measured: 4D twice
/// as slow).
constexpr size_t kChunkLanes = 256;
constexpr size_t kArrayStride = kChunkLanes + 16;
constexpr size_t kScratchWords = kArrayStride * 84;

namespace avx512vbmi { extern const KernelTable kTable; }
namespace avx512 { extern const KernelTable kTable; }
namespace avx2 { extern const KernelTable kTable; }
namespace sse2 { extern const KernelTable kTable; }

}  // namespace voxnoise::noise::simd
