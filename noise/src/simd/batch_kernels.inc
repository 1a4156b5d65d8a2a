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
#ifndef VOXNOISE_SIMD_NS
#error "define VOXNOISE_SIMD_NS before including batch_kernels.inc"
#endif

#include "batch_kernels.h"

#include <voxnoise/noise/lattice.h>

#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>  // intrinsics are always-inline: nothing from here is emitted out of line
#endif

namespace voxnoise::noise::simd::VOXNOISE_SIMD_NS {

namespace {

constexpr int kLanes = 16;
typedef float VecF __attribute__((vector_size(64)));
typedef uint32_t VecU __attribute__((vector_size(64)));
typedef int32_t VecI __attribute__((vector_size(64)));
typedef float VecF8 __attribute__((vector_size(32)));
typedef double VecD8 __attribute__((vector_size(64)));

inline VecF loadF(const float* p)
{
    VecF v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline VecU loadU(const uint32_t* p)
{
    VecU v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline void storeF(float* p, VecF v) { std::memcpy(p, &v, sizeof v); }
inline void storeU(uint32_t* p, VecU v) { std::memcpy(p, &v, sizeof v); }
/// A pure broadcast (not 0 + x, which the compiler must keep and which turns -0 into +0).
inline VecF splatF(float x) { return VecF{x, x, x, x, x, x, x, x, x, x, x, x, x, x, x, x}; }
inline VecU splatU(uint32_t x) { return VecU{} + x; }
inline VecU minU(VecU a, VecU b) { return a < b ? a : b; }

// ---- The permutations of hash.h, on lanes.  Inputs are the chain's sums: a reduced lattice
// coordinate (< ring) plus a previous hash (< range), so below 2 ring for bbs61 and perm289.

struct Bbs61 {
    static uint32_t perm(uint32_t k)
    {
        const uint32_t m = k % 61u;
        return (m * m) % 61u;
    }
    /// k < 122: m = k mod 61 by one conditional subtraction (min of k and k - 61, unsigned);
    /// m^2 < 3721 and floor(v / 61) = (v * 17190) >> 20 for all v < 3721 (the error
    /// v (17190 / 2^20 - 1 / 61) < 8e-4 never crosses an integer; the tests check every v).
#if defined(__AVX512F__)
    /// AVX-512: m^2 mod 61 = P(m) = P(61 - m), so the 31 values P(min(m, 61 - m)) fit one
    /// two-register table lookup (vpermt2d, 32 entries) instead of three 32-bit multiplies.
    static VecU perm(VecU k)
    {
        alignas(64) static const uint32_t kSquares[32] = {0,  1,  4,  9,  16, 25, 36, 49, 3,  20, 39,
                                                          60, 22, 47, 13, 42, 12, 45, 19, 56, 34, 14,
                                                          57, 41, 27, 15, 5,  58, 52, 48, 46, 0};
        const VecU m = minU(k, k - 61u);
        const VecU idx = minU(m, 61u - m);
        const __m512i lo = _mm512_load_si512(kSquares), hi = _mm512_load_si512(kSquares + 16);
        return VecU(_mm512_permutex2var_epi32(lo, __m512i(idx), hi));
    }
    /// ~P(t + x) for t, x < 61, the last step of the chain (only its complement is used):
    /// e = |t + x - 61| has P(e) = P(t + x) (P(k) = P(k - 61) = P(61 - k)), and the table holds
    /// the complements.  xm61 = x - 61.
    static VecU permLastNot(VecU t, int32_t xm61)
    {
        alignas(64) static const uint32_t kNotSquares[32] = {
            ~0u,  ~1u,  ~4u,  ~9u,  ~16u, ~25u, ~36u, ~49u, ~3u,  ~20u, ~39u, ~60u, ~22u, ~47u, ~13u, ~42u,
            ~12u, ~45u, ~19u, ~56u, ~34u, ~14u, ~57u, ~41u, ~27u, ~15u, ~5u,  ~58u, ~52u, ~48u, ~46u, ~0u};
        const VecI d = VecI(t) + xm61;
        const VecU e = VecU(d < 0 ? -d : d);
        const VecU idx = minU(e, 61u - e);
        const __m512i lo = _mm512_load_si512(kNotSquares), hi = _mm512_load_si512(kNotSquares + 16);
        return VecU(_mm512_permutex2var_epi32(lo, __m512i(idx), hi));
    }
    static constexpr bool kHasLastNot = true;
    /// P(k) for k < 61 (a reduced lattice coordinate, the chain's first step): no reduction.
    static VecU permBelowRing(VecU k)
    {
        alignas(64) static const uint32_t kSquares[32] = {0,  1,  4,  9,  16, 25, 36, 49, 3,  20, 39,
                                                          60, 22, 47, 13, 42, 12, 45, 19, 56, 34, 14,
                                                          57, 41, 27, 15, 5,  58, 52, 48, 46, 0};
        const VecU idx = minU(k, 61u - k);
        const __m512i lo = _mm512_load_si512(kSquares), hi = _mm512_load_si512(kSquares + 16);
        return VecU(_mm512_permutex2var_epi32(lo, __m512i(idx), hi));
    }
    /// ~P(t + x) for t, x < 61 per lane: permLastNot() with x in a vector.
    static VecU permNotSum(VecU t, VecU x) { return permLastNotD(VecI(t) + VecI(x) - 61); }
    static VecU permLastNotD(VecI d)
    {
        alignas(64) static const uint32_t kNotSquares[32] = {
            ~0u,  ~1u,  ~4u,  ~9u,  ~16u, ~25u, ~36u, ~49u, ~3u,  ~20u, ~39u, ~60u, ~22u, ~47u, ~13u, ~42u,
            ~12u, ~45u, ~19u, ~56u, ~34u, ~14u, ~57u, ~41u, ~27u, ~15u, ~5u,  ~58u, ~52u, ~48u, ~46u, ~0u};
        const VecU e = VecU(d < 0 ? -d : d);
        const VecU idx = minU(e, 61u - e);
        const __m512i lo = _mm512_load_si512(kNotSquares), hi = _mm512_load_si512(kNotSquares + 16);
        return VecU(_mm512_permutex2var_epi32(lo, __m512i(idx), hi));
    }
#elif defined(__AVX2__)
    /// k < 122: m = k mod 61 by one conditional subtraction (min of k and k - 61, unsigned);
    /// m^2 < 3721 and floor(v / 61) = (v * 17190) >> 20 for all v < 3721 (the error
    /// v (17190 / 2^20 - 1 / 61) < 8e-4 never crosses an integer; the tests check every v).
    static VecU perm(VecU k)
    {
        const VecU m = minU(k, k - 61u);
        const VecU v = m * m;
        const VecU q = (v * 17190u) >> 20;
        return v - q * 61u;
    }
    static constexpr bool kHasLastNot = false;
    static VecU permLastNot(VecU, int32_t) { return VecU{}; }
#else
    /// SSE2 has no 32-bit multiply (pmulld is SSE4.1), so instead (3D leaves on the loaded host:
    /// 145-170 M/s before, 171-253 M/s after):
    /// k < 122: m = k mod 61 by one conditional subtraction; m^2 and 61 q with 16-bit multiplies
    /// (the high half of every lane is 0), q = floor(m^2 / 61) from a float product: exact
    /// because m^2 < 3721 is a multiple of 61 only for m = 0 (61 is prime), so m^2 / 61 is at
    /// least 1/61 from the next integer, far beyond the float product's error (< 3e-4).
    static VecU perm(VecU k)
    {
        typedef uint16_t VecW __attribute__((vector_size(64)));
        const VecU m = minU(k, k - 61u);
        const VecU v = VecU(VecW(m) * VecW(m));
        const VecU q = VecU(__builtin_convertvector(__builtin_convertvector(VecI(v), VecF) * (1.0f / 61.0f), VecI));
        return v - VecU(VecW(q) * VecW(splatU(61u)));
    }
    static constexpr bool kHasLastNot = false;
    static VecU permLastNot(VecU, int32_t) { return VecU{}; }
#endif
};

struct Perm289 {
    static constexpr bool kHasLastNot = false;
    static VecU permLastNot(VecU, int32_t) { return VecU{}; }
    static uint32_t perm(uint32_t k)
    {
        const uint32_t m = k % 289u;
        return ((34u * m + 10u) * m) % 289u;
    }
    /// k < 578; v = (34 m + 10) m < 2^22 is exact in float, the float quotient is within 1 of
    /// floor(v / 289) and one correction step each way makes it exact.
    static VecU perm(VecU k)
    {
        const VecU m = minU(k, k - 289u);
        const VecU v = (34u * m + 10u) * m;
        const VecF qf = __builtin_convertvector(v, VecF) * (1.0f / 289.0f);
        const VecI q = __builtin_convertvector(qf, VecI);
        VecI r = VecI(v) - q * 289;
        r = r < 0 ? r + 289 : r;
        r = r >= 289 ? r - 289 : r;
        return VecU(r);
    }
};

struct Pcg {
    static constexpr bool kHasLastNot = false;
    static VecU permLastNot(VecU, int32_t) { return VecU{}; }
    static uint32_t perm(uint32_t v)
    {
        const uint32_t state = v * 747796405u + 2891336453u;
        const uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
        return ((word >> 22u) ^ word) >> 16u;
    }
    static VecU perm(VecU v)
    {
        const VecU state = v * 747796405u + 2891336453u;
        const VecU word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
        return ((word >> 22u) ^ word) >> 16u;
    }
};

/// ~H for the last step of the chain, H = P(t + x): the hash's shortcut where it has one.
template <class HashT>
inline VecU lastNot(VecU t, uint32_t x)
{
    if constexpr (HashT::kHasLastNot) return HashT::permLastNot(t, int32_t(x) - 61);
    else return ~HashT::perm(t + x);
}

/// signedTerm(h, a, d) with nh = ~h: bit a of h clear flips the sign of d.
template <int BitT>
inline VecF signedTerm(VecU nh, VecF d)
{
    if constexpr (BitT == 0) return VecF(VecU(d) ^ (nh << 31));
    else return VecF(VecU(d) ^ ((nh << (31 - BitT)) & 0x80000000u));
}

inline VecF lerpV(VecF s, VecF a, VecF b) { return a + s * (b - a); }

/// Blend the 2^N corner values by nested lerps, axis 0 innermost (detail::nestedLerp).
template <int N>
inline VecF nestedLerp(VecF* v, const VecF* s)
{
    int count = 1 << N;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        count >>= 1;
#pragma GCC unroll 8
        for (int j = 0; j < count; ++j) v[j] = lerpV(s[a], v[2 * j], v[2 * j + 1]);
    }
    return v[0];
}

/// Per-lane fractions of one voxel set: d[a][o] = f_a - o, fade s[a].
template <int N>
struct LaneFrac {
    VecF d[N][2];
    VecF s[N];
};

/// (2/N) raw_N from the complements of the corner hashes, nh[c] = ~h[c] (c's bit a = offset on axis a).
template <int N>
inline VecF directFromNotHashes(const VecU* nhs, const LaneFrac<N>& fr)
{
    VecF v[1 << N];
#pragma GCC unroll 16
    for (int c = 0; c < (1 << N); ++c) {
        const VecU nh = nhs[c];
        VecF dot = signedTerm<0>(nh, fr.d[0][c & 1]);
        dot = dot + signedTerm<1>(nh, fr.d[1][(c >> 1) & 1]);
        dot = dot + signedTerm<2>(nh, fr.d[2][(c >> 2) & 1]);
        if constexpr (N == 4) dot = dot + signedTerm<3>(nh, fr.d[3][(c >> 3) & 1]);
        v[c] = dot;
    }
    return splatF(2.0f / float(N)) * nestedLerp<N>(v, fr.s);
}

/// (2/N) raw_N from the corner hashes h[c].
template <int N>
inline VecF directFromHashes(const VecU* h, const LaneFrac<N>& fr)
{
    VecU nh[1 << N];
#pragma GCC unroll 16
    for (int c = 0; c < (1 << N); ++c) nh[c] = ~h[c];
    return directFromNotHashes<N>(nh, fr);
}

// ---- Grids: the yz plane (the lanes) is set up once per chunk with the partial chain
// t = P(y + P(z (+ P(w)))) per corner.  Each x row then needs only the last permutation, and
// consecutive rows in the same x cell (same corners x0, x1) share every corner hash: the
// hashes' sign masks and the signed y, z (, w) terms are cached per lane and reused, so such
// a row costs one xor and N - 1 adds per corner plus the lerps (PERFORMANCE-NOTES.md, "hash
// once per lattice cell").  The values are the same as recomputing: only integer results and
// exact sign flips are cached.

#if defined(__AVX512F__)
/// The rows i .. i + R - 1 of a grid chunk in the cached x cell (gridDirect): per corner c the
/// cached factor sigma_c = +-1 (cXm), signed y, z (, w) terms; dot = ((sigma dx + t_y) + t_z)
/// (+ t_w), the x term by FMA (exact product, one rounding: the add's bits), then the nested lerps.
template <int N, int R>
inline __attribute__((always_inline)) void cachedRows(const GridJob& job, size_t i, size_t plane, size_t m0, size_t len, size_t padded,
                                                      float sw, const uint32_t* cXm, const float* cTy, const float* cTz,
                                                      const float* cTw, const float* sSy, const float* sSz)
{
    const AxisData& X = job.axis[0];
    __m512 dx[R][2], sx[R];
    float* row[R];
    for (int r = 0; r < R; ++r) {
        dx[r][0] = _mm512_set1_ps(X.f[i + size_t(r)]);
        dx[r][1] = _mm512_set1_ps(X.fm1[i + size_t(r)]);
        sx[r] = _mm512_set1_ps(X.s[i + size_t(r)]);
        row[r] = job.out + (i + size_t(r)) * plane + m0;
    }
    const __m512 half = _mm512_set1_ps(2.0f / float(N)), swv = _mm512_set1_ps(sw);
    // a + b as fma(a, 1, b) (exact product: the add's one rounding) moves adds to the FMA ports;
    // the asm keeps the compiler from folding the 1 back into an add.
    __m512 one = _mm512_set1_ps(1.0f);
    __asm__("" : "+v"(one));
    (void)swv;
    auto lerp = [](__m512 s, __m512 a, __m512 b) { return _mm512_add_ps(a, _mm512_mul_ps(s, _mm512_sub_ps(b, a))); };
    for (size_t l = 0; l < padded; l += kLanes) {
        const __m512 sy = _mm512_loadu_ps(sSy + l), sz = _mm512_loadu_ps(sSz + l);
        __m512 xl[R][1 << (N - 1)];
#pragma GCC unroll 8
        for (int p = 0; p < (1 << (N - 1)); ++p) {
            const size_t o0 = size_t(2 * p) * kArrayStride + l, o1 = o0 + kArrayStride;
            const __m512 g0 = _mm512_loadu_ps(reinterpret_cast<const float*>(cXm + o0));
            const __m512 g1 = _mm512_loadu_ps(reinterpret_cast<const float*>(cXm + o1));
            const __m512 y0 = _mm512_loadu_ps(cTy + o0), y1 = _mm512_loadu_ps(cTy + o1);
            const __m512 z0 = _mm512_loadu_ps(cTz + o0), z1 = _mm512_loadu_ps(cTz + o1);
            __m512 w0 = z0, w1 = z1;
            if constexpr (N == 4) {
                w0 = _mm512_loadu_ps(cTw + o0);
                w1 = _mm512_loadu_ps(cTw + o1);
            }
#pragma GCC unroll 2
            for (int r = 0; r < R; ++r) {
                __m512 d0 = _mm512_fmadd_ps(_mm512_fmadd_ps(g0, dx[r][0], y0), one, z0);
                __m512 d1 = _mm512_fmadd_ps(_mm512_fmadd_ps(g1, dx[r][1], y1), one, z1);
                if constexpr (N == 4) {
                    d0 = _mm512_add_ps(d0, w0);
                    d1 = _mm512_add_ps(d1, w1);
                }
                xl[r][p] = lerp(sx[r], d0, d1);
            }
        }
#pragma GCC unroll 2
        for (int r = 0; r < R; ++r) {
            __m512 yl[1 << (N - 2)];
#pragma GCC unroll 4
            for (int q = 0; q < (1 << (N - 2)); ++q) yl[q] = lerp(sy, xl[r][2 * q], xl[r][2 * q + 1]);
            __m512 val;
            if constexpr (N == 4) val = lerp(swv, lerp(sz, yl[0], yl[1]), lerp(sz, yl[2], yl[3]));
            else val = lerp(sz, yl[0], yl[1]);
            val = _mm512_mul_ps(half, val);
            if (l + kLanes <= len) {
                _mm512_storeu_ps(row[r] + l, val);
            } else {
                _mm512_mask_storeu_ps(row[r] + l, __mmask16((1u << (len - l)) - 1u), val);
            }
        }
    }
}
#endif

/// The scratch arrays of a grid chunk (gridDirect, gridRows), kArrayStride words apart.
struct GridScratch {
    float *sFy, *sFy1, *sSy, *sFz, *sFz1, *sSz;
    uint32_t *sY0, *sY1, *sZ0, *sZ1;
    uint32_t* sT;   ///< kTerms arrays of the partial chain hash, term index = (c >> 1)
    uint32_t* cXm;  ///< gridDirect: per corner the sign of the x term; gridRows: G_0, R_0, G_1, R_1
    float *cTy, *cTz, *cTw;
    explicit GridScratch(uint32_t* scratch, int corners)
    {
        sFy = reinterpret_cast<float*>(scratch);
        sFy1 = sFy + kArrayStride;
        sSy = sFy1 + kArrayStride;
        sFz = sSy + kArrayStride;
        sFz1 = sFz + kArrayStride;
        sSz = sFz1 + kArrayStride;
        sY0 = scratch + 6 * kArrayStride;
        sY1 = sY0 + kArrayStride;
        sZ0 = sY1 + kArrayStride;
        sZ1 = sZ0 + kArrayStride;
        sT = sZ1 + kArrayStride;
        cXm = sT + 8 * kArrayStride;
        cTy = reinterpret_cast<float*>(cXm + size_t(corners) * kArrayStride);  // signed y term
        cTz = cTy + size_t(corners) * kArrayStride;                              // signed z term
        cTw = cTz + size_t(corners) * kArrayStride;                              // signed w term (4D)
    }
};

/// The time slice of a 4D grid: P of its two lattice rows, f, f - 1 and the fade.
struct GridTime {
    uint32_t pw[2] = {0, 0};
    float fw[2] = {0, 0};
    float sw = 0;
};

template <class HashT, int N>
inline GridTime gridTime(const GridJob& job)
{
    GridTime t;
    if constexpr (N == 4) {
        t.pw[0] = HashT::perm(job.axis[3].i0[0]);
        t.pw[1] = HashT::perm(job.axis[3].i1[0]);
        t.fw[0] = job.axis[3].f[0];
        t.fw[1] = job.axis[3].fm1[0];
        t.sw = job.axis[3].s[0];
    }
    return t;
}

/// Lanes m0 .. m0 + len of the yz plane into the scratch (padded to whole vectors with valid
/// lattice data, never stored), and per lane and yz(w) corner the partial chain P(y + P(z (+ P(w)))).
template <class HashT, int N>
inline void gridPlane(const GridJob& job, const GridScratch& g, const GridTime& tm, size_t m0, size_t len, size_t padded)
{
    constexpr int kTerms = 1 << (N - 1);
    const AxisData& Y = job.axis[1];
    const AxisData& Z = job.axis[2];
    const size_t nz = size_t(job.n[2]);
    // Lane l is plane index m0 + l = j nz + k: copy the z data in runs, the y data per run.
    size_t l = 0, j = m0 / nz, k = m0 % nz;
    if (nz == 8 && k == 0) {
        // A leaf's z rows (the fill's boxes): whole runs of 8, copied as 8-lane vectors.  (The loop
        // below with its run given as the constant 8 was measured 3-5% slower on fillbox octaves
        // 0-2, so this copy of its body stays.)
        for (; l + 8 <= len; l += 8, ++j) {
            std::memcpy(g.sFz + l, Z.f, 8 * sizeof(float));
            std::memcpy(g.sFz1 + l, Z.fm1, 8 * sizeof(float));
            std::memcpy(g.sSz + l, Z.s, 8 * sizeof(float));
            std::memcpy(g.sZ0 + l, Z.i0, 8 * sizeof(uint32_t));
            std::memcpy(g.sZ1 + l, Z.i1, 8 * sizeof(uint32_t));
            const float fy = Y.f[j], fy1 = Y.fm1[j], sy = Y.s[j];
            const uint32_t y0 = Y.i0[j], y1 = Y.i1[j];
            for (size_t r = 0; r < 8; ++r) {
                g.sFy[l + r] = fy;
                g.sFy1[l + r] = fy1;
                g.sSy[l + r] = sy;
                g.sY0[l + r] = y0;
                g.sY1[l + r] = y1;
            }
        }
    }
    while (l < len) {
        const size_t run = (nz - k < len - l) ? nz - k : len - l;
        const float fy = Y.f[j], fy1 = Y.fm1[j], sy = Y.s[j];
        const uint32_t y0 = Y.i0[j], y1 = Y.i1[j];
        for (size_t r = 0; r < run; ++r) {  // short runs: plain loops, not library calls
            g.sFz[l + r] = Z.f[k + r];
            g.sFz1[l + r] = Z.fm1[k + r];
            g.sSz[l + r] = Z.s[k + r];
            g.sZ0[l + r] = Z.i0[k + r];
            g.sZ1[l + r] = Z.i1[k + r];
            g.sFy[l + r] = fy;
            g.sFy1[l + r] = fy1;
            g.sSy[l + r] = sy;
            g.sY0[l + r] = y0;
            g.sY1[l + r] = y1;
        }
        l += run;
        k = 0;
        ++j;
    }
    for (; l < padded; ++l) {
        g.sFy[l] = g.sFy1[l] = g.sSy[l] = g.sFz[l] = g.sFz1[l] = g.sSz[l] = 0.0f;
        g.sY0[l] = g.sY1[l] = g.sZ0[l] = g.sZ1[l] = 0;
    }
    for (size_t v = 0; v < padded; v += kLanes) {
        const VecU y[2] = {loadU(g.sY0 + v), loadU(g.sY1 + v)};
        const VecU z[2] = {loadU(g.sZ0 + v), loadU(g.sZ1 + v)};
        if constexpr (N == 3) {
            const VecU pz[2] = {HashT::perm(z[0]), HashT::perm(z[1])};
            for (int t = 0; t < kTerms; ++t)  // t bit 0: y offset, bit 1: z offset
                storeU(g.sT + size_t(t) * kArrayStride + v, HashT::perm(y[t & 1] + pz[t >> 1]));
        } else {
            VecU pzw[4];
            for (int q = 0; q < 4; ++q) pzw[q] = HashT::perm(z[q & 1] + tm.pw[q >> 1]);
            for (int t = 0; t < kTerms; ++t)  // t bits: y, z, w offsets
                storeU(g.sT + size_t(t) * kArrayStride + v, HashT::perm(y[t & 1] + pzw[t >> 1]));
        }
    }
}

/// One x row of a chunk's values into the grid's output, the last vector cut to len lanes.
inline void storeRowVec(float* row, size_t l, size_t len, VecF val)
{
    if (l + kLanes <= len) {
        storeF(row + l, val);
    } else {
        float tmp[kLanes];
        storeF(tmp, val);
        std::memcpy(row + l, tmp, (len - l) * sizeof(float));
    }
}

template <class HashT, int N>
void gridDirect(const GridJob& job)
{
    constexpr int kCorners = 1 << N;
    const AxisData& X = job.axis[0];
    const size_t nx = size_t(job.n[0]), ny = size_t(job.n[1]), nz = size_t(job.n[2]);
    const size_t plane = ny * nz;
    const GridScratch gs(job.scratch, kCorners);
    float* const sFy = gs.sFy;
    float* const sFy1 = gs.sFy1;
    float* const sSy = gs.sSy;
    float* const sFz = gs.sFz;
    float* const sFz1 = gs.sFz1;
    float* const sSz = gs.sSz;
    uint32_t* const sT = gs.sT;
    uint32_t* const cXm = gs.cXm;
    float* const cTy = gs.cTy;
    float* const cTz = gs.cTz;
    float* const cTw = gs.cTw;
    const GridTime tm = gridTime<HashT, N>(job);
    const float* const fw = tm.fw;
    const float sw = tm.sw;

    // 4D caches 64 arrays per lane: half the chunk keeps them in a 48 KiB L1.
    constexpr size_t kChunk = N == 4 ? kChunkLanes / 2 : kChunkLanes;
    for (size_t m0 = 0; m0 < plane; m0 += kChunk) {
        const size_t len = (plane - m0 < kChunk) ? plane - m0 : kChunk;
        const size_t padded = (len + kLanes - 1) / kLanes * kLanes;
        gridPlane<HashT, N>(job, gs, tm, m0, len, padded);
        bool cached = false;
        uint32_t cx0 = 0, cx1 = 0;
        for (size_t i = 0; i < nx; ++i) {
            const uint32_t x[2] = {X.i0[i], X.i1[i]};
            const bool hit = cached && x[0] == cx0 && x[1] == cx1;
            const bool reused = i + 1 < nx && X.i0[i + 1] == x[0] && X.i1[i + 1] == x[1];
            if (!hit && !reused) {
                // A row alone in its x cell: hash and sum directly, nothing worth caching.
                const VecF dx[2] = {splatF(X.f[i]), splatF(X.fm1[i])};
                const VecF dw[2] = {splatF(fw[0]), splatF(fw[1])};
                VecF s[N];
                s[0] = splatF(X.s[i]);
                if constexpr (N == 4) s[3] = splatF(sw);
                float* const row = job.out + i * plane + m0;
                for (size_t l = 0; l < padded; l += kLanes) {
                    const VecF dy[2] = {loadF(sFy + l), loadF(sFy1 + l)};
                    const VecF dz[2] = {loadF(sFz + l), loadF(sFz1 + l)};
                    s[1] = loadF(sSy + l);
                    s[2] = loadF(sSz + l);
                    VecF v[kCorners];
#pragma GCC unroll 16
                    for (int c = 0; c < kCorners; ++c) {
                        const VecU nh = lastNot<HashT>(loadU(sT + size_t(c >> 1) * kArrayStride + l), x[c & 1]);
                        VecF dot = signedTerm<0>(nh, dx[c & 1]) + signedTerm<1>(nh, dy[(c >> 1) & 1]);
                        dot = dot + signedTerm<2>(nh, dz[(c >> 2) & 1]);
                        if constexpr (N == 4) dot = dot + signedTerm<3>(nh, dw[(c >> 3) & 1]);
                        v[c] = dot;
                    }
                    const VecF val = splatF(2.0f / float(N)) * nestedLerp<N>(v, s);
                    storeRowVec(row, l, len, val);
                }
                continue;
            }
            if (!hit) {
                // A new x cell: the last permutation, then the per-corner sign masks and terms.
                const VecF dw[2] = {splatF(fw[0]), splatF(fw[1])};
                for (size_t l = 0; l < padded; l += kLanes) {
                    const VecF dy[2] = {loadF(sFy + l), loadF(sFy1 + l)};
                    const VecF dz[2] = {loadF(sFz + l), loadF(sFz1 + l)};
#pragma GCC unroll 16
                    for (int c = 0; c < kCorners; ++c) {
                        const VecU nh = lastNot<HashT>(loadU(sT + size_t(c >> 1) * kArrayStride + l), x[c & 1]);
                        const size_t o = size_t(c) * kArrayStride + l;
#if defined(__AVX512F__)
                        storeU(cXm + o, (nh << 31) ^ 0x3f800000u);  // +-1.0f: the x term's sign as a factor
#else
                        storeU(cXm + o, nh << 31);
#endif
                        storeF(cTy + o, signedTerm<1>(nh, dy[(c >> 1) & 1]));
                        storeF(cTz + o, signedTerm<2>(nh, dz[(c >> 2) & 1]));
                        if constexpr (N == 4) storeF(cTw + o, signedTerm<3>(nh, dw[(c >> 3) & 1]));
                    }
                }
                cached = true;
                cx0 = x[0];
                cx1 = x[1];
            }
#if defined(__AVX512F__)
            // Two rows of the cell at once where the next row shares it: each corner's cached
            // terms are loaded once for both.  The x term enters by an FMA, sigma dx + t_y with
            // sigma = +-1: the product is exact, so it is the one rounding of the add (the same
            // bits), and it runs on the FMA ports, beside the adds.
            const bool pair = i + 1 < nx && X.i0[i + 1] == x[0] && X.i1[i + 1] == x[1];
            if (pair) {
                cachedRows<N, 2>(job, i, plane, m0, len, padded, sw, cXm, cTy, cTz, cTw, sSy, sSz);
                ++i;
            } else {
                cachedRows<N, 1>(job, i, plane, m0, len, padded, sw, cXm, cTy, cTz, cTw, sSy, sSz);
            }
#else
            const VecF dx[2] = {splatF(X.f[i]), splatF(X.fm1[i])};
            VecF s[N];
            s[0] = splatF(X.s[i]);
            if constexpr (N == 4) s[3] = splatF(sw);
            float* const row = job.out + i * plane + m0;
            for (size_t l = 0; l < padded; l += kLanes) {
                s[1] = loadF(sSy + l);
                s[2] = loadF(sSz + l);
                VecF v[kCorners];
#pragma GCC unroll 16
                for (int c = 0; c < kCorners; ++c) {
                    const size_t o = size_t(c) * kArrayStride + l;
                    // dot = ((t_x + t_y) + t_z) (+ t_w), as modifiedRawDirect() sums it
                    VecF dot = VecF(VecU(dx[c & 1]) ^ loadU(cXm + o)) + loadF(cTy + o);
                    dot = dot + loadF(cTz + o);
                    if constexpr (N == 4) dot = dot + loadF(cTw + o);
                    v[c] = dot;
                }
                const VecF val = splatF(2.0f / float(N)) * nestedLerp<N>(v, s);
                storeRowVec(row, l, len, val);
            }
#endif
        }
    }
}

/// One x face of mode rows (modifiedRawRowsCore): from the face's corner hashes nh[t] = ~h of
/// corner c = o + 2 t, G = the nested lerp of the x gradient signs and R = that of the signed
/// y, z (, w) terms summed, over axes 1 .. N - 1 (axis 1 innermost).  d[a] = {f_a, f_a - 1} and
/// s[a - 1] = the fade of axis a, for a >= 1.
template <int N>
inline void rowsFace(const VecU* nh, const VecF (*d)[2], const VecF* s, VecF& G, VecF& R)
{
    constexpr int kFace = 1 << (N - 1);
    const VecF one = splatF(1.0f);
    VecF gx[kFace], r[kFace];
#pragma GCC unroll 8
    for (int t = 0; t < kFace; ++t) {
        gx[t] = signedTerm<0>(nh[t], one);
        VecF v = signedTerm<1>(nh[t], d[1][t & 1]);
        if constexpr (N >= 3) v = v + signedTerm<2>(nh[t], d[2][(t >> 1) & 1]);
        if constexpr (N == 4) v = v + signedTerm<3>(nh[t], d[3][(t >> 2) & 1]);
        r[t] = v;
    }
    G = nestedLerp<N - 1>(gx, s);
    R = nestedLerp<N - 1>(r, s);
}

/// Mode `rows` on a grid (modified.h's modifiedRawRows, operation for operation): per x lattice
/// cell and lane the face values G_0, R_0, G_1, R_1 (the corner hashes' last permutation, the
/// signed y, z (, w) terms summed and blended by nested lerps over y, z (, w)); then each x row
/// of the cell is lerp(s_x, f_x G_0 + R_0, (f_x - 1) G_1 + R_1) times 2/N: five products and adds
/// per voxel instead of the direct order's 16 dots and 15 lerps.
template <class HashT, int N>
void gridRows(const GridJob& job)
{
    constexpr int kTerms = 1 << (N - 1);
    const AxisData& X = job.axis[0];
    const size_t nx = size_t(job.n[0]), ny = size_t(job.n[1]), nz = size_t(job.n[2]);
    const size_t plane = ny * nz;
    const GridScratch gs(job.scratch, 1 << N);
    const GridTime tm = gridTime<HashT, N>(job);
    // Per lane the face values G_o, R_o of the cached x cell (fG[o], fR[o]).  A face depends only on
    // its lattice x (its corners' hashes) and the lane's y, z (, w) data, not on the offset o, so
    // the next cell's face 0 is this cell's face 1: the same operations on the same inputs, the
    // same bits.  Where a new cell starts at the last one's x1, the arrays swap and only face 1 is
    // computed.
    float* fG[2] = {reinterpret_cast<float*>(gs.cXm), reinterpret_cast<float*>(gs.cXm) + 2 * kArrayStride};
    float* fR[2] = {fG[0] + kArrayStride, fG[1] + kArrayStride};
    const VecF half = splatF(2.0f / float(N));
    for (size_t m0 = 0; m0 < plane; m0 += kChunkLanes) {
        const size_t len = (plane - m0 < kChunkLanes) ? plane - m0 : kChunkLanes;
        const size_t padded = (len + kLanes - 1) / kLanes * kLanes;
        gridPlane<HashT, N>(job, gs, tm, m0, len, padded);
        bool cached = false;
        uint32_t cx0 = 0, cx1 = 0;
        for (size_t i = 0; i < nx; ++i) {
            const uint32_t x[2] = {X.i0[i], X.i1[i]};
            if (!cached || x[0] != cx0 || x[1] != cx1) {
                const bool shifted = cached && x[0] == cx1;
                if (shifted) {
                    std::swap(fG[0], fG[1]);
                    std::swap(fR[0], fR[1]);
                }
                const int oFirst = shifted ? 1 : 0;
                for (size_t l = 0; l < padded; l += kLanes) {
                    // d[a] for axes 1 .. N - 1 (d[0] unused: x is per row), the fades of y, z (, w).
                    const VecF d[4][2] = {{},
                                          {loadF(gs.sFy + l), loadF(gs.sFy1 + l)},
                                          {loadF(gs.sFz + l), loadF(gs.sFz1 + l)},
                                          {splatF(tm.fw[0]), splatF(tm.fw[1])}};
                    const VecF s[3] = {loadF(gs.sSy + l), loadF(gs.sSz + l), splatF(tm.sw)};
                    for (int o = oFirst; o < 2; ++o) {
                        VecU nh[kTerms];
#pragma GCC unroll 8
                        for (int t = 0; t < kTerms; ++t)  // corner c = o + 2 t
                            nh[t] = lastNot<HashT>(loadU(gs.sT + size_t(t) * kArrayStride + l), x[o]);
                        VecF G, R;
                        rowsFace<N>(nh, d, s, G, R);
                        storeF(fG[o] + l, G);
                        storeF(fR[o] + l, R);
                    }
                }
                cached = true;
                cx0 = x[0];
                cx1 = x[1];
            }
            const VecF fx = splatF(X.f[i]), fx1 = splatF(X.fm1[i]), sx = splatF(X.s[i]);
            float* const row = job.out + i * plane + m0;
            const float *g0 = fG[0], *r0 = fR[0], *g1 = fG[1], *r1 = fR[1];
            for (size_t l = 0; l < padded; l += kLanes) {
                const VecF a0 = fx * loadF(g0 + l) + loadF(r0 + l);
                const VecF a1 = fx1 * loadF(g1 + l) + loadF(r1 + l);
                storeRowVec(row, l, len, half * lerpV(sx, a0, a1));
            }
        }
    }
}

// ---- Points: every lane has its own cell, so the whole chain runs on lanes.
/// (2/N) raw_N of mode rows from the corner hashes h[c]: modifiedRawRows() (modified.h) on lanes,
/// operation for operation.
template <int N>
inline VecF rowsFromHashes(const VecU* h, const LaneFrac<N>& fr)
{
    constexpr int kFace = 1 << (N - 1);
    VecF face[2][2];
#pragma GCC unroll 2
    for (int o = 0; o < 2; ++o) {
        VecU nh[kFace];
#pragma GCC unroll 8
        for (int t = 0; t < kFace; ++t) nh[t] = ~h[o | (t << 1)];
        rowsFace<N>(nh, fr.d, fr.s + 1, face[o][0], face[o][1]);
    }
    const VecF a0 = fr.d[0][0] * face[0][0] + face[0][1];
    const VecF a1 = fr.d[0][1] * face[1][0] + face[1][1];
    return splatF(2.0f / float(N)) * lerpV(fr.s[0], a0, a1);
}


/// The lanes' 2^N corner hashes from their cells k[a] = {i0, i1}.  chainHash: H = P(k0 + P(k1 +
/// P(k2 (+ P(k3))))), last axis innermost; part[c] holds the hash of the trailing axes for the
/// corner bits c of those axes, so that at the end part's index has bit a = the offset on axis a
/// (axis a's bit is shifted up once per later level): modifiedRawDirect()'s corner numbering.
template <class HashT, int N>
inline void cornerHashes(const VecU (&k)[N][2], VecU (&part)[1 << N])
{
    part[0] = HashT::perm(k[N - 1][0]);
    part[1] = HashT::perm(k[N - 1][1]);
    int count = 2;
    for (int a = N - 2; a >= 0; --a) {
        VecU next[1 << N];
        for (int c = 0; c < count; ++c) {
            next[2 * c] = HashT::perm(k[a][0] + part[c]);
            next[2 * c + 1] = HashT::perm(k[a][1] + part[c]);
        }
        count *= 2;
        for (int c = 0; c < count; ++c) part[c] = next[c];
    }
}

template <class HashT, int N, bool RowsT = false>
inline VecF pointsBlock(const AxisData* ax, size_t p0)
{
    LaneFrac<N> fr;
    VecU k[N][2];
    for (int a = 0; a < N; ++a) {
        k[a][0] = loadU(ax[a].i0 + p0);
        k[a][1] = loadU(ax[a].i1 + p0);
        fr.d[a][0] = loadF(ax[a].f + p0);
        fr.d[a][1] = loadF(ax[a].fm1 + p0);
        fr.s[a] = loadF(ax[a].s + p0);
    }
    VecU part[1 << N];
    cornerHashes<HashT, N>(k, part);
    if constexpr (RowsT) return rowsFromHashes<N>(part, fr);
    else return directFromHashes<N>(part, fr);
}

/// job.n points of mode direct, or of mode rows where RowsT.
template <class HashT, int N, bool RowsT>
void pointsDirect(const PointJob& job)
{
    size_t p = 0;
    for (; p + kLanes <= job.n; p += kLanes) storeF(job.out + p, pointsBlock<HashT, N, RowsT>(job.axis, p));
    if (p == job.n) return;
    // Tail: copy the remaining points into padded lanes (padding repeats the last point).
    uint32_t i0[4][kLanes], i1[4][kLanes];
    float f[4][kLanes], fm1[4][kLanes], s[4][kLanes];
    AxisData ax[4];
    for (int a = 0; a < N; ++a) {
        for (int l = 0; l < kLanes; ++l) {
            const size_t q = (p + size_t(l) < job.n) ? p + size_t(l) : job.n - 1;
            i0[a][l] = job.axis[a].i0[q];
            i1[a][l] = job.axis[a].i1[q];
            f[a][l] = job.axis[a].f[q];
            fm1[a][l] = job.axis[a].fm1[q];
            s[a][l] = job.axis[a].s[q];
        }
        ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    }
    float tmp[kLanes];
    storeF(tmp, pointsBlock<HashT, N, RowsT>(ax, 0));
    std::memcpy(job.out + p, tmp, (job.n - p) * sizeof(float));
}

// ---- Points with the gradient: modifiedRawDirectGrad() (derivative.h) on lanes.  Each corner
// carries its value and its sign vector (+-1 per axis, an exact sign flip of 1.0f), and the
// nested lerps carry the gradient by the product rule, lerpAxisV repeating derivative.h's
// lerpAxis() operation for operation.

template <int N>
struct DualV {
    VecF v;
    VecF d[N];
};

template <int N>
inline DualV<N> lerpAxisV(VecF s, VecF ds, int axis, const DualV<N>& A, const DualV<N>& B)
{
    DualV<N> r;
    const VecF diff = B.v - A.v;
    r.v = A.v + s * diff;
#pragma GCC unroll 4
    for (int k = 0; k < N; ++k) r.d[k] = A.d[k] + s * (B.d[k] - A.d[k]);
    r.d[axis] = r.d[axis] + ds * diff;
    return r;
}

/// Value and gradient from the lanes' cells k and fractions d[a] = {f, f - 1}, fades s.
template <class HashT, int N>
inline void pointsGradCore(const VecU (&k)[N][2], const VecF (&d)[N][2], const VecF* s, VecF& value, VecF* grad)
{
    VecF ds[N];
    for (int a = 0; a < N; ++a) ds[a] = splatF(30.0f) * d[a][0] * d[a][0] * d[a][1] * d[a][1];  // fadeQuinticDeriv
    VecU part[1 << N];  // the chain hash per corner
    cornerHashes<HashT, N>(k, part);
    const VecU one = VecU(splatF(1.0f));
    DualV<N> v[1 << N];
#pragma GCC unroll 16
    for (int c = 0; c < (1 << N); ++c) {
        const VecU nh = ~part[c];
        VecF dot = signedTerm<0>(nh, d[0][c & 1]);
        dot = dot + signedTerm<1>(nh, d[1][(c >> 1) & 1]);
        dot = dot + signedTerm<2>(nh, d[2][(c >> 2) & 1]);
        if constexpr (N == 4) dot = dot + signedTerm<3>(nh, d[3][(c >> 3) & 1]);
        v[c].v = dot;
        v[c].d[0] = VecF(one ^ (nh << 31));  // gradBit: +1, or -1 where the bit is clear
        v[c].d[1] = VecF(one ^ ((nh << 30) & 0x80000000u));
        v[c].d[2] = VecF(one ^ ((nh << 29) & 0x80000000u));
        if constexpr (N == 4) v[c].d[3] = VecF(one ^ ((nh << 28) & 0x80000000u));
    }
    int width = 1 << N;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        width >>= 1;
#pragma GCC unroll 8
        for (int j = 0; j < width; ++j) v[j] = lerpAxisV<N>(s[a], ds[a], a, v[2 * j], v[2 * j + 1]);
    }
    const VecF scale = splatF(2.0f / float(N));
    value = scale * v[0].v;
    for (int a = 0; a < N; ++a) grad[a] = scale * v[0].d[a];
}

/// derivative.h's detail::FwdReal on lanes: every operation's value is the plain one and the
/// derivatives follow its sum and product rules in its order, zeros and their signs included, so
/// that modifiedRawRowsGrad()'s operations give its bits (pointsGradRowsCore).
template <int N>
struct FwdV {
    VecF v;
    VecF d[N];
};

template <int N>
inline FwdV<N> fwdConst(VecF c)
{
    FwdV<N> r;
    r.v = c;
    for (int k = 0; k < N; ++k) r.d[k] = splatF(0.0f);
    return r;
}

template <int N>
inline FwdV<N> fwdAdd(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v + b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] + b.d[k];
    return r;
}

template <int N>
inline FwdV<N> fwdSub(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v - b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] - b.d[k];
    return r;
}

template <int N>
inline FwdV<N> fwdMul(const FwdV<N>& a, const FwdV<N>& b)
{
    FwdV<N> r;
    r.v = a.v * b.v;
    for (int k = 0; k < N; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
    return r;
}

/// signedTerm on a forward number: where the bit is clear, value and derivatives flip sign.
template <int N>
inline FwdV<N> fwdFlip(const FwdV<N>& a, VecU signMask)
{
    FwdV<N> r;
    r.v = VecF(VecU(a.v) ^ signMask);
    for (int k = 0; k < N; ++k) r.d[k] = VecF(VecU(a.d[k]) ^ signMask);
    return r;
}

/// lerp(t, a, b) = a + t (b - a) on forward numbers (lattice.h's lerp, run on FwdReal).
template <int N>
inline FwdV<N> fwdLerp(const FwdV<N>& t, const FwdV<N>& a, const FwdV<N>& b)
{
    return fwdAdd<N>(a, fwdMul<N>(t, fwdSub<N>(b, a)));
}

/// Mode rows' value and gradient from the lanes' cells and fractions: modifiedRawRowsGrad()
/// (derivative.h, detail::modifiedRawRowsCore on FwdReal) operation for operation.
template <class HashT, int N>
inline void pointsGradRowsCore(const VecU (&k)[N][2], const VecF (&d)[N][2], const VecF* s, VecF& value, VecF* grad)
{
    FwdV<N> f[N], g[N], sf[N];
    for (int a = 0; a < N; ++a) {
        f[a] = fwdConst<N>(d[a][0]);
        f[a].d[a] = splatF(1.0f);
        g[a] = fwdSub<N>(f[a], fwdConst<N>(splatF(1.0f)));
        sf[a] = fwdConst<N>(s[a]);
        sf[a].d[a] = splatF(30.0f) * d[a][0] * d[a][0] * d[a][1] * d[a][1];  // fadeQuinticDeriv
    }
    VecU part[1 << N];  // the chain hash per corner
    cornerHashes<HashT, N>(k, part);
    constexpr int kFace = 1 << (N - 1);
    FwdV<N> face[2][2];
    for (int o = 0; o < 2; ++o) {
        FwdV<N> gx[kFace], r[kFace];
        for (int t = 0; t < kFace; ++t) {
            const int c = o | (t << 1);
            const VecU nh = ~part[c];
            gx[t] = fwdConst<N>(VecF(VecU(splatF(1.0f)) ^ (nh << 31)));  // gradBit: F(+-1)
            FwdV<N> dd = fwdFlip<N>(((c >> 1) & 1) ? g[1] : f[1], (nh << 30) & 0x80000000u);
            for (int a = 2; a < N; ++a)
                dd = fwdAdd<N>(dd, fwdFlip<N>(((c >> a) & 1) ? g[a] : f[a], (nh << (31 - a)) & 0x80000000u));
            r[t] = dd;
        }
        int width = kFace;
        for (int a = 1; a < N; ++a) {  // nestedLerp over axes 1 .. N - 1, axis 1 innermost
            width >>= 1;
            for (int j = 0; j < width; ++j) {
                gx[j] = fwdLerp<N>(sf[a], gx[2 * j], gx[2 * j + 1]);
                r[j] = fwdLerp<N>(sf[a], r[2 * j], r[2 * j + 1]);
            }
        }
        face[o][0] = gx[0];
        face[o][1] = r[0];
    }
    const FwdV<N> a0 = fwdAdd<N>(fwdMul<N>(f[0], face[0][0]), face[0][1]);
    const FwdV<N> a1 = fwdAdd<N>(fwdMul<N>(g[0], face[1][0]), face[1][1]);
    const FwdV<N> raw = fwdLerp<N>(sf[0], a0, a1);
    const VecF scale = splatF(2.0f / float(N));
    value = scale * raw.v;
    for (int a = 0; a < N; ++a) grad[a] = scale * raw.d[a];
}

/// Value and gradient of the 16 points at index p0 of the axis arrays.
template <class HashT, int N, bool RowsT>
inline void pointsGradBlock(const AxisData* ax, size_t p0, VecF& value, VecF* grad)
{
    VecU k[N][2];
    VecF d[N][2], s[N];
    for (int a = 0; a < N; ++a) {
        k[a][0] = loadU(ax[a].i0 + p0);
        k[a][1] = loadU(ax[a].i1 + p0);
        d[a][0] = loadF(ax[a].f + p0);
        d[a][1] = loadF(ax[a].fm1 + p0);
        s[a] = loadF(ax[a].s + p0);
    }
    if constexpr (RowsT) pointsGradRowsCore<HashT, N>(k, d, s, value, grad);
    else pointsGradCore<HashT, N>(k, d, s, value, grad);
}

/// Values and gradients of job.n points (mode direct, or rows where RowsT).
template <class HashT, int N, bool RowsT>
void pointsGradRun(const PointGradJob& job)
{
    size_t p = 0;
    VecF value, grad[N];
    for (; p + kLanes <= job.n; p += kLanes) {
        pointsGradBlock<HashT, N, RowsT>(job.axis, p, value, grad);
        storeF(job.value + p, value);
        for (int a = 0; a < N; ++a) storeF(job.grad[a] + p, grad[a]);
    }
    if (p == job.n) return;
    // Tail: the remaining points copied into padded lanes (padding repeats the last point).
    alignas(64) uint32_t i0[4][kLanes], i1[4][kLanes];
    alignas(64) float f[4][kLanes], fm1[4][kLanes], s[4][kLanes];
    AxisData ax[4];
    for (int a = 0; a < N; ++a) {
        for (int l = 0; l < kLanes; ++l) {
            const size_t q = (p + size_t(l) < job.n) ? p + size_t(l) : job.n - 1;
            i0[a][l] = job.axis[a].i0[q];
            i1[a][l] = job.axis[a].i1[q];
            f[a][l] = job.axis[a].f[q];
            fm1[a][l] = job.axis[a].fm1[q];
            s[a][l] = job.axis[a].s[q];
        }
        ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    }
    pointsGradBlock<HashT, N, RowsT>(ax, 0, value, grad);
    float tmp[kLanes];
    const size_t rest = job.n - p;
    storeF(tmp, value);
    std::memcpy(job.value + p, tmp, rest * sizeof(float));
    for (int a = 0; a < N; ++a) {
        storeF(tmp, grad[a]);
        std::memcpy(job.grad[a] + p, tmp, rest * sizeof(float));
    }
}

template <template <class, int> class KernelT, class JobT>
void byHashDims(const JobT& job)
{
    if (job.dims == 3) {
        if (job.hash == kHashBbs61) KernelT<Bbs61, 3>::run(job);
        else if (job.hash == kHashPerm289) KernelT<Perm289, 3>::run(job);
        else KernelT<Pcg, 3>::run(job);
    } else {
        if (job.hash == kHashBbs61) KernelT<Bbs61, 4>::run(job);
        else if (job.hash == kHashPerm289) KernelT<Perm289, 4>::run(job);
        else KernelT<Pcg, 4>::run(job);
    }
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

// ---- Lattice split of a row of coordinates: lattice.h's own splitAxis(), compiled here so that
// std::floor becomes one instruction; flatten inlines it, so no out-of-line copy built with this
// file's -m flags exists for the linker to pick for other files (checked in noise/CMakeLists.txt).

typedef int32_t VecI8 __attribute__((vector_size(32)));
typedef uint32_t VecU8 __attribute__((vector_size(32)));
typedef int64_t VecL8 __attribute__((vector_size(64)));

/// floor() of doubles with |x| < 2^30: truncate, step down where that rounded up (exact).
inline VecD8 floorSmall(VecD8 x)
{
    const VecD8 t = __builtin_convertvector(__builtin_convertvector(x, VecI8), VecD8);
    return t > x ? t - 1.0 : t;
}

/// Eight coordinates at once where splitAxis() takes its plain path: no period, |q| < 2^30.
/// The same steps as lattice.h's splitAxis() (floor, f = q - fl, the f >= 1 fix-up to the next
/// lattice point, the non-negative remainder, i1 = i0 + 1 wrapped) and fadeQuintic(), each exact
/// or rounded identically; test_batch.cpp compares every result with the scalar evaluator.
template <uint64_t RingT>
inline bool splitBlock8(const SplitJob& job, size_t n)
{
    VecD8 q;
    std::memcpy(&q, job.q + n, sizeof q);
    const VecD8 aq = VecD8(VecL8(q) & 0x7fffffffffffffffll);
    if (job.period != 0) return false;
    for (int l = 0; l < 8; ++l)
        if (!(aq[l] < 1073741824.0)) return false;  // also NaN
    VecD8 fl = floorSmall(q);
    VecD8 f = q - fl;
    const auto over = f >= 1.0;  // p = -tiny: the lattice point fl + 1 with f = 0
    f = over ? VecD8{} : f;
    fl = over ? fl + 1.0 : fl;
    const VecI8 i = __builtin_convertvector(fl, VecI8);
    VecU8 i0, i1;
    if constexpr (RingT == (uint64_t(1) << 32)) {
        i0 = VecU8(i);  // two's complement, as floorMod's power-of-two branch
        i1 = i0 + 1u;
    } else {
        constexpr int32_t kRing = int32_t(RingT);
        VecI8 r = i % kRing;  // C's remainder, then into [0, ring) as floorMod() does
        r = r < 0 ? r + kRing : r;
        i0 = VecU8(r);
        i1 = VecU8(r + 1 == kRing ? VecI8{} : r + 1);
    }
    const VecF8 ff = __builtin_convertvector(f, VecF8);
    const VecF8 s = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
    const VecF8 fm1 = ff - 1.0f;
    std::memcpy(job.i0 + n, &i0, sizeof i0);
    std::memcpy(job.i1 + n, &i1, sizeof i1);
    std::memcpy(job.f + n, &ff, sizeof ff);
    std::memcpy(job.fm1 + n, &fm1, sizeof fm1);
    std::memcpy(job.s + n, &s, sizeof s);
    return true;
}

template <uint64_t RingT>
inline void splitRow(const SplitJob& job)
{
    size_t n0 = 0;
    while (n0 + 8 <= job.count && splitBlock8<RingT>(job, n0)) n0 += 8;
    for (size_t n = n0; n < job.count; ++n) {
        const AxisSplit sp = splitAxis(job.q[n], job.period, RingT);
        const float f = static_cast<float>(sp.f);
        job.i0[n] = sp.i0;
        job.i1[n] = sp.i1;
        job.f[n] = f;
        job.fm1[n] = f - 1.0f;
        job.s[n] = fadeQuintic(f);
    }
}

__attribute__((flatten)) void splitEntry(const SplitJob& job)
{
    if (job.hash == kHashBbs61) splitRow<61>(job);
    else if (job.hash == kHashPerm289) splitRow<289>(job);
    else splitRow<uint64_t(1) << 32>(job);
}

// ---- Points straight from interleaved coordinates: the split, the hashes and the blend of a
// block of 16 points in registers, with no per-axis arrays in between (the split kernel above
// plus pointsDirect() cost twice the noise itself on random points).
//
// Fast lanes: |q| < 2^30 and q - floor(q) < 1.  There every step below is one that splitAxis()
// (lattice.h) performs, exactly or with the same rounding:
//  - floor(q) is exact (roundscale, or floorSmall: q fits int32);
//  - f = q - fl is the same double subtraction, float(f) the same round-to-nearest;
//  - the cell reduction floorMod(fl, R) is exact in double: fl + 1/2 is exact, and
//    x = (fl + 1/2) / R has the same floor as fl / R (fl is an integer) and a fractional part
//    (j + 1/2) / R, j = 0 .. R-1, so x is at least 1/(2R) >= 1/578 > 2^-10 from any integer;
//    y = (fl + 1/2) * RN(1/R) is within |x| 2^-51 < 2^-27 of x, hence floor(y) = floor(fl / R)
//    and r = fl - R floor(y) lies in [0, R) with R floor(y) and the subtraction exact (integers
//    below 2^53).  For pcg (ring 2^32) the cell is int32(fl) in two's complement, floorMod's
//    power-of-two branch.
// Any other lane (|q| >= 2^30, NaN, infinity, and -tiny, where f rounds to 1) sends its block
// of 16 to splitAxis() itself, lane by lane.  test_batch.cpp compares both against the point
// evaluator at and around every one of these edges.

constexpr double kFastBound = 1073741824.0;  // 2^30

inline VecD8 floorD(VecD8 x)
{
#if defined(__AVX512F__)
    // The zero-masked form: GCC 12 warns about the unmasked one's undefined pass-through
    // operand, and the merge-masked one makes the compiler copy x first (46 vmovapd per 64
    // points in the VBMI kernel).
    return VecD8(_mm512_maskz_roundscale_pd(__mmask8(0xff), __m512d(x), _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
#else
    return floorSmall(x);  // every lane that is used has |x| < 2^30
#endif
}

inline VecD8 absD8(VecD8 x) { return VecD8(VecL8(x) & 0x7fffffffffffffffll); }

/// Splits 8 coordinates on the fast path: the fraction f and the reduced cell; returns the lanes
/// (all bits set) where that path is exact.
template <uint64_t RingT>
inline VecL8 splitFast8(VecD8 q, VecD8& f, VecI8& cell)
{
    VecL8 ok = VecL8(absD8(q) < kFastBound);  // false for NaN
    q = ok ? q : VecD8{};  // other lanes are redone exactly; keep the conversions in range
    const VecD8 fl = floorD(q);
    f = q - fl;
    ok = ok & VecL8(f < 1.0);
    if constexpr (RingT == (uint64_t(1) << 32)) {
        cell = __builtin_convertvector(fl, VecI8);
    } else {
        constexpr double kR = double(RingT);
        const VecD8 quot = floorD((fl + 0.5) * (1.0 / kR));
        cell = __builtin_convertvector(fl - quot * kR, VecI8);
    }
    return ok;
}

/// Coordinates of axis a of 8 points, from the 8 * N doubles at p.
template <int N>
inline VecD8 axisOf8(const double* p, int a)
{
    VecD8 v[N];
    std::memcpy(v, p, sizeof v);
    if constexpr (N == 3) {
        if (a == 0) return __builtin_shufflevector(__builtin_shufflevector(v[0], v[1], 0, 3, 6, 9, 12, 15, 0, 0), v[2], 0, 1, 2, 3, 4, 5, 10, 13);
        if (a == 1) return __builtin_shufflevector(__builtin_shufflevector(v[0], v[1], 1, 4, 7, 10, 13, 0, 0, 0), v[2], 0, 1, 2, 3, 4, 8, 11, 14);
        return __builtin_shufflevector(__builtin_shufflevector(v[0], v[1], 2, 5, 8, 11, 14, 0, 0, 0), v[2], 0, 1, 2, 3, 4, 9, 12, 15);
    } else {
        const int lo = (a >> 1) * 2;  // axes (0, 1) or (2, 3) come out of one pair of shuffles
        const VecD8 t1 = lo == 0 ? __builtin_shufflevector(v[0], v[1], 0, 4, 8, 12, 1, 5, 9, 13)
                                 : __builtin_shufflevector(v[0], v[1], 2, 6, 10, 14, 3, 7, 11, 15);
        const VecD8 t2 = lo == 0 ? __builtin_shufflevector(v[2], v[3], 0, 4, 8, 12, 1, 5, 9, 13)
                                 : __builtin_shufflevector(v[2], v[3], 2, 6, 10, 14, 3, 7, 11, 15);
        if (a & 1) return __builtin_shufflevector(t1, t2, 4, 5, 6, 7, 12, 13, 14, 15);
        return __builtin_shufflevector(t1, t2, 0, 1, 2, 3, 8, 9, 10, 11);
    }
}

inline VecF joinF(VecF8 a, VecF8 b) { return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15); }
inline VecI joinI(VecI8 a, VecI8 b) { return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15); }

/// The corner hashes of pointsBlock() from the lanes' cells (the chain written out level by
/// level, as the grid kernel's plane set-up does, so that every array stays in registers), and
/// the blended value.
template <class HashT, int N>
inline VecF pointsFromCells(const VecU (&k)[N][2], const LaneFrac<N>& fr)
{
    // t[q]: hash of the trailing axes, q's bit j = offset on axis (N - L + j) at level L.
    // Where the hash has them (bbs61 on AVX-512), the first step skips the reduction (the cells
    // are below the ring) and the last one returns ~h, the form the sign flips take.
    auto first = [](VecU x) {
        if constexpr (HashT::kHasLastNot) return HashT::permBelowRing(x);
        else return HashT::perm(x);
    };
    auto lastNot = [](VecU t, VecU x) {
        if constexpr (HashT::kHasLastNot) return HashT::permNotSum(t, x);
        else return VecU(~HashT::perm(t + x));
    };
    VecU t1[2], t2[4];
    t1[0] = first(k[N - 1][0]);
    t1[1] = first(k[N - 1][1]);
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q) t2[q] = HashT::perm(k[N - 2][q & 1] + t1[q >> 1]);
    if constexpr (N == 3) {
        VecU nh[8];
#pragma GCC unroll 8
        for (int q = 0; q < 8; ++q) nh[q] = lastNot(t2[q >> 1], k[0][q & 1]);
        return directFromNotHashes<3>(nh, fr);
    } else {
        VecU t3[8];
#pragma GCC unroll 8
        for (int q = 0; q < 8; ++q) t3[q] = HashT::perm(k[1][q & 1] + t2[q >> 1]);
        VecU nh[16];
#pragma GCC unroll 16
        for (int q = 0; q < 16; ++q) nh[q] = lastNot(t3[q >> 1], k[0][q & 1]);
        return directFromNotHashes<4>(nh, fr);
    }
}

/// One block of 16 points at p (16 * N doubles); false = some lane needs the exact split.
/// RowsT: mode rows (rowsFromHashes on the corner hashes), else direct (pointsFromCells).
template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT = false>
inline bool fusedBlockFast(const PointsFusedJob& job, const double* p, VecF& out)
{
    VecU k[N][2];
    LaneFrac<N> fr;
    VecL8 ok = VecL8{} - 1;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        VecD8 q[2] = {axisOf8<N>(p, a), axisOf8<N>(p + 8 * N, a)};
        if constexpr (TransformT)
            for (VecD8& x : q) x = x * job.freq + job.off[a];
        VecD8 f[2];
        VecI8 c[2];
        ok &= splitFast8<RingT>(q[0], f[0], c[0]);
        ok &= splitFast8<RingT>(q[1], f[1], c[1]);
        const VecF ff = joinF(__builtin_convertvector(f[0], VecF8), __builtin_convertvector(f[1], VecF8));
        const VecU i0 = VecU(joinI(c[0], c[1]));
        k[a][0] = i0;
        if constexpr (RingT == (uint64_t(1) << 32)) k[a][1] = i0 + 1u;
        else k[a][1] = i0 + 1u == uint32_t(RingT) ? VecU{} : i0 + 1u;
        fr.d[a][0] = ff;
        fr.d[a][1] = ff - 1.0f;
        fr.s[a] = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
    }
    bool all = true;
    for (int l = 0; l < 8; ++l) all = all && ok[l] != 0;
    if (!all) return false;
    if constexpr (RowsT) {
        VecU h[1 << N];
        cornerHashes<HashT, N>(k, h);
        out = rowsFromHashes<N>(h, fr);
    } else {
        out = pointsFromCells<HashT, N>(k, fr);
    }
    return true;
}

/// The same block through splitAxis() lane by lane (the exact path), non-finite lanes giving 0.
/// Out of line (a rare block), flattened so that splitAxis() is inlined here too.
template <class HashT, int N, uint64_t RingT, bool RowsT = false>
__attribute__((noinline, flatten)) VecF fusedBlockExact(const PointsFusedJob& job, const double* p)
{
    alignas(64) uint32_t i0[N][kLanes], i1[N][kLanes];
    alignas(64) float f[N][kLanes], fm1[N][kLanes], s[N][kLanes];
    bool zero[kLanes] = {};
    for (int l = 0; l < kLanes; ++l)
        for (int a = 0; a < N; ++a) {
            double q = p[l * N + a];
            if (job.transform) q = q * job.freq + job.off[a];
            if (!(q - q == 0.0)) {  // not finite
                zero[l] = true;
                q = 0.0;
            }
            const AxisSplit sp = splitAxis(q, 0, RingT);
            const float ff = static_cast<float>(sp.f);
            i0[a][l] = sp.i0;
            i1[a][l] = sp.i1;
            f[a][l] = ff;
            fm1[a][l] = ff - 1.0f;
            s[a][l] = fadeQuintic(ff);
        }
    AxisData ax[N];
    for (int a = 0; a < N; ++a) ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    VecF v = pointsBlock<HashT, N, RowsT>(ax, 0);
    for (int l = 0; l < kLanes; ++l)
        if (zero[l]) v[l] = 0.0f;
    return v;
}

template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT = false>
void pointsFusedRun(const PointsFusedJob& job)
{
    size_t i = 0;
    for (; i + kLanes <= job.n; i += kLanes) {
        const double* p = job.pts + i * N;
        VecF v;
        if (!fusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, p, v)) v = fusedBlockExact<HashT, N, RingT, RowsT>(job, p);
        storeF(job.out + i, v);
    }
    if (i == job.n) return;
    // Tail: the remaining points padded with copies of the last one.
    double pad[kLanes * N];
    for (int l = 0; l < kLanes; ++l) {
        const size_t src = (i + size_t(l) < job.n) ? i + size_t(l) : job.n - 1;
        for (int a = 0; a < N; ++a) pad[l * N + a] = job.pts[src * N + size_t(a)];
    }
    VecF v;
    if (!fusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, pad, v)) v = fusedBlockExact<HashT, N, RingT, RowsT>(job, pad);
    float tmp[kLanes];
    storeF(tmp, v);
    std::memcpy(job.out + i, tmp, (job.n - i) * sizeof(float));
}

template <class HashT, int N, uint64_t RingT>
void pointsFusedT(const PointsFusedJob& job)
{
    if (job.rows) {
        if (job.transform) pointsFusedRun<HashT, N, RingT, true, true>(job);
        else pointsFusedRun<HashT, N, RingT, false, true>(job);
        return;
    }
    if (job.transform) pointsFusedRun<HashT, N, RingT, true>(job);
    else pointsFusedRun<HashT, N, RingT, false>(job);
}

#if defined(__AVX512VBMI__)
// ---- bbs61 points on byte lanes (AVX-512 VBMI, the AVX-512-VBMI target).
//
// Every input of the bbs61 chain is below 128: a reduced cell is in [0, 61) and a hash in
// [0, 61), so a sum of the two is below 122.  One vpermi2b (_mm512_permutex2var_epi8) looks 64
// byte lanes up in a 128-entry table, so a block of 64 points is hashed in byte lanes: the 14
// (3D) or 30 (4D) permutations of the chain become 14 or 30 byte adds and table lookups per 64
// points instead of five dword operations each per 16.  The last lookup returns, instead of
// h = P(k), the byte whose bits 7, 6, 5, 4 are set where bits 0, 1, 2, 3 of h are clear (where
// signedTerm() flips the sign of the axis's term); one vpermb per 16 points moves those bytes
// into the top byte of dword lanes, where bit 31 - a is the flip of axis a.  The split, the
// sign flips, the dot products and the lerps are the operations of fusedBlockFast() and
// directFromNotHashes(), lane for lane, so the values are the same bits.

/// P(k mod 61) for k < 128 (bbs61's permutation on the chain's sums), as bytes.
struct Bbs61Bytes {
    alignas(64) uint8_t perm[128];
    alignas(64) uint8_t flips[128];  ///< bit 7 - a set where bit a of P(k mod 61) is clear
    /// vpermb indices: byte 4 j + 3 = 16 b + j (sub-block b's byte j to the top of dword j).
    /// A constant, not built on the stack per block: 16 byte stores read back as one vector
    /// miss store forwarding (measured: the first vpermb after it took 11% of the samples).
    alignas(64) uint8_t widen[4][64];
    constexpr Bbs61Bytes() : perm(), flips(), widen()
    {
        for (int b = 0; b < 4; ++b)
            for (int j = 0; j < 16; ++j) widen[b][4 * j + 3] = uint8_t(16 * b + j);
        for (int k = 0; k < 128; ++k) {
            const int m = k % 61;
            const int h = (m * m) % 61;
            perm[k] = uint8_t(h);
            int f = 0;
            for (int a = 0; a < 4; ++a)
                if (!((h >> a) & 1)) f |= 0x80 >> a;
            flips[k] = uint8_t(f);
        }
    }
};
constexpr Bbs61Bytes kBbs61Bytes{};

/// 16 cells (int32 in [0, 61)) as 16 bytes (vpmovdb; the masked forms of the intrinsics, as
/// floorD(): GCC 12 warns about the unmasked ones' undefined pass-through operand).
typedef uint8_t VecB16 __attribute__((vector_size(16)));
typedef uint8_t VecB32 __attribute__((vector_size(32)));
typedef uint8_t VecB64 __attribute__((vector_size(64)));
inline VecB16 cellBytes(VecI c) { return VecB16(_mm512_maskz_cvtepi32_epi8(__mmask16(0xffff), __m512i(c))); }

inline __m512i joinBytes(VecB16 a, VecB16 b, VecB16 c, VecB16 d)
{
    const VecB32 lo = __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18,
                                              19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
    const VecB32 hi = __builtin_shufflevector(c, d, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18,
                                              19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
    return __m512i(__builtin_shufflevector(
        lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28,
        29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56,
        57, 58, 59, 60, 61, 62, 63));
}

/// vpermb: byte l of the result is t[idx[l] mod 64].
inline __m512i permBytes(__m512i idx, __m512i t) { return _mm512_maskz_permutexvar_epi8(~__mmask64(0), idx, t); }

/// splitFast8<61>() in fewer instructions, the same bits: fl = floor(q), f = q - fl and the
/// cell fl - 61 floor((fl + 1/2) RN(1/61)) (the argument above pointsFromCells()' callers:
/// splitFast8), with two fused multiply-adds that round exactly as the separate operations
/// did: fma(fl, c, c/2) = RN(fl c + c/2) = RN((fl + 1/2) c), because c/2 = RN(1/61)/2 is exact
/// and so is fl + 1/2 (|fl| < 2^30); fma(-61, quot, fl) = fl - 61 quot, an integer below 2^31
/// (exact either way).  No lane check here: bbs61Block64() checks |q| < 2^30 (NaN fails too)
/// and float(f) < 1 for the whole block.
inline void splitVbmi8(__m512d q, __m256& ff, __m256i& cell)
{
    const __m512d fl = __m512d(floorD(VecD8(q)));
    ff = _mm512_maskz_cvtpd_ps(__mmask8(0xff), _mm512_sub_pd(q, fl));
    const double c = 1.0 / 61.0;
    const __m512d quot = __m512d(floorD(VecD8(_mm512_fmadd_pd(fl, _mm512_set1_pd(c), _mm512_set1_pd(0.5 * c)))));
    cell = _mm512_maskz_cvttpd_epi32(__mmask8(0xff), _mm512_fnmadd_pd(quot, _mm512_set1_pd(61.0), fl));
}

/// The N axes of 8 points (8 N doubles at p), de-interleaved with two-source permutes straight
/// from the loads (axisOf8() through a local array made GCC copy every block to the stack and
/// read it back).
template <int N>
inline void axesOf8(const double* p, __m512d (&q)[N])
{
    const __m512d v0 = _mm512_loadu_pd(p), v1 = _mm512_loadu_pd(p + 8), v2 = _mm512_loadu_pd(p + 16);
    if constexpr (N == 3) {
        q[0] = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), v1),
                                      _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13), v2);
        q[1] = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), v1),
                                      _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14), v2);
        q[2] = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), v1),
                                      _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15), v2);
    } else {
        const __m512d v3 = _mm512_loadu_pd(p + 24);
        const __m512i lo = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13), hi = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
        const __m512d a01 = _mm512_permutex2var_pd(v0, lo, v1), b01 = _mm512_permutex2var_pd(v2, lo, v3);
        const __m512d a23 = _mm512_permutex2var_pd(v0, hi, v1), b23 = _mm512_permutex2var_pd(v2, hi, v3);
        const __m512i first = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11), second = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
        q[0] = _mm512_permutex2var_pd(a01, first, b01);
        q[1] = _mm512_permutex2var_pd(a01, second, b01);
        q[2] = _mm512_permutex2var_pd(a23, first, b23);
        q[3] = _mm512_permutex2var_pd(a23, second, b23);
    }
}

/// The corner flips of 64 points from their cells k[a][0] (bytes in [0, 61), axis a): the next
/// cells k[a][1] and, per corner c (bit a = offset on axis a), the byte whose bits 7 - a are the
/// sign flips of the corner's terms.  The chain from the last axis down, as pointsFromCells():
/// t[q], q's bit j = offset on axis N - L + j at level L; cells < 64, so the first step is a
/// one-register vpermb.
template <int N>
inline void bbs61CornerFlips(__m512i (&k)[N][2], __m512i (&flips)[1 << N])
{
    const __m512i tLo = _mm512_load_si512(kBbs61Bytes.perm), tHi = _mm512_load_si512(kBbs61Bytes.perm + 64);
    const __m512i sLo = _mm512_load_si512(kBbs61Bytes.flips), sHi = _mm512_load_si512(kBbs61Bytes.flips + 64);
    const __m512i one = _mm512_set1_epi8(1), m61 = _mm512_set1_epi8(61);
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        const __m512i up = _mm512_add_epi8(k[a][0], one);  // i1 = i0 + 1, 61 wraps to 0:
        k[a][1] = _mm512_min_epu8(up, _mm512_sub_epi8(up, m61));  // min(u, u - 61) unsigned
    }
    __m512i t1[2], t2[4];
    t1[0] = permBytes(k[N - 1][0], tLo);
    t1[1] = permBytes(k[N - 1][1], tLo);
#pragma GCC unroll 4
    for (int q = 0; q < 4; ++q)
        t2[q] = _mm512_permutex2var_epi8(tLo, _mm512_add_epi8(k[N - 2][q & 1], t1[q >> 1]), tHi);
    if constexpr (N == 3) {
#pragma GCC unroll 8
        for (int q = 0; q < 8; ++q)
            flips[q] = _mm512_permutex2var_epi8(sLo, _mm512_add_epi8(k[0][q & 1], t2[q >> 1]), sHi);
    } else {
        __m512i t3[8];
#pragma GCC unroll 8
        for (int q = 0; q < 8; ++q)
            t3[q] = _mm512_permutex2var_epi8(tLo, _mm512_add_epi8(k[1][q & 1], t2[q >> 1]), tHi);
#pragma GCC unroll 16
        for (int q = 0; q < 16; ++q)
            flips[q] = _mm512_permutex2var_epi8(sLo, _mm512_add_epi8(k[0][q & 1], t3[q >> 1]), sHi);
    }
}

/// One block of 64 points (64 * N doubles at p); false = some lane needs the exact split (the
/// caller then redoes the block 16 points at a time through the existing path).
template <int N, bool TransformT, bool RowsT = false>
inline bool bbs61Block64(const PointsFusedJob& job, const double* p, float* out)
{
    VecF fd[4][N];  // f per sub-block of 16 points and axis
    VecF fs[4][N];  // fade s(f)
    VecB16 kb[N][4];
    __m512d big = _mm512_setzero_pd();  // max |q| of the block (vrangepd; NaN stays NaN)
    __mmask16 below1 = 0xffff;          // float(f) < 1 (false for NaN, and for -tiny)
#pragma GCC unroll 4
    for (int b = 0; b < 4; ++b) {
        const double* pb = p + 16 * N * b;
        __m512d qa[N], qb[N];
        axesOf8<N>(pb, qa);
        axesOf8<N>(pb + 8 * N, qb);
#pragma GCC unroll 4
        for (int a = 0; a < N; ++a) {
            VecD8 q[2] = {VecD8(qa[a]), VecD8(qb[a])};
            if constexpr (TransformT)
                for (VecD8& x : q) x = x * job.freq + job.off[a];
            big = _mm512_range_pd(big, _mm512_range_pd(__m512d(q[0]), __m512d(q[1]), 0x0b), 0x0b);  // max |.|
            __m256 f8[2];
            __m256i c8[2];
            splitVbmi8(__m512d(q[0]), f8[0], c8[0]);
            splitVbmi8(__m512d(q[1]), f8[1], c8[1]);
            const VecF ff = joinF(VecF8(f8[0]), VecF8(f8[1]));
            below1 = _mm512_mask_cmp_ps_mask(below1, __m512(ff), _mm512_set1_ps(1.0f), _CMP_LT_OQ);
            fd[b][a] = ff;
            fs[b][a] = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
            kb[a][b] = cellBytes(joinI(VecI8(c8[0]), VecI8(c8[1])));
        }
    }
    const __mmask8 small = _mm512_cmp_pd_mask(big, _mm512_set1_pd(kFastBound), _CMP_LT_OQ);
    if (below1 != 0xffff || small != 0xff) return false;

    __m512i k[N][2];
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) k[a][0] = joinBytes(kb[a][0], kb[a][1], kb[a][2], kb[a][3]);
    constexpr int kCorners = 1 << N;
    __m512i flips[kCorners];
    bbs61CornerFlips<N>(k, flips);
    // Sub-block b: byte 16 b + j of a flips vector goes to the top byte of dword j, where bit
    // 31 - a is the flip of axis a; d ^ ((w << a) & sign) is one vpternlogd after the shift.
    const __m512i sign = _mm512_set1_epi32(int(0x80000000u));
#pragma GCC unroll 1
    for (int b = 0; b < 4; ++b) {
        const __m512i widen = _mm512_load_si512(kBbs61Bytes.widen[b]);
        VecF d[N][2];
#pragma GCC unroll 4
        for (int a = 0; a < N; ++a) {
            d[a][0] = fd[b][a];
            d[a][1] = fd[b][a] - 1.0f;
        }
        if constexpr (RowsT) {
            // Mode rows (rowsFromHashes' operations): per x face o the corners c = o + 2 t, the
            // x gradient sign as a factor +-1 and the signed y, z (, w) terms summed.
            constexpr int kFace = kCorners / 2;
            VecF face[2][2];
#pragma GCC unroll 2
            for (int o = 0; o < 2; ++o) {
                VecF gx[kFace], r[kFace];
#pragma GCC unroll 8
                for (int t = 0; t < kFace; ++t) {
                    const int c = o | (t << 1);
                    const __m512i w = _mm512_maskz_permutexvar_epi8(__mmask64(0x8888888888888888ull), widen, flips[c]);
                    gx[t] = VecF(_mm512_ternarylogic_epi32(w, __m512i(splatF(1.0f)), sign, 0x6c));
                    VecF v = VecF(_mm512_ternarylogic_epi32(__m512i(VecU(w) << 1u), __m512i(d[1][(c >> 1) & 1]), sign, 0x6c));
#pragma GCC unroll 4
                    for (int a = 2; a < N; ++a)
                        v = v + VecF(_mm512_ternarylogic_epi32(__m512i(VecU(w) << unsigned(a)), __m512i(d[a][(c >> a) & 1]), sign, 0x6c));
                    r[t] = v;
                }
                face[o][0] = nestedLerp<N - 1>(gx, fs[b] + 1);
                face[o][1] = nestedLerp<N - 1>(r, fs[b] + 1);
            }
            const VecF a0 = d[0][0] * face[0][0] + face[0][1];
            const VecF a1 = d[0][1] * face[1][0] + face[1][1];
            storeF(out + 16 * b, splatF(2.0f / float(N)) * lerpV(fs[b][0], a0, a1));
            continue;
        }
        VecF v[kCorners];
#pragma GCC unroll 16
        for (int c = 0; c < kCorners; ++c) {
            const __m512i w = _mm512_maskz_permutexvar_epi8(__mmask64(0x8888888888888888ull), widen, flips[c]);
            __m512i t[N];
            t[0] = _mm512_ternarylogic_epi32(w, __m512i(d[0][c & 1]), sign, 0x6c);  // (w & sign) ^ d
#pragma GCC unroll 4
            for (int a = 1; a < N; ++a)
                t[a] = _mm512_ternarylogic_epi32(__m512i(VecU(w) << unsigned(a)), __m512i(d[a][(c >> a) & 1]), sign, 0x6c);
            VecF dot = VecF(t[0]) + VecF(t[1]);
            dot = dot + VecF(t[2]);
            if constexpr (N == 4) dot = dot + VecF(t[3]);
            v[c] = dot;
        }
        storeF(out + 16 * b, splatF(2.0f / float(N)) * nestedLerp<N>(v, fs[b]));
    }
    return true;
}

// ---- The same 64-point blocks in two passes over the coordinates, still interleaved (no
// de-interleaving of doubles, no fractions kept across the hashing):
//  1. cells: floor(q) as int32 straight from the double (vcvtpd2dq rounding down: the exact
//     floor for |q| < 2^31), reduced mod 61 in float on 16 lanes:
//         quot = floor(RN(x RN_f(1/61) + RN_f(1/61) / 2)),  r = x - 61 quot   (x = float(fl))
//     x is exact (|fl| < 2^24), the fused multiply-add rounds once, 61 quot and x - 61 quot are
//     integers below 2^24 (exact), and r = fl mod 61 in [0, 61) for every |fl| < 4,683,642: the
//     first failure is at |fl| = 4,683,642 (checked exhaustively; test_batch.cpp's
//     Batch.PointCellReductionExactBelowBound evaluates every cell up to the bound and the first
//     failing one through evalPoints).  Blocks with |fl| >= kCellBound = 2^22 (and NaN or
//     infinity, which convert to INT_MIN) go to the 16-lane path (exact to 2^30) and beyond it
//     to splitAxis().  The cells of all 64 points are then moved from interleaved to per-axis
//     byte lanes with vpermt2b, and hashed as bbs61Block64() does.  Pass 1 also forms
//     f = q - floor(q) (the same double operations as splitAxis()) and float(f), kept for pass 2
//     in a block buffer of floats (fracHalves()).
//  2. per 16 points: the floats de-interleaved (vpermt2ps), fade, corners, lerps; a block with
//     float(f) = 1 somewhere (q = -tiny, where splitAxis() moves to the next cell) is redone by
//     the 16-lane path.
// The octave transform q = p freq + off (two roundings, as octaveCoordinate()) is done once, in
// pass 1.
constexpr float kCellBound = 4194304.0f;  // 2^22

/// Index vectors of the de-interleaving permutes (see bbs61Block64Two()).
struct DeinterleaveIdx {
    alignas(64) uint8_t b3[3][64];     ///< 3D bytes: (3 l + a) mod 128 from the first two vectors,
    alignas(64) uint8_t b3m[3][64];    ///< then lane l kept (l) or, where 3 l + a >= 128, from the third (64 + 3 l + a - 128)
    alignas(64) int32_t f3[3][16];     ///< 3D floats: (3 i + a) mod 32, then as b3m
    alignas(64) int32_t f3m[3][16];
    alignas(64) uint8_t w3[3][64];     ///< 3D bytes of the 16-bit pass (packed order), as b3
    alignas(64) uint8_t w3m[3][64];
    /// Byte of coordinate c (< 64) of a group in the 16-bit pass: vpackssdw interleaves its two
    /// sources per 128-bit lane (four words of each), vpmovwb keeps the word order.
    static constexpr int packedByte(int c)
    {
        const int h = c / 32, r = c % 32;
        return r < 16 ? 32 * h + 8 * (r / 4) + r % 4 : 32 * h + 8 * ((r - 16) / 4) + 4 + (r - 16) % 4;
    }
    /// The point whose cell goes to byte lane l (bbs61Block64Two()): byte b of dword j holds
    /// point 16 b + j, so that sub-block b's corner flips are byte b of each dword lane.
    static constexpr int pointOfByte(int l) { return 16 * (l & 3) + (l >> 2); }
    constexpr DeinterleaveIdx() : b3(), b3m(), f3(), f3m(), w3(), w3m()
    {
        for (int a = 0; a < 3; ++a)
            for (int l = 0; l < 64; ++l) {
                const int g = 3 * pointOfByte(l) + a;
                w3[a][l] = uint8_t(g < 128 ? 64 * (g / 64) + packedByte(g % 64) : packedByte(g % 64));
                w3m[a][l] = uint8_t(g >= 128 ? 64 + packedByte(g - 128) : l);
            }
        for (int a = 0; a < 3; ++a) {
            for (int l = 0; l < 64; ++l) {
                const int g = 3 * pointOfByte(l) + a;
                b3[a][l] = uint8_t(g & 127);
                b3m[a][l] = uint8_t(g >= 128 ? 64 + g - 128 : l);
            }
            for (int i = 0; i < 16; ++i) {
                f3[a][i] = (3 * i + a) & 31;
                f3m[a][i] = 3 * i + a >= 32 ? 16 + 3 * i + a - 32 : i;
            }
        }
    }
};
constexpr DeinterleaveIdx kDeint{};

inline __m512i loadIdx(const void* p) { return _mm512_load_si512(p); }
/// Two halves into one register (the cast leaves the upper half undefined, so no zeroing move).
inline __m512i join256i(__m256i lo, __m256i hi) { return _mm512_inserti32x8(_mm512_castsi256_si512(lo), hi, 1); }

/// float(q - floor(q)) of 16 coordinates (two vectors of 8) to fb (64-byte aligned): the double
/// subtraction and the rounding to float of splitAxis() (lattice.h).  Pass 1 of
/// bbs61Block64Two() has the coordinates in registers, and pass 2 reads these floats instead of
/// loading every coordinate again: the caller's points need not be 64-byte aligned (a large
/// std::vector comes from mmap at 16 mod 64), and then each of pass 2's 48 loads of 64 points
/// crossed a cache line (measured: 3D points 715-719 -> 812-813 M/s, fbm6 110-111 -> 117-119).
inline void fracHalves(__m512d x0, __m512d x1, float* fb)
{
    const __m256 f0 = _mm512_maskz_cvtpd_ps(__mmask8(0xff), _mm512_sub_pd(x0, __m512d(floorD(VecD8(x0)))));
    const __m256 f1 = _mm512_maskz_cvtpd_ps(__mmask8(0xff), _mm512_sub_pd(x1, __m512d(floorD(VecD8(x1)))));
    _mm256_store_ps(fb, f0);  // two stores rather than a vinsertf32x8 (shuffle pipes) and one
    _mm256_store_ps(fb + 8, f1);
}

/// The 16-lane path for one sub-block of 16 points (out of line: rare).
template <int N, bool TransformT>
__attribute__((noinline, flatten)) void bbs61Sub16(const PointsFusedJob& job, const double* pb, float* out)
{
    VecF v;
    if (!fusedBlockFast<Bbs61, N, 61, TransformT>(job, pb, v)) v = fusedBlockExact<Bbs61, N, 61>(job, pb);
    storeF(out, v);
}

/// One block of 64 points (64 * N doubles at p) in the two passes above; false (nothing
/// written) = some cell is at or beyond kCellBound, or not finite.  offv: the octave offsets
/// per lane of a vector of 8 interleaved coordinates (vector u uses offv[u % 3]; 3D only:
/// 4D keeps bbs61Block64).
/// Int16T: pass 1 in 16-bit lanes for blocks with every |floor(q)| < 2^14 (see kCell16Bound),
/// false where one is not; else in float as described above.
template <int N, bool TransformT, bool Int16T>
inline bool bbs61Block64Two(const PointsFusedJob& job, const __m512d* offv, const double* p, float* out)
{
    static_assert(N == 3, "the two-pass block is laid out for 3D (4D keeps bbs61Block64: measured 1.5% faster)");
    constexpr int kPairs = 4 * N;  // 16 interleaved coordinates each
    alignas(64) float fb[64 * N];  // float(f) of every coordinate, interleaved as at p (fracHalves())
    const __m512d freq = _mm512_set1_pd(job.freq);
    __m512i k[N][2];
    if constexpr (Int16T) {
        // Per group of 64 coordinates: floor(q) as int32 (rounding down), packed to int16 with
        // signed saturation; |fl| < 2^14 <=> bits 15 and 14 of the word agree (NaN and infinity
        // convert to INT_MIN, saturate to -2^15 and fail too).  u = fl + 61 * 269 lies in
        // [25, 32793) and fl mod 61 = u mod 61 = u - 61 floor(u / 61), with floor(u / 61) =
        // (u * 34380) >> 21 (vpmulhuw, then a shift) exact for every u < 2^16 (34380 = ceil(2^21 /
        // 61); the error u * 28 / (2^21 * 61) < 0.0144 stays below 1/61; test_batch.cpp's
        // Batch.PointCellReductionExactBelowBound checks every cell).
        __m512i bad = _mm512_setzero_si512();
        __m512i Bg[N];
        // 61 hidden from the optimiser: GCC otherwise turns the multiply by 61 into three
        // shifts and subtractions per vector (measured: 18 more instructions per block).
        __m512i r61w = _mm512_set1_epi16(61);
        asm("" : "+v"(r61w));
#pragma GCC unroll 4
        for (int g = 0; g < N; ++g) {
            __m512i z[4];
#pragma GCC unroll 4
            for (int m = 0; m < 4; ++m) {
                __m512d x0 = _mm512_loadu_pd(p + 64 * g + 16 * m), x1 = _mm512_loadu_pd(p + 64 * g + 16 * m + 8);
                if constexpr (TransformT) {
                    x0 = _mm512_add_pd(_mm512_mul_pd(x0, freq), offv[(8 * g + 2 * m) % 3]);
                    x1 = _mm512_add_pd(_mm512_mul_pd(x1, freq), offv[(8 * g + 2 * m + 1) % 3]);
                }
                fracHalves(x0, x1, fb + 64 * g + 16 * m);
                z[m] = join256i(_mm512_maskz_cvt_roundpd_epi32(__mmask8(0xff), x0, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                                _mm512_maskz_cvt_roundpd_epi32(__mmask8(0xff), x1, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
            }
            const __m512i h[2] = {_mm512_packs_epi32(z[0], z[1]), _mm512_packs_epi32(z[2], z[3])};
            __m256i r8[2];
#pragma GCC unroll 2
            for (int j = 0; j < 2; ++j) {
                bad = _mm512_ternarylogic_epi32(bad, h[j], _mm512_slli_epi16(h[j], 1), 0xf6);  // bad | (h ^ (h << 1))
                const __m512i u = _mm512_add_epi16(h[j], _mm512_set1_epi16(61 * 269));
                const __m512i q = _mm512_srli_epi16(_mm512_mulhi_epu16(u, _mm512_set1_epi16(short(34380))), 5);
                r8[j] = _mm512_maskz_cvtepi16_epi8(~__mmask32(0), _mm512_sub_epi16(u, _mm512_mullo_epi16(q, r61w)));
            }
            Bg[g] = join256i(r8[0], r8[1]);
        }
        if (_mm512_test_epi16_mask(bad, _mm512_set1_epi16(short(0x8000))) != 0) return false;
#pragma GCC unroll 3
        for (int a = 0; a < 3; ++a)
            k[a][0] = _mm512_permutex2var_epi8(_mm512_permutex2var_epi8(Bg[0], loadIdx(kDeint.w3[a]), Bg[1]),
                                               loadIdx(kDeint.w3m[a]), Bg[2]);
    } else {
        const __m512 c = _mm512_set1_ps(1.0f / 61.0f), c2 = _mm512_set1_ps(0.5f * (1.0f / 61.0f));
        const __m512 r61 = _mm512_set1_ps(61.0f);
        __m512 big = _mm512_setzero_ps();  // max |float(fl)| (vrangeps)
        VecB16 cb[kPairs];
#pragma GCC unroll 16
        for (int j = 0; j < kPairs; ++j) {
            __m512d x0 = _mm512_loadu_pd(p + 16 * j), x1 = _mm512_loadu_pd(p + 16 * j + 8);
            if constexpr (TransformT) {
                x0 = _mm512_add_pd(_mm512_mul_pd(x0, freq), offv[(2 * j) % 3]);
                x1 = _mm512_add_pd(_mm512_mul_pd(x1, freq), offv[(2 * j + 1) % 3]);
            }
            fracHalves(x0, x1, fb + 16 * j);
            const __m256i i0 = _mm512_maskz_cvt_roundpd_epi32(__mmask8(0xff), x0, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
            const __m256i i1 = _mm512_maskz_cvt_roundpd_epi32(__mmask8(0xff), x1, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
            const __m512 x = _mm512_maskz_cvtepi32_ps(__mmask16(0xffff), join256i(i0, i1));
            big = _mm512_range_ps(big, x, 0x0b);  // max |.|
            const __m512 quot = _mm512_maskz_roundscale_ps(__mmask16(0xffff), _mm512_fmadd_ps(x, c, c2),
                                                          _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
            const __m512i r = _mm512_maskz_cvttps_epi32(__mmask16(0xffff), _mm512_fnmadd_ps(quot, r61, x));
            cb[j] = cellBytes(VecI(r));
        }
        if (_mm512_cmp_ps_mask(big, _mm512_set1_ps(kCellBound), _CMP_LT_OQ) != 0xffff) return false;

        // Interleaved cell bytes (coordinate 64 m + l in byte l of B[m]) to per-axis lanes k[a][0].
        __m512i B[N];
#pragma GCC unroll 4
        for (int m = 0; m < N; ++m) B[m] = joinBytes(cb[4 * m], cb[4 * m + 1], cb[4 * m + 2], cb[4 * m + 3]);
#pragma GCC unroll 3
        for (int a = 0; a < 3; ++a)
            k[a][0] = _mm512_permutex2var_epi8(_mm512_permutex2var_epi8(B[0], loadIdx(kDeint.b3[a]), B[1]),
                                               loadIdx(kDeint.b3m[a]), B[2]);
    }

    constexpr int kCorners = 1 << N;
    __m512i flips[kCorners];
    bbs61CornerFlips<N>(k, flips);

    const __m512i sign = _mm512_set1_epi32(int(0x80000000u));
    // Software-pipelined: stage A (fractions, fades) of sub-block b + 1 is issued before stage B
    // (corners, lerps) of sub-block b, so that the out-of-order core overlaps their chains.
    VecF d[2][N][2], s[2][N];
    __mmask16 below1 = 0xffff;  // float(f) < 1 in every sub-block so far (false where q = -tiny)
    auto stageA = [&](int b, int slot) {
        __m512 F[N];
#pragma GCC unroll 4
        for (int j = 0; j < N; ++j) {
            F[j] = _mm512_load_ps(fb + 16 * N * b + 16 * j);
            below1 = _mm512_mask_cmp_ps_mask(below1, F[j], _mm512_set1_ps(1.0f), _CMP_LT_OQ);
        }
        VecF fa[N];
#pragma GCC unroll 3
        for (int a = 0; a < 3; ++a)
            fa[a] = VecF(_mm512_permutex2var_ps(_mm512_permutex2var_ps(F[0], loadIdx(kDeint.f3[a]), F[1]),
                                                loadIdx(kDeint.f3m[a]), F[2]));
#pragma GCC unroll 4
        for (int a = 0; a < N; ++a) {
            const VecF ff = fa[a];
            d[slot][a][0] = ff;
            d[slot][a][1] = ff - 1.0f;
            s[slot][a] = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
        }
    };
    auto stageB = [&](int b, int slot) {
        VecF v[kCorners];
#pragma GCC unroll 16
        for (int cc = 0; cc < kCorners; ++cc) {
            // Sub-block b's flips are byte b of each dword: bit 8 b + 7 - a is the flip of axis
            // a, rotated to bit 31 (vprold, on the multiply pipes; a vpermb per corner and
            // sub-block was on the shuffle pipes, this kernel's busiest).
            const VecU f = VecU(flips[cc]);
            __m512i t[N];
#pragma GCC unroll 4
            for (int a = 0; a < N; ++a) {
                const unsigned r = unsigned(8 * (3 - b) + a);
                const VecU w = r == 0 ? f : (f << r) | (f >> (32u - r));
                t[a] = _mm512_ternarylogic_epi32(__m512i(w), __m512i(d[slot][a][(cc >> a) & 1]), sign, 0x6c);  // (w & sign) ^ d
            }
            VecF dot = VecF(t[0]) + VecF(t[1]);
            dot = dot + VecF(t[2]);
            if constexpr (N == 4) dot = dot + VecF(t[3]);
            v[cc] = dot;
        }
        storeF(out + 16 * b, splatF(2.0f / float(N)) * nestedLerp<N>(v, s[slot]));
    };
    stageA(0, 0);
    stageA(1, 1);
    stageB(0, 0);
    stageA(2, 0);
    stageB(1, 1);
    stageA(3, 1);
    stageB(2, 0);
    stageB(3, 1);
    // A lane with float(f) = 1 somewhere (rare): the whole block again through the 16-lane path,
    // whose fast and exact splits handle it (one test per block instead of a branch per
    // sub-block).
    if (__builtin_expect(below1 != 0xffff, 0))
        for (int b = 0; b < 4; ++b) bbs61Sub16<N, TransformT>(job, p + 16 * N * b, out + 16 * b);
    return true;
}

template <int N, bool TransformT, bool RowsT>
void bbs61PointsRun(const PointsFusedJob& job)
{
    __m512d offv[3] = {};  // bbs61Block64Two()'s octave offsets (3D)
    if constexpr (TransformT && N == 3)
        for (int m = 0; m < 3; ++m) {
            alignas(64) double o[8];
            for (int l = 0; l < 8; ++l) o[l] = job.off[(8 * m + l) % 3];
            offv[m] = _mm512_load_pd(o);
        }
    size_t i = 0;
    for (; i + 4 * kLanes <= job.n; i += 4 * kLanes) {
        const double* p = job.pts + i * N;
        if constexpr (N == 3 && !RowsT) {  // the two-pass block blends in the direct order only
            if (bbs61Block64Two<N, TransformT, true>(job, offv, p, job.out + i)) continue;
            if (bbs61Block64Two<N, TransformT, false>(job, offv, p, job.out + i)) continue;
        }
        if (bbs61Block64<N, TransformT, RowsT>(job, p, job.out + i)) continue;
        for (int b = 0; b < 4; ++b) {  // a block with an exact-path lane: 16 points at a time
            const double* pb = p + 16 * N * b;
            VecF v;
            if (!fusedBlockFast<Bbs61, N, 61, TransformT, RowsT>(job, pb, v)) v = fusedBlockExact<Bbs61, N, 61, RowsT>(job, pb);
            storeF(job.out + i + 16 * b, v);
        }
    }
    if (i == job.n) return;
    PointsFusedJob rest = job;  // the last 0-63 points through the 16-lane path
    rest.n = job.n - i;
    rest.pts = job.pts + i * N;
    rest.out = job.out + i;
    pointsFusedRun<Bbs61, N, 61, TransformT, RowsT>(rest);
}

template <int N>
void bbs61PointsT(const PointsFusedJob& job)
{
    if (job.rows) {
        if (job.transform) bbs61PointsRun<N, true, true>(job);
        else bbs61PointsRun<N, false, true>(job);
        return;
    }
    if (job.transform) bbs61PointsRun<N, true, false>(job);
    else bbs61PointsRun<N, false, false>(job);
}
#endif  // __AVX512VBMI__

__attribute__((flatten)) void pointsFusedEntry(const PointsFusedJob& job)
{
#if defined(__AVX512VBMI__)
    if (job.hash == kHashBbs61) {
        if (job.dims == 3) bbs61PointsT<3>(job);
        else bbs61PointsT<4>(job);
        return;
    }
#endif
    if (job.dims == 3) {
        if (job.hash == kHashBbs61) pointsFusedT<Bbs61, 3, 61>(job);
        else if (job.hash == kHashPerm289) pointsFusedT<Perm289, 3, 289>(job);
        else pointsFusedT<Pcg, 3, uint64_t(1) << 32>(job);
    } else {
        if (job.hash == kHashBbs61) pointsFusedT<Bbs61, 4, 61>(job);
        else if (job.hash == kHashPerm289) pointsFusedT<Perm289, 4, 289>(job);
        else pointsFusedT<Pcg, 4, uint64_t(1) << 32>(job);
    }
}

// ---- Points with the gradient straight from interleaved coordinates: the fused split above
// (fusedBlockFast's steps, the same cells and fractions) feeding pointsGradCore() (mode rows:
// pointsGradRowsCore()); blocks with a
// lane off the fast path take splitAxis() lane by lane (fusedBlockExact's way).

template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT>
inline bool gradFusedBlockFast(const PointsGradFusedJob& job, const double* p, VecF& value, VecF* grad)
{
    VecU k[N][2];
    VecF d[N][2], s[N];
    VecL8 ok = VecL8{} - 1;
#pragma GCC unroll 4
    for (int a = 0; a < N; ++a) {
        VecD8 q[2] = {axisOf8<N>(p, a), axisOf8<N>(p + 8 * N, a)};
        if constexpr (TransformT)
            for (VecD8& x : q) x = x * job.freq + job.off[a];
        VecD8 f[2];
        VecI8 c[2];
        ok &= splitFast8<RingT>(q[0], f[0], c[0]);
        ok &= splitFast8<RingT>(q[1], f[1], c[1]);
        const VecF ff = joinF(__builtin_convertvector(f[0], VecF8), __builtin_convertvector(f[1], VecF8));
        const VecU i0 = VecU(joinI(c[0], c[1]));
        k[a][0] = i0;
        if constexpr (RingT == (uint64_t(1) << 32)) k[a][1] = i0 + 1u;
        else k[a][1] = i0 + 1u == uint32_t(RingT) ? VecU{} : i0 + 1u;
        d[a][0] = ff;
        d[a][1] = ff - 1.0f;
        s[a] = ff * ff * ff * (ff * (ff * 6.0f - 15.0f) + 10.0f);  // fadeQuintic
    }
    bool all = true;
    for (int l = 0; l < 8; ++l) all = all && ok[l] != 0;
    if (!all) return false;
    if constexpr (RowsT) pointsGradRowsCore<HashT, N>(k, d, s, value, grad);
    else pointsGradCore<HashT, N>(k, d, s, value, grad);
    return true;
}

template <class HashT, int N, uint64_t RingT, bool RowsT>
__attribute__((noinline, flatten)) void gradFusedBlockExact(const PointsGradFusedJob& job, const double* p, VecF& value,
                                                            VecF* grad)
{
    alignas(64) uint32_t i0[N][kLanes], i1[N][kLanes];
    alignas(64) float f[N][kLanes], fm1[N][kLanes], s[N][kLanes];
    bool zero[kLanes] = {};
    for (int l = 0; l < kLanes; ++l)
        for (int a = 0; a < N; ++a) {
            double q = p[l * N + a];
            if (job.transform) q = q * job.freq + job.off[a];
            if (!(q - q == 0.0)) {  // not finite: the point evaluator's 0 and zero gradient
                zero[l] = true;
                q = 0.0;
            }
            const AxisSplit sp = splitAxis(q, 0, RingT);
            const float ff = static_cast<float>(sp.f);
            i0[a][l] = sp.i0;
            i1[a][l] = sp.i1;
            f[a][l] = ff;
            fm1[a][l] = ff - 1.0f;
            s[a][l] = fadeQuintic(ff);
        }
    AxisData ax[N];
    for (int a = 0; a < N; ++a) ax[a] = {i0[a], i1[a], f[a], fm1[a], s[a]};
    pointsGradBlock<HashT, N, RowsT>(ax, 0, value, grad);
    for (int l = 0; l < kLanes; ++l)
        if (zero[l]) {
            value[l] = 0.0f;
            for (int a = 0; a < N; ++a) grad[a][l] = 0.0f;
        }
}

template <class HashT, int N, uint64_t RingT, bool TransformT, bool RowsT>
void pointsGradFusedRun(const PointsGradFusedJob& job)
{
    size_t i = 0;
    VecF value, grad[N];
    for (; i + kLanes <= job.n; i += kLanes) {
        const double* p = job.pts + i * N;
        if (!gradFusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, p, value, grad))
            gradFusedBlockExact<HashT, N, RingT, RowsT>(job, p, value, grad);
        storeF(job.value + i, value);
        for (int a = 0; a < N; ++a) storeF(job.grad[a] + i, grad[a]);
    }
    if (i == job.n) return;
    double pad[kLanes * N];  // the remaining points padded with copies of the last one
    for (int l = 0; l < kLanes; ++l) {
        const size_t src = (i + size_t(l) < job.n) ? i + size_t(l) : job.n - 1;
        for (int a = 0; a < N; ++a) pad[l * N + a] = job.pts[src * N + size_t(a)];
    }
    if (!gradFusedBlockFast<HashT, N, RingT, TransformT, RowsT>(job, pad, value, grad))
        gradFusedBlockExact<HashT, N, RingT, RowsT>(job, pad, value, grad);
    float tmp[kLanes];
    const size_t rest = job.n - i;
    storeF(tmp, value);
    std::memcpy(job.value + i, tmp, rest * sizeof(float));
    for (int a = 0; a < N; ++a) {
        storeF(tmp, grad[a]);
        std::memcpy(job.grad[a] + i, tmp, rest * sizeof(float));
    }
}

template <class HashT, int N, uint64_t RingT>
void pointsGradFusedT(const PointsGradFusedJob& job)
{
    if (job.rows) {
        if (job.transform) pointsGradFusedRun<HashT, N, RingT, true, true>(job);
        else pointsGradFusedRun<HashT, N, RingT, false, true>(job);
        return;
    }
    if (job.transform) pointsGradFusedRun<HashT, N, RingT, true, false>(job);
    else pointsGradFusedRun<HashT, N, RingT, false, false>(job);
}

__attribute__((flatten)) void pointsGradFusedEntry(const PointsGradFusedJob& job)
{
    if (job.dims == 3) {
        if (job.hash == kHashBbs61) pointsGradFusedT<Bbs61, 3, 61>(job);
        else if (job.hash == kHashPerm289) pointsGradFusedT<Perm289, 3, 289>(job);
        else pointsGradFusedT<Pcg, 3, uint64_t(1) << 32>(job);
    } else {
        if (job.hash == kHashBbs61) pointsGradFusedT<Bbs61, 4, 61>(job);
        else if (job.hash == kHashPerm289) pointsGradFusedT<Perm289, 4, 289>(job);
        else pointsGradFusedT<Pcg, 4, uint64_t(1) << 32>(job);
    }
}

// ---- Fractal sums, in double, in fractal.cpp's order of operations.

typedef uint64_t VecU64 __attribute__((vector_size(64)));
/// std::fabs: clear the sign bit (so -0 gives +0, as fabs does).
inline VecD8 absD(VecD8 x) { return VecD8(VecU64(x) & 0x7fffffffffffffffull); }

/// One octave's term added in fractal.cpp's order; the sum starts at 0.0 as there (0 + -0 = +0).
template <int KindT, bool InitT, bool OutT>
void accumulateT(const AccumJob& job)
{
    size_t i = 0;
    const VecD8 w = {job.weight, job.weight, job.weight, job.weight, job.weight, job.weight, job.weight, job.weight};
    for (; i + 8 <= job.n; i += 8) {
        VecF8 vf;
        std::memcpy(&vf, job.v + i, sizeof vf);
        const VecD8 v = __builtin_convertvector(vf, VecD8);
        VecD8 sum = VecD8{};
        if constexpr (!InitT) std::memcpy(&sum, job.sum + i, sizeof sum);
        if constexpr (KindT == 0) {
            sum = sum + w * v;
        } else if constexpr (KindT == 1) {
            sum = sum + w * absD(v);
        } else {
            VecD8 weight = VecD8{} + 1.0;
            if (!job.first) {
                VecD8 prev;
                std::memcpy(&prev, job.prev + i, sizeof prev);
                weight = prev * job.ridgeGain;
                weight = weight < 0.0 ? VecD8{} : weight;  // std::clamp(x, 0, 1)
                weight = weight > 1.0 ? VecD8{} + 1.0 : weight;
            }
            VecD8 signal = job.ridgeOffset - absD(v);
            signal = signal * signal;
            std::memcpy(job.prev + i, &signal, sizeof signal);
            sum = sum + ((w * signal) * weight) * job.ridgeNorm;
        }
        if constexpr (OutT) {
            const VecF8 f = __builtin_convertvector(sum, VecF8);
            std::memcpy(job.out + i, &f, sizeof f);
        } else {
            std::memcpy(job.sum + i, &sum, sizeof sum);
        }
    }
    for (; i < job.n; ++i) {
        const double v = double(job.v[i]);
        double sum = InitT ? 0.0 : job.sum[i];
        if constexpr (KindT == 0) {
            sum += job.weight * v;
        } else if constexpr (KindT == 1) {
            sum += job.weight * __builtin_fabs(v);
        } else {
            double weight = 1.0;
            if (!job.first) {
                weight = job.prev[i] * job.ridgeGain;
                weight = weight < 0.0 ? 0.0 : (weight > 1.0 ? 1.0 : weight);
            }
            double signal = job.ridgeOffset - __builtin_fabs(v);
            signal *= signal;
            job.prev[i] = signal;
            sum += job.weight * signal * weight * job.ridgeNorm;
        }
        if constexpr (OutT) job.out[i] = float(sum);
        else job.sum[i] = sum;
    }
}

template <int KindT>
void accumulateKind(const AccumJob& job)
{
    if (job.init) {
        if (job.out) accumulateT<KindT, true, true>(job);
        else accumulateT<KindT, true, false>(job);
    } else {
        if (job.out) accumulateT<KindT, false, true>(job);
        else accumulateT<KindT, false, false>(job);
    }
}

void accumulateEntry(const AccumJob& job)
{
    if (job.kind == 0) accumulateKind<0>(job);
    else if (job.kind == 1) accumulateKind<1>(job);
    else accumulateKind<2>(job);
}

}  // namespace

const KernelTable kTable = {VOXNOISE_SIMD_NAME, &gridEntry, &pointsEntry, &accumulateEntry, &splitEntry,
                             &pointsFusedEntry, &pointsGradEntry, &pointsGradFusedEntry};

}  // namespace voxnoise::noise::simd::VOXNOISE_SIMD_NS
