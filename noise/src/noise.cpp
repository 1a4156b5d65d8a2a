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
