/// @file kernels_points_vbmi.inc  bbs61 point kernels on byte lanes, compiled on the AVX-512-VBMI target only (a part of
/// batch_kernels.inc).
/// Included inside batch_kernels.inc's anonymous namespace, once per target, after the parts before it.
#ifndef VOXNOISE_SIMD_NS
#error "include batch_kernels.inc, not this part"
#endif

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

/// Pass 1 of bbs61Block64Two() in 16-bit lanes: float(f) of every coordinate into fb and the
/// cells k[a][0] of the 64 points; false where some |floor(q)| >= 2^14 (or q is not finite).
template <int N, bool TransformT>
inline __attribute__((always_inline)) bool bbs61CellsInt16(const PointsFusedJob& job, const __m512d* offv, const double* p,
                                                           float* fb, __m512i (&k)[N][2])
{
    const __m512d freq = _mm512_set1_pd(job.freq);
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
    return true;
}

/// Pass 1 of bbs61Block64Two() in float (the reduction described above): float(f) into fb and the
/// cells k[a][0]; false where some |floor(q)| >= kCellBound (or q is not finite).
template <int N, bool TransformT>
inline __attribute__((always_inline)) bool bbs61CellsFloat(const PointsFusedJob& job, const __m512d* offv, const double* p,
                                                           float* fb, __m512i (&k)[N][2])
{
    constexpr int kPairs = 4 * N;  // 16 interleaved coordinates each
    const __m512d freq = _mm512_set1_pd(job.freq);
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
    return true;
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
    alignas(64) float fb[64 * N];  // float(f) of every coordinate, interleaved as at p (fracHalves())
    __m512i k[N][2];
    if constexpr (Int16T) {
        if (!bbs61CellsInt16<N, TransformT>(job, offv, p, fb, k)) return false;
    } else if (!bbs61CellsFloat<N, TransformT>(job, offv, p, fb, k)) {
        return false;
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
