/// @file test_noise.cpp  Tests of noise.h: the registry, validate(), non-finite inputs and large coordinates for every variant.
#include <voxnoise/noise/noise.h>

#include <voxnoise/noise/lattice.h>
#include <voxnoise/noise/modified.h>

#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

using namespace voxnoise::noise;
using namespace voxnoise::noise::testref;

namespace {

constexpr Mode kAllModes[] = {Mode::Direct, Mode::Factored, Mode::Table};

/// The spec's rules, restated: which (variant, hash, mode, dims) may run.
bool legal(Variant v, Hash h, Mode m, int dims)
{
    int lo = 1, hi = 4;
    if (v == Variant::Perlin1985) hi = 3;
    if (dims < lo || dims > hi) return false;
    if (m == Mode::Direct) return true;
    if (v != Variant::Modified) return false;
    if (m == Mode::Factored) return dims >= 3;
    return dims >= 2 && hashInfo(h).periodic();  // table: 2D-4D, periodic hashes only
}

NoiseSpec spec(Variant v, Hash h = Hash::Bbs61, Mode m = Mode::Direct, Precision p = Precision::Double)
{
    NoiseSpec s;
    s.variant = v;
    s.hash = h;
    s.mode = m;
    s.precision = p;
    s.tableRes = 2;
    return s;
}

std::string label(const NoiseSpec& s, int n)
{
    std::ostringstream o;
    o << toString(s.variant) << " " << toString(s.hash) << " " << toString(s.mode) << " " << toString(s.precision) << " "
      << n << "D";
    return o.str();
}

/// Every combination validate() accepts, for loops over "every variant".
template <class FnT>
void forEachLegal(FnT fn)
{
    for (const VariantInfo& info : variantRegistry())
        for (Hash h : kAllHashes)
            for (Mode m : kAllModes)
                for (Precision p : kBothPrecisions)
                    for (int n = 1; n <= 4; ++n) {
                        if (!legal(info.variant, h, m, n)) continue;
                        if (!info.usesHash && h != Hash::Bbs61) continue;  // hash ignored: one is enough
                        fn(spec(info.variant, h, m, p), n);
                    }
}

}  // namespace

TEST(Registry, NamesRoundTripAndMatchTheSpec)
{
    std::set<std::string> names;
    for (const VariantInfo& info : variantRegistry()) {
        names.insert(info.name);
        ASSERT_TRUE(parseVariant(info.name).has_value());
        EXPECT_EQ(*parseVariant(info.name), info.variant);
        EXPECT_STREQ(toString(info.variant), info.name);
        EXPECT_NE(variantNames().find(info.name), std::string::npos);
        const bool isModified = info.variant == Variant::Modified;
        const bool isValue = info.variant == Variant::ValueLinear || info.variant == Variant::ValueCubic;
        EXPECT_EQ(info.hasModes, isModified) << info.name;
        EXPECT_EQ(info.usesHash, isModified || isValue) << info.name;
        EXPECT_EQ(info.periodic, isModified || isValue) << info.name;
        EXPECT_EQ(info.minDims, 1) << info.name;
        EXPECT_EQ(info.maxDims, info.variant == Variant::Perlin1985 ? 3 : 4) << info.name;
    }
    EXPECT_EQ(names, (std::set<std::string>{"value-linear", "value-cubic", "perlin1985", "improved", "modified"}));
    for (Hash h : kAllHashes) EXPECT_EQ(*parseHash(toString(h)), h);
    for (Mode m : kAllModes) EXPECT_EQ(*parseMode(toString(m)), m);
    for (Precision p : kBothPrecisions) EXPECT_EQ(*parsePrecision(toString(p)), p);
    EXPECT_FALSE(parseVariant("simplex").has_value());
    EXPECT_FALSE(parseVariant("Modified").has_value());
    EXPECT_FALSE(parseHash("md5").has_value());
    EXPECT_FALSE(parseMode("fast").has_value());
    EXPECT_FALSE(parsePrecision("half").has_value());
}

// validate() accepts exactly the spec's combinations: for every variant, hash, mode and
// dimension 0..5 it throws if and only if legal() says no; the Noise constructor agrees.
TEST(Validate, AcceptsExactlyTheSpecsCombinations)
{
    for (const VariantInfo& info : variantRegistry())
        for (Hash h : kAllHashes)
            for (Mode m : kAllModes)
                for (int n = 0; n <= 5; ++n) {
                    const NoiseSpec s = spec(info.variant, h, m);
                    if (legal(info.variant, h, m, n)) {
                        EXPECT_NO_THROW(validate(s, n)) << label(s, n);
                        EXPECT_NO_THROW(Noise(s, n)) << label(s, n);
                    } else {
                        EXPECT_THROW(validate(s, n), std::invalid_argument) << label(s, n);
                        EXPECT_THROW(Noise(s, n), std::invalid_argument) << label(s, n);
                    }
                }
}

TEST(Validate, RefusesBadParametersWithAMessage)
{
    auto refuses = [](NoiseSpec s, int n, const std::string& word) {
        try {
            validate(s, n);
            ADD_FAILURE() << "validate accepted " << label(s, n) << " (expected a message with '" << word << "')";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
        }
    };
    // mode for a variant without modes
    for (Variant v : {Variant::ValueLinear, Variant::ValueCubic, Variant::Perlin1985, Variant::Improved})
        for (Mode m : {Mode::Factored, Mode::Table}) refuses(spec(v, Hash::Bbs61, m), 3, toString(m));
    // factored in 1D and 2D, table in 1D, table with pcg
    refuses(spec(Variant::Modified, Hash::Bbs61, Mode::Factored), 1, "factored");
    refuses(spec(Variant::Modified, Hash::Bbs61, Mode::Factored), 2, "factored");
    refuses(spec(Variant::Modified, Hash::Bbs61, Mode::Table), 1, "table");
    refuses(spec(Variant::Modified, Hash::Pcg, Mode::Table), 3, "pcg");
    // table resolution
    for (int r : {0, -1, 257, -1000}) {
        NoiseSpec s = spec(Variant::Modified, Hash::Bbs61, Mode::Table);
        s.tableRes = r;
        refuses(s, 3, "resolution");
    }
    // periods: on a variant without periods, on an axis the points lack, too large, on x/y of the table
    for (Variant v : {Variant::Perlin1985, Variant::Improved})
        for (int a = 0; a < 3; ++a) {
            NoiseSpec s = spec(v);
            s.period[size_t(a)] = 16;
            refuses(s, 3, "period");
        }
    NoiseSpec s = spec(Variant::Modified);
    s.period = {0, 0, 0, 48};
    refuses(s, 3, "axis 4");
    EXPECT_NO_THROW(validate(s, 4));
    s.period = {uint64_t(1) << 54, 0, 0, 0};
    refuses(s, 3, "2^53");
    s = spec(Variant::Modified, Hash::Bbs61, Mode::Table);
    s.period = {5, 0, 0, 0};
    refuses(s, 3, "table");
    s.period = {0, 0, 7, 48};
    EXPECT_NO_THROW(validate(s, 4));
    // dimensions out of range, every variant
    for (const VariantInfo& info : variantRegistry()) {
        refuses(spec(info.variant), 0, "0D");
        refuses(spec(info.variant), 5, "5D");
    }
    refuses(spec(Variant::Perlin1985), 4, "4D");
}

// Spec "Common conventions": a non-finite input coordinate returns 0 and never NaN, for every
// variant, hash, mode, precision and dimension, whichever coordinate it is in.
TEST(Noise, NonFiniteInputsGiveZero)
{
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::quiet_NaN()};
    int checked = 0;
    forEachLegal([&](NoiseSpec s, int n) {
        for (bool periodic : {false, true}) {
            if (periodic) {
                if (!variantInfo(s.variant).periodic) continue;
                s.period = {0, 0, 5, 48};
                for (int a = n; a < 4; ++a) s.period[size_t(a)] = 0;
            }
            const Noise noise(s, n);
            for (double b : bad)
                for (int a = 0; a < n; ++a) {
                    double p[4] = {0.3, 1.7, -2.2, 5.5};
                    p[a] = b;
                    const double v = noise.eval(p);
                    ASSERT_EQ(v, 0.0) << label(s, n) << " coordinate " << a << " = " << b;
                    ASSERT_FALSE(std::signbit(v) && std::isnan(v));
                    double out = 1;
                    noise.evalPoints(p, 1, &out);
                    ASSERT_EQ(out, 0.0) << label(s, n);
                    ++checked;
                }
            // all coordinates bad at once
            double p[4];
            for (double& c : p) c = bad[0];
            ASSERT_EQ(noise.eval(p), 0.0) << label(s, n);
        }
    });
    EXPECT_GT(checked, 500);
}

namespace {

/// p = N + frac (exact in double) and the same point reduced by the period K: (N mod K) + frac.
struct Big {
    int64_t N;
    double frac;
    double value() const { return double(N) + frac; }
    double reduced(uint64_t K) const { return double(posMod(N, int64_t(K))) + frac; }
};

/// The period that governs axis @a a of @a s: the axis period if set, else the hash's ring
/// (HashInfo::ring) or Perlin's 256.
uint64_t governingPeriod(const NoiseSpec& s, int a)
{
    if (s.variant == Variant::Perlin1985 || s.variant == Variant::Improved) return 256;
    if (s.period[size_t(a)]) return s.period[size_t(a)];
    return hashInfo(s.hash).ring;
}

}  // namespace

// Spec "Common conventions": for large |p| the split into I and f is done in double before any
// float, and a periodic hash reduces I modulo its period as an integer.  So at |p| = 1e9 and 1e15
// the value equals, bit for bit, the value at the point reduced by the period (N + 0.25 with
// N up to 1e15 < 2^50 is exact, and so is its reduction).
TEST(Noise, LargeCoordinatesEqualTheReducedPoint)
{
    const Big bigs[] = {{1000000000, 0.25},        {-1000000000, 0.75},      {1000000000000000, 0.25},
                        {-1000000000000000, 0.5},  {999999999999999, 0.125}, {1000000007, 0.8125},
                        {4294967296 + 17, 0.375}, {-4294967296 * 3 - 5, 0.625}};
    int checked = 0;
    forEachLegal([&](NoiseSpec s, int n) {
        for (bool periodic : {false, true}) {
            if (periodic) {
                if (!variantInfo(s.variant).periodic) continue;
                s.period = {0, 0, 5, 48};
                if (s.mode != Mode::Table) s.period[0] = 7;
                for (int a = n; a < 4; ++a) s.period[size_t(a)] = 0;
            }
            const Noise noise(s, n);
            for (size_t i = 0; i < std::size(bigs); ++i) {
                double p[4], q[4];
                for (int a = 0; a < n; ++a) {
                    const Big& b = bigs[(i + size_t(a) * 3) % std::size(bigs)];
                    p[a] = b.value();
                    q[a] = b.reduced(governingPeriod(s, a));
                }
                ASSERT_EQ(noise.eval(p), noise.eval(q)) << label(s, n) << " p0 = " << p[0] << " q0 = " << q[0];
                ++checked;
            }
        }
    });
    EXPECT_GT(checked, 1000);
    // Beyond 2^53 every double is an integer: value noise at such a lattice point is the corner
    // value of the reduced integer (the int64 path up to 4.6e18, an exact fmod beyond).
    for (Hash h : kAllHashes)
        for (double big : {9007199254740992.0 * 3, 4.5e18, -4.5e18, 1e19, -1e19, 1.8e19}) {
            const Noise noise = makeNoise(Variant::ValueLinear, 1, h);
            const uint64_t K = hashInfo(h).ring;
            long double r = std::fmod(static_cast<long double>(big), static_cast<long double>(K));
            if (r < 0) r += K;
            const double q = double(r);
            EXPECT_EQ(noise.eval(&big), noise.eval(&q)) << toString(h) << " " << big;
        }
}

TEST(Noise, EvalPointsEqualsEval)
{
    std::mt19937_64 rng(41);
    std::uniform_real_distribution<double> u(-100, 100);
    forEachLegal([&](NoiseSpec s, int n) {
        const Noise noise(s, n);
        std::vector<double> pts(size_t(n) * 64), out(64);
        for (double& c : pts) c = u(rng);
        noise.evalPoints(pts.data(), 64, out.data());
        for (size_t i = 0; i < 64; ++i) ASSERT_EQ(out[i], noise.eval(pts.data() + i * size_t(n))) << label(s, n);
    });
}

// noise.h: "The float path ... computes in float; its value is returned widened to double
// (exactly)": every float-precision value is a float.
TEST(Noise, FloatPathReturnsFloats)
{
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    forEachLegal([&](NoiseSpec s, int n) {
        if (s.precision != Precision::Float) return;
        const Noise noise(s, n);
        for (int i = 0; i < 200; ++i) {
            const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
            const double v = noise.eval(p);
            ASSERT_EQ(double(float(v)), v) << label(s, n);
        }
    });
}

namespace {

/// modified_n restated from the layers: splitAxis per axis, then modifiedRawDirect (chainHash per
/// corner), scaled by 2/n, as the spec composes them.
template <class RealT, class HashT, int N>
double referenceModified(const double* p)
{
    for (int a = 0; a < N; ++a)
        if (!std::isfinite(p[a])) return 0.0;
    AxisSplit s[N];
    for (int a = 0; a < N; ++a) s[a] = splitAxis(p[a], 0, HashT::kRing);
    return double(RealT(RealT(2) / RealT(N)) * modifiedRawDirect<RealT, HashT, N>(s));
}

template <class RealT, class HashT, int N>
void expectEvalEqualsReference(const std::vector<double>& coords, std::mt19937_64& rng)
{
    NoiseSpec spec;
    spec.hash = HashT::kId;
    spec.precision = sizeof(RealT) == 4 ? Precision::Float : Precision::Double;
    const Noise n(spec, N);
    std::uniform_int_distribution<size_t> pick(0, coords.size() - 1);
    for (int i = 0; i < 3000; ++i) {
        double p[N];
        for (double& x : p) x = coords[pick(rng)];
        const double want = referenceModified<RealT, HashT, N>(p), got = n.eval(p);
        ASSERT_EQ(std::memcmp(&want, &got, sizeof want), 0) << HashT::kName << " " << N << "d " << p[0] << ": " << want
                                                            << " vs " << got;
    }
}

template <class HashT>
void expectEvalEqualsReferenceAllDims(const std::vector<double>& coords, std::mt19937_64& rng)
{
    expectEvalEqualsReference<float, HashT, 1>(coords, rng);
    expectEvalEqualsReference<float, HashT, 2>(coords, rng);
    expectEvalEqualsReference<float, HashT, 3>(coords, rng);
    expectEvalEqualsReference<float, HashT, 4>(coords, rng);
    expectEvalEqualsReference<double, HashT, 3>(coords, rng);
}

}  // namespace

TEST(Noise, ModifiedEvalEqualsTheLayersAtSplitEdges)
{
    // The point evaluator's int32 split below 2^30 and its exact split above must both give the
    // layers' own result: around 2^30 and 2^31, -tiny, +-0, lattice points, ring multiples, huge.
    std::vector<double> coords = {0.0, -0.0, -1e-20, 1e-20, 0.5, -0.5, 3.0, -3.0, 1e15 + 0.5, -1e18, 1e300,
                                  std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()};
    for (double b : {1073741824.0, 2147483648.0})
        for (double sg : {1.0, -1.0}) {
            double x = sg * b;
            for (int k = 0; k < 3; ++k) x = std::nextafter(x, 0.0);
            for (int k = 0; k < 7; ++k, x = std::nextafter(x, sg * 1e300)) {
                coords.push_back(x);
                coords.push_back(x - sg * 0.75);
            }
        }
    for (int64_t m : {int64_t(61) * 17602325, int64_t(289) * 3715369, int64_t(61) * -17602325, int64_t(289) * -3715369})
        for (int64_t d : {-1, 0, 1}) {
            coords.push_back(double(m + d));
            coords.push_back(double(m + d) + 0.375);
        }
    std::mt19937_64 rng(5150);
    std::uniform_real_distribution<double> u(-300.0, 300.0);
    for (int i = 0; i < 100; ++i) coords.push_back(u(rng));
    forEachHash([&](auto h) { expectEvalEqualsReferenceAllDims<decltype(h)>(coords, rng); });
}
