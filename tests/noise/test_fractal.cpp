/// @file test_fractal.cpp  Tests of fractal.h: the fBm sum, bounds, continuity in the octave count, band limit, periods, validation.
#include <voxnoise/noise/fractal.h>

#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

using namespace voxnoise::noise;
using namespace voxnoise::noise::testref;

namespace {

constexpr FractalKind kKinds[] = {FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged};

FractalSpec fractalSpec(FractalKind k, double octaves, double lacunarity = 2.0, double gain = 0.5, double footprint = 0)
{
    FractalSpec f;
    f.kind = k;
    f.octaves = octaves;
    f.lacunarity = lacunarity;
    f.gain = gain;
    f.footprint = footprint;
    return f;
}

NoiseSpec noiseSpec(Variant v, Hash h = Hash::Bbs61, Precision p = Precision::Double, std::array<uint64_t, 4> period = {})
{
    NoiseSpec s;
    s.variant = v;
    s.hash = h;
    s.precision = p;
    s.period = period;
    return s;
}

std::string label(const NoiseSpec& n, const FractalSpec& f, int dims)
{
    std::ostringstream o;
    o << toString(f.kind) << " of " << toString(n.variant) << "/" << toString(n.hash) << " " << dims << "D octaves "
      << f.octaves << " L " << f.lacunarity << " gain " << f.gain << " h " << f.footprint;
    return o.str();
}

}  // namespace

TEST(Fractal, NamesRoundTrip)
{
    for (FractalKind k : {FractalKind::None, FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged})
        EXPECT_EQ(*parseFractal(toString(k)), k);
    EXPECT_FALSE(parseFractal("billow").has_value());
}

// The spec's sum written out: fbm(p) = sum_{i<N} c_i a^i noise(L^i p + o_i) / sum c_i a^i, with
// N = ceil(octaves), c_i = 1 except c_{N-1} = frac(octaves) when fractional, and the documented
// offsets o_i = i * kOctaveOffset (fractal.h).  Turbulence sums |noise|.
TEST(Fractal, FbmAndTurbulenceAreTheSpecsSum)
{
    std::mt19937_64 rng(51);
    std::uniform_real_distribution<double> u(-100, 100);
    struct Case {
        double octaves, L, a;
    };
    const Case cases[] = {{1, 2, 0.5}, {3.5, 2, 0.5}, {6, 1.93, 0.6}, {4.25, 3, 0.35}, {2.999, 2.5, 1.2}};
    for (FractalKind kind : {FractalKind::Fbm, FractalKind::Turbulence})
        for (const Case& c : cases)
            for (int n : {2, 3, 4}) {
                const NoiseSpec ns = noiseSpec(Variant::Modified, Hash::Pcg);
                const FractalSpec fs = fractalSpec(kind, c.octaves, c.L, c.a);
                const Fractal fr(ns, fs, n);
                const Noise noise(ns, n);
                const int N = int(std::ceil(c.octaves));
                const double frac = c.octaves - std::floor(c.octaves);
                EXPECT_EQ(fr.octavesRequested(), N);
                EXPECT_EQ(fr.octavesEvaluated(), N);
                double norm = 0;
                std::vector<double> w;
                for (int i = 0; i < N; ++i) {
                    const double ci = (i == N - 1 && frac > 0) ? frac : 1.0;
                    w.push_back(ci * std::pow(c.a, i));
                    norm += w.back();
                }
                for (int i = 0; i < N; ++i) EXPECT_NEAR(fr.octaveWeight(i), w[size_t(i)] / norm, 1e-15);
                EXPECT_NEAR(fr.amplitudeBound(), 1.0, 1e-14);
                for (int k = 0; k < 300; ++k) {
                    const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                    double sum = 0;
                    for (int i = 0; i < N; ++i) {
                        double q[4];
                        for (int a = 0; a < n; ++a) q[a] = std::pow(c.L, i) * p[a] + i * kOctaveOffset[a];
                        const double v = noise.eval(q);
                        sum += w[size_t(i)] * (kind == FractalKind::Fbm ? v : std::fabs(v));
                    }
                    // pow(L, i) against the library's running product L * L * ...: a few ulps of the
                    // octave coordinate (|q| < 1e4 here), times |slope| <= 9.5.
                    ASSERT_NEAR(fr.eval(p), sum / norm, 1e-10) << label(ns, fs, n);
                }
            }
}

// |fbm| <= 1, turbulence and ridged in [0, 1] when normalised, over random samples of several
// noises and hashes (fbm of values in [-1, 1] with weights summing to 1; ridged: each signal
// (offset - |v|)^2 <= offset^2 and the normalisation divides by offset^2).
TEST(Fractal, NormalisedFractalsStayInRange)
{
    std::mt19937_64 rng(52);
    std::uniform_real_distribution<double> u(-1000, 1000);
    std::vector<NoiseSpec> noises;
    for (Hash h : hashList()) noises.push_back(noiseSpec(Variant::Modified, h));
    noises.push_back(noiseSpec(Variant::Modified, Hash::Pcg, Precision::Float));
    noises.push_back(noiseSpec(Variant::ValueCubic, Hash::Pcg));
    noises.push_back(noiseSpec(Variant::Perlin1985));
    for (const NoiseSpec& ns : noises)
        for (FractalKind kind : kKinds)
            for (int n : {2, 3}) {
                for (double gain : {0.5, 0.9, 1.5}) {
                    FractalSpec fs = fractalSpec(kind, 5.5, 2.0, gain);
                    if (kind == FractalKind::Ridged) {
                        fs.ridgeOffset = gain < 1 ? 1.0 : 1.3;
                        fs.ridgeGain = gain < 1 ? 2.0 : 0.7;
                    }
                    const Fractal fr(ns, fs, n);
                    double lo = 1e9, hi = -1e9;
                    for (int k = 0; k < 20000; ++k) {
                        const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                        const double v = fr.eval(p);
                        lo = std::min(lo, v);
                        hi = std::max(hi, v);
                    }
                    const double floor = kind == FractalKind::Fbm ? -1.0 : 0.0;
                    EXPECT_GE(lo, floor) << label(ns, fs, n);
                    EXPECT_LE(hi, 1.0) << label(ns, fs, n);
                    EXPECT_GT(hi - lo, 0.2) << label(ns, fs, n);  // not a constant
                }
            }
}

// The sum is continuous in the octave count: moving `octaves` by d changes only the last weight
// c_{N-1} by d, and d fbm / d c_{N-1} = a^{N-1} (v_{N-1} - fbm) / norm, at most 2 a^{N-1} / norm
// in size (the same for turbulence and ridged, whose terms are in [0, 1] after normalisation).
// The value at 3.5 lies between those at 3 and 4: (A + c B') / (norm + c b) is monotone in c.
TEST(Fractal, ContinuousInTheOctaveCount)
{
    std::mt19937_64 rng(53);
    std::uniform_real_distribution<double> u(-100, 100);
    const double a = 0.5;
    const double norm3 = 1 + a + a * a;
    const double bound = 2 * a * a / norm3 * 1e-3 + 1e-15;        // 2.999 <-> 3
    const double bound4 = 2 * a * a * a / norm3 * 1e-3 + 1e-15;   // 3 <-> 3.001
    for (FractalKind kind : kKinds)
        for (Hash h : kAllHashes) {
            const NoiseSpec ns = noiseSpec(Variant::Modified, h);
            const Fractal f2999(ns, fractalSpec(kind, 2.999), 3), f3(ns, fractalSpec(kind, 3.0), 3),
                f3001(ns, fractalSpec(kind, 3.001), 3), f35(ns, fractalSpec(kind, 3.5), 3), f4(ns, fractalSpec(kind, 4.0), 3);
            double worstA = 0, worstB = 0, moved = 0;
            for (int k = 0; k < 2000; ++k) {
                const double p[3] = {u(rng), u(rng), u(rng)};
                const double v3 = f3.eval(p), v4 = f4.eval(p), v35 = f35.eval(p);
                worstA = std::max(worstA, std::fabs(f2999.eval(p) - v3));
                worstB = std::max(worstB, std::fabs(f3001.eval(p) - v3));
                moved = std::max(moved, std::fabs(v4 - v3));
                ASSERT_GE(v35, std::min(v3, v4) - 1e-15) << toString(kind) << " " << toString(h);
                ASSERT_LE(v35, std::max(v3, v4) + 1e-15) << toString(kind) << " " << toString(h);
            }
            EXPECT_LE(worstA, bound) << toString(kind) << " " << toString(h);
            EXPECT_LE(worstB, bound4) << toString(kind) << " " << toString(h);
            EXPECT_GT(worstA, 0.0) << "2.999 and 3 octaves should differ a little";
            EXPECT_GT(moved, 100 * bound) << "the fourth octave should matter";
        }
}

// Spec "Band limit": an octave with L^i h > 1/2 is left out (weight exactly 0); an octave with
// L^i h <= 1/4 keeps its unbanded weight exactly; the octave in (1/4, 1/2) is faded (strictly
// between).  octavesEvaluated() counts the octaves left in.
TEST(Fractal, BandLimitDropsExactlyTheOctavesAboveNyquist)
{
    std::mt19937_64 rng(54);
    std::uniform_real_distribution<double> logH(std::log(1e-4), std::log(0.6));
    int crossing = 0, dropped = 0;
    for (double L : {2.0, 1.87, 2.5, 3.0})
        for (double octaves : {8.0, 6.5, 3.0})
            for (int k = 0; k < 40; ++k) {
                const double h = std::exp(logH(rng));
                const NoiseSpec ns = noiseSpec(Variant::Modified, Hash::Pcg);
                const Fractal banded(ns, fractalSpec(FractalKind::Fbm, octaves, L, 0.5, h), 3);
                const Fractal plain(ns, fractalSpec(FractalKind::Fbm, octaves, L, 0.5, 0.0), 3);
                ASSERT_EQ(banded.octavesRequested(), int(std::ceil(octaves)));
                int kept = 0;
                bool nearEdge = false;
                for (int i = 0; i < banded.octavesRequested(); ++i) {
                    const double x = std::pow(L, i) * h;
                    if (std::fabs(x - 0.25) < 1e-12 || std::fabs(x - 0.5) < 1e-12) nearEdge = true;
                }
                if (nearEdge) continue;  // pow and a running product may round differently there
                for (int i = 0; i < banded.octavesRequested(); ++i) {
                    const double x = std::pow(L, i) * h, w = banded.octaveWeight(i), w0 = plain.octaveWeight(i);
                    if (x > 0.5) {
                        EXPECT_EQ(w, 0.0) << "L " << L << " h " << h << " octave " << i;
                        ++dropped;
                    } else if (x <= 0.25) {
                        EXPECT_EQ(w, w0) << "L " << L << " h " << h << " octave " << i;
                        ++kept;
                    } else {
                        EXPECT_GT(w, 0.0) << "L " << L << " h " << h << " octave " << i;
                        EXPECT_LT(w, w0) << "L " << L << " h " << h << " octave " << i;
                        ++kept;
                        ++crossing;
                    }
                }
                EXPECT_EQ(banded.octavesEvaluated(), kept) << "L " << L << " h " << h;
                // The value is the sum of the octaves kept, with the weights reported.
                const Noise noise(ns, 3);
                const double p[3] = {1.25, -3.5, 7.75};
                double sum = 0;
                for (int i = 0; i < banded.octavesRequested(); ++i) {
                    if (banded.octaveWeight(i) == 0) continue;
                    double q[3];
                    for (int a = 0; a < 3; ++a) q[a] = std::pow(L, i) * p[a] + i * kOctaveOffset[a];
                    sum += banded.octaveWeight(i) * noise.eval(q);
                }
                EXPECT_NEAR(banded.eval(p), sum, 1e-11) << "L " << L << " h " << h;
            }
    EXPECT_GT(crossing, 50);
    EXPECT_GT(dropped, 100);
    // The fade itself: 1 up to 1/4, 0 from 1/2, continuous and non-increasing in between.
    EXPECT_EQ(bandWeight(0.0), 1.0);
    EXPECT_EQ(bandWeight(0.25), 1.0);
    EXPECT_EQ(bandWeight(0.5), 0.0);
    EXPECT_EQ(bandWeight(3.0), 0.0);
    EXPECT_NEAR(bandWeight(0.25 + 1e-9), 1.0, 1e-8);
    EXPECT_NEAR(bandWeight(0.5 - 1e-9), 0.0, 1e-8);
    for (double x = 0.25; x < 0.5; x += 1.0 / 1024) EXPECT_LE(bandWeight(x + 1.0 / 1024), bandWeight(x));
}

// A period K on an axis stays exact through the fractal: octave i repeats every K L^i in its own
// coordinates, which is K in the point's coordinates (integer L, as validate() enforces).
TEST(Fractal, PeriodicAxisStaysExactlyPeriodic)
{
    std::mt19937_64 rng(55);
    auto dyadic = [&] { return double(int64_t(rng() % 204800) - 102400) / 1024.0; };
    struct Case {
        Variant v;
        Hash h;
        int dims, axis;
        uint64_t K;
        double octaves, L;
    };
    const Case cases[] = {{Variant::Modified, Hash::Pcg, 4, 3, 48, 5, 2},   {Variant::Modified, Hash::Bbs61, 4, 3, 48, 4.5, 3},
                          {Variant::Modified, Hash::Pcg, 3, 0, 5, 6, 2},    {Variant::ValueCubic, Hash::Perm289, 4, 3, 48, 5, 2},
                          {Variant::Modified, Hash::Perm289, 2, 1, 7, 3, 4}};
    for (const Case& c : cases)
        for (FractalKind kind : kKinds)
            for (Precision prec : kBothPrecisions) {
                std::array<uint64_t, 4> period{};
                period[size_t(c.axis)] = c.K;
                const NoiseSpec ns = noiseSpec(c.v, c.h, prec, period);
                const FractalSpec fs = fractalSpec(kind, c.octaves, c.L);
                const Fractal fr(ns, fs, c.dims);
                for (int k = 0; k < 300; ++k) {
                    double p[4], q[4], r[4];
                    for (int a = 0; a < 4; ++a) p[a] = q[a] = r[a] = dyadic();
                    q[c.axis] += double(c.K);
                    r[c.axis] -= 10.0 * double(c.K);
                    const double v = fr.eval(p);
                    ASSERT_EQ(v, fr.eval(q)) << label(ns, fs, c.dims) << " " << toString(prec) << " at " << p[c.axis];
                    ASSERT_EQ(v, fr.eval(r)) << label(ns, fs, c.dims) << " " << toString(prec) << " at " << p[c.axis];
                }
            }
}

TEST(Fractal, NonFiniteInputsGiveZero)
{
    const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                          -std::numeric_limits<double>::infinity()};
    for (FractalKind kind : {FractalKind::None, FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged})
        for (Variant v : {Variant::Modified, Variant::ValueLinear, Variant::Improved, Variant::Perlin1985})
            for (Precision prec : kBothPrecisions)
                for (int n = 1; n <= 3; ++n) {
                    const Fractal fr(noiseSpec(v, Hash::Bbs61, prec), fractalSpec(kind, 4.5), n);
                    for (double b : bad)
                        for (int a = 0; a < n; ++a) {
                            double p[3] = {0.3, 1.7, -2.2};
                            p[a] = b;
                            ASSERT_EQ(fr.eval(p), 0.0) << toString(kind) << " " << toString(v) << " " << n << "D";
                            double out = 1;
                            fr.evalPoints(p, 1, &out);
                            ASSERT_EQ(out, 0.0);
                        }
                }
}

TEST(Fractal, ValidateRefusesBadParameters)
{
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    const NoiseSpec plain = noiseSpec(Variant::Modified);
    auto refuses = [&](FractalSpec f, const NoiseSpec& ns, const char* what) {
        EXPECT_THROW(validate(f, ns), std::invalid_argument) << what;
        EXPECT_THROW(Fractal(ns, f, 3), std::invalid_argument) << what;
    };
    for (double bad : {nan, inf, -inf, -1.0}) {
        FractalSpec f = fractalSpec(FractalKind::Fbm, 4);
        f.octaves = bad;
        refuses(f, plain, "octaves");
        f = fractalSpec(FractalKind::Fbm, 4);
        f.lacunarity = bad;
        refuses(f, plain, "lacunarity");
        f = fractalSpec(FractalKind::Fbm, 4);
        f.gain = bad;
        refuses(f, plain, "gain");
        f = fractalSpec(FractalKind::Fbm, 4);
        f.footprint = bad;
        refuses(f, plain, "footprint");
        f = fractalSpec(FractalKind::Ridged, 4);
        f.ridgeOffset = bad;
        refuses(f, plain, "ridge offset");
        f = fractalSpec(FractalKind::Ridged, 4);
        f.ridgeGain = bad;
        refuses(f, plain, "ridge gain");
    }
    FractalSpec f = fractalSpec(FractalKind::Fbm, 0);
    refuses(f, plain, "zero octaves");
    f = fractalSpec(FractalKind::Fbm, 4, 0.5);
    refuses(f, plain, "lacunarity below 1");
    f = fractalSpec(FractalKind::Fbm, 4, 2, 0);
    refuses(f, plain, "gain 0");
    // A period needs an integer lacunarity; without a period any lacunarity >= 1 is fine.
    const NoiseSpec looped = noiseSpec(Variant::Modified, Hash::Pcg, Precision::Double, {0, 0, 48, 0});
    for (double L : {1.5, 2.0000001, 2.5, 3.14159})
        for (FractalKind kind : kKinds) {
            refuses(fractalSpec(kind, 4, L), looped, "non-integer lacunarity with a period");
            EXPECT_NO_THROW(validate(fractalSpec(kind, 4, L), plain));
        }
    EXPECT_NO_THROW(validate(fractalSpec(FractalKind::Fbm, 4, 3.0), looped));
    EXPECT_NO_THROW(Fractal(looped, fractalSpec(FractalKind::Fbm, 4, 3.0), 3));
}
