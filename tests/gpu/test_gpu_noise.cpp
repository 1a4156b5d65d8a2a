/// @file test_gpu_noise.cpp  Tests of gpu_noise.h: the GLSL twins against the CPU kernels they mirror.
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/gpu_noise.h>

#include <voxnoise/noise/fractal.h>

#include <gtest/gtest.h>

#include <cmath>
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
    for (noise::Hash h : {noise::Hash::Bbs61, noise::Hash::Perm289, noise::Hash::Pcg})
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
    for (noise::Hash h : {noise::Hash::Bbs61, noise::Hash::Perm289})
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
