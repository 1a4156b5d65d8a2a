/// @file test_batch.cpp  Tests of batch.h: every batch result equals the point evaluator bit for bit, on every SIMD level.
#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/debug.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

using namespace voxnoise::noise;

namespace {

/// The grid points exactly as batch.h documents them, through the point evaluator.
template <class EvalT>
std::vector<float> scalarGrid(const EvalT& ev, const GridSpec& g)
{
    std::vector<float> r;
    r.reserve(g.size());
    double p[4] = {0, 0, 0, g.origin[3]};
    for (int i = 0; i < g.count[0]; ++i)
        for (int j = 0; j < g.count[1]; ++j)
            for (int k = 0; k < g.count[2]; ++k) {
                p[0] = g.origin[0] + double(g.first[0] + i) * g.step[0];
                p[1] = g.origin[1] + double(g.first[1] + j) * g.step[1];
                p[2] = g.origin[2] + double(g.first[2] + k) * g.step[2];
                r.push_back(float(ev.eval(p)));
            }
    return r;
}

uint32_t bits(float v)
{
    uint32_t b;
    std::memcpy(&b, &v, 4);
    return b;
}

/// Bitwise equality with the first differing index in the message.
::testing::AssertionResult sameBits(const std::vector<float>& want, const std::vector<float>& got)
{
    if (want.size() != got.size()) return ::testing::AssertionFailure() << "sizes differ";
    size_t bad = 0, first = 0;
    for (size_t i = 0; i < want.size(); ++i)
        if (bits(want[i]) != bits(got[i])) {
            if (bad++ == 0) first = i;
        }
    if (bad == 0) return ::testing::AssertionSuccess();
    char buf[200];
    std::snprintf(buf, sizeof buf, "%zu of %zu values differ; first at %zu: scalar %.9g, batch %.9g", bad,
                  want.size(), first, double(want[first]), double(got[first]));
    return ::testing::AssertionFailure() << buf;
}

GridSpec grid(std::initializer_list<double> origin, std::initializer_list<double> step, int nx, int ny, int nz)
{
    GridSpec g;
    int a = 0;
    for (double o : origin) g.origin[a++] = o;
    a = 0;
    for (double s : step) g.step[a++] = s;
    g.count[0] = nx;
    g.count[1] = ny;
    g.count[2] = nz;
    return g;
}

/// Grids with odd sizes, negative origins, large coordinates, tiny and large steps.
std::vector<GridSpec> testGrids(int dims)
{
    std::vector<GridSpec> r = {
        grid({0, 0, 0, 0}, {1.0 / 16, 1.0 / 16, 1.0 / 16}, 8, 8, 8),                // a VDB leaf
        grid({-3.3, -0.01, -17.9, -2.6}, {0.13, 0.29, 0.071}, 5, 7, 3),             // odd sizes, negative
        grid({1.5, -2.25, 0.75, 0.5}, {0.37, 0.11, 0.53}, 1, 1, 37),                // one z run, tail lanes
        grid({-7.1, 4.4, 2.2, 3.3}, {0.7, 1.3, 0.9}, 9, 11, 13),                    // several cells per row
        grid({1e6 + 0.3, -1e6 - 0.7, 1e6 + 0.1, 1e6}, {0.25, 0.125, 0.3}, 6, 5, 9), // |p| = 1e6
        grid({1e9 + 0.5, 1e9, -1e9 - 0.25, -1e9}, {0.5, 0.75, 0.0625}, 4, 6, 8),   // |p| = 1e9
        grid({0.1, 0.2, 0.3, 0.4}, {1e-7, 3e-7, 1e-9}, 4, 4, 20),                   // tiny steps
        grid({-100.5, 50.25, 3.0, 7.7}, {17.3, 9.1, 123.4}, 5, 6, 7),                 // large steps
        grid({2.0, -3.0, 4.0, 1.0}, {1.0, 1.0, 0.5}, 6, 5, 9),                      // on lattice points
        grid({0.3, 0.1, 0.6, 0.2}, {-0.3, 0.2, -0.45}, 6, 7, 17),                   // negative steps
        grid({5.5, 1.5, 2.5, 0.9}, {0.1, 0.1, 0.1}, 33, 2, 50),                     // long x runs, 100 lanes
        grid({-1.0, 2.0, 0.0, 0.0}, {0.05, 0.05, 0.05}, 3, 40, 41),                 // 1640 lanes: more than one chunk
        // -tiny (p - floor(p) rounds to 1: the lattice point above), 0 and +tiny on one axis at a time
        grid({-1e-20, 0.3, 0.2, 0.45}, {1e-21, 0.13, 0.07}, 8, 8, 16),
        grid({0.7, -3e-300, 0.2, 0.45}, {0.11, 1e-301, 0.07}, 8, 8, 16),
        grid({0.7, 0.3, -8e-17, 0.45}, {0.11, 0.13, 1e-17}, 8, 8, 16),
        grid({1073741823.5, -1073741824.25, 2147483647.0, 5.0}, {0.25, 0.25, 0.5}, 8, 8, 8),  // around 2^30, 2^31
    };
    // Windows of a larger lattice (first != 0): a run of 3 leaves at voxel (-1000, 24, 8) of a
    // 1/25 lattice, and one at 2^40 (the coordinate is formed from the whole index, not the window).
    GridSpec w = grid({0.37, -1.3, 2.2, 0.6}, {0.04, 0.04, 0.04}, 24, 8, 8);
    w.first[0] = -1000;
    w.first[1] = 24;
    w.first[2] = 8;
    r.push_back(w);
    GridSpec big = grid({-0.5, 0.25, 0.125, 3.0}, {1e-9, 0.5, 0.25}, 8, 8, 8);
    big.first[0] = int64_t(1) << 40;
    big.first[2] = -7;
    r.push_back(big);
    for (GridSpec& g : r) g.dims = dims;
    return r;
}

std::vector<NoiseSpec> allSpecs(int dims)
{
    std::vector<NoiseSpec> r;
    for (Hash h : hashList())
        for (Mode m : {Mode::Direct, Mode::Factored, Mode::Table, Mode::Rows})
            for (Precision p : {Precision::Float, Precision::Double}) {
                NoiseSpec s;
                s.hash = h;
                s.mode = m;
                s.precision = p;
                try {
                    validate(s, dims);
                } catch (const std::invalid_argument&) {
                    continue;
                }
                r.push_back(s);
            }
    return r;
}

std::string describe(const NoiseSpec& s, int dims, const std::string& target)
{
    return std::string(toString(s.hash)) + "/" + toString(s.mode) + "/" + toString(s.precision) + "/" +
           std::to_string(dims) + "d/" + target;
}

/// Runs @a body once per SIMD level this CPU has, restoring the dispatcher's choice afterwards.
template <class BodyT>
void forEachTarget(BodyT body)
{
    const std::string before = batchTarget();
    for (const std::string& t : batchTargets()) {
        ASSERT_TRUE(setBatchTarget(t));
        ASSERT_EQ(t, batchTarget());
        body(t);
    }
    setBatchTarget(before);
}

}  // namespace

TEST(Batch, TargetIsReported)
{
    const std::vector<std::string> targets = batchTargets();
    ASSERT_FALSE(targets.empty());
    EXPECT_EQ(targets.back(), "scalar");
    bool listed = false;
    for (const std::string& t : targets) listed = listed || t == batchTarget();
    EXPECT_TRUE(listed) << batchTarget();
#if defined(__x86_64__)
    // Without an override the dispatcher takes the best level the CPU has.
    if (debugValue("simd").empty()) {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
            __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))
            EXPECT_STREQ(batchTarget(), __builtin_cpu_supports("avx512vbmi") ? "AVX-512-VBMI" : "AVX-512");
        else if (__builtin_cpu_supports("avx2"))
            EXPECT_STREQ(batchTarget(), "AVX2");
        else
            EXPECT_STREQ(batchTarget(), "SSE2");
    }
#endif
    EXPECT_FALSE(setBatchTarget("no-such-target"));
    EXPECT_TRUE(batchVectorised(NoiseSpec{}, 3));
    EXPECT_TRUE(batchVectorised(NoiseSpec{}, 4));
    NoiseSpec d;
    d.precision = Precision::Double;
    EXPECT_FALSE(batchVectorised(d, 3));
    NoiseSpec rows;
    rows.mode = Mode::Rows;
    EXPECT_TRUE(batchVectorised(rows, 3));
    EXPECT_TRUE(batchVectorised(rows, 4));
    rows.precision = Precision::Double;
    EXPECT_FALSE(batchVectorised(rows, 4));
    NoiseSpec factored;
    factored.mode = Mode::Factored;
    EXPECT_FALSE(batchVectorised(factored, 3));
}

TEST(Batch, NoiseGridEqualsPointEvaluator)
{
    for (int dims : {3, 4})
        for (const NoiseSpec& spec : allSpecs(dims)) {
            const Noise noise(spec, dims);
            for (const GridSpec& g : testGrids(dims)) {
                const std::vector<float> want = scalarGrid(noise, g);
                forEachTarget([&](const std::string& t) {
                    std::vector<float> got(g.size(), -7.0f);
                    evalGrid(noise, g, got.data());
                    EXPECT_TRUE(sameBits(want, got)) << describe(spec, dims, t) << " grid origin " << g.origin[0];
                });
            }
        }
}

TEST(Batch, PeriodicNoiseGrid)
{
    for (int dims : {3, 4})
        for (Hash h : hashList())
            for (Mode mode : {Mode::Direct, Mode::Rows}) {
            NoiseSpec spec;
            spec.hash = h;
            spec.mode = mode;
            spec.period = {5, 7, 3, 2};
            if (dims == 3) spec.period[3] = 0;
            const Noise noise(spec, dims);
            for (const GridSpec& g : testGrids(dims)) {
                const std::vector<float> want = scalarGrid(noise, g);
                forEachTarget([&](const std::string& t) {
                    std::vector<float> got(g.size());
                    evalGrid(noise, g, got.data());
                    EXPECT_TRUE(sameBits(want, got)) << describe(spec, dims, t) << " periodic";
                });
            }
        }
}

// evalGridSplit (batch.h): windows of coordinates split once give the point evaluator's values
// at those coordinates, bit for bit, on every target (the scalar target has no grid kernel: false,
// out untouched); the coordinates need not be a grid's (irregular, negative, periodic axes).
TEST(Batch, GridOfSplitAxesEqualsPointEvaluator)
{
    std::mt19937_64 rng(1234);
    std::uniform_real_distribution<double> u(-40.0, 40.0);
    for (int dims : {3, 4})
        for (Hash h : hashList())
            for (bool periodic : {false, true})
                for (Mode mode : {Mode::Direct, Mode::Rows}) {
                NoiseSpec spec;
                spec.hash = h;
                spec.mode = mode;
                if (periodic) spec.period = {5, 7, 3, uint64_t(dims == 4 ? 2 : 0)};
                const Noise noise(spec, dims);
                std::vector<double> q[4];
                for (int a = 0; a < 4; ++a) {
                    q[a].resize(a == 3 ? 3 : 40);
                    for (double& x : q[a]) x = u(rng);
                    q[a][1] = std::nextafter(std::floor(q[a][0]), -1e9);  // a coordinate just below a lattice line
                }
                forEachTarget([&](const std::string& t) {
                    AxisSplits sp[4];
                    bool ok = true;
                    for (int a = 0; a < dims; ++a) ok = sp[a].assign(noise, a, q[a].data(), q[a].size()) && ok;
                    const bool vectorised = t != "scalar";
                    EXPECT_EQ(ok, vectorised) << t;
                    if (!ok) return;
                    const AxisSplits* axes[4] = {&sp[0], &sp[1], &sp[2], &sp[3]};
                    const int begin[4] = {3, 0, 17, 2};
                    const int count[3] = {9, 13, 21};
                    std::vector<float> got(size_t(9 * 13 * 21), -7.0f);
                    ASSERT_TRUE(evalGridSplit(noise, axes, begin, count, got.data()));
                    size_t m = 0, bad = 0;
                    for (int i = 0; i < count[0]; ++i)
                        for (int j = 0; j < count[1]; ++j)
                            for (int k = 0; k < count[2]; ++k, ++m) {
                                const double p[4] = {q[0][size_t(begin[0] + i)], q[1][size_t(begin[1] + j)], q[2][size_t(begin[2] + k)],
                                                     q[3][size_t(begin[3])]};
                                bad += bits(got[m]) != bits(float(noise.eval(p))) ? 1 : 0;
                            }
                    EXPECT_EQ(bad, 0u) << describe(spec, dims, t) << (periodic ? " periodic" : "");
                });
            }
    // A coordinate that is not finite: no splits (evalGrid takes its scalar loop there).
    const Noise noise(NoiseSpec{}, 3);
    const double bad[2] = {0.5, std::numeric_limits<double>::infinity()};
    AxisSplits sp;
    EXPECT_FALSE(sp.assign(noise, 0, bad, 2));
    EXPECT_EQ(sp.size(), 0u);
}

TEST(Batch, EveryHashInputIsCovered)
{
    // Steps just over one lattice unit walk every reduced corner coordinate, so every sum the
    // chained hash forms (coordinate + previous hash) reaches the lane permutations.
    for (Hash h : hashList(true)) {
        NoiseSpec spec;
        spec.hash = h;
        const int ring = int(hashPeriod(h));
        const Noise noise(spec, 3);
        const GridSpec g = grid({0.5, 0.25, 0.75}, {1.0, 1.0, 1.0}, ring, ring, 2);
        const std::vector<float> want = scalarGrid(noise, g);
        forEachTarget([&](const std::string& t) {
            std::vector<float> got(g.size());
            evalGrid(noise, g, got.data());
            EXPECT_TRUE(sameBits(want, got)) << toString(h) << " " << t;
        });
    }
}

TEST(Batch, FractalGridEqualsPointEvaluator)
{
    struct Case {
        FractalKind kind;
        double octaves, lacunarity, gain, footprint;
        bool periodic;
    };
    const Case cases[] = {
        {FractalKind::Fbm, 6, 2, 0.5, 0, false},         {FractalKind::Turbulence, 5, 2, 0.5, 0, false},
        {FractalKind::Ridged, 6, 2, 0.5, 0, false},      {FractalKind::Fbm, 3.5, 1.9, 0.6, 0, false},
        {FractalKind::Fbm, 8, 2, 0.5, 0.01, false},      {FractalKind::Ridged, 4.25, 2.5, 0.45, 0.02, false},
        {FractalKind::Fbm, 4, 2, 0.5, 0, true},          {FractalKind::None, 1, 2, 0.5, 0, false},
        {FractalKind::Turbulence, 2.7, 3, 0.4, 0, true}, {FractalKind::Fbm, 6, 2, 0.5, 1.0, false},
    };
    for (int dims : {3, 4})
        for (Hash h : hashList())
            for (const Case& c : cases)
                for (Mode mode : {Mode::Direct, Mode::Rows}) {
                NoiseSpec ns;
                ns.hash = h;
                ns.mode = mode;
                if (c.periodic) ns.period = {4, 6, 3, dims == 4 ? 5u : 0u};
                FractalSpec fs;
                fs.kind = c.kind;
                fs.octaves = c.octaves;
                fs.lacunarity = c.lacunarity;
                fs.gain = c.gain;
                fs.footprint = c.footprint;
                const Fractal fr(ns, fs, dims);
                for (const GridSpec& g : testGrids(dims)) {
                    const std::vector<float> want = scalarGrid(fr, g);
                    forEachTarget([&](const std::string& t) {
                        std::vector<float> got(g.size());
                        evalGrid(fr, g, got.data());
                        EXPECT_TRUE(sameBits(want, got))
                            << describe(ns, dims, t) << " fractal " << toString(c.kind) << " octaves " << c.octaves;
                    });
                }
            }
}

TEST(Batch, LargeGridUsesSlabs)
{
    // More voxels than one slab of the fractal path (2^15), so slabs and chunks both split.
    NoiseSpec ns;
    FractalSpec fs;
    fs.octaves = 3;
    const Fractal fr(ns, fs, 3);
    const GridSpec g = grid({-2.5, 1.25, 0.5}, {0.03, 0.05, 0.07}, 40, 37, 29);
    const std::vector<float> want = scalarGrid(fr, g);
    forEachTarget([&](const std::string& t) {
        std::vector<float> got(g.size());
        evalGrid(fr, g, got.data());
        EXPECT_TRUE(sameBits(want, got)) << t;
    });
}

TEST(Batch, NonFiniteGridGivesScalarValues)
{
    const Noise noise(NoiseSpec{}, 3);
    FractalSpec fs;
    const Fractal fr(NoiseSpec{}, fs, 3);
    GridSpec g = grid({std::numeric_limits<double>::quiet_NaN(), 0.5, 0.5}, {0.1, 0.1, 0.1}, 3, 4, 5);
    GridSpec h = grid({1e308, 0.5, 0.5}, {0.1, 0.1, 0.1}, 3, 4, 5);  // finite p, infinite L^i p
    forEachTarget([&](const std::string& t) {
        for (const GridSpec& gg : {g, h}) {
            std::vector<float> got(gg.size(), 5.0f);
            evalGrid(noise, gg, got.data());
            EXPECT_TRUE(sameBits(scalarGrid(noise, gg), got)) << t;
            evalGrid(fr, gg, got.data());
            EXPECT_TRUE(sameBits(scalarGrid(fr, gg), got)) << t;
        }
    });
}

TEST(Batch, PointsEqualPointEvaluator)
{
    std::mt19937_64 rng(12345);
    for (int dims : {3, 4}) {
        std::vector<double> pts;
        std::uniform_real_distribution<double> small(-50.0, 50.0), big(-1e9, 1e9);
        const size_t n = 1000 + 3;  // several kernel chunks and a partial lane block
        for (size_t i = 0; i < n; ++i)
            for (int a = 0; a < dims; ++a) pts.push_back(i % 7 == 3 ? big(rng) : small(rng));
        for (const NoiseSpec& spec : allSpecs(dims)) {
            const Noise noise(spec, dims);
            std::vector<float> want(n);
            for (size_t i = 0; i < n; ++i) want[i] = float(noise.eval(&pts[i * size_t(dims)]));
            FractalSpec fs;
            fs.kind = FractalKind::Ridged;
            fs.octaves = 4.5;
            const Fractal fr(spec, fs, dims);
            std::vector<float> wantF(n);
            for (size_t i = 0; i < n; ++i) wantF[i] = float(fr.eval(&pts[i * size_t(dims)]));
            forEachTarget([&](const std::string& t) {
                std::vector<float> got(n);
                evalPoints(noise, pts.data(), n, got.data());
                EXPECT_TRUE(sameBits(want, got)) << describe(spec, dims, t) << " points";
                evalPoints(fr, pts.data(), n, got.data());
                EXPECT_TRUE(sameBits(wantF, got)) << describe(spec, dims, t) << " fractal points";
            });
        }
    }
}

TEST(Batch, PointsWithNonFiniteCoordinates)
{
    const Noise noise(NoiseSpec{}, 3);
    FractalSpec fs;
    const Fractal fr(NoiseSpec{}, fs, 3);
    std::vector<double> pts;
    for (int i = 0; i < 300; ++i) {
        pts.push_back(0.1 * i);
        pts.push_back(i == 17 ? std::numeric_limits<double>::infinity() : -0.3 * i);
        pts.push_back(i == 290 ? std::numeric_limits<double>::quiet_NaN() : 0.7);
    }
    forEachTarget([&](const std::string& t) {
        std::vector<float> got(300), gotF(300);
        evalPoints(noise, pts.data(), 300, got.data());
        evalPoints(fr, pts.data(), 300, gotF.data());
        for (size_t i = 0; i < 300; ++i) {
            EXPECT_EQ(bits(got[i]), bits(float(noise.eval(&pts[3 * i])))) << t << " point " << i;
            EXPECT_EQ(bits(gotF[i]), bits(float(fr.eval(&pts[3 * i])))) << t << " point " << i;
        }
        EXPECT_EQ(got[17], 0.0f);
        EXPECT_EQ(gotF[290], 0.0f);
    });
}

TEST(Batch, OtherVariantsFallBackWithSameValues)
{
    for (const VariantInfo& info : variantRegistry())
        for (int dims = info.minDims; dims <= info.maxDims; ++dims) {
            NoiseSpec spec;
            spec.variant = info.variant;
            const Noise noise(spec, dims);
            const GridSpec g = grid({-1.3, 2.7, 0.4, 0.9}, {0.21, 0.17, 0.33}, 5, 6, 7);
            std::vector<float> got(g.size());
            evalGrid(noise, g, got.data());
            EXPECT_TRUE(sameBits(scalarGrid(noise, g), got)) << info.name << " " << dims << "d";
        }
}

TEST(Batch, ConcurrentCallsGiveTheSameBits)
{
    // volumes/ fills leaves from several threads at once: the per-thread scratch must not mix.
    FractalSpec fs;
    fs.octaves = 5;
    const Fractal fr(NoiseSpec{}, fs, 3);
    const Noise noise(NoiseSpec{}, 4);
    std::vector<GridSpec> grids;
    for (int n = 0; n < 16; ++n) {
        GridSpec g = grid({0.37 * n - 3.0, 1.1 * n, -0.6 * n, 0.25 * n}, {1.0 / 16, 0.07, 0.3}, 8, 8, 8);
        g.dims = n % 2 ? 4 : 3;
        grids.push_back(g);
    }
    std::vector<std::vector<float>> want(grids.size()), got(grids.size());
    for (size_t n = 0; n < grids.size(); ++n) {
        want[n] = grids[n].dims == 4 ? scalarGrid(noise, grids[n]) : scalarGrid(fr, grids[n]);
        got[n].assign(grids[n].size(), 0.0f);
    }
    auto work = [&](size_t first) {
        for (int rep = 0; rep < 20; ++rep)
            for (size_t n = first; n < grids.size(); n += 2) {
                if (grids[n].dims == 4) evalGrid(noise, grids[n], got[n].data());
                else evalGrid(fr, grids[n], got[n].data());
            }
    };
    std::thread a(work, 0), b(work, 1);
    a.join();
    b.join();
    for (size_t n = 0; n < grids.size(); ++n) EXPECT_TRUE(sameBits(want[n], got[n])) << "grid " << n;
}

namespace {

/// Coordinates where a split can go wrong: around the fast path's bound 2^30 and the int32
/// limit 2^31 (both signs, a few ulps either side), lattice points and their neighbours,
/// -tiny (the split rounds up to the next lattice point), +-0, cells that are multiples of the
/// hash rings 61 and 289 (where the quotient of the reduction is an integer), and magnitudes up
/// to 1e18 (the exact path), where every double is an integer.
std::vector<double> edgeCoordinates(std::mt19937_64& rng)
{
    std::vector<double> r = {0.0, -0.0, 1e-300, -1e-300, -1e-20, -1e-17, 0.5, -0.5, 1.0, -1.0};
    for (double b : {1073741824.0, 2147483648.0, 4294967296.0, 9007199254740992.0 / 2, 9007199254740992.0}) {
        for (double s : {1.0, -1.0}) {
            double x = s * b;
            for (int k = 0; k < 4; ++k) x = std::nextafter(x, 0.0);
            for (int k = 0; k < 9; ++k) {
                r.push_back(x);
                r.push_back(x - s * 0.5);
                r.push_back(x + s * 0.25);
                x = std::nextafter(x, s * 1e300);
            }
        }
    }
    std::uniform_int_distribution<int64_t> cell(-(int64_t(1) << 30), int64_t(1) << 30);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    for (int64_t ring : {61, 289}) {
        for (int i = 0; i < 40; ++i) {
            const int64_t c = (cell(rng) / ring) * ring;  // a multiple of the ring, both signs
            for (int64_t d : {-1, 0, 1}) {
                r.push_back(double(c + d));
                r.push_back(double(c + d) + frac(rng));
            }
        }
    }
    std::uniform_real_distribution<double> expo(-20.0, 18.0);
    for (int i = 0; i < 200; ++i) {
        const double x = std::pow(10.0, expo(rng));
        r.push_back(i % 2 ? x : -x);
    }
    return r;
}

/// n points of @a dims coordinates: each coordinate drawn from @a coords or, one in three, uniform
/// in [-256, 256) (so that blocks mix fast and exact lanes).
std::vector<double> mixedPoints(const std::vector<double>& coords, int dims, size_t n, std::mt19937_64& rng)
{
    std::uniform_int_distribution<size_t> pick(0, coords.size() - 1);
    std::uniform_real_distribution<double> u(-256.0, 256.0);
    std::vector<double> pts;
    for (size_t i = 0; i < n * size_t(dims); ++i) pts.push_back(i % 3 == 1 ? u(rng) : coords[pick(rng)]);
    return pts;
}

std::vector<FractalSpec> pointFractals()
{
    std::vector<FractalSpec> r;
    const struct {
        FractalKind kind;
        double octaves, lacunarity, gain;
    } cases[] = {{FractalKind::Fbm, 6, 2, 0.5},         {FractalKind::Turbulence, 3.5, 2, 0.5},
                 {FractalKind::Ridged, 5, 2.2, 0.5},    {FractalKind::None, 1, 2, 0.5},
                 {FractalKind::Fbm, 4, 1.7, 0.6}};
    for (const auto& c : cases) {
        FractalSpec fs;
        fs.kind = c.kind;
        fs.octaves = c.octaves;
        fs.lacunarity = c.lacunarity;
        fs.gain = c.gain;
        r.push_back(fs);
    }
    return r;
}

}  // namespace

TEST(Batch, PointsAtSplitEdgesEqualPointEvaluator)
{
    std::mt19937_64 rng(424242);
    const std::vector<double> coords = edgeCoordinates(rng);
    for (int dims = 1; dims <= 4; ++dims) {
        const size_t n = 777;  // several chunks and a partial lane block
        const std::vector<double> pts = mixedPoints(coords, dims, n, rng);
        for (const NoiseSpec& spec : allSpecs(dims)) {
            const Noise noise(spec, dims);
            std::vector<float> want(n);
            for (size_t i = 0; i < n; ++i) want[i] = float(noise.eval(&pts[i * size_t(dims)]));
            forEachTarget([&](const std::string& t) {
                std::vector<float> got(n, -9.0f);
                evalPoints(noise, pts.data(), n, got.data());
                EXPECT_TRUE(sameBits(want, got)) << describe(spec, dims, t) << " edge points";
            });
        }
    }
}

TEST(Batch, FractalPointsAtSplitEdgesEqualPointEvaluator)
{
    std::mt19937_64 rng(777);
    const std::vector<double> coords = edgeCoordinates(rng);
    for (int dims = 1; dims <= 4; ++dims) {
        const size_t n = 531;
        const std::vector<double> pts = mixedPoints(coords, dims, n, rng);
        for (Hash h : hashList())
            for (const FractalSpec& fs : pointFractals()) {
                NoiseSpec ns;
                ns.hash = h;
                const Fractal fr(ns, fs, dims);
                std::vector<float> want(n);
                for (size_t i = 0; i < n; ++i) want[i] = float(fr.eval(&pts[i * size_t(dims)]));
                forEachTarget([&](const std::string& t) {
                    std::vector<float> got(n, -9.0f);
                    evalPoints(fr, pts.data(), n, got.data());
                    EXPECT_TRUE(sameBits(want, got))
                        << describe(ns, dims, t) << " fractal " << toString(fs.kind) << " edge points";
                });
            }
    }
}

TEST(Batch, RandomPointsEqualPointEvaluator)
{
    // The benchmark's workload ([-256, 256)^d) and a wide one ([-2^31, 2^31)^d), every length
    // from 0 to 40 (lane tails), plain noise and fBm.
    std::mt19937_64 rng(99);
    for (int dims = 1; dims <= 4; ++dims)
        for (double range : {256.0, 2147483648.0}) {
            std::uniform_real_distribution<double> u(-range, range);
            std::vector<double> pts(4096 * size_t(dims));
            for (double& x : pts) x = u(rng);
            const Noise noise(NoiseSpec{}, dims);
            FractalSpec fs;
            const Fractal fr(NoiseSpec{}, fs, dims);
            std::vector<float> want(4096), wantF(4096);
            for (size_t i = 0; i < 4096; ++i) {
                want[i] = float(noise.eval(&pts[i * size_t(dims)]));
                wantF[i] = float(fr.eval(&pts[i * size_t(dims)]));
            }
            forEachTarget([&](const std::string& t) {
                std::vector<float> got(4096), gotF(4096);
                evalPoints(noise, pts.data(), 4096, got.data());
                evalPoints(fr, pts.data(), 4096, gotF.data());
                EXPECT_TRUE(sameBits(want, got)) << dims << "d range " << range << " " << t;
                EXPECT_TRUE(sameBits(wantF, gotF)) << dims << "d range " << range << " fbm " << t;
                for (size_t len = 0; len <= 40; ++len) {
                    std::vector<float> part(len + 1, -3.0f);
                    evalPoints(noise, pts.data(), len, part.data());
                    EXPECT_TRUE(sameBits(std::vector<float>(want.begin(), want.begin() + long(len)),
                                         std::vector<float>(part.begin(), part.begin() + long(len))))
                        << dims << "d, " << len << " points, " << t;
                    EXPECT_EQ(part[len], -3.0f) << "wrote past the end: " << len << " points, " << t;
                }
            });
        }
}

TEST(Batch, DoublePointsEqualEvalBitForBit)
{
    // The double overloads (and Fractal::evalPoints / Noise::evalPoints, which call them) keep the
    // fractal's double sum: every value equals eval() exactly, on every target.
    std::mt19937_64 rng(31337);
    std::vector<double> coords = edgeCoordinates(rng);
    coords.push_back(std::numeric_limits<double>::infinity());
    coords.push_back(std::numeric_limits<double>::quiet_NaN());
    coords.push_back(1e308);  // finite, but L^i p overflows in the higher octaves
    auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
    for (int dims = 1; dims <= 4; ++dims) {
        const size_t n = 613;
        const std::vector<double> pts = mixedPoints(coords, dims, n, rng);
        for (const NoiseSpec& spec : allSpecs(dims)) {
            NoiseSpec periodic = spec;
            periodic.period[0] = 6;
            for (const NoiseSpec& ns : {spec, periodic}) {
                if (ns.mode == Mode::Table && ns.period[0] != 0) continue;
                const Noise noise(ns, dims);
                for (FractalSpec fs : pointFractals()) {
                    if (ns.period[0] != 0) fs.lacunarity = 2;  // a period needs an integer lacunarity
                    const Fractal fr(ns, fs, dims);
                    forEachTarget([&](const std::string& t) {
                        std::vector<double> got(n, -9.0), gotN(n, -9.0);
                        fr.evalPoints(pts.data(), n, got.data());
                        noise.evalPoints(pts.data(), n, gotN.data());
                        size_t bad = 0, badN = 0;
                        for (size_t i = 0; i < n; ++i) {
                            bad += !same(got[i], fr.eval(&pts[i * size_t(dims)]));
                            badN += !same(gotN[i], noise.eval(&pts[i * size_t(dims)]));
                        }
                        EXPECT_EQ(bad, 0u) << describe(ns, dims, t) << " " << toString(fs.kind) << " period " << ns.period[0];
                        EXPECT_EQ(badN, 0u) << describe(ns, dims, t) << " noise, period " << ns.period[0];
                    });
                }
            }
        }
    }
}

namespace {

/// The specs with a gradient in @a dims dimensions: allSpecs() where hasGradient(), plus improved.
std::vector<NoiseSpec> gradSpecs(int dims)
{
    std::vector<NoiseSpec> r;
    for (const NoiseSpec& s : allSpecs(dims))
        if (hasGradient(s, dims)) r.push_back(s);
    for (Precision p : {Precision::Float, Precision::Double}) {
        NoiseSpec s;
        s.variant = Variant::Improved;
        s.precision = p;
        r.push_back(s);
    }
    return r;
}

template <class T>
bool sameValue(T a, T b)
{
    return std::memcmp(&a, &b, sizeof a) == 0;
}

/// evalPointsGrad in ValueT against evalPoints (values) and the scalar evalGrad (gradients).
template <class ValueT, class EvalT>
size_t gradMismatches(const EvalT& ev, const std::vector<double>& pts, size_t n, int dims)
{
    std::vector<ValueT> value(n + 1, ValueT(-9)), grad(n * size_t(dims) + 1, ValueT(-9)), want(n);
    evalPointsGrad(ev, pts.data(), n, value.data(), grad.data());
    evalPoints(ev, pts.data(), n, want.data());
    size_t bad = 0;
    for (size_t i = 0; i < n; ++i) {
        double g[4];
        ev.evalGrad(&pts[i * size_t(dims)], g);
        bad += !sameValue(value[i], want[i]);
        for (int a = 0; a < dims; ++a) bad += !sameValue(grad[i * size_t(dims) + size_t(a)], ValueT(g[a]));
    }
    bad += value[n] != ValueT(-9) || grad[n * size_t(dims)] != ValueT(-9);  // nothing written past the end
    return bad;
}

}  // namespace

TEST(Batch, PointsGradEqualEvalPointsAndEvalGradBitForBit)
{
    // Values equal evalPoints' in the same type, gradients the scalar evalGrad's, bit for bit, on
    // every target: plain and edge coordinates (2^30, 2^31, 2^32, 2^53, -tiny), non-finite ones
    // and overflowing octaves, every hash and mode with a gradient, with and without a period.
    std::mt19937_64 rng(4242);
    std::vector<double> coords = edgeCoordinates(rng);
    coords.push_back(std::numeric_limits<double>::infinity());
    coords.push_back(std::numeric_limits<double>::quiet_NaN());
    coords.push_back(1e308);
    for (int dims = 1; dims <= 4; ++dims) {
        const size_t n = 150;  // more than one lane block, a tail; 2 chunks would need 257
        const std::vector<double> pts = mixedPoints(coords, dims, n, rng);
        for (const NoiseSpec& spec : gradSpecs(dims)) {
            NoiseSpec periodic = spec;
            periodic.period[0] = spec.variant == Variant::Modified ? 6 : 0;
            for (const NoiseSpec& ns : {spec, periodic}) {
                const Noise noise(ns, dims);
                forEachTarget([&](const std::string& t) {
                    EXPECT_EQ(gradMismatches<float>(noise, pts, n, dims), 0u) << describe(ns, dims, t) << " float";
                    EXPECT_EQ(gradMismatches<double>(noise, pts, n, dims), 0u) << describe(ns, dims, t) << " double";
                    for (FractalSpec fs : pointFractals()) {
                        if (ns.period[0] != 0) fs.lacunarity = 2;
                        const Fractal fr(ns, fs, dims);
                        EXPECT_EQ(gradMismatches<float>(fr, pts, n, dims), 0u)
                            << describe(ns, dims, t) << " " << toString(fs.kind) << " float";
                        EXPECT_EQ(gradMismatches<double>(fr, pts, n, dims), 0u)
                            << describe(ns, dims, t) << " " << toString(fs.kind) << " double";
                    }
                });
            }
        }
    }
}

TEST(Batch, PointsGradOfRandomPointsAndEveryLength)
{
    // The SIMD path's lane tails (every length 0 to 40) and chunks, 3D and 4D, noise and fbm, in
    // modes direct and rows, every hash (finite points: the fused kernels, which split the
    // coordinates themselves).
    std::mt19937_64 rng(77);
    for (int dims : {3, 4}) {
        std::uniform_real_distribution<double> u(-256, 256);
        std::vector<double> pts(600 * size_t(dims));
        for (double& x : pts) x = u(rng);
        for (Hash h : hashList())
            for (Mode mode : {Mode::Direct, Mode::Rows}) {
                NoiseSpec ns;
                ns.hash = h;
                ns.mode = mode;
                const Noise noise(ns, dims);
                const Fractal fr(ns, FractalSpec{}, dims);
                const std::string what = describe(ns, dims, "");
                forEachTarget([&](const std::string& t) {
                    for (size_t len = 0; len <= 40; ++len) {
                        EXPECT_EQ(gradMismatches<float>(noise, pts, len, dims), 0u) << what << t << " " << len;
                        EXPECT_EQ(gradMismatches<float>(fr, pts, len, dims), 0u) << what << t << " fbm " << len;
                    }
                    // Across the 256-point chunks of the batch path.
                    EXPECT_EQ(gradMismatches<float>(noise, pts, 600, dims), 0u) << what << t << " 600";
                    EXPECT_EQ(gradMismatches<double>(fr, pts, 600, dims), 0u) << what << t << " fbm 600";
                });
            }
    }
}

TEST(Batch, PointsGradRefusesSpecsWithoutGradient)
{
    NoiseSpec s;
    s.mode = Mode::Table;
    const Noise table(s, 3);
    const double p[3] = {0.1, 0.2, 0.3};
    float v, g[3];
    EXPECT_THROW(evalPointsGrad(table, p, 1, &v, g), std::invalid_argument);
    EXPECT_THROW(evalPointsGrad(table, p, 0, &v, g), std::invalid_argument);  // also with no points
    s.mode = Mode::Direct;
    s.variant = Variant::ValueLinear;
    const Fractal fr(s, FractalSpec{}, 3);
    double vd, gd[3];
    EXPECT_THROW(evalPointsGrad(fr, p, 1, &vd, gd), std::invalid_argument);
}

TEST(Batch, PointBlocksOf64WithExactLanesEqualPointEvaluator)
{
    // The VBMI kernel hashes bbs61 points 64 at a time and redoes a 64-block with any lane off
    // its fast path 16 points at a time: one edge coordinate (2^30, -tiny, NaN, 2^31 + 0.5, ...)
    // placed at a different point and axis of each block, lengths around multiples of 64.
    std::mt19937_64 rng(6464);
    const double edges[] = {1073741824.0, -1073741824.0, std::nextafter(1073741824.0, 0.0), -1e-20, -0.0,
                            2147483648.5, 1e18, std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::infinity(), -1e-300, 60.999999999, -61.0};
    for (int dims = 3; dims <= 4; ++dims) {
        const size_t n = 64 * 14 + 37;
        std::uniform_real_distribution<double> u(-256.0, 256.0);
        std::vector<double> pts(n * size_t(dims));
        for (double& x : pts) x = u(rng);
        for (size_t b = 0; b < 12; ++b) pts[(64 * b + (b * 23) % 64) * size_t(dims) + b % size_t(dims)] = edges[b];
        const Noise noise(NoiseSpec{}, dims);
        FractalSpec fs;
        const Fractal fr(NoiseSpec{}, fs, dims);
        std::vector<float> want(n), wantF(n);
        for (size_t i = 0; i < n; ++i) {
            want[i] = float(noise.eval(&pts[i * size_t(dims)]));
            wantF[i] = float(fr.eval(&pts[i * size_t(dims)]));
        }
        forEachTarget([&](const std::string& t) {
            std::vector<float> got(n), gotF(n);
            evalPoints(noise, pts.data(), n, got.data());
            evalPoints(fr, pts.data(), n, gotF.data());
            EXPECT_TRUE(sameBits(want, got)) << dims << "d " << t;
            EXPECT_TRUE(sameBits(wantF, gotF)) << dims << "d fbm " << t;
            for (size_t len : {size_t(63), size_t(64), size_t(65), size_t(127), size_t(128), size_t(129), size_t(150)}) {
                std::vector<float> part(len + 1, -3.0f);
                evalPoints(noise, pts.data() + 64 * 12 * size_t(dims), len, part.data());
                EXPECT_TRUE(sameBits(std::vector<float>(want.begin() + 64 * 12, want.begin() + 64 * 12 + long(len)),
                                     std::vector<float>(part.begin(), part.begin() + long(len))))
                    << dims << "d, " << len << " points, " << t;
                EXPECT_EQ(part[len], -3.0f) << "wrote past the end: " << len << " points, " << t;
            }
        });
    }
}

TEST(Batch, PointCellReductionExactBelowBound)
{
    // The VBMI kernel's 64-point blocks reduce floor(q) mod 61 in float, exact for |floor(q)| <
    // 4,683,642; it takes blocks whose cells all lie below 2^22 and sends any other block to the
    // 16-lane path.  Every cell in [-4,800,000, 4,800,000) (in order, so that blocks lie on both
    // sides of the bound, and past the first cell the float reduction gets wrong) as a 3D point
    // coordinate, against the point evaluator; then the same for a 6-octave fBm (cells up to
    // 2^5 times larger in the last octave) on random points.
    const Noise noise(NoiseSpec{}, 3);
    constexpr int64_t kLo = -4800000, kHi = 4800000;
    std::mt19937_64 rng(20261222);
    std::uniform_real_distribution<double> frac(0.0, 1.0);
    std::vector<double> pts;
    pts.reserve(size_t(kHi - kLo) + 3);
    for (int64_t c = kLo; c < kHi; ++c) pts.push_back(double(c) + (c % 7 == 0 ? 0.0 : frac(rng)));
    while (pts.size() % 3) pts.push_back(0.5);
    const size_t n = pts.size() / 3;
    std::vector<float> got(n);
    evalPoints(noise, pts.data(), n, got.data());
    size_t bad = 0;
    for (size_t i = 0; i < n; ++i) bad += bits(got[i]) != bits(float(noise.eval(&pts[3 * i])));
    EXPECT_EQ(bad, 0u) << batchTarget();

    FractalSpec fs;
    const Fractal fr(NoiseSpec{}, fs, 3);
    const size_t m = 64 * 300;
    std::uniform_real_distribution<double> u(-140000.0, 140000.0);  // x 32 in octave 5: below 2^22 and above
    std::vector<double> rp(m * 3);
    for (double& x : rp) x = u(rng);
    std::vector<float> gotF(m);
    evalPoints(fr, rp.data(), m, gotF.data());
    bad = 0;
    for (size_t i = 0; i < m; ++i) bad += bits(gotF[i]) != bits(float(fr.eval(&rp[3 * i])));
    EXPECT_EQ(bad, 0u) << batchTarget() << " fbm";
}

// Every row of the hash registry has batch kernels on every target: vectorised (not the scalar
// loop) and the point evaluator's bits through each path (grid, points, fused fractal points,
// gradients), so a registry hash without a lane form or dispatched to another hash's kernel fails.
TEST(Batch, EveryRegistryHashHasBatchKernels)
{
    std::mt19937_64 rng(2718);
    std::uniform_real_distribution<double> u(-100.0, 100.0);
    for (const HashInfo& info : kHashRegistry)
        for (int dims : {3, 4})
            for (Mode mode : {Mode::Direct, Mode::Rows}) {
                NoiseSpec ns;
                ns.hash = info.hash;
                ns.mode = mode;
                EXPECT_TRUE(batchVectorised(ns, dims)) << info.name << " " << dims << "D";
                const Noise noise(ns, dims);
                const Fractal fr(ns, FractalSpec{}, dims);
                const GridSpec g = grid({0.3, -1.7, 2.2, 5.5}, {0.37, 0.41, 0.29}, 9, 7, 19);
                GridSpec g4 = g;
                g4.dims = dims;
                const std::vector<float> wantGrid = scalarGrid(noise, g4), wantFrGrid = scalarGrid(fr, g4);
                const size_t n = 200;  // several 64-point blocks and a tail
                std::vector<double> pts(n * size_t(dims));
                for (double& x : pts) x = u(rng);
                std::vector<float> want(n), wantFr(n);
                for (size_t i = 0; i < n; ++i) {
                    want[i] = float(noise.eval(&pts[i * size_t(dims)]));
                    wantFr[i] = float(fr.eval(&pts[i * size_t(dims)]));
                }
                const std::string what = describe(ns, dims, "");
                forEachTarget([&](const std::string& t) {
                    std::vector<float> got(g4.size(), -7.0f);
                    evalGrid(noise, g4, got.data());
                    EXPECT_TRUE(sameBits(wantGrid, got)) << what << t << " grid";
                    evalGrid(fr, g4, got.data());
                    EXPECT_TRUE(sameBits(wantFrGrid, got)) << what << t << " fbm grid";
                    std::vector<float> gotPts(n, -7.0f);
                    evalPoints(noise, pts.data(), n, gotPts.data());
                    EXPECT_TRUE(sameBits(want, gotPts)) << what << t << " points";
                    evalPoints(fr, pts.data(), n, gotPts.data());
                    EXPECT_TRUE(sameBits(wantFr, gotPts)) << what << t << " fbm points";
                    EXPECT_EQ(gradMismatches<float>(noise, pts, n, dims), 0u) << what << t << " gradient";
                    EXPECT_EQ(gradMismatches<float>(fr, pts, n, dims), 0u) << what << t << " fbm gradient";
                });
            }
}
