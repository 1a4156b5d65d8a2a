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

#if defined(__SSE2__)
#include <emmintrin.h>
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
const char* toString(Hash h)
{
    switch (h) {
        case Hash::Bbs61: return HashBbs61::kName;
        case Hash::Perm289: return HashPerm289::kName;
        case Hash::Pcg: return HashPcg::kName;
    }
    return "?";
}
const char* toString(Mode m)
{
    switch (m) {
        case Mode::Direct: return "direct";
        case Mode::Factored: return "factored";
        case Mode::Table: return "table";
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
    for (Hash h : {Hash::Bbs61, Hash::Perm289, Hash::Pcg})
        if (s == toString(h)) return h;
    return std::nullopt;
}
std::optional<Mode> parseMode(const std::string& s)
{
    for (Mode m : {Mode::Direct, Mode::Factored, Mode::Table})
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
std::string hashNames() { return "bbs61, perm289, pcg"; }
std::string modeNames() { return "direct, factored, table"; }

uint64_t hashPeriod(Hash h)
{
    switch (h) {
        case Hash::Bbs61: return HashBbs61::kRing;
        case Hash::Perm289: return HashPerm289::kRing;
        case Hash::Pcg: return 0;
    }
    return 0;
}

int modeMinDims(Mode m) { return m == Mode::Direct ? 1 : (m == Mode::Factored ? 3 : 2); }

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
        if (spec.hash == Hash::Pcg)
            throw std::invalid_argument("mode 'table' needs a periodic hash (bbs61 or perm289); pcg has no period");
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
    } else {
        raw = modifiedRawTable<RealT, HashT, N>(*self.table(), s);
    }
    // modified_n = (2 / n) raw_n (spec "Value").
    return double(RealT(RealT(2) / RealT(N)) * raw);
}

#if defined(__SSE2__)
/// Tables of the bbs61 fast 3D point kernel (modified3Bbs61Sse2), built at compile time from
/// HashBbs61::perm.  A lattice coordinate there is r = floor(p) mod 61 in [0, 60] and its next one
/// r + 1 in [1, 61], left unreduced: P(k) depends on k mod 61 only, so P(r + 1 + t) with t < 61
/// is the hash of the reduced (r + 1) mod 61 plus t, and every chain sum stays below 122.
struct Bbs61PointTables {
    /// yz[62 y + z] = P(y + P(z)) for y, z in [0, 61]: the two trailing links of the chain.
    uint8_t yz[62 * 62];
    /// xmask[k] = (~P(k) & 7) << 13 for k < 122: the last link, holding the three sign bits
    /// (set = negate) at bits 13-15 so that a 16-bit lane moved to the top of a 32-bit lane puts
    /// them at bits 29 (x), 30 (y) and 31 (z).
    uint16_t xmask[2 * 61];
    constexpr Bbs61PointTables() : yz(), xmask()
    {
        for (uint32_t y = 0; y < 62; ++y)
            for (uint32_t z = 0; z < 62; ++z) yz[62 * y + z] = static_cast<uint8_t>(HashBbs61::perm(y + HashBbs61::perm(z)));
        for (uint32_t k = 0; k < 2 * 61; ++k) xmask[k] = static_cast<uint16_t>((~HashBbs61::perm(k) & 7u) << 13);
    }
};
inline constexpr Bbs61PointTables kBbs61PointTables{};

/// modifiedKernel<float, HashBbs61, 3, Direct>'s splitSmall + modifiedRaw3Lanes, on SSE2 lanes
/// (the x86-64 baseline): false, with nothing written, where that kernel would not take its
/// fast split (|p_a| >= 2^30, NaN, infinities) or where p - floor(p) rounds to 1 (p = -tiny).
/// Otherwise the same bits (tests/noise/test_noise.cpp ScalarBbs61FastPathAtItsBounds):
///  - floor: c = trunc(p) in int32, minus 1 where p < c: floor(p) exactly for |p| < 2^30; f = p -
///    floor(p) exact as before, and max(f, +0) makes p = -0 give +0 as p - floor(-0) = -0 - -0 does;
///  - r = floor(p) mod 61 in double: u = fl + 61 2^25 is an integer in (0, 2^32) with u = fl
///    (mod 61); v = u + 0.5 (exact); trunc(v * double(1/61)) = floor(u / 61) because the product's
///    error, below 2^32/61 * 2^-52 < 2^-25, is far below the 0.5/61 that separates v/61 from an
///    integer; then v - 61 q = r + 0.5 exactly, and its trunc is r;
///  - the hashes as the 14-permutation tree (the tables above), the dot products, sign flips, fade
///    weights and lerps are modifiedRaw3Lanes' float operations in the same order, per lane.
inline bool modified3Bbs61Sse2(const double* p, double* out)
{
    // Two 8-byte loads, not one 16-byte one: a caller that has just stored the coordinates one by
    // one (a grid loop) gets them by store forwarding, which a load spanning two stores defeats.
    // (The empty asm keeps the compiler from merging them into one movupd.)
    __m128d py = _mm_load_sd(p + 1);
#if defined(__GNUC__)
    __asm__("" : "+x"(py));
#endif
    const __m128d pyz = _mm_loadh_pd(py, p + 2);  // {y, z}
    const __m128d px = _mm_load_sd(p);        // {x, 0}
    const __m128d one = _mm_set1_pd(1.0);
    const __m128d absMask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
    const __m128d bound = _mm_set1_pd(kSmallBound);
    // floor(p) for |p| < 2^30 (cvttpd2dq gives INT_MIN beyond, refused below anyway).
    __m128d flyz = _mm_cvtepi32_pd(_mm_cvttpd_epi32(pyz));
    __m128d flx = _mm_cvtepi32_pd(_mm_cvttpd_epi32(px));
    flyz = _mm_sub_pd(flyz, _mm_and_pd(_mm_cmplt_pd(pyz, flyz), one));
    flx = _mm_sub_pd(flx, _mm_and_pd(_mm_cmplt_pd(px, flx), one));
    const __m128d fyz = _mm_max_pd(_mm_sub_pd(pyz, flyz), _mm_setzero_pd());
    const __m128d fx = _mm_max_pd(_mm_sub_pd(px, flx), _mm_setzero_pd());
    // Lanes fit (|p| < 2^30, not NaN) and f < 1; px's lane 1 is 0, which passes both.
    const __m128d fits = _mm_and_pd(_mm_and_pd(_mm_cmplt_pd(_mm_and_pd(pyz, absMask), bound), _mm_cmplt_pd(fyz, one)),
                                    _mm_and_pd(_mm_cmplt_pd(_mm_and_pd(px, absMask), bound), _mm_cmplt_pd(fx, one)));
    if (_mm_movemask_pd(fits) != 3) return false;
    // r = floor(p) mod 61 (see above).
    const __m128d bias = _mm_set1_pd(61.0 * 33554432.0 + 0.5), inv61 = _mm_set1_pd(1.0 / 61.0),
                  r61 = _mm_set1_pd(61.0);
    const __m128d vyz = _mm_add_pd(flyz, bias), vx = _mm_add_pd(flx, bias);
    const __m128d qyz = _mm_cvtepi32_pd(_mm_cvttpd_epi32(_mm_mul_pd(vyz, inv61)));
    const __m128d qx = _mm_cvtepi32_pd(_mm_cvttpd_epi32(_mm_mul_pd(vx, inv61)));
    const __m128i ryz = _mm_cvttpd_epi32(_mm_sub_pd(vyz, _mm_mul_pd(qyz, r61)));  // {ry, rz, 0, 0}
    const __m128i rx = _mm_cvttpd_epi32(_mm_sub_pd(vx, _mm_mul_pd(qx, r61)));     // {rx, 0, 0, 0}
    // 16-bit words {ry, rz, rx, 0} times {62, 1, 1, 0}, adjacent pairs summed: {62 ry + rz, rx}.
    const __m128i words = _mm_packs_epi32(_mm_unpacklo_epi64(ryz, rx), _mm_setzero_si128());
    const uint64_t both = static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_madd_epi16(words, _mm_set_epi16(0, 0, 0, 0, 0, 1, 1, 62))));
    const uint8_t* yz = kBbs61PointTables.yz + static_cast<uint32_t>(both);
    const uint16_t* xm = kBbs61PointTables.xmask + static_cast<uint32_t>(both >> 32);
    // Lanes j = z + 2 y: (y0 z0), (y0 z1), (y1 z0), (y1 z1); words 0-3 corner x0, 4-7 corner x1.
    const uint32_t t0 = yz[0], t1 = yz[1], t2 = yz[62], t3 = yz[63];
    __m128i h = _mm_cvtsi32_si128(xm[t0]);
    h = _mm_insert_epi16(h, xm[t1], 1);
    h = _mm_insert_epi16(h, xm[t2], 2);
    h = _mm_insert_epi16(h, xm[t3], 3);
    h = _mm_insert_epi16(h, xm[t0 + 1], 4);
    h = _mm_insert_epi16(h, xm[t1 + 1], 5);
    h = _mm_insert_epi16(h, xm[t2 + 1], 6);
    h = _mm_insert_epi16(h, xm[t3 + 1], 7);
    const __m128i sign = _mm_set1_epi32(int32_t(0x80000000u));
    const __m128i m0 = _mm_unpacklo_epi16(_mm_setzero_si128(), h), m1 = _mm_unpackhi_epi16(_mm_setzero_si128(), h);
    // f = {fx, 0, fy, fz} in float, g = f - 1, s = fadeQuintic(f) lane by lane.
    const __m128 f = _mm_movelh_ps(_mm_cvtpd_ps(fx), _mm_cvtpd_ps(fyz));
    const __m128 g = _mm_sub_ps(f, _mm_set1_ps(1.0f));
    const __m128 s = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(f, f), f),
                                _mm_add_ps(_mm_mul_ps(f, _mm_sub_ps(_mm_mul_ps(f, _mm_set1_ps(6.0f)), _mm_set1_ps(15.0f))),
                                           _mm_set1_ps(10.0f)));
    const __m128 dx0 = _mm_shuffle_ps(f, f, 0), dx1 = _mm_shuffle_ps(g, g, 0);
    const __m128 dy = _mm_shuffle_ps(f, g, _MM_SHUFFLE(2, 2, 2, 2));        // {fy, fy, gy, gy}
    const __m128 dzw = _mm_unpackhi_ps(f, g);                               // {fy, gy, fz, gz}
    const __m128 dz = _mm_movehl_ps(dzw, dzw);                              // {fz, gz, fz, gz}
    auto flip = [](__m128 d, __m128i m) { return _mm_castsi128_ps(_mm_xor_si128(_mm_castps_si128(d), m)); };
    // signedTerm per axis, summed x + y, then + z.
    const __m128 c0 = _mm_add_ps(_mm_add_ps(flip(dx0, _mm_slli_epi32(m0, 2)), flip(dy, _mm_and_si128(_mm_slli_epi32(m0, 1), sign))),
                                 flip(dz, _mm_and_si128(m0, sign)));
    const __m128 c1 = _mm_add_ps(_mm_add_ps(flip(dx1, _mm_slli_epi32(m1, 2)), flip(dy, _mm_and_si128(_mm_slli_epi32(m1, 1), sign))),
                                 flip(dz, _mm_and_si128(m1, sign)));
    const __m128 v = _mm_add_ps(c0, _mm_mul_ps(_mm_shuffle_ps(s, s, 0), _mm_sub_ps(c1, c0)));  // lerp(s_x, x0, x1)
    const __m128 vb = _mm_movehl_ps(v, v);
    const __m128 w = _mm_add_ps(v, _mm_mul_ps(_mm_shuffle_ps(s, s, _MM_SHUFFLE(2, 2, 2, 2)), _mm_sub_ps(vb, v)));  // lerp(s_y, y0, y1)
    const float w0 = _mm_cvtss_f32(w), w1 = _mm_cvtss_f32(_mm_shuffle_ps(w, w, 1));
    const float raw = lerp(_mm_cvtss_f32(_mm_shuffle_ps(s, s, 3)), w0, w1);
    *out = double(float(2.0f / 3.0f) * raw);
    return true;
}

/// The default spec's kernel (modified, bbs61, direct, float, 3D): the SSE2 path where it applies,
/// else modifiedKernel itself.
double modified3Bbs61Float(const Noise& self, const double* p, const uint64_t* period)
{
    double r;
    if ((period[0] | period[1] | period[2]) == 0 && modified3Bbs61Sse2(p, &r)) return r;
    return modifiedKernel<float, HashBbs61, 3, Mode::Direct>(self, p, period);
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
    return nullptr;
}

template <class RealT, int N>
Noise::GradFn pickGradDims(const NoiseSpec& spec)
{
    if (spec.variant == Variant::Improved) return &improvedGradKernel<RealT, N>;
    if (spec.variant != Variant::Modified) return nullptr;
    switch (spec.hash) {
        case Hash::Bbs61: return pickGradHashed<RealT, HashBbs61, N>(spec);
        case Hash::Perm289: return pickGradHashed<RealT, HashPerm289, N>(spec);
        case Hash::Pcg: return pickGradHashed<RealT, HashPcg, N>(spec);
    }
    return nullptr;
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
#if defined(__SSE2__)
            if constexpr (N == 3 && std::is_same_v<RealT, float> && std::is_same_v<HashT, HashBbs61>)
                if (spec.mode == Mode::Direct) return &modified3Bbs61Float;
#endif
            if (spec.mode == Mode::Direct) return &modifiedKernel<RealT, HashT, N, Mode::Direct>;
            if constexpr (N >= 3)
                if (spec.mode == Mode::Factored) return &modifiedKernel<RealT, HashT, N, Mode::Factored>;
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
    switch (spec.hash) {
        case Hash::Bbs61: return pickHashed<RealT, HashBbs61, N>(spec);
        case Hash::Perm289: return pickHashed<RealT, HashPerm289, N>(spec);
        case Hash::Pcg: return pickHashed<RealT, HashPcg, N>(spec);
    }
    throw std::logic_error("unknown hash");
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
        if (h == Hash::Bbs61) slot = std::make_shared<ModifiedTable>(ModifiedTable::build<HashBbs61>(res));
        else if (h == Hash::Perm289) slot = std::make_shared<ModifiedTable>(ModifiedTable::build<HashPerm289>(res));
        else throw std::invalid_argument("the table needs a periodic hash (bbs61 or perm289)");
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
    return spec.variant == Variant::Modified && (spec.mode == Mode::Direct || spec.mode == Mode::Factored);
}

double Noise::evalGrad(const double* p, const uint64_t* period, double* grad) const
{
    if (!mGradFn) {
        if (mSpec.variant == Variant::Modified && mSpec.mode == Mode::Table)
            throw std::invalid_argument(
                "mode 'table' has no analytic gradient (its bilinear texels have a slope that jumps at every "
                "texel edge); use --mode factored, the same noise without the table, or --mode direct");
        throw std::invalid_argument(std::string("noise '") + toString(mSpec.variant) +
                                    "' has no analytic gradient; use 'modified' (modes direct, factored) or "
                                    "'improved'");
    }
    return mGradFn(*this, p, period, grad);
}

void Noise::evalPoints(const double* pts, size_t n, double* out) const
{
    noise::evalPoints(*this, pts, n, out);  // the batch path (batch.h): the same values as eval
}

}  // namespace voxnoise::noise
