/// @file fill_kernels.cpp  The fill's leaf loops (fill_kernels.h): target_clones for AVX-512, AVX2 and the baseline.
#include "fill_kernels.h"

#include <voxnoise/noise/batch.h>

#include <cmath>
#include <cstring>
#include <limits>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#endif

namespace voxnoise::volumes::detail {

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VOXNOISE_FILL_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VOXNOISE_FILL_CLONES
#endif

// Leaf loops written so that GCC vectorises them (lanes kept apart; selects, not branches).
// Each gives the bits of the plain loop: max, comparisons and float conversions are exact.

/// Per x slice of a leaf (the 64 voxels v = 64 x + 8 y + z), max(0, the largest e[v]), over
/// every voxel or over those with in[v] set.
VOXNOISE_FILL_CLONES void sliceMaxima(const double* e, const uint8_t* in, double out[8])
{
    for (int x = 0; x < 8; ++x) {
        double m[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        const double* ex = e + x * 64;
        if (in) {
            const uint8_t* ix = in + x * 64;
            for (int v = 0; v < 64; v += 8)
                for (int k = 0; k < 8; ++k) {
                    const double y = ix[v + k] ? ex[v + k] : 0.0;
                    m[k] = m[k] < y ? y : m[k];
                }
        } else {  // the 8 lanes as one vector (GCC left the array form scalar): the same maxima
            typedef double Lanes __attribute__((vector_size(64)));
            Lanes acc = {0, 0, 0, 0, 0, 0, 0, 0};
            for (int v = 0; v < 64; v += 8) {
                Lanes y;
                std::memcpy(&y, ex + v, sizeof y);
                acc = acc < y ? y : acc;
            }
            for (int k = 0; k < 8; ++k) m[k] = acc[k];
        }
        double r = 0.0;
        for (double y : m) r = r < y ? y : r;
        out[x] = r;
    }
}

/// Bit x set where x slice x of a leaf holds a density above the threshold as a float.
VOXNOISE_FILL_CLONES unsigned slicesAbove(const double* d, float threshold)
{
    unsigned bits = 0;
    for (int x = 0; x < 8; ++x) {
        int n = 0;
        for (int v = 0; v < 64; ++v) n += float(d[x * 64 + v]) > threshold ? 1 : 0;
        bits |= unsigned(n > 0) << x;
    }
    return bits;
}

/// d[v] = eroded[v] where float(d[v]) is above the threshold, for v < count.
VOXNOISE_FILL_CLONES void applyErosion(double* d, const double* eroded, float threshold, size_t count)
{
    for (size_t v = 0; v < count; ++v) d[v] = float(d[v]) > threshold ? eroded[v] : d[v];
}


template <bool Abs, bool Init>
inline __attribute__((always_inline)) unsigned addRow(double* su, const double* lim, uint8_t* al, const float* v, int n, double w,
                                                      double rest)
{
    unsigned stopped = 0;
    for (int k = 0; k < n; ++k) {
        const double t = Abs ? std::fabs(double(v[k])) : double(v[k]);
        const double x = (Init ? 0.0 : su[k]) + w * t;
        su[k] = x;
        const unsigned stop = unsigned(al[k]) & unsigned(x + rest <= lim[k]);  // alive is 0 or 1
        stopped += stop;
        al[k] = uint8_t(unsigned(al[k]) ^ stop);
    }
    return stopped;
}

/// Bit z set where byte z of the 8 flags (bytes 0 or 1) at @a row is 1: byte z's bit 0 goes to
/// bit 56 + z of the product (its terms x_z 2^(8z + 56 - 7z); the others land on distinct bits
/// below 56, no carry, or above 63).
inline unsigned rowBits(const uint8_t* row)
{
    uint64_t w;
    std::memcpy(&w, row, 8);
    return unsigned((w * 0x0102040810204080ull) >> 56);
}

/// The alive rows and columns of the box's slice @a i after its add, ORed into ym / zm.
inline void markExtents(const PieceAdd& p, int i, size_t base)
{
    const unsigned cols = ((1u << p.nbz) - 1u) << p.z0;  // the piece's columns (another piece of the box may follow)
    unsigned yb = 0, zb = 0;
    for (int j = 0; j < p.nby; ++j) {
        const unsigned r = rowBits(p.alive + base - size_t(p.z0) + size_t(j) * 8) & cols;
        yb |= unsigned(r != 0) << (p.y0 + j);
        zb |= r;
    }
    p.ym[p.lx0 + i] = uint8_t(p.ym[p.lx0 + i] | yb);
    p.zm[p.lx0 + i] = uint8_t(p.zm[p.lx0 + i] | zb);
}

template <bool Abs, bool Init>
inline __attribute__((always_inline)) unsigned addPieceT(const PieceAdd& p, const float* v)
{
    unsigned stopped = 0;
    for (int i = 0; i < p.nbx; ++i) {
        const int lx = p.lx0 + i;
        const size_t base = size_t(lx >> 3) * 512 + size_t(lx & 7) * 64 + size_t(p.y0) * 8 + size_t(p.z0);
        const float* vi = v + size_t(i) * size_t(p.nby) * size_t(p.nbz);
        if (p.nbz == 8) {  // whole z rows: the box's rows are contiguous in the sums too
            stopped += addRow<Abs, Init>(p.sum + base, p.limit + base, p.alive + base, vi, p.nby * 8, p.weight, p.rest);
        } else {
            for (int j = 0; j < p.nby; ++j) {
                const size_t u = base + size_t(j) * 8;
                stopped += addRow<Abs, Init>(p.sum + u, p.limit + u, p.alive + u, vi + size_t(j) * size_t(p.nbz), p.nbz, p.weight, p.rest);
            }
        }
        markExtents(p, i, base);
    }
    return stopped;
}

/// The octave values @a v of the box @a p added to the sums, the early exit applied; returns how
/// many voxels stopped.
VOXNOISE_FILL_CLONES unsigned addPiece(const PieceAdd& p, const float* v)
{
    if (p.absValue) return p.init ? addPieceT<true, true>(p, v) : addPieceT<true, false>(p, v);
    return p.init ? addPieceT<false, true>(p, v) : addPieceT<false, false>(p, v);
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VOXNOISE_FILL_AVX512 1
#define VOXNOISE_AVX512_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq")))
/// addPiece in AVX-512, a y row (up to 8 voxels, one masked vector) at a time: the same operations
/// per voxel (float to double, |.|, w t, sum + w t, sum + rest <= limit, ordered: NaN false), so
/// the same bits; the row's alive flags come out as a mask, which gives the extents directly.
/// (GCC vectorised the portable loop in 4-lane halves with the byte flags unpacked: perf put it at
/// 8% of the 0.005 frame's samples.)
template <bool Abs, bool Init, bool Shift>
VOXNOISE_AVX512_TARGET inline unsigned addPiece512T(const PieceAdd& p, const float* v)
{
    double* const sum = p.sum;
    const double* const limit = p.limit;
    uint8_t* const alive = p.alive;
    const int y0 = p.y0, nby = p.nby, nbz = p.nbz;
    const __m512d w = _mm512_set1_pd(p.weight), rest = _mm512_set1_pd(p.rest);
    // A y row is one vector over the row's 8 z places (lanes z0 .. z0 + nbz - 1 in use), so that
    // every access stays inside its row (a masked store that spans into the next row's bytes
    // stalls that row's load: no store forwarding); the slice's 64 alive flags are one mask.
    const __mmask8 m = __mmask8((1u << nbz) - 1u), lanes = __mmask8(unsigned(m) << p.z0);
    const __m512i shift = _mm512_and_si512(_mm512_sub_epi64(_mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7), _mm512_set1_epi64(p.z0)),
                                           _mm512_set1_epi64(7));
    const __m512i one = _mm512_set1_epi8(1);
    uint64_t box = 0;  // the piece's voxels of a slice, bit 8 y + z
    for (int j = 0; j < nby; ++j) box |= uint64_t(lanes) << (8 * (y0 + j));
    unsigned stopped = 0;
    for (int i = 0; i < p.nbx; ++i) {
        const int lx = p.lx0 + i;
        const size_t slice = size_t(lx >> 3) * 512 + size_t(lx & 7) * 64;
        const float* vi = v + size_t(i) * size_t(nby) * size_t(nbz);
        uint64_t le = 0;  // sum + rest <= limit, bit 8 y + z
        for (int j = 0; j < nby; ++j) {
            const size_t row = slice + size_t(y0 + j) * 8;
            __m512d t = _mm512_maskz_cvtps_pd(m, _mm256_maskz_loadu_ps(m, vi + size_t(j) * size_t(nbz)));
            if (Shift) t = _mm512_maskz_permutexvar_pd(lanes, shift, t);  // lane z0 + k: value k
            if (Abs) t = _mm512_abs_pd(t);
            const __m512d wt = _mm512_mul_pd(w, t);
            const __m512d x = _mm512_add_pd(Init ? _mm512_setzero_pd() : _mm512_maskz_loadu_pd(lanes, sum + row), wt);
            _mm512_mask_storeu_pd(sum + row, lanes, x);
            const __mmask8 below = _mm512_mask_cmp_pd_mask(lanes, _mm512_add_pd(x, rest), _mm512_maskz_loadu_pd(lanes, limit + row), _CMP_LE_OQ);
            le |= uint64_t(below) << (8 * (y0 + j));
        }
        const __m512i flags = _mm512_loadu_si512(alive + slice);
        const uint64_t a = _mm512_test_epi8_mask(flags, flags);
        const uint64_t stop = a & le, now = a & ~stop;
        if (stop) _mm512_storeu_si512(alive + slice, _mm512_maskz_mov_epi8(now, one));
        stopped += unsigned(__builtin_popcountll(stop));
        const uint64_t in = now & box;
        const __m128i bytes = _mm_cvtsi64_si128(int64_t(in));
        uint64_t cols = in | (in >> 32);
        cols |= cols >> 16;
        cols |= cols >> 8;
        p.ym[lx] = uint8_t(p.ym[lx] | unsigned(_mm_test_epi8_mask(bytes, bytes)));
        p.zm[lx] = uint8_t(p.zm[lx] | unsigned(cols & 0xff));
    }
    return stopped;
}

VOXNOISE_AVX512_TARGET unsigned addPiece512(const PieceAdd& p, const float* v)
{
    const bool shift = p.z0 != 0;
    if (p.absValue) {
        if (p.init) return shift ? addPiece512T<true, true, true>(p, v) : addPiece512T<true, true, false>(p, v);
        return shift ? addPiece512T<true, false, true>(p, v) : addPiece512T<true, false, false>(p, v);
    }
    if (p.init) return shift ? addPiece512T<false, true, true>(p, v) : addPiece512T<false, true, false>(p, v);
    return shift ? addPiece512T<false, false, true>(p, v) : addPiece512T<false, false, false>(p, v);
}
#else
unsigned addPiece512(const PieceAdd& p, const float* v) { return addPiece(p, v); }
#endif

/// Whether the fill adds the octaves with addPiece512: an AVX-512 CPU, and the noise's batch
/// target an AVX-512 one (so VOXNOISE_DEBUG=simd=AVX2 or setBatchTarget runs the portable add too).
bool useAddPiece512()
{
#ifdef VOXNOISE_FILL_AVX512
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512dq") && std::strncmp(noise::batchTarget(), "AVX-512", 7) == 0;
#else
    return false;
#endif
}

/// alive[v] = 1 where voxel v of a leaf is in a slice of @a slices, inside the domain (@a in null:
/// all are) and undecided (its limit below @a bound), else 0; returns how many are alive.
VOXNOISE_FILL_CLONES unsigned markUndecided(const double* limit, double bound, const uint8_t* in, unsigned slices, uint8_t* alive)
{
    unsigned count = 0;
    if (in) {
        for (int v = 0; v < 512; ++v) {
            const unsigned ok = ((slices >> (v >> 6)) & 1u) & unsigned(in[v] != 0) & unsigned(!(bound <= limit[v]));
            alive[v] = uint8_t(ok);
            count += ok;
        }
    } else {
        for (int v = 0; v < 512; ++v) {
            const unsigned ok = ((slices >> (v >> 6)) & 1u) & unsigned(!(bound <= limit[v]));
            alive[v] = uint8_t(ok);
            count += ok;
        }
    }
    return count;
}

/// d[v] kept where alive[v], +0 where not (`alive[v] ? d[v] : 0.0`), as a mask of the bits (vectorises;
/// the loop in the leaf pass was 1.1% of the 0.005 frame's samples: perf).
VOXNOISE_FILL_CLONES void zeroDead(const uint8_t* alive, size_t count, double* d)
{
    for (size_t v = 0; v < count; ++v) {
        uint64_t b;
        std::memcpy(&b, d + v, 8);
        b &= 0u - uint64_t(alive[v] != 0);
        std::memcpy(d + v, &b, 8);
    }
}

/// n[v] = float(sum[v]) where alive, 0 elsewhere (a stale sum is converted, never kept).
VOXNOISE_FILL_CLONES void aliveNoise(const double* sum, const uint8_t* alive, size_t count, float* n)
{
    for (size_t v = 0; v < count; ++v) {  // alive[v] ? x : +0.0f, as a mask of the bits (vectorises)
        const float x = float(sum[v]);
        uint32_t b;
        std::memcpy(&b, &x, 4);
        b &= 0u - uint32_t(alive[v] != 0);
        std::memcpy(n + v, &b, 4);
    }
}


/// The smallest and largest active value of a leaf (+inf, -inf where none), in 16 lanes as vectors
/// (GCC left the byte-indexed loop scalar: perf, 1.8% of the 0.005 frame's samples): the active
/// values are above the threshold (no NaN; densities, so no -0), whose extremes are the same in
/// any order.
VOXNOISE_FILL_CLONES void activeRange(const float* values, const uint8_t* on, float& lo, float& hi)
{
    typedef float Floats16 __attribute__((vector_size(64)));
    typedef int32_t Ints16 __attribute__((vector_size(64)));
    typedef uint8_t Bytes16 __attribute__((vector_size(16)));
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const Floats16 up = Floats16{} + kInf, down = Floats16{} - kInf;
    Floats16 l = up, h = down;
    for (int v = 0; v < 512; v += 16) {
        Bytes16 b;
        Floats16 x;
        std::memcpy(&b, on + v, sizeof b);
        std::memcpy(&x, values + v, sizeof x);
        const Ints16 active = __builtin_convertvector(b, Ints16) != 0;
        const Floats16 xl = active ? x : up, xh = active ? x : down;
        l = xl < l ? xl : l;
        h = h < xh ? xh : h;
    }
    lo = kInf;
    hi = -kInf;
    for (int k = 0; k < 16; ++k) {
        lo = l[k] < lo ? l[k] : lo;
        hi = hi < h[k] ? h[k] : hi;
    }
}

/// A leaf's float values (0, the background, where not above the threshold) and its active flags.
VOXNOISE_FILL_CLONES void leafValues(const double* d, float threshold, float* values, uint8_t* on)
{
    for (int v = 0; v < 512; ++v) {
        const float x = float(d[v]);
        const bool above = x > threshold;
        values[v] = above ? x : 0.0f;
        on[v] = above ? 1 : 0;
    }
}

bool constantLeaf(const float* v)
{
    float lo = v[0], hi = v[0];
    for (int i = 1; i < 512; ++i) {
        if (v[i] < lo) {
            if ((hi - v[i]) > 0.0f) return false;
            lo = v[i];
        } else if (v[i] > hi) {
            if ((v[i] - lo) > 0.0f) return false;
            hi = v[i];
        }
    }
    return true;
}

}  // namespace voxnoise::volumes::detail
