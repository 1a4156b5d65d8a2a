/// @file test_gpu_noise.cpp  Tests of gpu_noise.h: the GLSL twins against the CPU kernels they mirror.
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/gpu_noise.h>

#include <voxnoise/noise/fractal.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

using namespace voxnoise;
using namespace voxnoise::gpu;

namespace {

std::vector<double> randomPoints(size_t n, int dims, double range, uint64_t seed)
{
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-range, range);
    std::vector<double> p(n * size_t(dims));
    for (double& x : p) x = u(rng);
    return p;
}

double maxDiff(const std::vector<double>& a, const std::vector<double>& b)
{
    double m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
    return m;
}

std::vector<double> cpu(const noise::NoiseSpec& s, const noise::FractalSpec& f, int dims, const std::vector<double>& pts)
{
    const noise::Fractal fr(s, f, dims);
    std::vector<double> out(pts.size() / size_t(dims));
    for (size_t i = 0; i < out.size(); ++i) out[i] = fr.eval(&pts[i * size_t(dims)]);
    return out;
}

}  // namespace

// The analytic twin performs the CPU float kernel's operations in the same order (split in double,
// kernel in float, `precise`), so on llvmpipe it must give the same bits, for every hash and dimension.
TEST(GpuNoise, AnalyticMatchesCpuFloatEveryHashAndDimension)
{
    GlContext ctx;
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    for (noise::Hash h : noise::hashList())
        for (int dims = 1; dims <= 4; ++dims) {
            noise::NoiseSpec s;
            s.hash = h;
            const auto pts = randomPoints(4000, dims, 50.0, 11 + uint64_t(dims));
            GpuNoise g(ctx, s, none, dims);
            const auto gv = g.evalPoints(pts.data(), pts.size() / size_t(dims));
            EXPECT_LE(maxDiff(gv, cpu(s, none, dims, pts)), toleranceAnalytic(dims))
                << noise::toString(h) << " " << dims << "D";
        }
}

// Mode rows' twin (vn_modifiedRawRows) does modifiedRawRows' operations in its order: the CPU rows
// bits on llvmpipe, and other values than the direct twin (the mode reaches the shader).
TEST(GpuNoise, RowsMatchesCpuFloatEveryHashAndDimension)
{
    GlContext ctx;
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    for (noise::Hash h : noise::hashList())
        for (int dims = 2; dims <= 4; ++dims) {
            noise::NoiseSpec s;
            s.hash = h;
            s.mode = noise::Mode::Rows;
            const auto pts = randomPoints(4000, dims, 50.0, 21 + uint64_t(dims));
            GpuNoise g(ctx, s, none, dims);
            const auto gv = g.evalPoints(pts.data(), pts.size() / size_t(dims));
            const auto want = cpu(s, none, dims, pts);
            EXPECT_LE(maxDiff(gv, want), toleranceAnalytic(dims)) << noise::toString(h) << " " << dims << "D";
            size_t same = 0;
            for (size_t i = 0; i < gv.size(); ++i) same += gv[i] == want[i] ? 1 : 0;
            RecordProperty(std::string("rows_gpu_equal_") + noise::toString(h) + "_" + std::to_string(dims) + "d",
                           std::to_string(same) + " of " + std::to_string(gv.size()));
            noise::NoiseSpec d = s;
            d.mode = noise::Mode::Direct;
            GpuNoise gd(ctx, d, none, dims);
            const auto dv = gd.evalPoints(pts.data(), pts.size() / size_t(dims));
            size_t differ = 0;
            for (size_t i = 0; i < gv.size(); ++i) differ += gv[i] != dv[i] ? 1 : 0;
            EXPECT_GT(differ, 0u) << noise::toString(h) << " " << dims << "D";
        }
    noise::NoiseSpec s;
    s.mode = noise::Mode::Rows;
    GpuNoise g(ctx, s, none, 3);
    const double p[3] = {0.3, 1.7, -2.2};
    EXPECT_THROW(g.evalPointsGrad(p, 1), std::invalid_argument);
}

TEST(GpuNoise, SpecSpotValues)
{
    // docs/NOISE-SPEC.md, "Golden values of modified_n in double precision", at float accuracy.
    GlContext ctx;
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    const double p[4] = {0.3, 1.7, -2.2, 5.5};
    const double expect[3][4] = {{-0.730464, -0.10918793087999998, -0.1231272597196118, 0.3527657683727874},
                                 {-0.2738399999999999, -0.03723312095999991, -0.21164623011409947, -0.11040312820085771},
                                 {0.730464, -0.53938512096, 0.18683778150133792, -0.24629028311485443}};
    for (int h = 0; h < 3; ++h)
        for (int dims = 1; dims <= 4; ++dims) {
            noise::NoiseSpec s;
            s.hash = noise::Hash(h);
            GpuNoise g(ctx, s, none, dims);
            EXPECT_NEAR(g.evalPoints(p, 1)[0], expect[h][dims - 1], 2e-6) << h << " " << dims << "D";
        }
}

TEST(GpuNoise, FbmMatchesCpuFloat)
{
    GlContext ctx;
    for (auto kind : {noise::FractalKind::Fbm, noise::FractalKind::Turbulence, noise::FractalKind::Ridged}) {
        noise::NoiseSpec s;
        s.hash = noise::Hash::Perm289;
        noise::FractalSpec f;
        f.kind = kind;
        f.octaves = 5.5;  // fractional last octave
        f.footprint = 0.05;  // band limit drops and fades octaves
        const auto pts = randomPoints(3000, 3, 20.0, 5);
        GpuNoise g(ctx, s, f, 3);
        EXPECT_LE(maxDiff(g.evalPoints(pts.data(), 3000), cpu(s, f, 3, pts)), toleranceAnalytic(3)) << noise::toString(kind);
    }
}

TEST(GpuNoise, PeriodicAxisAndLargeCoordinatesSplitExactly)
{
    GlContext ctx;
    noise::NoiseSpec s;
    s.hash = noise::Hash::Pcg;
    s.period = {0, 0, 0, 48};
    noise::FractalSpec f;
    f.octaves = 3;
    // Coordinates around 1e9 and 3e15: a float lattice coordinate would be wrong by whole cells.
    for (double range : {1e9, 3e15}) {
        const auto pts = randomPoints(2000, 4, range, 9);
        GpuNoise g(ctx, s, f, 4);
        EXPECT_LE(maxDiff(g.evalPoints(pts.data(), 2000), cpu(s, f, 4, pts)), toleranceAnalytic(4)) << range;
    }
    // Exact periodicity in w: p and p + (0,0,0,48).
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    GpuNoise g(ctx, s, none, 4);
    auto pts = randomPoints(500, 4, 30.0, 3);
    std::vector<double> shifted = pts;
    for (size_t i = 0; i < 500; ++i) shifted[i * 4 + 3] += 48.0;
    const auto a = g.evalPoints(pts.data(), 500), b = g.evalPoints(shifted.data(), 500);
    for (size_t i = 0; i < 500; ++i) EXPECT_EQ(a[i], b[i]) << i;
}

TEST(GpuNoise, NonFiniteGivesZero)
{
    GlContext ctx;
    noise::NoiseSpec s;
    noise::FractalSpec f;
    GpuNoise g(ctx, s, f, 3);
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    const double pts[9] = {inf, 0.5, 0.5, 0.5, nan, 0.5, 0.1, 0.2, -inf};
    for (double v : g.evalPoints(pts, 3)) EXPECT_EQ(v, 0.0);
}

TEST(GpuNoise, TableWithinFilterToleranceOfCpuEmulation)
{
    GlContext ctx;
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    for (noise::Hash h : noise::hashList(true))
        for (int dims = 2; dims <= 4; ++dims) {
            noise::NoiseSpec s;
            s.hash = h;
            s.mode = noise::Mode::Table;
            s.tableRes = 8;
            const auto pts = randomPoints(5000, dims, 200.0, 21 + uint64_t(dims));
            GpuNoise g(ctx, s, none, dims);
            const auto gv = g.evalPoints(pts.data(), 5000);
            const double d = maxDiff(gv, cpu(s, none, dims, pts));
            EXPECT_LE(d, toleranceFilter(s, dims)) << noise::toString(h) << " " << dims << "D";
            noise::NoiseSpec exact = s;
            exact.mode = noise::Mode::Direct;
            exact.precision = noise::Precision::Double;
            EXPECT_LE(maxDiff(gv, cpu(exact, none, dims, pts)), toleranceTable(s, dims));
        }
}

TEST(GpuNoise, RefusesSpecsWithoutTwin)
{
    GlContext ctx;
    noise::NoiseSpec s;
    noise::FractalSpec f;
    s.variant = noise::Variant::Improved;
    EXPECT_THROW(GpuNoise(ctx, s, f, 3), std::invalid_argument);
    s.variant = noise::Variant::Modified;
    s.mode = noise::Mode::Factored;
    EXPECT_THROW(GpuNoise(ctx, s, f, 3), std::invalid_argument);
    s.mode = noise::Mode::Table;
    s.hash = noise::Hash::Pcg;
    EXPECT_THROW(GpuNoise(ctx, s, f, 3), std::invalid_argument);
}

// ---- Value and gradient in one call (GpuNoise::evalPointsGrad, vn_fractalGrad) ----
//
// The GPU gradient is checked against central differences of the CPU double value,
// (f(p + h e_a) - f(p - h e_a)) / 2h, with a tolerance made of three parts that follow from the
// kernel and from h.  All bounds are per unit of (octave weight x octave frequency L^i) and use the
// fade s(t) = 6t^5 - 15t^4 + 10t^3, max|s'| = 15/8, max|s''| = 10/sqrt(3), max|s'''| = 60, and the
// corner dots dot_c = sum_a +-(f_a - c_a): |dot_c| <= n, slope +-1 along each axis.  Along axis a,
// raw_n is a convex combination (the other axes' fade weights) of A + s(t) D, D = B - A the
// difference of two corner dots: |D| <= 2n, |D'| <= 2, D'' = 0.  modified_n = (2/n) raw_n.
namespace {

constexpr double kS1 = 15.0 / 8.0, kS3 = 60.0;
const double kS2 = 10.0 / std::sqrt(3.0);
constexpr double kF = 1.0 / 16777216.0;  // 2^-24, float's unit roundoff x 2
constexpr double kD = 1.0 / 9007199254740992.0;  // 2^-53

// |d modified_n / dp_a| <= (2/n) (1 + 2n s'max): d/dt (A + s D) = A' + s D' + s' D.
double gradBound(int n) { return 2.0 / n * (1.0 + 2.0 * n * kS1); }

// |d^3 modified_n / dp_a^3| <= (2/n) (2n s'''max + 3 * 2 s''max): d^3/dt^3 (A + s D) = s''' D + 3 s'' D'.
// The central difference errs by at most h^2 / 6 max|f'''| (f is C^2 with f'' Lipschitz, also across cells).
double thirdBound(int n) { return 2.0 / n * (2.0 * n * kS3 + 6.0 * kS2); }

// The float gradient's error, in units of 2^-24 (a first-order rounding estimate, not a proof):
// (a) the fraction f_a is rounded to float (|df| <= 2^-25 per axis) and moves the gradient by the
//     Hessian's row sum: d^2/dt^2 = s'' D + 2 s' D' on the diagonal, s'_a s'_b (4n) + 2 * 2 s' off it;
// (b) n lerp levels of about 8 roundings each on terms of size <= 1 + 2n s'max.
double floatGradUlps(int n)
{
    const double diag = 2.0 * n * kS2 + 4.0 * kS1, off = 4.0 * n * kS1 * kS1 + 4.0 * kS1;
    const double hessianRow = diag + (n - 1) * off;
    return 2.0 / n * (0.5 * hessianRow + 8.0 * n * (1.0 + 2.0 * n * kS1));
}

struct OctaveInfo {
    double freq, weight;
    int index;
    std::array<uint64_t, 4> period;
};

// The evaluated octaves of a Fractal, rebuilt as the constructor does (freq by repeated product).
std::vector<OctaveInfo> octavesOf(const noise::Fractal& fr)
{
    std::vector<OctaveInfo> out;
    double freq = 1;
    for (int i = 0; i < fr.octavesRequested(); ++i) {
        if (fr.octaveWeight(i) > 0) {
            OctaveInfo o{fr.spec().kind == noise::FractalKind::None ? 1.0 : freq, fr.octaveWeight(i), i, {}};
            for (int a = 0; a < 4; ++a) {
                const uint64_t k = fr.noise().spec().period[size_t(a)];
                o.period[size_t(a)] = k == 0 ? 0 : uint64_t(std::llround(double(k) * freq));
            }
            out.push_back(o);
        }
        freq *= fr.spec().lacunarity;
    }
    return out;
}

struct GradTolerance {
    double h;      // the central-difference step
    double total;  // float part + truncation + roundoff
    double floatPart, truncation, roundoff;
};

// The tolerance for a fractal (or a single octave, kind None) on the GPU against central
// differences of its CPU double twin, with h = 1e-5 / (highest evaluated frequency): then the
// truncation (h L)^2 / 6 * thirdBound is ~1e-9 of the gradient scale and the float part dominates.
GradTolerance gradTolerance(const noise::Fractal& fr)
{
    const int n = fr.dims();
    const auto oct = octavesOf(fr);
    double lmax = 0, sumWL = 0, sumWL3 = 0, sumW = 0;
    for (const auto& o : oct) {
        lmax = std::max(lmax, o.freq);
        sumWL += o.weight * o.freq;
        sumWL3 += o.weight * o.freq * o.freq * o.freq;
        sumW += o.weight;
    }
    GradTolerance t;
    t.h = 1e-5 / lmax;
    // Ridged: the octave's gradient is w norm (ds m + s dm), ds = -2 (offset - |v|) sign(v) g L:
    // a float error of g enters with 2 (offset + 1), once directly and once through the next
    // octave's weight m = clamp(gain s) with s <= (offset + 1)^2, plus the float value v (error
    // <= 2e-6, the value pair's tolerance) times 2 |g| L.
    double kind = 1.0, valueTerm = 0.0;
    const auto& fs = fr.spec();
    if (fs.kind == noise::FractalKind::Ridged) {
        const double norm = fs.normalize ? 1.0 / (fs.ridgeOffset * fs.ridgeOffset) : 1.0, b = fs.ridgeOffset + 1.0;
        kind = norm * 2.0 * b * (1.0 + fs.ridgeGain * b * b);
        valueTerm = norm * 2.0 * gradBound(n) * 2e-6 * (1.0 + fs.ridgeGain * b * b) * sumWL;
    }
    t.floatPart = kind * floatGradUlps(n) * kF * sumWL + valueTerm;
    t.truncation = kind * t.h * t.h / 6.0 * thirdBound(n) * sumWL3;
    // The CPU double value is good to ~ 8n ulps of values <= n per octave; the difference divides by 2h.
    t.roundoff = 8.0 * n * n * kD * sumW * kind / t.h;
    t.total = t.floatPart + t.truncation + t.roundoff;
    return t;
}

// Whether a kink of |v| (turbulence, ridged) or of ridged's clamp lies within the stencil p +- h e_a:
// |v_o| changes by at most gradBound h L_o there (x2 margin).
bool nearKink(const noise::Fractal& fr, const std::vector<OctaveInfo>& oct, const double* p, double h)
{
    const auto kind = fr.spec().kind;
    if (kind != noise::FractalKind::Turbulence && kind != noise::FractalKind::Ridged) return false;
    const int n = fr.dims();
    const double off = fr.spec().ridgeOffset, gain = fr.spec().ridgeGain;
    double prevSignal = -1, prevReach = 0;
    for (const auto& o : oct) {
        double q[4] = {0, 0, 0, 0};
        for (int a = 0; a < n; ++a)
            q[a] = noise::octaveCoordinate(p[a], fr.noise().spec().period[size_t(a)], o.freq, o.index, a);
        const double v = fr.noise().eval(q, o.period.data());
        const double reach = 2.0 * gradBound(n) * h * o.freq + 1e-5;
        if (std::fabs(v) <= reach) return true;
        if (kind == noise::FractalKind::Ridged) {
            if (std::fabs(off - std::fabs(v)) <= reach) return true;
            if (prevSignal >= 0 && std::fabs(gain * prevSignal - 1.0) <= gain * prevReach) return true;
            prevSignal = (off - std::fabs(v)) * (off - std::fabs(v));
            prevReach = 2.0 * (off + 1.0) * reach;
        }
    }
    return false;
}

struct GradCheck {
    double maxErr = 0;   // max |gpu - central difference| over points and axes
    double maxGrad = 0;  // max |central difference|
    size_t checked = 0, skipped = 0;
};

GradCheck checkGradAgainstCentralDifferences(const noise::Fractal& exact, const GradResult& gpu, const std::vector<double>& pts,
                                             double h)
{
    const int n = exact.dims();
    const auto oct = octavesOf(exact);
    GradCheck c;
    for (size_t i = 0; i < gpu.values.size(); ++i) {
        const double* p = &pts[i * size_t(n)];
        if (nearKink(exact, oct, p, h)) {
            ++c.skipped;
            continue;
        }
        ++c.checked;
        for (int a = 0; a < n; ++a) {
            double lo[4], hi[4];
            for (int b = 0; b < n; ++b) lo[b] = hi[b] = p[b];
            lo[a] -= h;
            hi[a] += h;
            const double cd = (exact.eval(hi) - exact.eval(lo)) / (2.0 * h);
            c.maxErr = std::max(c.maxErr, std::fabs(gpu.grad[i * size_t(n) + size_t(a)] - cd));
            c.maxGrad = std::max(c.maxGrad, std::fabs(cd));
        }
    }
    return c;
}

// Random points plus points within 1e-7 of lattice planes (the stencil straddles a cell boundary).
std::vector<double> gradPoints(size_t n, int dims, double range, uint64_t seed)
{
    auto pts = randomPoints(n, dims, range, seed);
    for (size_t i = 0; i < n / 4; ++i) {
        double& x = pts[i * size_t(dims) + i % size_t(dims)];
        x = std::round(x) + ((i & 1) ? 1e-7 : -1e-7);
    }
    return pts;
}

noise::NoiseSpec doubleOf(noise::NoiseSpec s)
{
    s.precision = noise::Precision::Double;
    return s;
}

}  // namespace

// Single octave, every hash, 1D-4D: the value part has the bits of the value-only path, and the
// gradient is within the tolerance of central differences of the CPU double noise.
TEST(GpuNoiseGrad, SingleOctaveEveryHashAndDimension)
{
    GlContext ctx;
    noise::FractalSpec none;
    none.kind = noise::FractalKind::None;
    for (noise::Hash hash : noise::hashList())
        for (int dims = 1; dims <= 4; ++dims) {
            noise::NoiseSpec s;
            s.hash = hash;
            const auto pts = gradPoints(2000, dims, 50.0, 31 + uint64_t(dims));
            GpuNoise g(ctx, s, none, dims);
            const GradResult r = g.evalPointsGrad(pts.data(), 2000);
            ASSERT_EQ(r.grad.size(), 2000u * size_t(dims));
            const auto values = g.evalPoints(pts.data(), 2000);
            for (size_t i = 0; i < values.size(); ++i) ASSERT_EQ(r.values[i], values[i]) << i;
            const noise::Fractal exact(doubleOf(s), none, dims);
            const GradTolerance tol = gradTolerance(exact);
            const GradCheck c = checkGradAgainstCentralDifferences(exact, r, pts, tol.h);
            EXPECT_EQ(c.checked, 2000u);
            EXPECT_GT(c.maxGrad, 1.0);  // the gradients are O(1): the comparison says something
            EXPECT_LE(c.maxErr, tol.total) << noise::toString(hash) << " " << dims << "D";
            std::printf("[grad] %s %dD: max |gpu - cd| = %.3g, tolerance %.3g (float %.3g, trunc %.3g, roundoff %.3g), "
                        "max |grad| %.3g\n",
                        noise::toString(hash), dims, c.maxErr, tol.total, tol.floatPart, tol.truncation, tol.roundoff,
                        c.maxGrad);
        }
}

// fbm (fractional octaves, band limit), turbulence and ridged, 3D and 4D with a periodic w: the
// chain rule through the octaves.  Turbulence and ridged skip the points whose stencil may hold a
// kink (|v| = 0, ridged's clamp), at most a few percent.
TEST(GpuNoiseGrad, FractalsChainRule)
{
    GlContext ctx;
    for (int dims : {3, 4})
        for (auto kind : {noise::FractalKind::Fbm, noise::FractalKind::Turbulence, noise::FractalKind::Ridged}) {
            noise::NoiseSpec s;
            s.hash = dims == 3 ? noise::Hash::Perm289 : noise::Hash::Bbs61;
            if (dims == 4) s.period = {0, 0, 0, 12};
            noise::FractalSpec f;
            f.kind = kind;
            f.octaves = 5.5;
            f.footprint = 0.05;  // octaves 16 and 32 dropped, 8 faded
            const auto pts = gradPoints(1500, dims, 20.0, 7 + uint64_t(dims));
            GpuNoise g(ctx, s, f, dims);
            const GradResult r = g.evalPointsGrad(pts.data(), 1500);
            const auto values = g.evalPoints(pts.data(), 1500);
            for (size_t i = 0; i < values.size(); ++i) ASSERT_EQ(r.values[i], values[i]) << i;
            const noise::Fractal exact(doubleOf(s), f, dims);
            const GradTolerance tol = gradTolerance(exact);
            const GradCheck c = checkGradAgainstCentralDifferences(exact, r, pts, tol.h);
            EXPECT_GE(c.checked, 1400u) << noise::toString(kind);
            EXPECT_GT(c.maxGrad, 1.0);
            EXPECT_LE(c.maxErr, tol.total) << noise::toString(kind) << " " << dims << "D";
            std::printf("[grad] %s %dD: max |gpu - cd| = %.3g, tolerance %.3g (float %.3g, trunc %.3g, roundoff %.3g), "
                        "%zu checked, %zu skipped\n",
                        noise::toString(kind), dims, c.maxErr, tol.total, tol.floatPart, tol.truncation, tol.roundoff,
                        c.checked, c.skipped);
        }
}

// The comparison has teeth: the planted wrong hash bit makes the GPU gradient that of another
// noise, far outside the tolerance.
TEST(GpuNoiseGrad, FlippedHashBitFails)
{
    GlContext ctx;
    noise::NoiseSpec s;
    noise::FractalSpec f;
    f.octaves = 3;
    GpuNoiseOptions bad;
    bad.testFlipHashBit = 0;
    GpuNoise g(ctx, s, f, 3, bad);
    const auto pts = gradPoints(500, 3, 10.0, 3);
    const noise::Fractal exact(doubleOf(s), f, 3);
    const GradTolerance tol = gradTolerance(exact);
    const GradCheck c = checkGradAgainstCentralDifferences(exact, g.evalPointsGrad(pts.data(), 500), pts, tol.h);
    EXPECT_GT(c.maxErr, 100.0 * tol.total);
}

TEST(GpuNoiseGrad, NonFiniteGivesZeroAndTableIsRefused)
{
    GlContext ctx;
    noise::NoiseSpec s;
    noise::FractalSpec f;
    GpuNoise g(ctx, s, f, 3);
    const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
    const double pts[9] = {inf, 0.5, 0.5, 0.5, nan, 0.5, 0.1, 0.2, -inf};
    const GradResult r = g.evalPointsGrad(pts, 3);
    for (double v : r.values) EXPECT_EQ(v, 0.0);
    for (double d : r.grad) EXPECT_EQ(d, 0.0);
    s.mode = noise::Mode::Table;
    s.tableRes = 8;
    GpuNoise t(ctx, s, f, 3);
    EXPECT_THROW(t.evalPointsGrad(pts, 3), std::invalid_argument);
}

// The CPU analytic gradient (noise::Fractal::evalGrad, float precision as the GPU kernel): the
// same function, computed by other code in float; the two agree within the float part of the
// tolerance above, and the values are the CPU float values (toleranceAnalytic, measured 0).
TEST(GpuNoiseGrad, MatchesTheCpuAnalyticGradient)
{
    GlContext ctx;
    struct Case {
        noise::FractalKind kind;
        int dims;
        noise::Hash hash;
    };
    std::vector<Case> cases;
    for (int dims = 1; dims <= 4; ++dims)
        for (noise::Hash h : noise::hashList())
            cases.push_back({noise::FractalKind::None, dims, h});
    for (int dims : {3, 4})
        for (auto kind : {noise::FractalKind::Fbm, noise::FractalKind::Turbulence, noise::FractalKind::Ridged})
            cases.push_back({kind, dims, noise::Hash::Perm289});
    for (const Case& c : cases) {
        noise::NoiseSpec s;
        s.hash = c.hash;
        noise::FractalSpec f;
        f.kind = c.kind;
        f.octaves = 5.5;
        f.footprint = 0.05;
        const auto pts = gradPoints(1000, c.dims, 30.0, 17 + uint64_t(c.dims));
        GpuNoise g(ctx, s, f, c.dims);
        const GradResult r = g.evalPointsGrad(pts.data(), 1000);
        const noise::Fractal cpu(s, f, c.dims);
        double maxValue = 0, maxGrad = 0;
        size_t sameBits = 0;
        for (size_t i = 0; i < 1000; ++i) {
            double grad[4] = {0, 0, 0, 0};
            const double v = cpu.evalGrad(&pts[i * size_t(c.dims)], grad);
            maxValue = std::max(maxValue, std::fabs(v - r.values[i]));
            for (int a = 0; a < c.dims; ++a) {
                const double gpu = r.grad[i * size_t(c.dims) + size_t(a)];
                maxGrad = std::max(maxGrad, std::fabs(gpu - grad[a]));
                sameBits += gpu == grad[a];
            }
        }
        const GradTolerance tol = gradTolerance(noise::Fractal(doubleOf(s), f, c.dims));
        EXPECT_LE(maxValue, toleranceAnalytic(c.dims));
        EXPECT_LE(maxGrad, tol.floatPart) << noise::toString(c.kind) << " " << noise::toString(c.hash) << " " << c.dims << "D";
        std::printf("[grad vs cpu] %s %s %dD: max |gpu - cpu analytic| = %.3g (float tolerance %.3g), %zu of %zu partials "
                    "the same bits, max value diff %.3g\n",
                    noise::toString(c.kind), noise::toString(c.hash), c.dims, maxGrad, tol.floatPart, sameBits,
                    size_t(1000 * c.dims), maxValue);
    }
}
