/// @file kernels_points_fused.inc  The lattice split of a row, and point kernels straight from interleaved coordinates: split,
/// hashes and blend of 16 points in registers (a part of batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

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
    byHash(job.hash, [&](auto h) { splitRow<decltype(h)::kRing>(job); });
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
