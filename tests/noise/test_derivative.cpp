/// @file test_derivative.cpp  Tests of derivative.h through Noise::evalGrad and Fractal::evalGrad: values bit for bit, gradients against central differences.
#include <voxnoise/noise/derivative.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace voxnoise::noise;

namespace {

struct Case {
    NoiseSpec spec;
    int dims;
};

std::string label(const NoiseSpec& s, int dims)
{
    std::ostringstream o;
    o << toString(s.variant) << "/" << toString(s.mode) << "/" << toString(s.hash) << "/" << toString(s.precision) << " "
      << dims << "D period " << s.period[0] << "," << s.period[1] << "," << s.period[2] << "," << s.period[3];
    return o.str();
}

/// Every spec with a gradient, in @a precision: modified direct 1D-4D, factored 3D-4D and rows 2D-4D on
/// every hash (also with axis periods), improved 1D-4D.
std::vector<Case> gradientCases(Precision precision)
{
    std::vector<Case> r;
    for (Hash h : hashList())
        for (int dims = 1; dims <= 4; ++dims)
            for (Mode m : {Mode::Direct, Mode::Factored, Mode::Rows}) {
                if (m != Mode::Direct && dims < modeMinDims(m)) continue;
                NoiseSpec s;
                s.variant = Variant::Modified;
                s.hash = h;
                s.mode = m;
                s.precision = precision;
                r.push_back({s, dims});
                s.period = {};
                for (int a = 0; a < dims; ++a) s.period[size_t(a)] = uint64_t(5 + 2 * a);
                r.push_back({s, dims});
            }
    for (int dims = 1; dims <= 4; ++dims) {
        NoiseSpec s;
        s.variant = Variant::Improved;
        s.precision = precision;
        r.push_back({s, dims});
    }
    return r;
}

constexpr double kHuge = 68719476736.0;  // 2^36

/// Random points in [-50, 50]^n (@a huge = 0), or "huge" ones: +-(huge + j) + k 2^-16 with
/// j < 2^20.  At huge = 2^36 the spacing of doubles is 2^-16, so that p +- h for h a multiple of
/// 2^-16 is exact and the lattice split (lattice.h) still gives the exact cell and fraction.
std::vector<double> testPoints(int dims, int count, double huge, uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-50, 50);
    std::uniform_int_distribution<int64_t> j(0, (int64_t(1) << 20) - 1), k(0, 65535);
    std::vector<double> pts(size_t(count) * size_t(dims));
    for (double& x : pts) {
        if (huge > 0) {
            const double mag = huge + double(j(rng)) + double(k(rng)) / 65536.0;
            x = (rng() & 1) ? mag : -mag;
        } else {
            x = u(rng);
        }
    }
    return pts;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// ---- The central-difference bound.
//
// For v smooth along axis a (C^2 across lattice faces, piecewise C^3), with |v'''| <= M3,
//     (v(p + h) - v(p - h)) / (2h) - v'(p) = h^2 v'''(xi) / 6,  so truncation <= h^2 M3 / 6,
// and each evaluation carries a rounding error of at most delta, which the difference divides
// by 2h: rounding <= delta / h.  Hence |CD - grad| <= h^2 M3 / 6 + delta / h.
//
// M3 for one noise: along axis a, raw = A + s(f)(B - A), where A and B blend the other axes'
// corners and are linear in f with slopes |A'|, |B'| <= 1.  So raw''' = s'''(B - A) + 3 s''(B - A)'
// with |s'''| = |60 (6t^2 - 6t + 1)| <= 60 and |s''| = |60 t (2t^2 - 3t + 1)| <= 10 / sqrt(3) < 5.78.
//  - modified n-D: |A|, |B| <= n (n terms |f - o| <= 1), times 2/n: M3 <= 2 (60 * 2n + 3 * 5.78 * 2) / n <= 310;
//  - improved 1D-3D: |grad3| <= 2, M3 <= 60 * 4 + 34.7 < 275;  4D: |grad4| <= 3, M3 <= 60 * 6 + 34.7 < 395.
// delta: at most 64 roundings of 2^-53 relative on magnitudes <= 4: delta <= 2^6 * 4 * 2^-53 < 3e-14.
// With h = 2^-13 (a multiple of 2^-16, exact at the huge points): h^2 M3 / 6 = 9.9e-7 (M3 = 400)
// and delta / h = 2.5e-10, so the bound is 1.0e-6 on gradients of size O(1) (|grad| <= 8.5).
constexpr double kM3Noise = 400;
constexpr double kDeltaNoise = 3e-14;
constexpr double kStep = 1.0 / 8192.0;

double cdBound(double h, double m3, double delta) { return h * h * m3 / 6 + delta / h; }

template <class F>
double centralDifference(const F& value, double* p, int a, double h)
{
    const double x = p[a];
    p[a] = x + h;
    const double vp = value(p);
    const double xp = p[a];
    p[a] = x - h;
    const double vm = value(p);
    const double xm = p[a];
    p[a] = x;
    return (vp - vm) / (xp - xm);  // the step actually taken
}

}  // namespace

TEST(Derivative, FadeDerivativeIsThePolynomialsSlope)
{
    // s(t) = 6t^5 - 15t^4 + 10t^3, so s'(t) = 30t^4 - 60t^3 + 30t^2 = 30 t^2 (t - 1)^2, restated
    // here in the expanded form; also zero at both ends (C^1 blends across lattice faces).
    for (int i = 0; i <= 64; ++i) {
        const double t = i / 64.0;
        const double expanded = 30 * t * t * t * t - 60 * t * t * t + 30 * t * t;
        EXPECT_NEAR(fadeQuinticDeriv(t), expanded, 1e-14) << t;
        const double h = 1e-5;
        EXPECT_NEAR(fadeQuinticDeriv(t), (fadeQuintic(t + h) - fadeQuintic(t - h)) / (2 * h), 1e-8) << t;
    }
    EXPECT_EQ(fadeQuinticDeriv(0.0), 0.0);
    EXPECT_EQ(fadeQuinticDeriv(1.0), 0.0);
    EXPECT_EQ(fadeQuinticDeriv(0.5), 30 * 0.25 * 0.25);
}

TEST(Derivative, HasGradientNamesTheSupportedSpecs)
{
    NoiseSpec s;
    for (int dims = 1; dims <= 4; ++dims) {
        s.variant = Variant::Modified;
        s.mode = Mode::Direct;
        EXPECT_TRUE(hasGradient(s, dims)) << dims;
        s.mode = Mode::Factored;
        EXPECT_EQ(hasGradient(s, dims), dims >= 3) << dims;
        s.mode = Mode::Table;
        EXPECT_FALSE(hasGradient(s, dims)) << dims;
        s.mode = Mode::Rows;
        EXPECT_EQ(hasGradient(s, dims), dims >= 2) << dims;
        s.mode = Mode::Direct;
        s.variant = Variant::Improved;
        EXPECT_TRUE(hasGradient(s, dims)) << dims;
        s.variant = Variant::ValueCubic;
        EXPECT_FALSE(hasGradient(s, dims)) << dims;
    }
    s.variant = Variant::Improved;
    EXPECT_FALSE(hasGradient(s, 5));
}

TEST(Derivative, UnsupportedSpecsThrowAnActionableMessage)
{
    NoiseSpec s;
    s.mode = Mode::Table;
    const Noise table(s, 3);
    const double p[3] = {0.3, 0.4, 0.5};
    double g[3];
    try {
        table.evalGrad(p, g);
        FAIL() << "table mode gave a gradient";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("--mode factored"), std::string::npos) << e.what();
    }
    s.mode = Mode::Direct;
    s.variant = Variant::Perlin1985;
    const Noise perlin(s, 3);
    EXPECT_THROW(perlin.evalGrad(p, g), std::invalid_argument);
    FractalSpec fs;
    s.variant = Variant::ValueLinear;
    const Fractal fr(s, fs, 3);
    try {
        fr.evalGrad(p, g);
        FAIL() << "value noise gave a gradient";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("'improved'"), std::string::npos) << e.what();
    }
}

// The value part is the value-only path's, bit for bit, on every variant, precision and dims,
// at ordinary, huge and edge points (lattice points, -tiny, beyond 2^53).
TEST(Derivative, ValueIsBitIdenticalToEval)
{
    for (Precision prec : {Precision::Float, Precision::Double})
        for (const Case& c : gradientCases(prec)) {
            const Noise noise(c.spec, c.dims);
            std::vector<double> pts = testPoints(c.dims, 300, 0, 11);
            const std::vector<double> huge = testPoints(c.dims, 100, kHuge, 12);
            pts.insert(pts.end(), huge.begin(), huge.end());
            for (double e : {0.0, -1e-300, -0.0, 3.0, -61.0, 1e17, -4294967296.5, 2e30})
                for (int a = 0; a < c.dims; ++a) pts.push_back(a == 0 ? e : 0.25 * a);
            const size_t n = pts.size() / size_t(c.dims);
            for (size_t i = 0; i < n; ++i) {
                const double* p = &pts[i * size_t(c.dims)];
                double g[4];
                const double v = noise.evalGrad(p, g);
                ASSERT_TRUE(sameBits(v, noise.eval(p))) << label(c.spec, c.dims) << " point " << i;
                for (int a = 0; a < c.dims; ++a) ASSERT_TRUE(std::isfinite(g[a])) << label(c.spec, c.dims);
            }
        }
}

TEST(Derivative, NonFinitePointGivesZeroValueAndGradient)
{
    for (const Case& c : gradientCases(Precision::Float)) {
        const Noise noise(c.spec, c.dims);
        double p[4] = {0.5, 0.5, 0.5, 0.5}, g[4] = {7, 7, 7, 7};
        p[c.dims - 1] = std::numeric_limits<double>::quiet_NaN();
        EXPECT_EQ(noise.evalGrad(p, g), 0.0);
        for (int a = 0; a < c.dims; ++a) EXPECT_EQ(g[a], 0.0) << label(c.spec, c.dims);
    }
}

// Double precision against central differences with the bound derived above, at random and at
// huge coordinates.
TEST(Derivative, DoubleGradientMatchesCentralDifferences)
{
    const double bound = cdBound(kStep, kM3Noise, kDeltaNoise);
    for (const Case& c : gradientCases(Precision::Double)) {
        const Noise noise(c.spec, c.dims);
        auto value = [&](const double* q) { return noise.eval(q); };
        for (bool huge : {false, true}) {
            std::vector<double> pts = testPoints(c.dims, 400, huge ? kHuge : 0, huge ? 22 : 21);
            double worst = 0, maxGrad = 0;
            for (size_t i = 0; i < pts.size() / size_t(c.dims); ++i) {
                double* p = &pts[i * size_t(c.dims)];
                double g[4];
                noise.evalGrad(p, g);
                for (int a = 0; a < c.dims; ++a) {
                    worst = std::max(worst, std::fabs(centralDifference(value, p, a, kStep) - g[a]));
                    maxGrad = std::max(maxGrad, std::fabs(g[a]));
                }
            }
            EXPECT_LE(worst, bound) << label(c.spec, c.dims) << (huge ? " huge" : "");
            // The test has teeth: gradients are O(1), a million times the bound.
            EXPECT_GT(maxGrad, 0.3) << label(c.spec, c.dims);
        }
    }
}

// Float precision: the same derivative formulas in float, against the double gradient at the
// same points.  Bound: the fraction rounds to float (|df| <= 2^-24, moving the gradient by at
// most |v''| 2^-24 <= 30 * 6e-8 = 1.8e-6), and at most 48 float roundings (2^-24 relative) on
// terms of magnitude <= 8.5 add 48 * 8.5 * 6e-8 = 2.4e-5: 3e-5 in all.
TEST(Derivative, FloatGradientMatchesDouble)
{
    const std::vector<Case> fc = gradientCases(Precision::Float), dc = gradientCases(Precision::Double);
    for (size_t k = 0; k < fc.size(); ++k) {
        const Noise nf(fc[k].spec, fc[k].dims), nd(dc[k].spec, dc[k].dims);
        const int n = fc[k].dims;
        for (bool huge : {false, true}) {
            const std::vector<double> pts = testPoints(n, 400, huge ? kHuge : 0, 31);
            double worst = 0;
            for (size_t i = 0; i < pts.size() / size_t(n); ++i) {
                double gf[4], gd[4];
                nf.evalGrad(&pts[i * size_t(n)], gf);
                nd.evalGrad(&pts[i * size_t(n)], gd);
                for (int a = 0; a < n; ++a) worst = std::max(worst, std::fabs(gf[a] - gd[a]));
            }
            EXPECT_LE(worst, 3e-5) << label(fc[k].spec, n) << (huge ? " huge" : "");
        }
    }
}

// A periodic axis keeps the gradient periodic bit for bit (the lattice split reduces the cell).
TEST(Derivative, PeriodicAxisGradientRepeats)
{
    NoiseSpec s;
    s.precision = Precision::Double;
    s.period = {5, 7, 9, 0};
    const Noise noise(s, 3);
    const std::vector<double> pts = testPoints(3, 200, 0, 41);
    for (size_t i = 0; i < pts.size() / 3; ++i) {
        double p[3] = {pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]}, g0[3], g1[3];
        const double x = std::floor(p[0]);
        p[0] = x + 0.5;  // exact after the shift by 5
        noise.evalGrad(p, g0);
        p[0] += 5;
        noise.evalGrad(p, g1);
        for (int a = 0; a < 3; ++a) EXPECT_TRUE(sameBits(g0[a], g1[a]));
    }
}

// The factored form is the direct form refactored (Olano 2005, section 4): the same function, so
// the same gradient up to rounding.
TEST(Derivative, FactoredGradientEqualsDirect)
{
    for (Hash h : hashList())
        for (int dims = 3; dims <= 4; ++dims) {
            NoiseSpec s;
            s.hash = h;
            s.precision = Precision::Double;
            const Noise direct(s, dims);
            s.mode = Mode::Factored;
            const Noise factored(s, dims);
            const std::vector<double> pts = testPoints(dims, 300, 0, 51);
            for (size_t i = 0; i < pts.size() / size_t(dims); ++i) {
                double gd[4], gf[4];
                direct.evalGrad(&pts[i * size_t(dims)], gd);
                factored.evalGrad(&pts[i * size_t(dims)], gf);
                for (int a = 0; a < dims; ++a) ASSERT_NEAR(gd[a], gf[a], 1e-12) << toString(h) << " " << dims << "D";
            }
        }
}

// Rows is the direct form summed in another order: the same gradient up to rounding.
TEST(Derivative, RowsGradientEqualsDirect)
{
    for (Hash h : hashList())
        for (int dims = 2; dims <= 4; ++dims)
            for (Precision prec : {Precision::Double, Precision::Float}) {
                NoiseSpec s;
                s.hash = h;
                s.precision = prec;
                const Noise direct(s, dims);
                s.mode = Mode::Rows;
                const Noise rows(s, dims);
                const std::vector<double> pts = testPoints(dims, 300, 0, 52);
                const double tol = prec == Precision::Double ? 1e-12 : 2e-5;
                for (size_t i = 0; i < pts.size() / size_t(dims); ++i) {
                    double gd[4], gr[4];
                    direct.evalGrad(&pts[i * size_t(dims)], gd);
                    const double v = rows.evalGrad(&pts[i * size_t(dims)], gr);
                    ASSERT_EQ(v, rows.eval(&pts[i * size_t(dims)]));  // the value is eval's, bit for bit
                    for (int a = 0; a < dims; ++a)
                        ASSERT_NEAR(gd[a], gr[a], tol) << toString(h) << " " << dims << "D " << toString(prec);
                }
            }
}

// ---- Fractals.
//
// Truncation: octave i (frequency f_i = L^i, weight w_i) contributes w_i n(f_i p + o_i), whose
// third derivative is w_i f_i^3 n^(3), at most w_i f_i^3 M3 (fbm; turbulence away from the kink
// of |n| too).  Ridged: term_i = w_i rho S_i W_i with S = r^2, r = offset - |n| (|r| <= 3),
// W = clamp(g S_prev); with the noise's bounds |n'| <= 8.5, |n''| <= 30, |n^(3)| <= 400 per unit
// frequency, S' <= 51 f, S'' <= 325 f^2, S^(3) <= 4000 f^3 and W^(k) <= g S_prev^(k) (a lower
// frequency), so (S W)^(3) <= S^(3) W + 3 S'' W' + 3 S' W'' + S W^(3) <= f^3 (4000 + 136000 g),
// <= 3e5 f^3 for g <= 2.
// Rounding: besides the noise's own delta, the octave coordinate q_i = f_i p + o_i is rounded
// twice (2 * 2^-53 |q_i|), which moves n by up to 8.5 times that; a term moves by at most
// K |dn| with K = 1 (fbm, turbulence) or K = 120 (ridged: 2|r| <= 6 through its own octave, plus
// S g 2|r| <= 108 through the next octave's weight).  So delta = sum_i |w_i| K (8.5 * 2^-52
// (|p| f_i + 4) + 3e-14), and |CD - grad| <= h^2 M3 / 6 + delta / h as above.
// h = 2^-14, a multiple of 2^-16: exact steps at the huge points, here |p| ~ 2^20 (at 2^36 the
// octaves' coordinates round to 2^-13 and more, and no central difference resolves a slope).
namespace {

constexpr double kFractalStep = 1.0 / 16384.0;
constexpr double kFractalHuge = 1048576.0;  // 2^20

double fractalBound(const Fractal& fr, double maxAbsP)
{
    const bool ridged = fr.spec().kind == FractalKind::Ridged;
    double m3 = 0, delta = 0, freq = 1;
    for (int i = 0; i < fr.octavesRequested(); ++i) {
        const double w = std::fabs(fr.octaveWeight(i));
        m3 += w * freq * freq * freq * (ridged ? 3e5 : kM3Noise);
        delta += w * (ridged ? 120.0 : 1.0) * (8.5 * std::ldexp(maxAbsP * freq + 4, -52) + kDeltaNoise);
        freq *= fr.spec().lacunarity;
    }
    return cdBound(kFractalStep, m3, delta);
}

/// Whether the point lies within @a margin of a kink of some octave: |n| = 0 (turbulence, ridged)
/// or ridged's weight clamp at g S_prev = 1, where a central difference straddles the kink.
bool nearKink(const Fractal& fr, const double* p, double margin)
{
    const FractalSpec& fs = fr.spec();
    if (fs.kind == FractalKind::Fbm || fs.kind == FractalKind::None) return false;
    const NoiseSpec& ns = fr.noise().spec();
    double q[4], freq = 1, prev = 1;
    for (int i = 0; i < fr.octavesRequested(); ++i) {
        uint64_t period[4] = {0, 0, 0, 0};
        for (int a = 0; a < fr.dims(); ++a) {
            q[a] = octaveCoordinate(p[a], ns.period[size_t(a)], freq, i, a);
            period[a] = ns.period[size_t(a)] == 0 ? 0 : uint64_t(std::llround(double(ns.period[size_t(a)]) * freq));
        }
        const double v = fr.noise().eval(q, period);
        if (std::fabs(v) < margin) return true;
        if (fs.kind == FractalKind::Ridged) {
            if (i > 0 && std::fabs(prev * fs.ridgeGain - 1) < margin) return true;
            prev = (fs.ridgeOffset - std::fabs(v)) * (fs.ridgeOffset - std::fabs(v));
        }
        freq *= fs.lacunarity;
    }
    return false;
}

}  // namespace

TEST(Derivative, FractalValueIsBitIdenticalToEval)
{
    for (Precision prec : {Precision::Float, Precision::Double})
        for (const Case& c : gradientCases(prec))
            for (FractalKind k : {FractalKind::None, FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged}) {
                FractalSpec fs;
                fs.kind = k;
                fs.octaves = 4.5;
                fs.footprint = 0.05;  // band limit: the last octave's weight is reduced
                const Fractal fr(c.spec, fs, c.dims);
                std::vector<double> pts = testPoints(c.dims, 60, 0, 61);
                const std::vector<double> huge = testPoints(c.dims, 20, kHuge, 62);
                pts.insert(pts.end(), huge.begin(), huge.end());
                for (size_t i = 0; i < pts.size() / size_t(c.dims); ++i) {
                    double g[4];
                    const double* p = &pts[i * size_t(c.dims)];
                    ASSERT_TRUE(sameBits(fr.evalGrad(p, g), fr.eval(p))) << toString(k) << " of " << label(c.spec, c.dims);
                }
            }
}

TEST(Derivative, FractalGradientMatchesCentralDifferences)
{
    const double h = kFractalStep;
    for (const Case& c : gradientCases(Precision::Double)) {
        for (FractalKind k : {FractalKind::Fbm, FractalKind::Turbulence, FractalKind::Ridged}) {
            FractalSpec fs;
            fs.kind = k;
            fs.octaves = 4;
            const Fractal fr(c.spec, fs, c.dims);
            auto value = [&](const double* q) { return fr.eval(q); };
            for (bool huge : {false, true}) {
                const double bound = fractalBound(fr, huge ? 2 * kFractalHuge : 50);
                std::vector<double> pts = testPoints(c.dims, 150, huge ? kFractalHuge : 0, huge ? 72 : 71);
                double worst = 0;
                int tested = 0, total = 0;
                for (size_t i = 0; i < pts.size() / size_t(c.dims); ++i) {
                    double* p = &pts[i * size_t(c.dims)];
                    ++total;
                    // |dn| over +-h at frequency <= 8 is <= 8.5 * 8 h = 4e-3: a wider margin.
                    if (nearKink(fr, p, 1e-2)) continue;
                    ++tested;
                    double g[4];
                    fr.evalGrad(p, g);
                    for (int a = 0; a < c.dims; ++a)
                        worst = std::max(worst, std::fabs(centralDifference(value, p, a, h) - g[a]));
                }
                EXPECT_LE(worst, bound) << toString(k) << " of " << label(c.spec, c.dims) << (huge ? " huge" : "");
                // improved 1D is improved(x, 0, 0), which vanishes on every cell whose two edge
                // vectors have no x component: there most points lie at |n| < margin.
                if (!(c.spec.variant == Variant::Improved && c.dims == 1)) {
                    EXPECT_GE(tested, total * 2 / 3) << "too many points near a kink: " << toString(k) << " of "
                                                     << label(c.spec, c.dims);
                }
            }
        }
    }
}

// The chain rule restated independently: fbm's gradient is sum_i w_i L^i grad n(L^i p + o_i).
TEST(Derivative, FbmGradientIsTheWeightedOctaveSum)
{
    NoiseSpec s;
    s.precision = Precision::Double;
    FractalSpec fs;
    fs.octaves = 5;
    fs.lacunarity = 2.5;
    const Fractal fr(s, fs, 3);
    const Noise& n = fr.noise();
    const std::vector<double> pts = testPoints(3, 100, 0, 81);
    for (size_t i = 0; i < pts.size() / 3; ++i) {
        const double* p = &pts[3 * i];
        double expect[3] = {0, 0, 0}, freq = 1;
        for (int o = 0; o < 5; ++o) {
            double q[3], g[3];
            for (int a = 0; a < 3; ++a) q[a] = p[a] * freq + o * kOctaveOffset[a];
            n.evalGrad(q, g);
            for (int a = 0; a < 3; ++a) expect[a] += fr.octaveWeight(o) * freq * g[a];
            freq *= 2.5;
        }
        double got[3];
        fr.evalGrad(p, got);
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(got[a], expect[a], 1e-12);
    }
}

// At a zero of one octave's noise the turbulence takes the derivative of +n: check at n = 0
// exactly, a lattice point of modified noise (all fractions 0 give raw = 0).
TEST(Derivative, TurbulenceAtZeroTakesThePlusBranch)
{
    NoiseSpec s;
    s.precision = Precision::Double;
    FractalSpec fs;
    fs.kind = FractalKind::Turbulence;
    fs.octaves = 1;
    const Fractal fr(s, fs, 3);
    const double p[3] = {3.0, -2.0, 5.0};
    double gn[3], gt[3];
    ASSERT_EQ(fr.noise().eval(p), 0.0);
    fr.noise().evalGrad(p, gn);
    EXPECT_EQ(fr.evalGrad(p, gt), 0.0);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(gt[a], gn[a]);
}
