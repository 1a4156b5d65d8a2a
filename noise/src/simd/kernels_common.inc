/// @file kernels_common.inc  The lane types and helpers every batch kernel family shares: loads, the permutations of hash.h on
/// lanes, signed terms, lerps and the blend of corner values (a part of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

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

/// The lanes of a hash policy that has no lane form of its own: its scalar perm() once per lane
/// (the same integers, for any input).  flatten inlines HashT::perm, so that no out-of-line copy
/// built with this file's -m flags exists.
template <class HashT>
struct LanesGeneric {
    static constexpr bool kHasLastNot = false;
    static VecU permLastNot(VecU, int32_t) { return VecU{}; }
    __attribute__((flatten)) static uint32_t perm(uint32_t k) { return HashT::perm(k); }
    __attribute__((flatten)) static VecU perm(VecU k)
    {
        VecU r;
        for (int l = 0; l < kLanes; ++l) r[l] = HashT::perm(k[l]);
        return r;
    }
};

/// The lane form of a registry policy (hash.h) that the kernels instantiate.
template <class HashT>
struct LanesOf {
    using type = LanesGeneric<HashT>;
};
template <>
struct LanesOf<HashBbs61> {
    using type = Bbs61;
};
template <>
struct LanesOf<HashPerm289> {
    using type = Perm289;
};
template <>
struct LanesOf<HashPcg> {
    using type = Pcg;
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
