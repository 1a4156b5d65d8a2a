/// @file noise.cpp  Registry, names, validation and the kernel dispatch of the point evaluator.
#include <voxnoise/noise/noise.h>

#include <voxnoise/noise/batch.h>

#include <voxnoise/noise/derivative.h>
#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>
#include <voxnoise/noise/modified.h>
#include <voxnoise/noise/perlin.h>
#include <voxnoise/noise/value.h>

#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <type_traits>

// The default spec's scalar kernels on SSE2 lanes: x86-64 only (SSE2 is its baseline; the 64-bit
// moves and GNU asm are used), with GCC or Clang.
#if defined(__SSE2__) && defined(__x86_64__) && defined(__GNUC__)
#define VOXNOISE_SCALAR_SSE2 1
#include <emmintrin.h>
#else
#define VOXNOISE_SCALAR_SSE2 0
#endif

namespace voxnoise::noise {

const std::vector<VariantInfo>& variantRegistry()
{
    static const std::vector<VariantInfo> kRegistry = {
        {Variant::ValueLinear, "value-linear", 1, 4, true, false, true},
        {Variant::ValueCubic, "value-cubic", 1, 4, true, false, true},
        {Variant::Perlin1985, "perlin1985", 1, 3, false, false, false},
        {Variant::Improved, "improved", 1, 4, false, false, false},
        {Variant::Modified, "modified", 1, 4, true, true, true},
    };
    return kRegistry;
}

const VariantInfo& variantInfo(Variant v)
{
    for (const auto& info : variantRegistry())
        if (info.variant == v) return info;
    throw std::logic_error("variant missing from the registry");
}

const char* toString(Variant v) { return variantInfo(v).name; }
const char* toString(Hash h) { return hashInfo(h).name; }
const char* toString(Mode m)
{
    switch (m) {
        case Mode::Direct: return "direct";
        case Mode::Factored: return "factored";
        case Mode::Table: return "table";
        case Mode::Rows: return "rows";
    }
    return "?";
}
const char* toString(Precision p) { return p == Precision::Float ? "float" : "double"; }

std::optional<Variant> parseVariant(const std::string& s)
{
    for (const auto& info : variantRegistry())
        if (s == info.name) return info.variant;
    return std::nullopt;
}
std::optional<Hash> parseHash(const std::string& s)
{
    for (const HashInfo& info : kHashRegistry)
        if (s == info.name) return info.hash;
    return std::nullopt;
}
std::optional<Mode> parseMode(const std::string& s)
{
    for (Mode m : {Mode::Direct, Mode::Factored, Mode::Table, Mode::Rows})
        if (s == toString(m)) return m;
    return std::nullopt;
}
std::optional<Precision> parsePrecision(const std::string& s)
{
    if (s == "float") return Precision::Float;
    if (s == "double") return Precision::Double;
    return std::nullopt;
}
std::string variantNames()
{
    std::string r;
    for (const auto& info : variantRegistry()) r += (r.empty() ? "" : ", ") + std::string(info.name);
    return r;
}
std::string hashNames(bool periodicOnly)
{
    std::string r;
    for (const HashInfo& info : kHashRegistry)
        if (!periodicOnly || info.periodic()) r += (r.empty() ? "" : ", ") + std::string(info.name);
    return r;
}
std::string modeNames() { return "direct, factored, table, rows"; }

uint64_t hashPeriod(Hash h) { return hashInfo(h).period; }

int modeMinDims(Mode m) { return m == Mode::Direct ? 1 : (m == Mode::Factored ? 3 : 2); }  // table, rows: 2

void validate(const NoiseSpec& spec, int dims)
{
    const VariantInfo& info = variantInfo(spec.variant);
    if (dims < info.minDims || dims > info.maxDims)
        throw std::invalid_argument(std::string("noise '") + info.name + "' exists in " +
                                    std::to_string(info.minDims) + "D to " + std::to_string(info.maxDims) +
                                    "D, not " + std::to_string(dims) + "D");
    if (spec.mode != Mode::Direct) {
        if (!info.hasModes)
            throw std::invalid_argument(std::string("mode '") + toString(spec.mode) + "' exists for 'modified' only; '" +
                                        info.name + "' is evaluated directly");
        if (dims < modeMinDims(spec.mode))
            throw std::invalid_argument(std::string("mode '") + toString(spec.mode) + "' needs " +
                                        std::to_string(modeMinDims(spec.mode)) + "D to 4D points, got " +
                                        std::to_string(dims) + "D; use --mode direct");
    }
    if (spec.mode == Mode::Table) {
        if (!hashInfo(spec.hash).periodic())
            throw std::invalid_argument("mode 'table' needs a periodic hash (" + hashNames(true) + "); " +
                                        toString(spec.hash) + " has no period");
        if (spec.tableRes < 1 || spec.tableRes > 256)
            throw std::invalid_argument("table resolution must be 1 to 256 texels per unit, got " +
                                        std::to_string(spec.tableRes));
        if (spec.period[0] != 0 || spec.period[1] != 0)
            throw std::invalid_argument("mode 'table' cannot take a period on x or y (the table repeats with the "
                                        "hash's own period); put periods on z or w, or use --mode direct");
    }
    for (int a = 0; a < 4; ++a) {
        if (spec.period[a] == 0) continue;
        if (!info.periodic)
            throw std::invalid_argument(std::string("noise '") + info.name +
                                        "' takes no axis period (its table repeats every 256); use modified or value-*");
        if (a >= dims)
            throw std::invalid_argument("a period is given on axis " + std::to_string(a + 1) + " but the points are " +
                                        std::to_string(dims) + "D");
        if (spec.period[a] > (uint64_t(1) << 53))
            throw std::invalid_argument("axis period " + std::to_string(spec.period[a]) + " exceeds 2^53");
    }
}

namespace {

template <class HashT>
inline void splitAll(const double* p, const uint64_t* period, int n, AxisSplit* s)
{
    for (int a = 0; a < n; ++a) s[a] = splitAxis(p[a], period[a], HashT::kRing);
}

inline bool allFinite(const double* p, int n)
{
    for (int a = 0; a < n; ++a)
        if (!std::isfinite(p[a])) return false;
    return true;
}

constexpr double kSmallBound = 1073741824.0;  // 2^30

/// splitAxis(p[a], 0, ring) for every axis where |p[a]| < 2^30 (false, and @a s not complete,
/// otherwise; also for NaN and infinities): the same steps, with the cell in int32, whose
/// remainder equals floorMod's int64 one there.
template <class HashT, int N>
inline bool splitSmall(const double* p, AxisSplit* s)
{
    for (int a = 0; a < N; ++a) {
        if (!(std::fabs(p[a]) < kSmallBound)) return false;
        double fl = std::floor(p[a]);
        double f = p[a] - fl;
        if (f >= 1.0) {  // p = -tiny: the lattice point above, as splitAxis()
            f = 0.0;
            fl += 1.0;
        }
        const int32_t c = static_cast<int32_t>(fl);
        if constexpr (HashT::kRing == (uint64_t(1) << 32)) {
            s[a].i0 = static_cast<uint32_t>(c);
            s[a].i1 = s[a].i0 + 1u;
        } else {
            constexpr int32_t kR = static_cast<int32_t>(HashT::kRing);
            int32_t r = c % kR;
            if (r < 0) r += kR;
            s[a].i0 = static_cast<uint32_t>(r);
            s[a].i1 = static_cast<uint32_t>(r + 1 == kR ? 0 : r + 1);
        }
        s[a].f = f;
    }
    return true;
}

#if defined(__GNUC__)
/// modifiedRawDirectShared<float, HashT, 3>() with the 8 corners on vector lanes: the same hashes,
/// the same sign flips (exact) and the same float adds and lerps in the same order, per lane.
template <class HashT>
inline float modifiedRaw3Lanes(const AxisSplit* split)
{
    typedef float F8 __attribute__((vector_size(32)));
    typedef float F4 __attribute__((vector_size(16)));
    typedef uint32_t U8 __attribute__((vector_size(32)));
    float f[3], g[3], s[3];
    for (int a = 0; a < 3; ++a) {
        f[a] = static_cast<float>(split[a].f);
        g[a] = f[a] - 1.0f;
        s[a] = fadeQuintic(f[a]);
    }
    using detail::permChain;
    const uint32_t z0 = permChain<HashT>(split[2].i0), z1 = permChain<HashT>(split[2].i1);
    const uint32_t t[4] = {permChain<HashT>(split[1].i0 + z0), permChain<HashT>(split[1].i1 + z0),
                           permChain<HashT>(split[1].i0 + z1), permChain<HashT>(split[1].i1 + z1)};
    const uint32_t x0 = split[0].i0, x1 = split[0].i1;
    const U8 h = {permChain<HashT>(x0 + t[0]), permChain<HashT>(x1 + t[0]), permChain<HashT>(x0 + t[1]),
                  permChain<HashT>(x1 + t[1]), permChain<HashT>(x0 + t[2]), permChain<HashT>(x1 + t[2]),
                  permChain<HashT>(x0 + t[3]), permChain<HashT>(x1 + t[3])};
    const U8 nh = ~h;
    const U8 sign = U8{} + 0x80000000u;
    const F8 dx = {f[0], g[0], f[0], g[0], f[0], g[0], f[0], g[0]};
    const F8 dy = {f[1], f[1], g[1], g[1], f[1], f[1], g[1], g[1]};
    const F8 dz = {f[2], f[2], f[2], f[2], g[2], g[2], g[2], g[2]};
    // signedTerm: bit a of h clear negates (a flip of the sign bit, exact).
    const F8 dot = (F8(U8(dx) ^ (nh << 31)) + F8(U8(dy) ^ ((nh << 30) & sign))) + F8(U8(dz) ^ ((nh << 29) & sign));
    const F4 a = __builtin_shufflevector(dot, dot, 0, 2, 4, 6), b = __builtin_shufflevector(dot, dot, 1, 3, 5, 7);
    const F4 v = a + s[0] * (b - a);  // lerp(s_x, corner, corner + x)
    const float y0 = lerp(s[1], v[0], v[1]), y1 = lerp(s[1], v[2], v[3]);
    return lerp(s[2], y0, y1);
}
#endif

template <class RealT, class HashT, int N, Mode M>
double modifiedKernel(const Noise& self, const double* p, const uint64_t* period)
{
    AxisSplit s[N];
    if constexpr (M == Mode::Direct) {
        bool periodic = false;
        for (int a = 0; a < N; ++a) periodic = periodic || period[a] != 0;
        if (!periodic && splitSmall<HashT, N>(p, s)) {
#if defined(__GNUC__)
            if constexpr (N == 3 && sizeof(RealT) == sizeof(float))
                return double(RealT(RealT(2) / RealT(N)) * modifiedRaw3Lanes<HashT>(s));
#endif
            return double(RealT(RealT(2) / RealT(N)) * modifiedRawDirectShared<RealT, HashT, N>(s));
        }
    }
    if (!allFinite(p, N)) return 0.0;
    splitAll<HashT>(p, period, N, s);
    RealT raw;
    if constexpr (M == Mode::Direct) {
        raw = modifiedRawDirectShared<RealT, HashT, N>(s);
    } else if constexpr (M == Mode::Factored) {
        raw = modifiedRawFactored<RealT, HashT, N>(s);
    } else if constexpr (M == Mode::Rows) {
        raw = modifiedRawRows<RealT, HashT, N>(s);
    } else {
        raw = modifiedRawTable<RealT, HashT, N>(*self.table(), s);
    }
    // modified_n = (2 / n) raw_n (spec "Value").
    return double(RealT(RealT(2) / RealT(N)) * raw);
}

#if VOXNOISE_SCALAR_SSE2
/// Tables of the bbs61 fast point kernels (modified3Bbs61Sse2, modified4Bbs61Sse2), built at
/// compile time from HashBbs61::perm.  A lattice coordinate there is r = floor(p) mod 61 in
/// [0, 60] and its next one r + 1 in [1, 61], left unreduced: P(k) depends on k mod 61 only, so
/// P(r + 1 + t) with t < 61 is the hash of the reduced (r + 1) mod 61 plus t, and every chain sum
/// stays below 122.
struct Bbs61PointTables {
    /// pair[62 a + b] = P(a + P(b)) for a, b in [0, 61]: the two innermost links of the chain
    /// (y, z in 3D; z, w in 4D).
    uint8_t pair[62 * 62];
    /// perm[k] = P(k) for k < 122: a middle link (y in 4D).
    uint8_t perm[2 * 61];
    /// mask3[k] = (~P(k) & 7) << 13 for k < 122: the last link, holding the three sign bits
    /// (set = negate) at bits 13-15, so that a 16-bit lane moved to the top of a 32-bit lane puts
    /// them at bits 29 (x), 30 (y) and 31 (z).
    uint16_t mask3[2 * 61];
    /// mask4[k] = (~P(k) & 15) << 12: the four sign bits of 4D, then at bits 28 (x) to 31 (w).
    uint16_t mask4[2 * 61];
    constexpr Bbs61PointTables() : pair(), perm(), mask3(), mask4()
    {
        for (uint32_t a = 0; a < 62; ++a)
            for (uint32_t b = 0; b < 62; ++b) pair[62 * a + b] = static_cast<uint8_t>(HashBbs61::perm(a + HashBbs61::perm(b)));
        for (uint32_t k = 0; k < 2 * 61; ++k) {
            perm[k] = static_cast<uint8_t>(HashBbs61::perm(k));
            mask3[k] = static_cast<uint16_t>((~HashBbs61::perm(k) & 7u) << 13);
            mask4[k] = static_cast<uint16_t>((~HashBbs61::perm(k) & 15u) << 12);
        }
    }
};
inline constexpr Bbs61PointTables kBbs61PointTables{};

/// Two coordinates split on SSE2 lanes as splitSmall does for bbs61 (the fast kernels' split).
struct Bbs61Pair {
    __m128d f;     ///< p - floor(p)
    __m128i r;     ///< floor(p) mod 61 in int32 lanes 0 and 1
    __m128d fits;  ///< all ones where |p| < 2^30 (not NaN) and f < 1
};

/// The split of two lanes, exact for |p| < 2^30 (where @a fits is set):
///  - floor: c = trunc(p) in int32, minus 1 where p < c: floor(p) exactly for |p| < 2^30; f = p -
///    floor(p) exact as before, and max(f, +0) makes p = -0 give +0 as p - floor(-0) = -0 - -0 does;
///  - r = floor(p) mod 61 in double: u = fl + 61 2^25 is an integer in (0, 2^32) with u = fl
///    (mod 61); v = u + 0.5 (exact); trunc(v * double(1/61)) = floor(u / 61) because the product's
///    error, below 2^32/61 * 2^-52 < 2^-25, is far below the 0.5/61 that separates v/61 from an
///    integer; then v - 61 q = r + 0.5 exactly (integers below 2^53), and its trunc is r.
/// p - floor(p) rounds to 1 for p = -tiny, where splitSmall moves to the lattice point above;
/// such lanes do not fit, and the caller takes modifiedKernel's own path.
inline Bbs61Pair splitBbs61Pair(__m128d p)
{
    const __m128d one = _mm_set1_pd(1.0);
    const __m128d absMask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    Bbs61Pair s;
    __m128d fl = _mm_cvtepi32_pd(_mm_cvttpd_epi32(p));  // INT_MIN beyond int32: such lanes do not fit
    fl = _mm_sub_pd(fl, _mm_and_pd(_mm_cmplt_pd(p, fl), one));
    s.f = _mm_max_pd(_mm_sub_pd(p, fl), _mm_setzero_pd());
    s.fits = _mm_and_pd(_mm_cmplt_pd(_mm_and_pd(p, absMask), _mm_set1_pd(kSmallBound)), _mm_cmplt_pd(s.f, one));
    const __m128d v = _mm_add_pd(fl, _mm_set1_pd(61.0 * 33554432.0 + 0.5));
    const __m128d q = _mm_cvtepi32_pd(_mm_cvttpd_epi32(_mm_mul_pd(v, _mm_set1_pd(1.0 / 61.0))));
    s.r = _mm_cvttpd_epi32(_mm_sub_pd(v, _mm_mul_pd(q, _mm_set1_pd(61.0))));
    return s;
}

/// Two coordinates p[0], p[1] as two 8-byte loads, not one 16-byte one: a caller that has just
/// stored the coordinates one by one (a grid loop) gets them by store forwarding, which a load
/// spanning two stores defeats.  (The empty asm keeps the compiler from merging them into movupd.)
inline __m128d loadPair(const double* p)
{
    __m128d lo = _mm_load_sd(p);
    __asm__("" : "+x"(lo));
    return _mm_loadh_pd(lo, p + 1);
}

inline __m128 flipSigns(__m128 d, __m128i m) { return _mm_castsi128_ps(_mm_xor_si128(_mm_castps_si128(d), m)); }

/// The sign masks of 8 corners as 16-bit words: words 0-3 xm[a], xm[b], xm[c], xm[d] (the last
/// link at offset 0), words 4-7 the same at offset 1.
inline __m128i cornerMasks(const uint16_t* xm, uint32_t a, uint32_t b, uint32_t c, uint32_t d)
{
    __m128i h = _mm_cvtsi32_si128(xm[a]);
    h = _mm_insert_epi16(h, xm[b], 1);
    h = _mm_insert_epi16(h, xm[c], 2);
    h = _mm_insert_epi16(h, xm[d], 3);
    h = _mm_insert_epi16(h, xm[a + 1], 4);
    h = _mm_insert_epi16(h, xm[b + 1], 5);
    h = _mm_insert_epi16(h, xm[c + 1], 6);
    return _mm_insert_epi16(h, xm[d + 1], 7);
}

/// fadeQuintic lane by lane: the same float operations in the same order.
inline __m128 fadeQuintic4(__m128 f)
{
    return _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(f, f), f),
                      _mm_add_ps(_mm_mul_ps(f, _mm_sub_ps(_mm_mul_ps(f, _mm_set1_ps(6.0f)), _mm_set1_ps(15.0f))),
                                 _mm_set1_ps(10.0f)));
}

/// modifiedKernel<float, HashBbs61, 3, Direct>'s splitSmall + modifiedRaw3Lanes, on SSE2 lanes
/// (the x86-64 baseline): false, with nothing written, where that kernel would not take its
/// fast split (|p_a| >= 2^30, NaN, infinities) or where p - floor(p) rounds to 1 (p = -tiny).
/// Otherwise the same bits (tests/noise/test_modified.cpp ScalarBbs61FastPathAtItsBounds): the
/// split of splitBbs61Pair, the hashes as the 14-permutation tree (the tables above), and the dot
/// products, sign flips, fade weights and lerps as modifiedRaw3Lanes' float operations in the
/// same order, per lane.
inline bool modified3Bbs61Sse2(const double* p, double* out)
{
    const Bbs61Pair x = splitBbs61Pair(_mm_load_sd(p));  // {x, 0}: lane 1 fits
    const Bbs61Pair yz = splitBbs61Pair(loadPair(p + 1));
    if (_mm_movemask_pd(_mm_and_pd(x.fits, yz.fits)) != 3) return false;
    // 16-bit words {ry, rz, rx, 0} times {62, 1, 1, 0}, adjacent pairs summed: {62 ry + rz, rx}.
    const __m128i words = _mm_packs_epi32(_mm_unpacklo_epi64(yz.r, x.r), _mm_setzero_si128());
    const uint64_t both = static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_madd_epi16(words, _mm_set_epi16(0, 0, 0, 0, 0, 1, 1, 62))));
    const uint8_t* tyz = kBbs61PointTables.pair + static_cast<uint32_t>(both);
    const uint16_t* xm = kBbs61PointTables.mask3 + static_cast<uint32_t>(both >> 32);
    // Lanes j = z + 2 y: (y0 z0), (y0 z1), (y1 z0), (y1 z1); words 0-3 corner x0, 4-7 corner x1.
    const uint32_t t0 = tyz[0], t1 = tyz[1], t2 = tyz[62], t3 = tyz[63];
    const __m128i h = cornerMasks(xm, t0, t1, t2, t3);
    const __m128i sign = _mm_set1_epi32(int32_t(0x80000000u));
    const __m128i m0 = _mm_unpacklo_epi16(_mm_setzero_si128(), h), m1 = _mm_unpackhi_epi16(_mm_setzero_si128(), h);
    // f = {fx, 0, fy, fz} in float, g = f - 1, s = fadeQuintic(f) lane by lane.
    const __m128 f = _mm_movelh_ps(_mm_cvtpd_ps(x.f), _mm_cvtpd_ps(yz.f));
    const __m128 g = _mm_sub_ps(f, _mm_set1_ps(1.0f));
    const __m128 s = fadeQuintic4(f);
    const __m128 dx0 = _mm_shuffle_ps(f, f, 0), dx1 = _mm_shuffle_ps(g, g, 0);
    const __m128 dy = _mm_shuffle_ps(f, g, _MM_SHUFFLE(2, 2, 2, 2));  // {fy, fy, gy, gy}
    const __m128 dzw = _mm_unpackhi_ps(f, g);                         // {fy, gy, fz, gz}
    const __m128 dz = _mm_movehl_ps(dzw, dzw);                        // {fz, gz, fz, gz}
    // signedTerm per axis, summed x + y, then + z.
    const __m128 c0 = _mm_add_ps(_mm_add_ps(flipSigns(dx0, _mm_slli_epi32(m0, 2)), flipSigns(dy, _mm_and_si128(_mm_slli_epi32(m0, 1), sign))),
                                 flipSigns(dz, _mm_and_si128(m0, sign)));
    const __m128 c1 = _mm_add_ps(_mm_add_ps(flipSigns(dx1, _mm_slli_epi32(m1, 2)), flipSigns(dy, _mm_and_si128(_mm_slli_epi32(m1, 1), sign))),
                                 flipSigns(dz, _mm_and_si128(m1, sign)));
    const __m128 v = _mm_add_ps(c0, _mm_mul_ps(_mm_shuffle_ps(s, s, 0), _mm_sub_ps(c1, c0)));  // lerp(s_x, x0, x1)
    const __m128 vb = _mm_movehl_ps(v, v);
    const __m128 w = _mm_add_ps(v, _mm_mul_ps(_mm_shuffle_ps(s, s, _MM_SHUFFLE(2, 2, 2, 2)), _mm_sub_ps(vb, v)));  // lerp(s_y, y0, y1)
    const float w0 = _mm_cvtss_f32(w), w1 = _mm_cvtss_f32(_mm_shuffle_ps(w, w, 1));
    const float raw = lerp(_mm_cvtss_f32(_mm_shuffle_ps(s, s, 3)), w0, w1);
    *out = double(float(2.0f / 3.0f) * raw);
    return true;
}

/// modifiedKernel<float, HashBbs61, 4, Direct>'s splitSmall + modifiedRawDirectShared on SSE2
/// lanes, as modified3Bbs61Sse2: the chain P(x + P(y + P(z + P(w)))) as 4 pair-table loads (z, w),
/// 8 perm loads (y) and 16 sign-mask loads (x), 28 instead of 30; the 16 corners on 4 vectors,
/// dots summed ((x + y) + z) + w and lerped x, y, z, w as modifiedRawDirectShared does per corner.
inline bool modified4Bbs61Sse2(const double* p, double* out)
{
    const Bbs61Pair xy = splitBbs61Pair(loadPair(p));
    const Bbs61Pair zw = splitBbs61Pair(loadPair(p + 2));
    if (_mm_movemask_pd(_mm_and_pd(xy.fits, zw.fits)) != 3) return false;
    // 16-bit words {rz, rw, rx, ry}; times {62, 1, 0, 0} pairwise summed: lane 0 = 62 rz + rw.
    const __m128i words = _mm_packs_epi32(_mm_unpacklo_epi64(zw.r, xy.r), _mm_setzero_si128());
    const uint32_t izw = static_cast<uint32_t>(_mm_cvtsi128_si32(_mm_madd_epi16(words, _mm_set_epi16(0, 0, 0, 0, 0, 0, 1, 62))));
    const uint64_t wxy = static_cast<uint64_t>(_mm_cvtsi128_si64(words));
    const uint32_t rx = static_cast<uint32_t>(wxy >> 32) & 0xffffu, ry = static_cast<uint32_t>(wxy >> 48);
    const uint8_t* tzw = kBbs61PointTables.pair + izw;
    const uint8_t* py = kBbs61PointTables.perm + ry;
    const uint16_t* xm = kBbs61PointTables.mask4 + rx;
    // Lanes j = w + 2 z: (z0 w0), (z0 w1), (z1 w0), (z1 w1).
    const uint32_t t0 = tzw[0], t1 = tzw[1], t2 = tzw[62], t3 = tzw[63];
    const uint32_t u0[4] = {py[t0], py[t1], py[t2], py[t3]};          // y0
    const uint32_t u1[4] = {py[t0 + 1], py[t1 + 1], py[t2 + 1], py[t3 + 1]};  // y1
    // h0: corners y0 (words 0-3 x0, 4-7 x1), h1: corners y1.
    const __m128i h0 = cornerMasks(xm, u0[0], u0[1], u0[2], u0[3]);
    const __m128i h1 = cornerMasks(xm, u1[0], u1[1], u1[2], u1[3]);
    const __m128i zero = _mm_setzero_si128();
    // m[x + 2 y]: sign bits at 28 (x), 29 (y), 30 (z), 31 (w) of each lane.
    const __m128i m[4] = {_mm_unpacklo_epi16(zero, h0), _mm_unpackhi_epi16(zero, h0), _mm_unpacklo_epi16(zero, h1),
                          _mm_unpackhi_epi16(zero, h1)};
    // f = {fx, fy, fz, fw} in float, g = f - 1, s = fadeQuintic(f).
    const __m128 f = _mm_movelh_ps(_mm_cvtpd_ps(xy.f), _mm_cvtpd_ps(zw.f));
    const __m128 g = _mm_sub_ps(f, _mm_set1_ps(1.0f));
    const __m128 s = fadeQuintic4(f);
    const __m128 d[2][2] = {{_mm_shuffle_ps(f, f, 0), _mm_shuffle_ps(g, g, 0)},    // dx: x0, x1
                            {_mm_shuffle_ps(f, f, 0x55), _mm_shuffle_ps(g, g, 0x55)}};  // dy: y0, y1
    const __m128 dz = _mm_shuffle_ps(f, g, _MM_SHUFFLE(2, 2, 2, 2));  // {fz, fz, gz, gz}
    const __m128 dfw = _mm_unpackhi_ps(f, g);                         // {fz, gz, fw, gw}
    const __m128 dw = _mm_movehl_ps(dfw, dfw);                        // {fw, gw, fw, gw}
    const __m128i sign = _mm_set1_epi32(int32_t(0x80000000u));
    __m128 c[4];
    for (int k = 0; k < 4; ++k) {
        const __m128i mk = m[k];
        const __m128 dxy = _mm_add_ps(flipSigns(d[0][k & 1], _mm_slli_epi32(mk, 3)),
                                      flipSigns(d[1][k >> 1], _mm_and_si128(_mm_slli_epi32(mk, 2), sign)));
        c[k] = _mm_add_ps(_mm_add_ps(dxy, flipSigns(dz, _mm_and_si128(_mm_slli_epi32(mk, 1), sign))),
                          flipSigns(dw, _mm_and_si128(mk, sign)));
    }
    const __m128 sx = _mm_shuffle_ps(s, s, 0), sy = _mm_shuffle_ps(s, s, 0x55);
    const __m128 a0 = _mm_add_ps(c[0], _mm_mul_ps(sx, _mm_sub_ps(c[1], c[0])));  // lerp(s_x), y0
    const __m128 a1 = _mm_add_ps(c[2], _mm_mul_ps(sx, _mm_sub_ps(c[3], c[2])));  // lerp(s_x), y1
    const __m128 b = _mm_add_ps(a0, _mm_mul_ps(sy, _mm_sub_ps(a1, a0)));          // lerp(s_y)
    const __m128 bh = _mm_movehl_ps(b, b);
    const __m128 e = _mm_add_ps(b, _mm_mul_ps(_mm_shuffle_ps(s, s, 0xaa), _mm_sub_ps(bh, b)));  // lerp(s_z): {w0, w1}
    const float e0 = _mm_cvtss_f32(e), e1 = _mm_cvtss_f32(_mm_shuffle_ps(e, e, 1));
    const float raw = lerp(_mm_cvtss_f32(_mm_shuffle_ps(s, s, 0xff)), e0, e1);
    *out = double(float(2.0f / 4.0f) * raw);
    return true;
}

/// The default spec's kernels (modified, bbs61, direct, float, 3D and 4D): the SSE2 path where it
/// applies, else modifiedKernel itself.
template <int N>
double modifiedBbs61Float(const Noise& self, const double* p, const uint64_t* period)
{
    double r;
    if constexpr (N == 3) {
        if ((period[0] | period[1] | period[2]) == 0 && modified3Bbs61Sse2(p, &r)) return r;
    } else {
        if ((period[0] | period[1] | period[2] | period[3]) == 0 && modified4Bbs61Sse2(p, &r)) return r;
    }
    return modifiedKernel<float, HashBbs61, N, Mode::Direct>(self, p, period);
}
#endif

/// modifiedKernel() with the gradient: the same split (splitSmall where that kernel takes it)
/// and the same raw value (derivative.h), scaled by the same float(2 / N), so the value is the
/// value kernel's bit for bit; d modified / d p = (2 / N) d raw / d f.
template <class RealT, class HashT, int N, Mode M>
double modifiedGradKernel(const Noise&, const double* p, const uint64_t* period, double* grad)
{
    AxisSplit s[N];
    bool split = false;
    if constexpr (M == Mode::Direct) {
        bool periodic = false;
        for (int a = 0; a < N; ++a) periodic = periodic || period[a] != 0;
        split = !periodic && splitSmall<HashT, N>(p, s);
    }
    if (!split) {
        if (!allFinite(p, N)) {
            for (int a = 0; a < N; ++a) grad[a] = 0.0;
            return 0.0;
        }
        splitAll<HashT>(p, period, N, s);
    }
    RealT g[N];
    RealT raw;
    if constexpr (M == Mode::Direct) raw = modifiedRawDirectGrad<RealT, HashT, N>(s, g);
    else if constexpr (M == Mode::Rows) raw = modifiedRawRowsGrad<RealT, HashT, N>(s, g);
    else raw = modifiedRawFactoredGrad<RealT, HashT, N>(s, g);
    const RealT scale = RealT(RealT(2) / RealT(N));
    for (int a = 0; a < N; ++a) grad[a] = double(scale * g[a]);
    return double(scale * raw);
}

template <class RealT, int N>
double improvedGradKernel(const Noise&, const double* p, const uint64_t*, double* grad)
{
    if (!allFinite(p, N)) {
        for (int a = 0; a < N; ++a) grad[a] = 0.0;
        return 0.0;
    }
    AxisSplit s[N];
    for (int a = 0; a < N; ++a) s[a] = splitAxis(p[a], 0, 256);
    RealT g[N];
    const RealT v = improvedNoiseGrad<RealT, N>(s, g);
    for (int a = 0; a < N; ++a) grad[a] = double(g[a]);
    return double(v);
}

template <class RealT, class HashT, int N>
Noise::GradFn pickGradHashed(const NoiseSpec& spec)
{
    if (spec.mode == Mode::Direct) return &modifiedGradKernel<RealT, HashT, N, Mode::Direct>;
    if constexpr (N >= 3)
        if (spec.mode == Mode::Factored) return &modifiedGradKernel<RealT, HashT, N, Mode::Factored>;
    if constexpr (N >= 2)
        if (spec.mode == Mode::Rows) return &modifiedGradKernel<RealT, HashT, N, Mode::Rows>;
    return nullptr;
}

template <class RealT, int N>
Noise::GradFn pickGradDims(const NoiseSpec& spec)
{
    if (spec.variant == Variant::Improved) return &improvedGradKernel<RealT, N>;
    if (spec.variant != Variant::Modified) return nullptr;
    Noise::GradFn fn = nullptr;
    if (!withHash(spec.hash, [&](auto h) { fn = pickGradHashed<RealT, decltype(h), N>(spec); }))
        throw std::logic_error("unknown hash");
    return fn;
}

/// The gradient kernel of a validated spec, or null where hasGradient() is false.
template <class RealT>
Noise::GradFn pickGrad(const NoiseSpec& spec, int dims)
{
    switch (dims) {
        case 1: return pickGradDims<RealT, 1>(spec);
        case 2: return pickGradDims<RealT, 2>(spec);
        case 3: return pickGradDims<RealT, 3>(spec);
        case 4: return pickGradDims<RealT, 4>(spec);
    }
    return nullptr;
}

template <class RealT, class HashT, int N, bool CubicT>
double valueKernel(const Noise&, const double* p, const uint64_t* period)
{
    if (!allFinite(p, N)) return 0.0;
    AxisSplit s[N];
    splitAll<HashT>(p, period, N, s);
    return double(valueNoise<RealT, HashT, N, CubicT>(s));
}

template <class RealT, int N, bool ImprovedT>
double perlinKernel(const Noise&, const double* p, const uint64_t*)
{
    if (!allFinite(p, N)) return 0.0;
    AxisSplit s[N];
    for (int a = 0; a < N; ++a) s[a] = splitAxis(p[a], 0, 256);
    if constexpr (ImprovedT) return double(improvedNoise<RealT, N>(s));
    else return double(perlin1985<RealT, N>(s));
}

template <class RealT, class HashT, int N>
Noise::KernelFn pickHashed(const NoiseSpec& spec)
{
    switch (spec.variant) {
        case Variant::ValueLinear: return &valueKernel<RealT, HashT, N, false>;
        case Variant::ValueCubic: return &valueKernel<RealT, HashT, N, true>;
        case Variant::Modified:
#if VOXNOISE_SCALAR_SSE2
            if constexpr ((N == 3 || N == 4) && std::is_same_v<RealT, float> && std::is_same_v<HashT, HashBbs61>)
                if (spec.mode == Mode::Direct) return &modifiedBbs61Float<N>;
#endif
            if (spec.mode == Mode::Direct) return &modifiedKernel<RealT, HashT, N, Mode::Direct>;
            if constexpr (N >= 3)
                if (spec.mode == Mode::Factored) return &modifiedKernel<RealT, HashT, N, Mode::Factored>;
            if constexpr (N >= 2)
                if (spec.mode == Mode::Rows) return &modifiedKernel<RealT, HashT, N, Mode::Rows>;
            if constexpr (N >= 2 && HashT::kRing < 65536)
                if (spec.mode == Mode::Table) return &modifiedKernel<RealT, HashT, N, Mode::Table>;
            break;
        default: break;
    }
    throw std::logic_error("no kernel for this spec (validate() should have refused it)");
}

template <class RealT, int N>
Noise::KernelFn pickDims(const NoiseSpec& spec)
{
    if (spec.variant == Variant::Improved) return &perlinKernel<RealT, N, true>;
    if (spec.variant == Variant::Perlin1985) {
        if constexpr (N <= 3) return &perlinKernel<RealT, N, false>;
        throw std::logic_error("perlin1985 is 1D-3D");
    }
    Noise::KernelFn fn = nullptr;
    if (!withHash(spec.hash, [&](auto h) { fn = pickHashed<RealT, decltype(h), N>(spec); }))
        throw std::logic_error("unknown hash");
    return fn;
}

template <class RealT>
Noise::KernelFn pickKernel(const NoiseSpec& spec, int dims)
{
    switch (dims) {
        case 1: return pickDims<RealT, 1>(spec);
        case 2: return pickDims<RealT, 2>(spec);
        case 3: return pickDims<RealT, 3>(spec);
        case 4: return pickDims<RealT, 4>(spec);
    }
    throw std::logic_error("dims must be 1-4");
}

}  // namespace

std::shared_ptr<const ModifiedTable> sharedTable(Hash h, int res)
{
    static std::mutex mutex;
    static std::map<std::pair<int, int>, std::shared_ptr<const ModifiedTable>> cache;
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = cache[{int(h), res}];
    if (!slot) {
        withHash(h, [&](auto policy) {
            using HashT = decltype(policy);
            if constexpr (HashT::kPeriod != 0) slot = std::make_shared<ModifiedTable>(ModifiedTable::build<HashT>(res));
        });
        if (!slot) throw std::invalid_argument("the table needs a periodic hash (" + hashNames(true) + ")");
    }
    return slot;
}

Noise::Noise(const NoiseSpec& spec, int dims) : mSpec(spec), mDims(dims)
{
    validate(spec, dims);
    if (spec.variant != Variant::Modified && spec.variant != Variant::ValueLinear &&
        spec.variant != Variant::ValueCubic)
        mSpec.period = {};
    if (spec.variant == Variant::Modified && spec.mode == Mode::Table) mTable = sharedTable(spec.hash, spec.tableRes);
    mFn = spec.precision == Precision::Float ? pickKernel<float>(mSpec, dims) : pickKernel<double>(mSpec, dims);
    if (hasGradient(mSpec, dims))
        mGradFn = spec.precision == Precision::Float ? pickGrad<float>(mSpec, dims) : pickGrad<double>(mSpec, dims);
}

bool hasGradient(const NoiseSpec& spec, int dims)
{
    try {
        validate(spec, dims);
    } catch (const std::invalid_argument&) {
        return false;
    }
    if (spec.variant == Variant::Improved) return true;
    return spec.variant == Variant::Modified &&
           (spec.mode == Mode::Direct || spec.mode == Mode::Factored || spec.mode == Mode::Rows);
}

double Noise::evalGrad(const double* p, const uint64_t* period, double* grad) const
{
    if (!mGradFn) {
        if (mSpec.variant == Variant::Modified && mSpec.mode == Mode::Table)
            throw std::invalid_argument(
                "mode 'table' has no analytic gradient (its bilinear texels have a slope that jumps at every "
                "texel edge); use --mode factored, the same noise without the table, or --mode direct");
        throw std::invalid_argument(std::string("noise '") + toString(mSpec.variant) +
                                    "' has no analytic gradient; use 'modified' (modes direct, factored, rows) or "
                                    "'improved'");
    }
    return mGradFn(*this, p, period, grad);
}

void Noise::evalPoints(const double* pts, size_t n, double* out) const
{
    noise::evalPoints(*this, pts, n, out);  // the batch path (batch.h): the same values as eval
}

}  // namespace voxnoise::noise
