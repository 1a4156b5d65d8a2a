/// @file fill.cpp  The sparse fill (TBB over 8^3 leaves, batch noise per leaf) and the atomic .vdb writer.
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/tiles.h>
#include <voxnoise/volumes/velocity.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/version.h>

#include "look_stats.h"
#include "vdb_serialize.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/NodeManager.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <future>
#include <limits>
#include <ostream>
#include <streambuf>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include <sys/mman.h>
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#endif
#include <unistd.h>

namespace voxnoise::volumes {

namespace {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3STree::LeafNodeType;  ///< the velocity grid's (velocity.h)
constexpr int kLeafDim = 8;
constexpr int kBlockLeaves = 8;  ///< a block of 8^3 leaves (64^3 voxels) is tested before its leaves
constexpr int kRunLeaves = 8;    ///< leaves per evalGrid call (a run along x)
constexpr int kMaxBlobs = 64;    ///< scene.cpp allows 1 to 64 blobs

int64_t floorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// The index range of voxels that can hold density: the domain clipped to the shape's bounds.
bool activeRegion(const Scene& s, int64_t lo[3], int64_t hi[3])
{
    const IndexBox box = domainIndexBox(s);
    double wlo[3], whi[3];
    shapeBounds(s, wlo, whi);
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::max<int64_t>(box.lo[size_t(a)], int64_t(std::floor(wlo[a] / s.voxelSize)));
        hi[a] = std::min<int64_t>(box.hi[size_t(a)], int64_t(std::ceil(whi[a] / s.voxelSize)));
        if (hi[a] < lo[a]) return false;
    }
    return true;
}

/// fn(l0, l1) for each maximal stretch [l0, l1) of the @a count leaves whose flag is set.
template <class Fn>
void forEachStretch(const bool* flags, int count, Fn&& fn)
{
    for (int l = 0; l < count;) {
        if (!flags[l]) {
            ++l;
            continue;
        }
        int l1 = l;
        while (l1 < count && flags[l1]) ++l1;
        fn(l, l1);
        l = l1;
    }
}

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

/// One evalGrid result (a box of the stretch, x-major, z fastest) added into the octave sums, and
/// the per-octave early exit of those voxels at once: what the box's octave add and then
/// stopBelowLimit over its slices did, in the same operations (a voxel's sum is final for the
/// octave once its box is added; a voxel outside every box is dead already).  It also ORs, per x
/// slice lx of the box, the rows (bit y) and columns (bit z) holding a voxel still alive into
/// ym[lx] and zm[lx]: the next octave's box extents, without a scan of the alive flags.
struct PieceAdd {
    double* sum;
    const double* limit;
    uint8_t* alive;
    uint8_t *ym, *zm;                ///< per x slice of the stretch: alive rows, alive columns (ORed)
    int lx0, y0, z0, nbx, nby, nbz;  ///< the box: first x slice of the stretch, first y, z; extents
    double weight, rest;             ///< the octave's weight; the bound of the octaves left + margin
    bool absValue, init;             ///< turbulence (w |v|); the first octave (sum = 0 + w v)
};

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
#endif

/// Whether the fill adds the octaves with addPiece512: an AVX-512 CPU, and the noise's batch
/// target an AVX-512 one (so VOXNOISE_SIMD=avx2 or setBatchTarget runs the portable add too).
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
/// the loop in the leaf pass was 1.1% of the 0.005 frame's samples: perf, at caa9bef).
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

/// Bit x set where x slice x of a leaf's 512 flags (bytes 0 or 1) holds a 1.
unsigned slicesHolding(const uint8_t* flags)
{
    unsigned bits = 0;
    for (int x = 0; x < 8; ++x) {
        uint64_t any = 0;
        for (int w = 0; w < 8; ++w) {
            uint64_t word;
            std::memcpy(&word, flags + x * 64 + w * 8, 8);
            any |= word;
        }
        bits |= unsigned(any != 0) << x;
    }
    return bits;
}

int lowestSlice(unsigned bits) { return __builtin_ctz(bits); }
int highestSlice(unsigned bits) { return 31 - __builtin_clz(bits); }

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

/// One window of a grid axis whose coordinates are exactly origin + double(first + i) * step for
/// i < count (batch.h's GridSpec rule), from index @a begin of the window.
struct AxisPiece {
    int begin, count;
    double origin, step;
    int64_t first;
};

/// The base fractal octave by octave, for the per-octave early exit (issue 14, target 4). Where
/// the batch kernels evaluate the noise (modified, direct, float: values in [-1, 1], the point
/// evaluator's as floats) and the sum is an fbm (or none) or a turbulence (a periodic axis too:
/// each octave's noise has the octave's periods, its coordinates the reduction of octaveCoordinate),
/// the fill sums the octaves itself in Fractal::eval's order and arithmetic (sum = 0 + w_0 v_0,
/// then sum + w_i v_i, |v_i| for turbulence, in double; the float of the sum last), which is the
/// value evalGrid of the fractal gives, bit for bit (batch.h's contract: each octave's values are
/// the noise at octaveCoordinate(p), whichever kernel computes them).  After k octaves a voxel
/// whose partial sum plus rest[k], the bound of the octaves left (sum of their weights), plus a
/// margin for rounding (the float of the sum: 2^-24 relative; noiseAtMost's 1e-9) is at most its
/// limit (NoiseLimit: the base noise at or below which its density is at most the threshold)
/// ends below the threshold whatever the rest gives: it is inactive and stops there.
struct OctavePlan {
    struct Octave {
        int index;
        double freq, weight;
    };
    OctavePlan(const DensityModel& m, double threshold) : limit(m.transferParams(), threshold)
    {
        const noise::Fractal& fr = m.base();
        const noise::FractalSpec& fs = fr.spec();
        double freq = 1;  // as Fractal's constructor forms it: L^i by repeated products
        for (int i = 0; i < fr.octavesRequested(); ++i) {
            if (fr.octaveWeight(i) > 0) octaves.push_back({i, freq, fr.octaveWeight(i)});
            freq *= fs.lacunarity;
        }
        rest.assign(octaves.size() + 1, 0.0);
        for (size_t k = octaves.size(); k-- > 0;) rest[k] = rest[k + 1] + octaves[k].weight;
        absValue = fs.kind == noise::FractalKind::Turbulence;
        const bool kind = fs.kind == noise::FractalKind::Fbm || fs.kind == noise::FractalKind::None || absValue;
        enabled = kind && octaves.size() >= 2 && noise::batchVectorised(fr.noise().spec(), fr.dims());
        margin = 1e-6 * (1.0 + rest[0]) + 1e-9;
    }
    /// One axis of one octave over the domain's index range: the octave coordinate of each index
    /// (octaveCoordinate of the grid coordinate, as the fractal's evalGrid forms it) and the range
    /// cut into exact grids (a window of a piece is one too: first + its offset), made once a frame.
    struct AxisTable {
        int64_t lo = 0;               ///< index of q[0]; pieces' begin counts from it
        std::vector<double> q;
        std::vector<AxisPiece> pieces;
        bool exact = true;            ///< false: some coordinate is no grid's (the point path then)
    };
    void buildTables(const DensityModel& m, const IndexBox& domain);

    bool enabled = false;
    bool absValue = false;         ///< turbulence: the octaves add w |v|
    bool add512 = useAddPiece512();  ///< the octave adds in AVX-512 (the same bits as addPiece)
    std::vector<Octave> octaves;   ///< those evaluated (weight > 0), in order
    std::vector<double> rest;      ///< rest[k]: the bound of octaves k.. (rest[K] = 0)
    double margin = 0;
    NoiseLimit limit;
    std::vector<std::array<AxisTable, 3>> axes;  ///< per octave
    std::vector<double> qw;                      ///< per octave: the w coordinate (4D)
    /// Per octave, the lattice splits of each axis's coordinates (q, and qw as axis 3), made once
    /// a frame where every assign succeeds (split[k] true): a box is then one evalGridSplit call
    /// over a window of them, not an evalGrid per exact piece, each splitting its coordinates
    /// again (perf, the 0.005 frame: the per-call split and set-up were ~3% of the samples).
    std::vector<std::array<noise::AxisSplits, 4>> splits;
    std::vector<bool> split;
    /// Per octave, the noise with the octave's axis periods (K L^i, as Fractal gives them): a
    /// periodic axis (a loop's w) repeats every K for the whole sum.
    std::vector<std::unique_ptr<noise::Noise>> noises;
    int dims = 3;
};


/// @a x moved by @a k units in the last place (away from 0 for k > 0): a candidate only, each
/// is checked exactly, so no edge (0, infinities) needs care.
double ulpsAway(double x, int k)
{
    uint64_t b;
    std::memcpy(&b, &x, 8);
    b += uint64_t(int64_t(k));
    std::memcpy(&x, &b, 8);
    return x;
}

/// The longest exact grid from q[0]: out.count = how many of q[0, n) are origin + double(first +
/// i) * step, for the best of the candidates near what the spacing suggests (a few ulps of the
/// two step estimates; first 0 with origin q[0], or @a firstHint with origins within 8 ulps of
/// q[0] - firstHint step); each candidate is checked up to its first mismatch.  0 where q[0] is -0
/// (-0 + 0 is +0: no grid gives it).
void longestExact(const double* q, int n, double stepHint, int64_t firstHint, AxisPiece& out)
{
    out.count = 0;
    if (q[0] == 0.0 && std::signbit(q[0])) return;
    out.origin = q[0];
    out.step = stepHint;
    out.first = 0;
    out.count = 1;
    if (n == 1) return;
    auto prefix = [&](double origin, double step, int64_t first) {
        int i = 0;
        while (i < n && origin + double(first + i) * step == q[i]) ++i;
        if (i > out.count) {
            out.origin = origin;
            out.step = step;
            out.first = first;
            out.count = i;
        }
        return i == n;
    };
    const double spacing = (q[n - 1] - q[0]) / double(n - 1);
    for (double base : {stepHint, spacing})
        for (int k : {0, -1, 1, -2, 2, -3, 3}) {
            const double step = ulpsAway(base, k);
            if (prefix(q[0], step, 0)) return;
            const double o0 = q[0] - double(firstHint) * step;
            for (int j = -8; j <= 8; ++j)  // +-2 ulps left octave 3 of the default in pieces of 7 (measured)
                if (prefix(ulpsAway(o0, j), step, firstHint)) return;
        }
}

/// Cuts q[0, n) into windows that are exact grids (greedily, the longest from each start);
/// false where a coordinate is in none (then the point path is taken).
bool exactPieces(const double* q, int n, double stepHint, int64_t firstHint, std::vector<AxisPiece>& pieces)
{
    pieces.clear();
    for (int i = 0; i < n;) {
        AxisPiece p{};
        longestExact(q + i, n - i, stepHint, firstHint + i, p);
        if (p.count == 0) return false;
        p.begin = i;
        pieces.push_back(p);
        i += p.count;
    }
    return true;
}

void OctavePlan::buildTables(const DensityModel& m, const IndexBox& domain)
{
    if (!enabled) return;
    const int64_t o[3] = {domain.lo[0], domain.lo[1], domain.lo[2]};
    const noise::GridSpec g = m.runGrid(o, 1, false);  // origin and step: the same for every run
    dims = g.dims;
    axes.resize(octaves.size());
    qw.resize(octaves.size());
    splits.resize(octaves.size());
    split.assign(octaves.size(), false);
    const noise::NoiseSpec& base = m.base().noise().spec();
    for (size_t k = 0; k < octaves.size(); ++k) {
        const Octave& oc = octaves[k];
        noise::NoiseSpec ns = base;
        for (int a = 0; a < 4; ++a) {
            const uint64_t K = base.period[size_t(a)];
            ns.period[size_t(a)] = K == 0 ? 0 : uint64_t(std::llround(double(K) * oc.freq));
        }
        noises.push_back(std::make_unique<noise::Noise>(ns, dims));
        qw[k] = dims == 4 ? noise::octaveCoordinate(g.origin[3], base.period[3], oc.freq, oc.index, 3) : 0.0;
        for (int a = 0; a < 3; ++a) {
            AxisTable& t = axes[k][size_t(a)];
            t.lo = domain.lo[size_t(a)];
            const int64_t n = domain.hi[size_t(a)] - t.lo + 1;
            t.q.resize(size_t(n));
            for (int64_t i = 0; i < n; ++i)
                t.q[size_t(i)] = noise::octaveCoordinate(g.origin[a] + double(t.lo + i) * g.step[a], base.period[size_t(a)],
                                                         oc.freq, oc.index, a);
            t.exact = exactPieces(t.q.data(), int(n), g.step[a] * oc.freq, t.lo, t.pieces);
        }
        bool ok = true;
        for (int a = 0; a < 3; ++a) ok = splits[k][size_t(a)].assign(*noises[k], a, axes[k][size_t(a)].q.data(), axes[k][size_t(a)].q.size()) && ok;
        if (dims == 4) ok = splits[k][3].assign(*noises[k], 3, &qw[k], 1) && ok;
        split[k] = ok;
    }
}

/// The arenas' 8 MiB chunks, kept for the next frame once a frame's arenas are gone (its file
/// written): a chunk is touched once per run, not once per frame.  A fresh chunk's first touch is
/// a page fault per 2 MiB and the kernel zeroing it (perf, 2 frames at 0.005: clear_page under the
/// arena's faults was 4.8% of all samples, about 0.26 s per frame, most of the run's system time).
/// The pool holds at most what the frames in flight used at once (a frame takes its chunks from
/// it before it allocates), and at most kMaxPooled chunks; it lives as long as the process (never
/// destroyed, so that no arena can outlive it at exit).
class ChunkPool {
public:
    static constexpr size_t kAlign = size_t(2) << 20, kChunk = size_t(8) << 20;
    static constexpr size_t kMaxPooled = 512;  ///< 4 GiB
    static ChunkPool& instance()
    {
        static ChunkPool* const pool = new ChunkPool;
        return *pool;
    }
    char* take()
    {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (!mFree.empty()) {
                char* p = mFree.back();
                mFree.pop_back();
                return p;
            }
        }
        void* p = std::aligned_alloc(kAlign, kChunk);
        if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
        madvise(p, kChunk, MADV_HUGEPAGE);  // advice only: no error matters
#endif
        return static_cast<char*>(p);
    }
    void give(char* p)
    {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (mFree.size() < kMaxPooled) {
                mFree.push_back(p);
                return;
            }
        }
        std::free(p);
    }

private:
    std::mutex mMutex;
    std::vector<char*> mFree;
};

/// Bytes appended in chunks that never move (a leaf's serialised bytes stay where they were put).
/// A leaf is serialised straight into its chunk (room(), then commit()): no copy.  The chunks are
/// 8 MiB, 2 MiB aligned and madvise(MADV_HUGEPAGE)'d (where the kernel has transparent huge pages
/// on "madvise"), so that the first touch of the frame's ~file-size of bytes takes one page fault
/// per 2 MiB, not per 4 KiB (perf at 0.005: the faults of the 4 KiB pages and the copy were ~9% of
/// the frame's samples); they come from and go back to the ChunkPool.
class ByteArena {
public:
    /// Where the next leaf's bytes go (room for kMaxLeafBytes).
    char* room()
    {
        if (mChunks.empty() || mUsed + kMaxLeafBytes > kChunk) {
            mChunks.emplace_back(ChunkPool::instance().take());
            mUsed = 0;
        }
        return mChunks.back().get() + mUsed;
    }
    /// The @a n bytes written at room() kept.
    LeafBytes commit(size_t n)
    {
        char* at = mChunks.back().get() + mUsed;
        mUsed += n;
        return {at, n};
    }

private:
    struct Give {
        void operator()(char* p) const { ChunkPool::instance().give(p); }
    };
    static constexpr size_t kChunk = ChunkPool::kChunk;
    static_assert(kChunk >= kMaxLeafBytes);
    std::vector<std::unique_ptr<char, Give>> mChunks;
    size_t mUsed = 0;
};

/// The serialised leaves of a frame, one arena per fill thread.
using LeafArenas = tbb::enumerable_thread_specific<ByteArena>;

struct Filled {
    openvdb::FloatGrid::Ptr density, temperature;
    openvdb::Vec3SGrid::Ptr velocity;
    FrameStats stats;
    /// Where the leaves were serialised in the fill (their value buffers dropped): their bytes,
    /// for the writer, and the arenas that hold them.  Null otherwise.
    std::unique_ptr<PrecomputedLeaves> pre;
    std::unique_ptr<LeafArenas> arenas;
    /// A streamed frame (fillLeaves with a file): the file, its leaves' bytes written already in
    /// tree order (their origins in streamedOrder, their sizes in streamedSizes); the writer puts
    /// the rest in front of them.
    std::unique_ptr<io::AtomicFile> stream;
    std::vector<openvdb::Coord> streamedOrder;
    std::vector<size_t> streamedSizes;
    std::future<void> syncing;  ///< to be waited for before the head goes in front
};

/// The leaves of a frame before they go into a tree (fillLeaves), owned until then: the fill's
/// whole output.  Where the writer in use takes leaf bytes made ahead (leafBytesAhead), each leaf
/// is serialised as it is made and only its bytes are kept (the leaf has no value buffer), and a
/// leaf of one value, all active, which tools::prune would make a tile, is that tile from the
/// start: a frame then holds about its file's size, not its tree's.
struct FilledLeaves {
    std::vector<std::unique_ptr<FloatLeaf>> density, temperature;  ///< in candidate order, null where empty
    std::vector<std::unique_ptr<Vec3Leaf>> velocity;                ///< full leaves on the density's active voxels
    FrameStats stats;
    float minValue = std::numeric_limits<float>::infinity(), maxValue = -std::numeric_limits<float>::infinity();
    bool valuesDropped = false;
    uint32_t compression = 0;                             ///< the file's flags the bytes were made with
    std::vector<LeafBytes> densityBytes, temperatureBytes;  ///< by candidate, where valuesDropped
    std::vector<float> densityTile, temperatureTile;        ///< by candidate: a tile's value, NaN where none
    std::vector<openvdb::Coord> candidateOrigins;           ///< where valuesDropped (the tiles' places)
    std::unique_ptr<LeafArenas> arenas;
    std::unique_ptr<io::AtomicFile> stream;                 ///< a streamed frame's file (Filled::stream)
    std::vector<openvdb::Coord> streamedOrder;
    std::vector<size_t> streamedSizes;
    std::future<void> syncing;                              ///< the streamed leaf data's fdatasync
};

/// LeafNode::isConstant(min, max, state, tolerance 0) for the values of a leaf whose voxels are
/// all active (the test tools::prune makes), in the same comparisons; tools::prune's tile then gets
/// the leaf's median, which for values that all compare equal is values[0] (active values are above
/// a threshold >= 0, so no -0 / +0 pair).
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

/// Upper bound of the density over the voxels [lo, hi] (index space, inclusive).
double boxBound(const DensityModel& m, const int64_t lo[3], const int64_t hi[3])
{
    const double vs = m.scene().voxelSize;
    double wlo[3], whi[3];
    for (int a = 0; a < 3; ++a) {
        wlo[a] = double(lo[a]) * vs;
        whi[a] = double(hi[a]) * vs;
    }
    return m.densityBound(m.envelopeBound(wlo, whi));
}

/// The .vdb compression flags of a scene.
uint32_t fileCompression(const Scene& s)
{
    return s.codec == Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK : openvdb::io::COMPRESS_NONE;
}

/// The frame's statistics known before any voxel is filled.
FrameStats frameHeader(const Scene& s, const DensityModel& model, int frame)
{
    FrameStats st;
    st.frame = frame;
    st.time = model.time();
    st.noiseDims = s.noiseDims();
    st.domainVoxels = domainIndexBox(s).voxels();
    st.octaves = model.base().octavesEvaluated();
    st.octavesRequested = model.base().octavesRequested();
    if (model.erosion()) {
        st.erosionOctaves = model.erosion()->octavesEvaluated();
        st.erosionOctavesRequested = model.erosion()->octavesRequested();
    }
    return st;
}

/// Pass "candidates": the origins of the leaves that the envelope, with the noise at its bound,
/// can lift above the threshold; first 64^3 blocks are tested, then the leaves of those that pass.
/// @a leavesTested counts the leaves of the region the shape's bounds clip the domain to.
std::vector<openvdb::Coord> candidateLeaves(const Scene& s, const DensityModel& model, const Tile& tile, uint64_t& leavesTested)
{
    std::vector<openvdb::Coord> candidates;
    int64_t lo[3], hi[3];
    if (!activeRegion(s, lo, hi)) return candidates;
    int64_t llo[3], lhi[3];  // leaf coordinates
    for (int a = 0; a < 3; ++a) {
        llo[a] = floorDiv(lo[a], kLeafDim);
        lhi[a] = floorDiv(hi[a], kLeafDim);
    }
    // Voxel range of a box of leaves, clipped to the region.
    auto voxelRange = [&](const int64_t l0[3], const int64_t l1[3], int64_t v0[3], int64_t v1[3]) {
        for (int a = 0; a < 3; ++a) {
            v0[a] = std::max(lo[a], l0[a] * kLeafDim);
            v1[a] = std::min(hi[a], l1[a] * kLeafDim + kLeafDim - 1);
        }
    };
    // The blocks in their order (x, then y, then z), tested in parallel; each block's leaves go
    // into its own list and the lists are joined in the block order: the candidates of the
    // serial loop, in its order, for any thread count (0.005: this pass was ~45 ms alone on one
    // core before the fill's threads start).
    struct Block {
        int64_t b0[3], b1[3];
    };
    std::vector<Block> blocks;
    for (int64_t bx = llo[0]; bx <= lhi[0]; bx += kBlockLeaves)
        for (int64_t by = llo[1]; by <= lhi[1]; by += kBlockLeaves)
            for (int64_t bz = llo[2]; bz <= lhi[2]; bz += kBlockLeaves) {
                Block b{{bx, by, bz}, {std::min(bx + kBlockLeaves - 1, lhi[0]), std::min(by + kBlockLeaves - 1, lhi[1]), std::min(bz + kBlockLeaves - 1, lhi[2])}};
                leavesTested += uint64_t((b.b1[0] - b.b0[0] + 1) * (b.b1[1] - b.b0[1] + 1) * (b.b1[2] - b.b0[2] + 1));
                blocks.push_back(b);
            }
    std::vector<std::vector<openvdb::Coord>> found(blocks.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t bi = r.begin(); bi != r.end(); ++bi) {
            const Block& b = blocks[bi];
            int64_t v0[3], v1[3];
            voxelRange(b.b0, b.b1, v0, v1);
            if (boxBound(model, v0, v1) <= s.threshold) continue;
            std::vector<openvdb::Coord>& out = found[bi];
            for (int64_t x = b.b0[0]; x <= b.b1[0]; ++x)
                for (int64_t y = b.b0[1]; y <= b.b1[1]; ++y)
                    for (int64_t z = b.b0[2]; z <= b.b1[2]; ++z) {
                        const int64_t l[3] = {x, y, z};
                        voxelRange(l, l, v0, v1);
                        if (boxBound(model, v0, v1) <= s.threshold) continue;
                        out.emplace_back(int(x * kLeafDim), int(y * kLeafDim), int(z * kLeafDim));
                    }
        }
    });
    size_t total = 0;
    for (const auto& f : found) total += f.size();
    candidates.reserve(total);
    for (const auto& f : found) candidates.insert(candidates.end(), f.begin(), f.end());
    if (tile.tiled()) {
        // Tile I of N: the candidates whose share of the frame's estimated work falls in
        // [(I-1)/N, I/N) (tiles.h, tileRange), the same cut in every tile's run.
        // The work of a leaf, estimated: the envelope pass for every candidate (1); where the
        // envelope e at the leaf's centre lets the noise pass (the shape's body; leaves at its rim
        // pass in a few voxels only) the base noise (4 more), and the erosion noise and the
        // compression, which follow the active voxels and so grow with e (up to 6 more).  Fitted
        // on the default scene at voxel 0.01 (docs/PERFORMANCE.md, "Balanced tiles").
        std::vector<uint64_t> work(candidates.size());
        const double vs = s.voxelSize;
        for (size_t i = 0; i < candidates.size(); ++i) {
            const openvdb::Coord& c = candidates[i];
            const double p[3] = {(c.x() + 3.5) * vs, (c.y() + 3.5) * vs, (c.z() + 3.5) * vs};
            const double e = shapeEnvelope(s, p);
            work[i] = model.densityBound(e) > s.threshold ? 5 + uint64_t(6.0 * e) : 1;
        }
        const auto [first, last] = tileRange(work, tile);
        candidates.erase(candidates.begin() + std::ptrdiff_t(last), candidates.end());
        candidates.erase(candidates.begin(), candidates.begin() + std::ptrdiff_t(first));
    }
    return candidates;
}

/// Up to kRunLeaves candidate leaves side by side along x, candidates[first .. first + leaves).
struct Run {
    size_t first;
    int leaves;
};

/// The runs' order of leaves: y, then z, then x (a run is consecutive leaves along x).
bool yzxLess(const openvdb::Coord& a, const openvdb::Coord& b)
{
    if (a.y() != b.y()) return a.y() < b.y();
    if (a.z() != b.z()) return a.z() < b.z();
    return a.x() < b.x();
}

/// The runs of @a sorted (in yzxLess order): up to kRunLeaves side by side along x each.
std::vector<Run> groupRuns(const std::vector<openvdb::Coord>& sorted)
{
    std::vector<Run> runs;
    for (size_t i = 0; i < sorted.size(); ++i) {
        const openvdb::Coord& c = sorted[i];
        if (!runs.empty()) {
            Run& r = runs.back();
            const openvdb::Coord& p = sorted[r.first + size_t(r.leaves) - 1];
            if (r.leaves < kRunLeaves && p.y() == c.y() && p.z() == c.z() && p.x() + kLeafDim == c.x()) {
                ++r.leaves;
                continue;
            }
        }
        runs.push_back(Run{i, 1});
    }
    return runs;
}

/// Pass "runs": sorts @a candidates (y, z, then x) and groups them in runs along x. One evalGrid
/// call per run amortises the per-call set-up of the noise kernels (lattice splits, the first
/// row's hashes) over up to 64 x rows. A voxel's noise coordinate depends on its index only
/// (runGrid), so how the leaves are grouped changes no value: any tile, thread count or grouping
/// gives the same bits.
std::vector<Run> leafRuns(std::vector<openvdb::Coord>& candidates)
{
    // Distinct coordinates under a total order: one sorted sequence whatever the sort (parallel here).
    tbb::parallel_sort(candidates.begin(), candidates.end(), yzxLess);
    return groupRuns(candidates);
}

/// A leaf's place in a FloatTree's leaf order (Tree::writeBuffers, LeafManager), as a key pair of
/// the same order: the root's table by the origins of its 4096^3 nodes (std::map of Coord: x, then
/// y, then z; 20 bits a coordinate, the int32 shifted by 12 and moved to unsigned), then each
/// internal node's children by index, x most significant (InternalNode::coordToOffset), for the
/// 128^3 (5 bits an axis) and the 8^3 (4 bits) levels.  Arithmetic shifts: a negative coordinate's
/// node is the one below it.
std::pair<uint64_t, uint32_t> treeKey(const openvdb::Coord& c)
{
    const int32_t v[3] = {c.x(), c.y(), c.z()};
    uint64_t hi = 0;
    uint32_t lo = 0;
    for (int32_t x : v) hi = (hi << 20) | uint32_t((x >> 12) + (1 << 19));
    for (int32_t x : v) lo = (lo << 5) | uint32_t((x >> 7) & 31);
    for (int32_t x : v) lo = (lo << 4) | uint32_t((x >> 3) & 15);
    return {hi, lo};
}

/// A streamed frame's candidates in batches of whole 128^3 nodes, in tree order: batch b is
/// candidates [first, last) (sorted within for runs, y, z then x) with its runs [runFirst, runLast),
/// and @a treeOrder its candidates' indices in tree order (the order its leaves go to the file).
struct Batch {
    size_t first, last, runFirst, runLast;
    std::vector<uint32_t> treeOrder;
};
constexpr size_t kBatchLeaves = 8192;  ///< leaves per batch, at least (the last: what is left)

/// Sorts leaf origins into tree order (treeKey's).  Where the origins span fewer than 4096 root
/// nodes per axis (16.7 M voxels), the key is one uint64 that is also the origin, coded: 12 bits a
/// root coordinate (from the least), then treeKey's 27 bits of the lower levels; 8 bytes sort
/// faster than the key pairs with their coordinates (0.005 frame: 25-27 -> 13-15 ms before
/// the fill's threads start).  Leaf origins are multiples of 8, so the key gives them back.
void sortTreeOrder(std::vector<openvdb::Coord>& candidates)
{
    int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
    for (const openvdb::Coord& c : candidates)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], c[a] >> 12);
            hi[a] = std::max(hi[a], c[a] >> 12);
        }
    bool narrow = true;
    for (int a = 0; a < 3; ++a) narrow = narrow && int64_t(hi[a]) - int64_t(lo[a]) < 4096;
    if (!narrow) {
        std::vector<std::pair<std::pair<uint64_t, uint32_t>, openvdb::Coord>> keyed(candidates.size());
        tbb::parallel_for(size_t(0), candidates.size(), [&](size_t i) { keyed[i] = {treeKey(candidates[i]), candidates[i]}; });
        tbb::parallel_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
        for (size_t i = 0; i < keyed.size(); ++i) candidates[i] = keyed[i].second;
        return;
    }
    std::vector<uint64_t> keys(candidates.size());
    tbb::parallel_for(size_t(0), candidates.size(), [&](size_t i) {
        const openvdb::Coord& c = candidates[i];
        uint64_t k = 0;
        for (int a = 0; a < 3; ++a) k = (k << 12) | uint64_t(int64_t(c[a] >> 12) - lo[a]);  // treeKey's hi, in order
        k = (k << 27) | treeKey(c).second;
        keys[i] = k;
    });
    tbb::parallel_sort(keys.begin(), keys.end());
    tbb::parallel_for(size_t(0), keys.size(), [&](size_t i) {
        const uint64_t k = keys[i];
        int32_t v[3];
        for (int a = 0; a < 3; ++a) {
            const int64_t root = int64_t((k >> (27 + 12 * (2 - a))) & 4095) + lo[a];
            const int64_t mid = int64_t((k >> (12 + 5 * (2 - a))) & 31), leaf = int64_t((k >> (4 * (2 - a))) & 15);
            v[a] = int32_t(root * 4096 + mid * 128 + leaf * 8);
        }
        candidates[i] = openvdb::Coord(v[0], v[1], v[2]);
    });
}

std::vector<Batch> treeBatches(std::vector<openvdb::Coord>& candidates, std::vector<Run>& runs)
{
    sortTreeOrder(candidates);
    std::vector<Batch> batches;
    auto node = [](const openvdb::Coord& c) { return std::array<int32_t, 3>{c.x() >> 7, c.y() >> 7, c.z() >> 7}; };
    for (size_t i = 0; i < candidates.size();) {
        size_t j = std::min(candidates.size(), i + kBatchLeaves);
        while (j < candidates.size() && node(candidates[j]) == node(candidates[j - 1])) ++j;  // whole nodes
        batches.push_back(Batch{i, j, 0, 0, {}});
        i = j;
    }
    // Per batch, in parallel: its runs (its candidates sorted y, z, x) and its tree order.
    std::vector<std::vector<Run>> local(batches.size());
    tbb::parallel_for(size_t(0), batches.size(), [&](size_t bi) {
        Batch& b = batches[bi];
        std::vector<std::pair<openvdb::Coord, uint32_t>> part(b.last - b.first);  // coordinate, place in tree order
        for (size_t k = 0; k < part.size(); ++k) part[k] = {candidates[b.first + k], uint32_t(k)};
        std::sort(part.begin(), part.end(), [](const auto& a, const auto& c) { return yzxLess(a.first, c.first); });
        b.treeOrder.resize(part.size());
        std::vector<openvdb::Coord> sorted(part.size());
        for (size_t k = 0; k < part.size(); ++k) {
            sorted[k] = part[k].first;
            b.treeOrder[part[k].second] = uint32_t(b.first + k);
        }
        local[bi] = groupRuns(sorted);
        std::copy(sorted.begin(), sorted.end(), candidates.begin() + std::ptrdiff_t(b.first));
    });
    runs.clear();
    for (size_t bi = 0; bi < batches.size(); ++bi) {
        batches[bi].runFirst = runs.size();
        for (Run r : local[bi]) runs.push_back(Run{r.first + batches[bi].first, r.leaves});
        batches[bi].runLast = runs.size();
    }
    return batches;
}

/// Whether the fill serialises the frame's leaves and drops their values (FilledLeaves::
/// valuesDropped): full floats, and a writer that takes leaf bytes made ahead.
bool leavesSerialisedInFill(const Scene& s) { return !s.half && leafBytesAhead(fileCompression(s)); }

/// Whether the frame's leaves go to the file as they are made (fillLeaves with a file): one
/// float grid whose leaves the fill serialises (no temperature, no velocity), unless
/// VOXNOISE_STREAM=0; and then only where the file system can put the file's head in front
/// (AtomicFile::enablePrepend).
bool streamable(const Scene& s)
{
    const char* v = std::getenv("VOXNOISE_STREAM");
    if (v && std::string(v) == "0") return false;
    return leavesSerialisedInFill(s) && !s.temperature && !s.velocity;
}

/// What every run of a frame shares: inputs, and the outputs the threads add to.
struct FrameFill {
    const Scene& scene;
    const DensityModel& model;
    const IndexBox domain;
    const std::vector<openvdb::Coord>& candidates;
    FilledLeaves& out;
    std::atomic<uint64_t> erosionVoxels{0}, baseLeaves{0}, baseVoxels{0};
    std::atomic<uint64_t> undecidedVoxels{0}, voxelOctaves{0}, voxelOctavesSaved{0};
    std::atomic<int64_t> noiseNanos{0}, allocNanos{0}, velocityNanos{0};
    const VelocityModel* velocity = nullptr;       ///< where the scene writes a velocity grid
    struct Range {
        float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    };
    tbb::enumerable_thread_specific<Range> range;  ///< the value range, per thread (min/max: any order)
    LeafArenas* arenas = nullptr;                  ///< where out.valuesDropped
    LookAccumulator look;                          ///< the look figures, leaf by leaf (look_stats.h)
    OctavePlan plan;                               ///< the base noise octave by octave, where enabled

    /// DensityModel::supportEnvelope(threshold), once per frame: the envelope pass tests e >= supportE
    /// instead of evaluating densityBound per slice (1.5% of the 0.005 frame's samples).
    double supportE;

    FrameFill(const Scene& s, const DensityModel& m, const std::vector<openvdb::Coord>& c, FilledLeaves& o)
        : scene(s), model(m), domain(domainIndexBox(s)), candidates(c), out(o), look(domain), plan(m, s.threshold)
    {
        plan.buildTables(m, domain);
        supportE = m.supportEnvelope(s.threshold);
    }
};

/// A thread's buffers for one run (kept from run to run: no allocation in the loop).
struct RunBuffers {
    static constexpr size_t kMax = size_t(kRunLeaves) * 512;
    std::vector<float> n = std::vector<float>(kMax), m = std::vector<float>(kMax);  ///< base / erosion noise
    std::vector<double> e = std::vector<double>(kMax), d = std::vector<double>(kMax), tmp = std::vector<double>(512);
    std::vector<uint8_t> in = std::vector<uint8_t>(kMax);  ///< inside the domain, for border leaves
    // The octave-wise base noise (OctavePlan), indexed from the stretch's first leaf.
    std::vector<double> limit = std::vector<double>(kMax), sum = std::vector<double>(kMax);
    std::vector<uint8_t> alive = std::vector<uint8_t>(kMax);  ///< undecided and not stopped
    std::vector<float> values = std::vector<float>(kMax);
    std::vector<double> d1 = std::vector<double>(kMax);  ///< the base composition's coverage stage (transfer.h)
    std::vector<double> pts = std::vector<double>(kMax * 4);
    std::vector<AxisPiece> boxPieces[3];  ///< a box's windows of the plan's exact pieces
};

int64_t nanosSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
}

/// One run through the passes, in order: envelope, base noise, erosion, leaves. Leaf l of the run
/// has its 512 values at l * 512 in each buffer (v = 64 x + 8 y + z).
class RunFill {
public:
    RunFill(FrameFill& f, const Run& run, RunBuffers& b) : mF(f), mS(f.scene), mRun(run), mB(b) {}

    void fill()
    {
        envelopePass();
        baseNoisePass();
        if (mF.model.erosion()) erosionPass();
        for (int l = 0; l < mRun.leaves; ++l)
            if (mHoldsDensity[l]) keepLeaf(l);
    }

private:
    const openvdb::Coord& origin(int l) const { return mF.candidates[mRun.first + size_t(l)]; }

    /// Pass "envelope", per leaf: the envelope, and which x slices of the leaf hold a voxel that can
    /// pass the threshold with the noise at its bound (exact per voxel: densityBound is
    /// non-decreasing, so a slice passes iff the bound of its largest envelope does, iff that
    /// envelope is at least FrameFill::supportE; the candidate test bounded the whole leaf by its
    /// bounding box).
    void envelopePass()
    {
        const double vs = mS.voxelSize;
        const bool blobs = mS.shape == ShapeType::Blobs;
        for (int l = 0; l < mRun.leaves; ++l) {
            const openvdb::Coord& c = origin(l);
            const int64_t o[3] = {c.x(), c.y(), c.z()};
            double* e = mB.e.data() + size_t(l) * 512;
            int64_t v0[3], v1[3];
            mWhole[l] = true;
            for (int a = 0; a < 3; ++a) {
                v0[a] = std::max<int64_t>(o[a], mF.domain.lo[size_t(a)]);
                v1[a] = std::min<int64_t>(o[a] + 7, mF.domain.hi[size_t(a)]);
                mWhole[l] = mWhole[l] && v0[a] == o[a] && v1[a] == o[a] + 7;
            }
            uint16_t blobList[kMaxBlobs];
            int blobCount = 0;
            if (blobs) {
                const double wlo[3] = {double(v0[0]) * vs, double(v0[1]) * vs, double(v0[2]) * vs};
                const double whi[3] = {double(v1[0]) * vs, double(v1[1]) * vs, double(v1[2]) * vs};
                blobCount = relevantBlobs(mS, wlo, whi, blobList);
            }
            leafEnvelope(mS, o, blobs ? blobList : nullptr, blobCount, e);
            const uint8_t* inside = nullptr;
            if (!mWhole[l]) {  // a leaf on the domain's border: its voxels outside stay inactive
                uint8_t* in = mB.in.data() + size_t(l) * 512;
                for (int v = 0; v < 512; ++v) {
                    const int64_t idx[3] = {o[0] + (v >> 6), o[1] + ((v >> 3) & 7), o[2] + (v & 7)};
                    bool ok = true;
                    for (int a = 0; a < 3; ++a) ok = ok && idx[a] >= v0[a] && idx[a] <= v1[a];
                    in[v] = ok;
                }
                inside = in;
            }
            double sliceMax[8];
            sliceMaxima(e, inside, sliceMax);
            mSupportSlices[l] = 0;
            for (int x = 0; x < 8; ++x) mSupportSlices[l] |= unsigned(!(sliceMax[x] < mF.supportE)) << x;  // NaN passes, as before
            mSupport[l] = mSupportSlices[l] != 0;
        }
    }

    /// The grid of the stretch of leaves [l, l1), from the first wanted x slice of leaf l to the
    /// last of leaf l1 - 1 (a voxel's value depends on its index only, so trimming the grid changes
    /// no value); sets mSliceLo / mSliceHi, each leaf's evaluated slices.
    noise::GridSpec trimmedGrid(int l, int l1, const unsigned* slices, bool erosion)
    {
        const openvdb::Coord& c = origin(l);
        const int64_t o[3] = {c.x(), c.y(), c.z()};
        const int x0 = lowestSlice(slices[l]), x1 = (l1 - 1 - l) * 8 + highestSlice(slices[l1 - 1]);
        for (int k = l; k < l1; ++k) {
            mSliceLo[k] = k == l ? x0 : 0;
            mSliceHi[k] = k == l1 - 1 ? highestSlice(slices[l1 - 1]) : 7;
        }
        noise::GridSpec g = mF.model.runGrid(o, l1 - l, erosion);
        g.first[0] += x0;
        g.count[0] = x1 - x0 + 1;
        return g;
    }

    /// Pass "base noise": one evalGrid per stretch of leaves with support, then the density without
    /// erosion (an upper bound: erosion only removes density) on the evaluated slices; 0 (inactive)
    /// on the other slices and outside the domain.
    void baseNoisePass()
    {
        const float threshold = float(mS.threshold);
        float* const n = mB.n.data();
        forEachStretch(mSupport, mRun.leaves, [&](int l, int l1) {
            if (mF.plan.enabled) {
                octaveStretch(l, l1);
                return;
            }
            countUndecided(l, l1);
            const noise::GridSpec g = trimmedGrid(l, l1, mSupportSlices, false);
            const auto tn = std::chrono::steady_clock::now();
            noise::evalGrid(mF.model.base(), g, n + size_t(l) * 512 + size_t(mSliceLo[l]) * 64);
            mF.noiseNanos += nanosSince(tn);
            mF.baseLeaves += uint64_t(l1 - l);
            mF.baseVoxels += uint64_t(g.count[0]) * 64u;
            for (int k = l; k < l1; ++k) {
                const size_t off = size_t(k) * 512, v0k = size_t(mSliceLo[k]) * 64, v1k = size_t(mSliceHi[k] + 1) * 64;
                double* d = mB.d.data() + off;
                std::fill(d, d + v0k, 0.0);
                std::fill(d + v1k, d + 512, 0.0);
                mF.model.composeMany(mB.e.data() + off + v0k, n + off + v0k, nullptr, v1k - v0k, d + v0k);
                if (!mWhole[k]) {
                    const uint8_t* in = mB.in.data() + off;
                    for (int v = 0; v < 512; ++v)
                        if (!in[v]) d[v] = 0.0;
                }
                mAboveSlices[k] = slicesAbove(d, threshold);
                mHoldsDensity[k] = mAboveSlices[k] != 0;
            }
        });
    }

    /// alive[u] for the voxels u of the stretch [l, l1) (from leaf l's first voxel): inside the
    /// domain, in a slice with support, and not decided by the envelope (its limit below @a bound,
    /// the noise's largest value plus the margin); returns their count.
    uint64_t undecided(int l, int l1, double bound, const double* limits, uint8_t* alive) const
    {
        uint64_t count = 0;
        for (int k = l; k < l1; ++k)
            count += markUndecided(limits + size_t(k - l) * 512, bound, mWhole[k] ? nullptr : mB.in.data() + size_t(k) * 512,
                                   mSupportSlices[k], alive + size_t(k - l) * 512);
        return count;
    }

    /// The limits of the stretch [l, l1)'s voxels, on each leaf's slices with support (the only
    /// ones read: markUndecided masks the others, and the boxes hold undecided voxels only).
    void limitsOf(int l, int l1, double* limits) const
    {
        const NoiseLimit& lim = mF.plan.limit;
        for (int k = l; k < l1; ++k) {
            if (!mSupportSlices[k]) continue;
            const size_t v0 = size_t(lowestSlice(mSupportSlices[k])) * 64, v1 = size_t(highestSlice(mSupportSlices[k]) + 1) * 64;
            double* out = limits + size_t(k - l) * 512;
            if (lim.constant) std::fill(out + v0, out + v1, lim.value);
            else noiseLimits(lim, mB.e.data() + size_t(k) * 512 + v0, v1 - v0, out + v0);
        }
    }

    /// The undecided voxels' count where the fractal is evaluated whole (no OctavePlan).
    void countUndecided(int l, int l1)
    {
        limitsOf(l, l1, mB.limit.data());
        const double bound = mF.model.base().amplitudeBound() + mF.plan.margin;
        mF.undecidedVoxels += undecided(l, l1, bound, mB.limit.data(), mB.alive.data());
    }

    /// Pass "base noise", octave by octave (OctavePlan) over the stretch [l, l1): per octave, boxes
    /// around the voxels still alive (runs of x slices holding one, each to its y and z extent),
    /// evaluated at the octave's coordinates through exact grids (exactPieces; the point path
    /// where a coordinate is no grid's), summed; then the voxels that cannot reach their limit stop.
    void octaveStretch(int l, int l1)
    {
        const OctavePlan& plan = mF.plan;
        const size_t off0 = size_t(l) * 512;
        double* const lim = mB.limit.data();
        double* const sum = mB.sum.data();
        uint8_t* const alive = mB.alive.data();
        limitsOf(l, l1, lim);
        const uint64_t undecidedCount = undecided(l, l1, plan.rest[0] + plan.margin, lim, alive);
        mF.undecidedVoxels += undecidedCount;
        float* const n = mB.n.data() + off0;
        const int K = int(plan.octaves.size());
        const int nx = (l1 - l) * 8;
        const int64_t o[3] = {origin(l).x(), origin(l).y(), origin(l).z()};
        uint64_t saved = 0, evaluated = 0;
        const auto tn = std::chrono::steady_clock::now();
        if (undecidedCount > 0) {
            mF.baseLeaves += uint64_t(l1 - l);
            uint8_t ym[64], zm[64];
            for (int oi = 0; oi < K; ++oi) {
                const OctavePlan::Octave& octave = plan.octaves[size_t(oi)];
                // The y and z extents of the alive voxels per x slice (bytes are 0 or 1): scanned
                // for the first octave, then each octave's adds give them for the next (addPiece:
                // a slice in no box has none alive, and each box zeroes its slices' before it adds).
                for (int lx = 0; lx < nx && oi == 0; ++lx) {
                    const uint8_t* row = alive + size_t(lx >> 3) * 512 + size_t(lx & 7) * 64;
                    uint64_t any = 0;
                    unsigned ybits = 0;
                    for (int y = 0; y < 8; ++y) {
                        uint64_t w;
                        std::memcpy(&w, row + y * 8, 8);
                        any |= w;
                        ybits |= unsigned(w != 0) << y;
                    }
                    // Byte z's bit 0 to bit z: the product's terms x_z 2^(8z + 56 - 7z) land on
                    // bit 56 + z, the others on distinct bits below 56 (no carry) or above 63.
                    ym[lx] = uint8_t(ybits);
                    zm[lx] = uint8_t((any * 0x0102040810204080ull) >> 56);
                }
                // Boxes: runs of x slices holding an alive voxel, each slice to its y and z extent,
                // consecutive slices in one box while the box has at most kBoxSlack more voxels
                // than the slices' own extents (the deep inside: one box of whole slices; the rim:
                // a box per few slices).
                // The early exit (in addPiece, box by box): partial sum + the rest's bound + margin
                // <= limit: below the threshold.
                const double rest = plan.rest[size_t(oi) + 1] + plan.margin;
                uint64_t stopped = 0;
                constexpr double kBoxSlack = 1.04;
                int bx0 = -1, by0 = 0, by1 = 0, bz0 = 0, bz1 = 0;
                uint64_t own = 0;
                auto flush = [&](int bx1) {
                    if (bx0 < 0) return;
                    std::fill(ym + bx0, ym + bx1, uint8_t(0));  // the slices already read: addPiece ORs the next octave's
                    std::fill(zm + bx0, zm + bx1, uint8_t(0));
                    stopped += octaveBox(ym, zm, size_t(oi), o, *plan.noises[size_t(oi)], octave, plan.absValue, oi == 0, rest, bx0, bx1, by0, by1,
                                         bz0, bz1);
                    const uint64_t box = uint64_t(bx1 - bx0) * uint64_t(by1 - by0) * uint64_t(bz1 - bz0);
                    evaluated += box;
                    if (oi == 0) mF.baseVoxels += box;
                    bx0 = -1;
                };
                for (int lx = 0; lx < nx; ++lx) {
                    if (!ym[lx]) {
                        flush(lx);
                        continue;
                    }
                    const int y0 = lowestSlice(ym[lx]), y1 = highestSlice(ym[lx]) + 1;
                    const int z0 = lowestSlice(zm[lx]), z1 = highestSlice(zm[lx]) + 1;
                    const uint64_t area = uint64_t(y1 - y0) * uint64_t(z1 - z0);
                    if (bx0 >= 0) {
                        const int uy0 = std::min(by0, y0), uy1 = std::max(by1, y1), uz0 = std::min(bz0, z0), uz1 = std::max(bz1, z1);
                        const uint64_t merged = uint64_t(lx + 1 - bx0) * uint64_t(uy1 - uy0) * uint64_t(uz1 - uz0);
                        if (double(merged) <= kBoxSlack * double(own + area)) {
                            by0 = uy0, by1 = uy1, bz0 = uz0, bz1 = uz1;
                            own += area;
                            continue;
                        }
                        flush(lx);
                    }
                    bx0 = lx, by0 = y0, by1 = y1, bz0 = z0, bz1 = z1;
                    own = area;
                }
                flush(nx);
                saved += stopped * uint64_t(K - 1 - oi);
            }
        }
        mF.noiseNanos += nanosSince(tn);
        mF.voxelOctaves += evaluated;
        mF.voxelOctavesSaved += saved;
        for (int k = l; k < l1; ++k) {
            // The density without erosion on the slices with support; 0 (inactive) wherever the
            // voxel is not alive: outside the domain, decided by the envelope, or stopped early.
            // Composed only from the first x slice holding an alive voxel to the last (a dead
            // voxel's density is 0 whatever the composition gives).
            const size_t off = size_t(k) * 512;
            const uint8_t* a = alive + (off - off0);
            double* d = mB.d.data() + off;
            const unsigned aliveSlices = slicesHolding(a);
            if (!aliveSlices) {
                std::fill(d, d + 512, 0.0);
                mAboveSlices[k] = 0;
                mHoldsDensity[k] = false;
                continue;
            }
            const size_t v0k = size_t(lowestSlice(aliveSlices)) * 64, v1k = size_t(highestSlice(aliveSlices) + 1) * 64;
            // The base noise where alive, 0 where dead, on these slices only: the composition here
            // and the erosion's select (float(d) > threshold: alive) use no other value of n.
            aliveNoise(sum + (off - off0) + v0k, a + v0k, v1k - v0k, n + (off - off0) + v0k);
            std::fill(d, d + v0k, 0.0);
            std::fill(d + v1k, d + 512, 0.0);
            if (mF.model.erosion()) {  // the coverage stage kept for the erosion's composition
                // Until the erosion pass, d is read only as float(d) > threshold (slicesAbove, the
                // erosion's select, which replaces every value that passes; a value that does not
                // pass stays inactive): composeManyKeepAbove decides most voxels by comparison.
                mF.model.composeManyKeepAbove(mB.e.data() + off + v0k, mB.n.data() + off + v0k, v1k - v0k, d + v0k, mB.d1.data() + off + v0k);
                mKeptLo[k] = int(v0k);
                mKeptHi[k] = int(v1k);
            } else {
                mF.model.composeMany(mB.e.data() + off + v0k, mB.n.data() + off + v0k, nullptr, v1k - v0k, d + v0k);
            }
            zeroDead(a + v0k, v1k - v0k, d + v0k);
            mAboveSlices[k] = slicesAbove(d, float(mS.threshold));
            mHoldsDensity[k] = mAboveSlices[k] != 0;
        }
    }

    /// The exact pieces of table @a t over the indices [lo, hi), with begin relative to lo.
    static void windowPieces(const OctavePlan::AxisTable& t, int64_t lo, int64_t hi, std::vector<AxisPiece>& out)
    {
        out.clear();
        const int64_t b0 = lo - t.lo, e0 = hi - t.lo;
        auto it = std::upper_bound(t.pieces.begin(), t.pieces.end(), b0,
                                   [](int64_t v, const AxisPiece& p) { return v < int64_t(p.begin) + p.count; });
        for (; it != t.pieces.end() && it->begin < e0; ++it) {
            const int64_t b = std::max<int64_t>(it->begin, b0), e = std::min<int64_t>(int64_t(it->begin) + it->count, e0);
            out.push_back({int(b - b0), int(e - b), it->origin, it->step, it->first + (b - it->begin)});
        }
    }

    /// One octave (index @a ok of the plan) of the base noise over the box [x0, x1) x [y0, y1) x
    /// [z0, z1) of the stretch whose first voxel is @a o, added to the sums (@a init: the first
    /// octave, sum = 0 + w v), and the early exit of its voxels (@a rest); returns how many stopped.
    unsigned octaveBox(uint8_t* ym, uint8_t* zm, size_t ok, const int64_t o[3], const noise::Noise& noiseFn, const OctavePlan::Octave& oc, bool absValue,
                       bool init, double rest, int x0, int x1, int y0, int y1, int z0, int z1)
    {
        const OctavePlan& plan = mF.plan;
        const std::array<OctavePlan::AxisTable, 3>& ax = plan.axes[ok];
        const int dims = plan.dims;
        const int cx = x1 - x0, cy = y1 - y0, cz = z1 - z0;
        float* const vals = mB.values.data();
        unsigned stopped = 0;
        auto add = [&](int bx, int nbx, int by, int nby, int bz, int nbz, const float* v) {
            const PieceAdd p{mB.sum.data(), mB.limit.data(), mB.alive.data(), ym, zm, x0 + bx, y0 + by, z0 + bz, nbx, nby, nbz,
                             oc.weight, rest, absValue, init};
#ifdef VOXNOISE_FILL_AVX512
            if (plan.add512) {
                stopped += addPiece512(p, v);
                return;
            }
#endif
            stopped += addPiece(p, v);
        };
        if (plan.split[ok]) {  // the frame's splits of these coordinates: the box in one call
            const std::array<noise::AxisSplits, 4>& sp = plan.splits[ok];
            const noise::AxisSplits* axp[4] = {&sp[0], &sp[1], &sp[2], &sp[3]};
            const int begin[4] = {int(o[0] + x0 - ax[0].lo), int(o[1] + y0 - ax[1].lo), int(o[2] + z0 - ax[2].lo), 0};
            const int count[3] = {cx, cy, cz};
            if (noise::evalGridSplit(noiseFn, axp, begin, count, vals)) {
                add(0, cx, 0, cy, 0, cz, vals);
                return stopped;
            }
        }
        if (!ax[0].exact || !ax[1].exact || !ax[2].exact) {  // the point path, at the same coordinates
            const double* qx = ax[0].q.data() + (o[0] + x0 - ax[0].lo);
            const double* qy = ax[1].q.data() + (o[1] + y0 - ax[1].lo);
            const double* qz = ax[2].q.data() + (o[2] + z0 - ax[2].lo);
            size_t m = 0;
            for (int i = 0; i < cx; ++i)
                for (int j = 0; j < cy; ++j)
                    for (int kz = 0; kz < cz; ++kz, ++m) {
                        double* p = mB.pts.data() + m * size_t(dims);
                        p[0] = qx[i];
                        p[1] = qy[j];
                        p[2] = qz[kz];
                        if (dims == 4) p[3] = plan.qw[ok];
                    }
            noise::evalPoints(noiseFn, mB.pts.data(), m, vals);
            add(0, cx, 0, cy, 0, cz, vals);
            return stopped;
        }
        std::vector<AxisPiece>* pc = mB.boxPieces;
        windowPieces(ax[0], o[0] + x0, o[0] + x1, pc[0]);
        windowPieces(ax[1], o[1] + y0, o[1] + y1, pc[1]);
        windowPieces(ax[2], o[2] + z0, o[2] + z1, pc[2]);
        for (const AxisPiece& px : pc[0])
            for (const AxisPiece& py : pc[1])
                for (const AxisPiece& pz : pc[2]) {
                    noise::GridSpec gs;
                    gs.dims = dims;
                    gs.origin[0] = px.origin;
                    gs.origin[1] = py.origin;
                    gs.origin[2] = pz.origin;
                    gs.origin[3] = plan.qw[ok];
                    gs.step[0] = px.step;
                    gs.step[1] = py.step;
                    gs.step[2] = pz.step;
                    gs.first[0] = px.first;
                    gs.first[1] = py.first;
                    gs.first[2] = pz.first;
                    gs.count[0] = px.count;
                    gs.count[1] = py.count;
                    gs.count[2] = pz.count;
                    noise::evalGrid(noiseFn, gs, vals);
                    add(px.begin, px.count, py.begin, py.count, pz.begin, pz.count, vals);
                }
        return stopped;
    }

    /// Pass "erosion": the erosion noise, one evalGrid per stretch of leaves that still hold
    /// density, from the first slice above the threshold to the last (no voxel outside needs it),
    /// applied where the voxel is above the threshold without it.
    void erosionPass()
    {
        const float threshold = float(mS.threshold);
        float* const n = mB.n.data();
        float* const m = mB.m.data();
        forEachStretch(mHoldsDensity, mRun.leaves, [&](int l, int l1) {
            const noise::GridSpec g = trimmedGrid(l, l1, mAboveSlices, true);
            const auto tn = std::chrono::steady_clock::now();
            noise::evalGrid(*mF.model.erosion(), g, m + size_t(l) * 512 + size_t(mSliceLo[l]) * 64);
            mF.noiseNanos += nanosSince(tn);
            mF.erosionVoxels += uint64_t(g.count[0]) * 64u;
            for (int k = l; k < l1; ++k) {
                // Composed from the leaf's first slice above the threshold to its last (the grid
                // spans whole leaves between the stretch's ends): no other voxel takes the erosion.
                const size_t off = size_t(k) * 512, v0k = size_t(lowestSlice(mAboveSlices[k])) * 64,
                             v1k = size_t(highestSlice(mAboveSlices[k]) + 1) * 64;
                // Where the base composition kept the coverage stage of these voxels (the same e
                // and n: the base noise pass wrote both), only the erosion's rest is left.
                if (int(v0k) >= mKeptLo[k] && int(v1k) <= mKeptHi[k])
                    mF.model.composeEroded(mB.d1.data() + off + v0k, m + off + v0k, v1k - v0k, mB.tmp.data());
                else
                    mF.model.composeMany(mB.e.data() + off + v0k, n + off + v0k, m + off + v0k, v1k - v0k, mB.tmp.data());
                applyErosion(mB.d.data() + off + v0k, mB.tmp.data(), float(threshold), v1k - v0k);
            }
        });
    }

    /// Pass "leaves": leaf l's values (0, the background, where inactive) and active mask into a
    /// new leaf, kept when a voxel is active, with its temperature twin; the frame's value range.
    void keepLeaf(int l)
    {
        const size_t li = mRun.first + size_t(l);
        const double* d = mB.d.data() + size_t(l) * 512;
        alignas(64) float values[512];
        alignas(64) uint8_t on[512];
        leafValues(d, float(mS.threshold), values, on);
        uint64_t words[8];
        uint64_t any = 0;
        for (int w = 0; w < 8; ++w) {
            words[w] = packFlags(on + w * 64);
            any |= words[w];
        }
        if (!any) return;
        const float leafMax = addToRange(values, on);
        mF.look.addLeaf(origin(l), values, on, leafMax);  // activeMax(values, on) is activeRange's hi
        if (mF.velocity) keepVelocity(l, li, words);
        if (mF.out.valuesDropped) {
            keepLeafBytes(l, li, words, values);
            return;
        }
        const auto ta = std::chrono::steady_clock::now();
        auto leaf = std::make_unique<FloatLeaf>(origin(l), 0.0f, false);  // allocation and first touch of the buffer
        mF.allocNanos += nanosSince(ta);
        std::memcpy(leaf->buffer().data(), values, sizeof values);
        FloatLeaf::NodeMaskType mask;
        for (int w = 0; w < 8; ++w) mask.template getWord<uint64_t>(openvdb::Index(w)) = words[w];
        leaf->setValueMask(mask);
        if (mS.temperature) {
            const double* e = mB.e.data() + size_t(l) * 512;
            auto t = std::make_unique<FloatLeaf>(origin(l), 0.0f, false);
            for (auto it = leaf->cbeginValueOn(); it; ++it) t->setValueOn(it.pos(), float(e[it.pos()]));
            mF.out.temperature[li] = std::move(t);
        }
        mF.out.density[li] = std::move(leaf);
    }

    /// keepLeaf where the leaves are serialised here: the leaf's bytes into this thread's arena
    /// and a leaf without values (or the tile tools::prune would make of it); the same for the
    /// temperature twin.
    void keepLeafBytes(int l, size_t li, const uint64_t* words, const float* values)
    {
        bool full = true;
        for (int w = 0; w < 8; ++w) full = full && words[w] == ~uint64_t(0);
        ByteArena& arena = mF.arenas->local();
        FloatLeaf::NodeMaskType mask;
        for (int w = 0; w < 8; ++w) mask.template getWord<uint64_t>(openvdb::Index(w)) = words[w];
        auto keep = [&](const float* v, std::unique_ptr<FloatLeaf>& leaf, LeafBytes& bytes, float& tile) {
            if (full && constantLeaf(v)) {
                tile = v[0];
                return;
            }
            bytes = arena.commit(serializeActiveValues(words, v, mF.out.compression, arena.room()));
            leaf = std::make_unique<FloatLeaf>(openvdb::PartialCreate(), origin(l), 0.0f, false);
            leaf->setValueMask(mask);
        };
        keep(values, mF.out.density[li], mF.out.densityBytes[li], mF.out.densityTile[li]);
        if (mS.temperature) {
            const double* e = mB.e.data() + size_t(l) * 512;
            alignas(64) float t[512];
            for (int v = 0; v < 512; ++v) t[v] = (words[v >> 6] >> (v & 63)) & 1 ? float(e[v]) : 0.0f;
            keep(t, mF.out.temperature[li], mF.out.temperatureBytes[li], mF.out.temperatureTile[li]);
        }
    }

    /// The velocity twin of a finished leaf (velocity.h), on its active voxels: a full leaf also
    /// where the density's leaf became a tile or bytes (curl noise is never constant).
    void keepVelocity(int l, size_t li, const uint64_t* words)
    {
        const auto tv = std::chrono::steady_clock::now();
        const openvdb::Coord& c = origin(l);
        const int64_t o[3] = {c.x(), c.y(), c.z()};
        auto leaf = std::make_unique<Vec3Leaf>(c, openvdb::Vec3s(0.0f), false);
        static_assert(sizeof(openvdb::Vec3s) == 3 * sizeof(float));
        mF.velocity->leafVelocity(o, words, reinterpret_cast<float*>(leaf->buffer().data()));
        Vec3Leaf::NodeMaskType mask;
        for (int w = 0; w < 8; ++w) mask.template getWord<uint64_t>(openvdb::Index(w)) = words[w];
        leaf->setValueMask(mask);
        mF.out.velocity[li] = std::move(leaf);
        mF.velocityNanos += nanosSince(tv);
    }

    /// The leaf's value range into the thread's; returns the leaf's largest active value.
    float addToRange(const float* values, const uint8_t* on)
    {
        float vlo, vhi;
        activeRange(values, on, vlo, vhi);
        FrameFill::Range& acc = mF.range.local();
        acc.lo = std::min(acc.lo, vlo);
        acc.hi = std::max(acc.hi, vhi);
        return vhi;
    }

    FrameFill& mF;
    const Scene& mS;
    const Run& mRun;
    RunBuffers& mB;
    bool mSupport[kRunLeaves] = {}, mWhole[kRunLeaves] = {}, mHoldsDensity[kRunLeaves] = {};
    unsigned mSupportSlices[kRunLeaves] = {}, mAboveSlices[kRunLeaves] = {};
    int mSliceLo[kRunLeaves] = {}, mSliceHi[kRunLeaves] = {};
    int mKeptLo[kRunLeaves] = {}, mKeptHi[kRunLeaves] = {};  ///< the voxels [lo, hi) of a leaf whose d1 is kept (none: lo = hi)
};

/// Pass "statistics": the threads' counters and value ranges into the frame's summary.
void collectStatistics(FrameFill& f, FilledLeaves& out)
{
    FrameStats& st = out.stats;
    st.erosionVoxels = f.erosionVoxels.load();
    st.undecidedVoxels = f.undecidedVoxels.load();
    st.voxelOctaves = f.voxelOctaves.load();
    st.voxelOctavesSaved = f.voxelOctavesSaved.load();
    st.leavesEvaluated = f.baseLeaves.load();
    st.voxelsEvaluated = f.baseVoxels.load();
    st.noiseCpuSeconds = double(f.noiseNanos.load()) * 1e-9;
    st.allocCpuSeconds = double(f.allocNanos.load()) * 1e-9;
    st.velocityCpuSeconds = double(f.velocityNanos.load()) * 1e-9;
    for (const FrameFill::Range& acc : f.range) {  // what tools::minMax of the tree gives, from the leaf loop
        out.minValue = std::min(out.minValue, acc.lo);
        out.maxValue = std::max(out.maxValue, acc.hi);
    }
    f.look.finish(out.maxValue, st);
}

/// The fill: a scene and a frame (and optionally a tile) into leaves and statistics. The leaves'
/// file bytes are the writer's (serializeVdb compresses them in its own parallel loop: measured as
/// fast as compressing them here, docs/PERFORMANCE.md "Cloud fill", fifth session).
/// What a fill reports its progress to (FrameSequenceWriter::setProgress).
struct FillProgress {
    FrameSequenceWriter::Progress report;
    double after = 1.0;
};

/// Calls a FillProgress from the fill's threads: one at a time (a thread that finds another
/// reporting goes on filling) and at most every 0.25 s.
class ProgressTicker {
public:
    ProgressTicker(const FillProgress* p, int frame, uint64_t total) : mP(p && p->report ? p : nullptr), mFrame(frame), mTotal(total) {}
    void add(uint64_t leaves)
    {
        if (!mP) return;
        const uint64_t done = mDone.fetch_add(leaves) + leaves;
        const double t = seconds(mStart);
        if (t < mP->after || t < mNext.load(std::memory_order_relaxed)) return;
        std::unique_lock<std::mutex> lock(mMutex, std::try_to_lock);
        if (!lock.owns_lock() || t < mNext.load()) return;
        mNext = t + 0.25;
        mP->report(mFrame, done, mTotal, t);
    }

private:
    const FillProgress* mP;
    int mFrame;
    uint64_t mTotal;
    std::atomic<uint64_t> mDone{0};
    std::atomic<double> mNext{0.0};
    std::mutex mMutex;
    std::chrono::steady_clock::time_point mStart = std::chrono::steady_clock::now();
};

bool directWrites();

/// @a streamTo: the frame's file, where its leaves may go there as they are made (streamable):
/// the candidates are then filled in batches in tree order, and each batch's leaf bytes are
/// written (on a thread of their own) while the next batch is filled; the arenas of a batch go
/// back to the pool once it is written, so a frame holds a few batches of bytes, not its file
/// (perf at 0.005: the first touch of the arenas' fresh pages was 14% of the frame's CPU).
FilledLeaves fillLeaves(const Scene& s, int frame, const Tile& tile, const FillProgress* progress = nullptr,
                        const std::string* streamTo = nullptr)
{
    initOpenVdb();
    const auto t0 = std::chrono::steady_clock::now();
    const DensityModel model(s, frame);
    FilledLeaves out;
    out.stats = frameHeader(s, model, frame);
    std::vector<openvdb::Coord> candidates = candidateLeaves(s, model, tile, out.stats.leavesTested);
    out.compression = fileCompression(s);
    out.valuesDropped = leavesSerialisedInFill(s);
    if (streamTo && streamable(s)) {  // out.valuesDropped then
        std::unique_ptr<io::AtomicFile> file;
        try {
            file = std::make_unique<io::AtomicFile>(*streamTo);
        } catch (const io::IoError&) {
            // not streamed: the write after the fill meets the same error and reports it, as before
        }
        if (file && file->enablePrepend()) {
            if (directWrites()) file->preferDirectWrites();
            out.stream = std::move(file);
        }
    }
    std::vector<Run> runs;
    std::vector<Batch> batches;
    if (out.stream) batches = treeBatches(candidates, runs);
    else runs = leafRuns(candidates);
    out.density.resize(candidates.size());
    if (s.temperature) out.temperature.resize(candidates.size());
    if (s.velocity) out.velocity.resize(candidates.size());
    if (out.valuesDropped) {
        const float none = std::numeric_limits<float>::quiet_NaN();
        out.densityBytes.resize(candidates.size());
        out.densityTile.assign(candidates.size(), none);
        if (s.temperature) {
            out.temperatureBytes.resize(candidates.size());
            out.temperatureTile.assign(candidates.size(), none);
        }
        out.arenas = std::make_unique<LeafArenas>();
    }
    FrameFill f(s, model, candidates, out);
    f.arenas = out.arenas.get();
    std::unique_ptr<VelocityModel> velocity;
    if (s.velocity) {
        velocity = std::make_unique<VelocityModel>(s, frame);
        out.stats.velocityOctaves = velocity->potential().octavesEvaluated();
        out.stats.velocityOctavesRequested = velocity->potential().octavesRequested();
    }
    f.velocity = velocity.get();
    ProgressTicker ticker(progress, frame, candidates.size());
    auto fillRuns = [&](size_t r0, size_t r1) {
        tbb::parallel_for(tbb::blocked_range<size_t>(r0, r1, 1), [&](const tbb::blocked_range<size_t>& r) {
            thread_local RunBuffers buffers;
            for (size_t ri = r.begin(); ri != r.end(); ++ri) {
                RunFill(f, runs[ri], buffers).fill();
                ticker.add(uint64_t(runs[ri].leaves));
            }
        });
    };
    if (!out.stream) {
        fillRuns(0, runs.size());
    } else {
        // Batch b's leaves to the file (tree order) while batch b + 1 is filled; one write in
        // flight, so a batch's arenas are freed (to the pool) before the next batch but one starts.
        io::AtomicFile& file = *out.stream;
        out.streamedOrder.reserve(candidates.size());
        out.streamedSizes.reserve(candidates.size());
        std::future<void> writing;
        try {
            for (Batch& b : batches) {
                auto arenas = std::make_shared<LeafArenas>();
                f.arenas = arenas.get();
                fillRuns(b.runFirst, b.runLast);
                if (writing.valid()) writing.get();
                writing = std::async(std::launch::async, [&out, &file, &b, arenas]() mutable {
                    for (uint32_t i : b.treeOrder) {
                        if (!out.density[i]) continue;  // empty, or a tile
                        file.write(out.densityBytes[i].data, out.densityBytes[i].size);
                        out.streamedOrder.push_back(out.density[i]->origin());
                        out.streamedSizes.push_back(out.densityBytes[i].size);
                        out.densityBytes[i].data = nullptr;  // the arena goes: only the size stays
                    }
                    arenas.reset();
                });
            }
            if (writing.valid()) writing.get();
        } catch (...) {
            if (writing.valid()) writing.wait();
            throw;
        }
        // The leaf data to the disk while the trees and the head are made (writeFilled waits for
        // it before the head goes in front): commit's fsync then has the head and the metadata
        // left (0.005: the write after the fill 0.40 -> 0.25 s when this sync was part of the fill).
        out.syncing = std::async(std::launch::async, [&file]() { file.syncSoFar(); });
        f.arenas = nullptr;
        out.arenas.reset();
    }
    collectStatistics(f, out);
    if (out.valuesDropped) out.candidateOrigins = std::move(candidates);
    out.stats.fillSeconds = seconds(t0);
    return out;
}

/// tools::prune (tolerance 0) above the leaf level: an internal node whose values are all one
/// tile value and state becomes that tile, bottom up (TolerancePruneOp's operators for the root and
/// the internal nodes whose children are internal nodes; its leaf-level test, which reads values,
/// is not run: the fill made those tiles).
using PruneOp = openvdb::tools::TolerancePruneOp<openvdb::FloatTree>;
struct PruneAboveLeavesOp {
    const PruneOp* op;
    void operator()(openvdb::FloatTree::RootNodeType& root) const { (*op)(root); }
    template <typename NodeT>
    void operator()(NodeT& node) const
    {
        if constexpr (NodeT::LEVEL >= 2) (*op)(node);
    }
};

void pruneAboveLeaves(openvdb::FloatTree& tree)
{
    using Upper = PruneAboveLeavesOp;
    const PruneOp op(tree, 0.0f);
    openvdb::tree::NodeManager<openvdb::FloatTree, openvdb::FloatTree::DEPTH - 2> nodes(tree);
    nodes.foreachBottomUp(Upper{&op}, /*threaded=*/true, /*grainSize=*/1);
}

/// The grids of a frame from its leaves: a tree each, pruned, and the frame's summary completed.
/// `voxnoise cloud` runs this on the writer thread, beside the next frame's fillLeaves.
Filled buildGrids(const Scene& s, FilledLeaves&& in)
{
    const auto t0 = std::chrono::steady_clock::now();
    Filled out;
    out.stats = in.stats;
    FrameStats& st = out.stats;
    const double vs = s.voxelSize;
    auto makeGrid = [&](const std::string& name) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        g->setGridClass(openvdb::GRID_FOG_VOLUME);
        g->setTransform(openvdb::math::Transform::createLinearTransform(vs));
        g->setSaveFloatAsHalf(s.half);
        return g;
    };
    if (in.valuesDropped) {
        out.pre = std::make_unique<PrecomputedLeaves>();
        out.pre->compression = in.compression;
        out.pre->valuesDropped = true;
        out.arenas = std::move(in.arenas);
    }
    out.stream = std::move(in.stream);
    out.streamedOrder = std::move(in.streamedOrder);
    out.streamedSizes = std::move(in.streamedSizes);
    out.syncing = std::move(in.syncing);
    // The leaves without values (valuesDropped) and the tiles their constant twins became: the
    // tree tools::prune makes of the full leaves, whose leaf level the fill has pruned already.
    auto assemble = [&](openvdb::FloatGrid& grid, std::vector<std::unique_ptr<FloatLeaf>>& leaves,
                        const std::vector<LeafBytes>& bytes, const std::vector<float>& tiles) {
        auto& tree = grid.tree();
        if (!in.valuesDropped) {
            for (auto& l : leaves)
                if (l) tree.addLeaf(l.release());
            openvdb::tools::prune(tree);
            return;
        }
        // A streamed frame's leaves are in the file; the writer has their sizes in tree order
        // (streamedSizes), not by leaf: no map of them to build here and to search there.
        const bool byLeaf = !out.stream;
        if (byLeaf) out.pre->leaves.reserve(out.pre->leaves.size() + leaves.size() / 2);
        for (size_t i = 0; i < leaves.size(); ++i) {
            if (leaves[i]) {
                if (byLeaf) out.pre->leaves.emplace(leaves[i].get(), bytes[i]);
                tree.addLeaf(leaves[i].release());
            } else if (!std::isnan(tiles[i])) {
                tree.addTile(1, in.candidateOrigins[i], tiles[i], true);
            }
        }
        pruneAboveLeaves(tree);
    };
    out.density = makeGrid(s.grid);
    assemble(*out.density, in.density, in.densityBytes, in.densityTile);
    if (s.temperature) {
        out.temperature = makeGrid("temperature");
        assemble(*out.temperature, in.temperature, in.temperatureBytes, in.temperatureTile);
    }
    if (s.velocity) {
        out.velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        out.velocity->setName(kVelocityGridName);
        out.velocity->setTransform(openvdb::math::Transform::createLinearTransform(vs));
        out.velocity->setSaveFloatAsHalf(s.half);
        // World units per second, world axes (velocity.h); Blender's Volume.velocity_unit "SECOND".
        out.velocity->insertMeta("voxnoise_velocity_unit", openvdb::StringMetadata("world units per second"));
        for (auto& l : in.velocity)
            if (l) out.velocity->tree().addLeaf(l.release());
    }
    // The file's statistics of the float grids (evalGridStatistics: the walks side by side), kept
    // for the writer where it takes leaf bytes made here; the frame's count and memory from them.
    auto statistics = [&](const openvdb::FloatGrid& g) {
        PrecomputedLeaves::GridStatistics gs;
        if (out.pre) {
            gs = evalGridStatistics(g);
            out.pre->gridStatistics.push_back(gs);
        } else {
            gs.memUsage = g.memUsage();
            gs.activeVoxels = g.activeVoxelCount();
        }
        return gs;
    };
    const PrecomputedLeaves::GridStatistics densityStats = statistics(*out.density);
    const uint64_t temperatureMemory = out.temperature ? uint64_t(statistics(*out.temperature).memUsage) : 0;
    st.activeVoxels = densityStats.activeVoxels;
    st.activeLeaves = out.density->tree().leafCount();
    if (st.activeVoxels > 0) {
        st.minValue = in.minValue;
        st.maxValue = in.maxValue;
    }
    // Grid::memUsage of the full tree: leaves without values lack SIZE floats each.
    auto memory = [&](const openvdb::FloatGrid& g, uint64_t memUsage) {
        return memUsage + (in.valuesDropped ? uint64_t(g.tree().leafCount()) * FloatLeaf::SIZE * sizeof(float) : 0);
    };
    st.memoryBytes = memory(*out.density, densityStats.memUsage) + (out.temperature ? memory(*out.temperature, temperatureMemory) : 0) +
                     (out.velocity ? uint64_t(out.velocity->memUsage()) : 0);
    st.fillSeconds += seconds(t0);
    return out;
}

Filled fill(const Scene& s, int frame, const Tile& tile) { return buildGrids(s, fillLeaves(s, frame, tile)); }

}  // namespace

MemoryEstimate estimateMemory(const Scene& s, bool streamed, int threads)
{
    MemoryEstimate est;
    int64_t lo[3], hi[3];
    if (!activeRegion(s, lo, hi)) return est;
    double leaves = 1, nodes1 = 1, nodes2 = 1;  // of the bounding box: leaves, 128^3 and 4096^3 nodes
    for (int a = 0; a < 3; ++a) {
        leaves *= double(floorDiv(hi[a], kLeafDim) - floorDiv(lo[a], kLeafDim) + 1);
        nodes1 *= double(floorDiv(hi[a], 128) - floorDiv(lo[a], 128) + 1);
        nodes2 *= double(floorDiv(hi[a], 4096) - floorDiv(lo[a], 4096) + 1);
    }
    est.leaves = uint64_t(leaves);
    // Every leaf of the bounding box counts, so this is an upper bound (the default cloud at voxel
    // 0.005 estimates 4.5 GiB unstreamed and peaks at 0.42 GB RSS).  Where the fill serialises the leaves
    // (leafBytesAhead: Blosc or no codec, no half floats, the fast writer) a frame holds per leaf
    // a leaf node without values, its bytes (at most kMaxLeafBytes) and 48 bytes of bookkeeping
    // (candidate origin, pointer, byte span, tile value); the writer streams those bytes to the
    // file.  Otherwise the leaf with its 512 values, 128 bytes for the internal nodes' share and
    // allocator overhead, and the writer's compressed copy (kMaxLeafBytes).  Per frame: a run of
    // frames also holds the previous frame while it is written.
    if (streamed && streamable(s)) {
        // A streamed frame (fillLeaves with a file) holds, per leaf: the leaf node without values
        // and its heap header, the 48 bytes of bookkeeping, its origin in the file's order (12),
        // the batches' sort entry (32) and tree order (4), and its share of the head (72: origin and
        // masks); the tree's internal nodes of the box; the bytes of two batches (the one being
        // filled, the one being written), each at most kBatchLeaves + 4095 leaves (whole 128^3
        // nodes), in arenas whose chunks are touched a huge page (2 MiB) at a time, one arena per
        // thread and batch; and the head's 8 MiB spare.  The default cloud (0.02): 77 MiB streamed,
        // 79 MiB not, 57 MB peak RSS; at 0.01: 143 / 589 MiB, 82 / 101 MB; at 0.005: 646 / 4539 MiB,
        // 158 / 419 MB (2 threads; docs/PERFORMANCE.md, "Session of 2026-12-24").
        using Node1 = openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
        using Node2 = openvdb::FloatTree::RootNodeType::ChildNodeType;
        const double t = double(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency()));
        const double perLeaf = double(sizeof(FloatLeaf) + 16 + 48 + 12 + 32 + 4 + 72);
        const double batchBytes = std::min(leaves, 2.0 * double(kBatchLeaves + 4095)) * double(kMaxLeafBytes) +
                                  2 * t * double(ChunkPool::kAlign);
        est.bytes = uint64_t(std::min(leaves * perLeaf + nodes1 * double(sizeof(Node1)) + nodes2 * double(sizeof(Node2)) +
                                          batchBytes + double(size_t(8) << 20),
                                      1.8e19));
        est.streamed = true;
        return est;
    }
    const bool ahead = leavesSerialisedInFill(s);
    const double perGrid = ahead ? double(sizeof(FloatLeaf) + kMaxLeafBytes + 48)
                                 : double(sizeof(FloatLeaf) + 512 * sizeof(float) + 128 + kMaxLeafBytes);
    const double perLeaf = perGrid * (s.temperature ? 2.0 : 1.0) + (s.velocity ? double(sizeof(Vec3Leaf) + 512 * 12 + 128 + 3 * kMaxLeafBytes) : 0.0);
    est.bytes = uint64_t(std::min(leaves * perLeaf, 1.8e19));
    return est;
}

std::string streamingHint(const Scene& s, const MemoryEstimate& est, uint64_t budget, const std::string& folder, int threads)
{
    if (est.streamed) return "";
    const MemoryEstimate streamed = estimateMemory(s, true, threads);
    if (!streamed.streamed || streamed.bytes > budget) return "";
    char need[48];
    std::snprintf(need, sizeof need, "%.1f MiB", double(streamed.bytes) / 1048576.0);
    return ", or write to a folder on ext4 or XFS (there the frames are streamed to their files and need up to " +
           std::string(need) + "; the file system of " + folder + " cannot put a file's head in front of its leaves)";
}

bool framesStream(const Scene& s, const std::string& folder)
{
    if (!streamable(s)) return false;
    try {
        io::AtomicFile probe((std::filesystem::path(folder) / ".voxnoise_stream_probe").string());
        return probe.enablePrepend();  // the temporary goes with probe (never committed)
    } catch (const io::IoError&) {
        return false;
    }
}

FrameStats fillFrame(const Scene& scene, int frame, const Tile& tile) { return fill(scene, frame, tile).stats; }

namespace {

/// Whether a frame's file goes to the disk with O_DIRECT (AtomicFile::preferDirectWrites): yes,
/// unless VOXNOISE_DIRECT_IO=0.  A frame at voxel 0.005 (290 MiB) writes in about half the time
/// and system CPU on this project's VMs (docs/PERFORMANCE.md, "Direct writes").
bool directWrites()
{
    static const bool on = [] {
        const char* v = std::getenv("VOXNOISE_DIRECT_IO");
        return !(v && std::string(v) == "0");
    }();
    return on;
}

/// Write a filled frame to @a file through its temporary file; @a scratch is the caller's.
FrameStats writeFilled(const Scene& s, int frame, const std::string& file, const Tile& tile, Filled& f,
                       VdbScratch& scratch, const PrecomputedLeaves* pre)
{
    const auto t0 = std::chrono::steady_clock::now();
    openvdb::GridCPtrVec grids{f.density};
    if (f.temperature) grids.push_back(f.temperature);
    if (f.velocity) grids.push_back(f.velocity);

    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("voxnoise " VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_version", openvdb::StringMetadata(VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_scene", openvdb::StringMetadata(s.json));
    meta.insertMeta("voxnoise_variant", openvdb::StringMetadata(noise::toString(s.noise.variant)));
    meta.insertMeta("voxnoise_hash", openvdb::StringMetadata(noise::toString(s.noise.hash)));
    meta.insertMeta("voxnoise_mode", openvdb::StringMetadata(noise::toString(s.noise.mode)));
    meta.insertMeta("voxnoise_frame", openvdb::Int32Metadata(frame));
    meta.insertMeta("voxnoise_time", openvdb::DoubleMetadata(f.stats.time));
    meta.insertMeta("voxnoise_voxel_size", openvdb::DoubleMetadata(s.voxelSize));
    meta.insertMeta("voxnoise_noise_dims", openvdb::Int32Metadata(s.noiseDims()));
    meta.insertMeta("voxnoise_octaves", openvdb::Int32Metadata(f.stats.octaves));
    meta.insertMeta("voxnoise_octaves_requested", openvdb::Int32Metadata(f.stats.octavesRequested));
    meta.insertMeta("voxnoise_active_voxels", openvdb::Int64Metadata(int64_t(f.stats.activeVoxels)));
    requestHeadPadding(meta, grids.size());  // streamed or not: the same bytes
    if (tile.tiled()) {  // voxnoise merge checks and then drops these (tiles.cpp)
        meta.insertMeta("voxnoise_tile", openvdb::StringMetadata(std::to_string(tile.index) + "/" + std::to_string(tile.count)));
        meta.insertMeta("voxnoise_tile_blocks", openvdb::Int64Metadata(tileBlocks(s)));
    }

    // io::File::write's bytes (Archive::write, seekable), with each leaf compressed once and in
    // parallel (vdb_serialize.cpp), passed to an AtomicFile as they are made: the header, then
    // each grid's compressed leaves straight from the compression buffers, so the whole file is
    // never in memory beside the tree.  The frame is complete or absent, also on a full disk or a
    // signal (an io::IoError from a write leaves the temporary removed).
    if (pre && pre->valuesDropped && vdbWriter() != VdbWriter::Fast)  // the leaves have only bytes now
        throw std::logic_error("the .vdb writer changed between the fill and the write of " + file);
    // Streamed (f.stream): the leaves' bytes are in the file; the bytes before them (header,
    // metadata, topology) go in front (AtomicFile::prepend), in whole blocks (the head padding),
    // made by serializeVdb with the streamed leaves skipped: the file's bytes are those of a frame
    // not streamed.  The head comes to the sink in one piece (nothing follows a one-grid file's
    // leaf data), from the serialiser's buffer: it goes in front from there, once the leaf data's
    // sync (fillLeaves) is done.  That buffer is sized for it at once (fresh pages cost: a
    // doubling buffer touches twice the head's size).
    std::optional<io::AtomicFile> own;
    io::AtomicFile* out = f.stream.get();
    bool placed = false;
    ByteSink sink;
    if (out) {
        if (out->path() != file || !f.pre) throw std::logic_error("a streamed frame written to another file");
        f.pre->streamed = true;
        f.pre->streamedOrder = std::move(f.streamedOrder);
        f.pre->streamedSizes = std::move(f.streamedSizes);
        pre = f.pre.get();
        scratch.file.reserve(f.pre->streamedOrder.size() * 72 + (size_t(8) << 20));
        static_assert(io::AtomicFile::kPrependBlock == kHeadBlock);
        sink = [&](const char* data, size_t n) {
            if (n == 0) return;
            if (placed) throw std::logic_error("a streamed .vdb's head came in two pieces");
            placed = true;
            if (n % kHeadBlock != 0) throw std::logic_error("the head of a streamed .vdb is not in whole blocks");
            if (f.syncing.valid()) f.syncing.get();  // rethrows its IoError (the temporary is gone then)
            out->prepend(data, n);
        };
    } else {
        out = &own.emplace(file);
        if (directWrites()) out->preferDirectWrites();
        if (f.pre) f.pre->sinkGathers = out->gathers();  // the leaves' bytes straight into the file's stage
        sink = [out](const char* data, size_t n) { out->write(data, n); };
    }
    try {
        serializeVdb(scratch, grids, meta, fileCompression(s), sink, pre);
    } catch (const io::IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(file, std::string("cannot serialise the grids: ") + e.what()));
    }
    if (f.stream && !placed) throw std::logic_error("a streamed .vdb without its head");
    f.stats.fileBytes = uint64_t(out->size());
    out->commit();
    f.stats.writeSeconds = seconds(t0);
    return f.stats;
}

/// The trees of @a leaves, written to @a file.
FrameStats buildAndWrite(const Scene& s, int frame, const std::string& file, const Tile& tile, FilledLeaves& leaves,
                         VdbScratch& scratch)
{
    Filled filled = buildGrids(s, std::move(leaves));  // the leaves move into the trees
    // The leaves' bytes made in the fill, or (pre null) serializeVdb compresses the leaves.
    return writeFilled(s, frame, file, tile, filled, scratch, filled.pre.get());
}

}  // namespace

FrameStats writeFrame(const Scene& s, int frame, const std::string& file, const Tile& tile)
{
    FilledLeaves leaves = fillLeaves(s, frame, tile, nullptr, &file);
    VdbScratch scratch;
    return buildAndWrite(s, frame, file, tile, leaves, scratch);
}

struct FrameSequenceWriter::Impl {
    Done done;
    std::future<FrameStats> pending;
    std::string pendingFile;
    VdbScratch scratch;  ///< used by one write at a time, kept across the frames
    FillProgress progress;

    void collect()
    {
        if (!pending.valid()) return;
        const FrameStats st = pending.get();  // rethrows the write's error
        done(st, pendingFile);
    }
};

FrameSequenceWriter::FrameSequenceWriter(Done done) : mImpl(std::make_unique<Impl>())
{
    mImpl->done = std::move(done);
}

FrameSequenceWriter::~FrameSequenceWriter()
{
    if (mImpl->pending.valid()) mImpl->pending.wait();  // the write removes its own temporary on failure
}

void FrameSequenceWriter::submit(const Scene& scene, int frame, const std::string& file, const Tile& tile)
{
    // The leaves here; the tree, the file, and freeing the frame on the writer thread, beside the
    // next frame's leaves.
    auto leaves = std::make_shared<FilledLeaves>(fillLeaves(scene, frame, tile, &mImpl->progress, &file));
    mImpl->collect();
    Impl* impl = mImpl.get();
    const Scene* s = &scene;
    mImpl->pendingFile = file;
    mImpl->pending = std::async(std::launch::async, [impl, s, frame, file, tile, leaves]() mutable {
        const FrameStats st = buildAndWrite(*s, frame, file, tile, *leaves, impl->scratch);  // the trees are freed in there
        leaves.reset();
        return st;
    });
}

void FrameSequenceWriter::finish() { mImpl->collect(); }

bool FrameSequenceWriter::alreadyComplete(const Scene& scene, int frame, const std::string& file, const Tile& tile)
{
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return false;
    finish();
    return tile.tiled() ? tileComplete(file, scene, frame, tile) : frameComplete(file, scene, frame);
}

void FrameSequenceWriter::setProgress(Progress progress, double after)
{
    mImpl->progress.report = std::move(progress);
    mImpl->progress.after = after;
}

std::string temporaryPath(const std::string& file) { return io::temporaryPath(file); }
int removeStaleTemporaries(const std::string& file) { return io::removeStaleTemporaries(file); }

std::shared_ptr<void> limitThreads(int threads)
{
    if (threads <= 0) return nullptr;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

void installInterruptCleanup() { io::installInterruptCleanup(); }

}  // namespace voxnoise::volumes
