/// @file test_value.cpp  Tests of value.h: value noise against the spec formula, lattice values, range, continuity, periods.
#include <voxnoise/noise/value.h>

#include "properties.h"
#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace voxnoise::noise;
using namespace voxnoise::noise::testref;

namespace {

constexpr Variant kValueVariants[] = {Variant::ValueLinear, Variant::ValueCubic};

double dyadic(std::mt19937_64& rng) { return double(int64_t(rng() % 204800) - 102400) / 1024.0; }

}  // namespace

TEST(Value, EqualsTheSpecFormula)
{
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> u(-1e4, 1e4);
    for (Variant v : kValueVariants)
        for (Hash h : kAllHashes)
            for (int n = 1; n <= 4; ++n)
                for (bool periodic : {false, true}) {
                    std::array<uint64_t, 4> period{};
                    if (periodic) period = {5, 2, 7, 48};
                    for (int a = n; a < 4; ++a) period[size_t(a)] = 0;
                    const Noise d = makeNoise(v, n, h, Precision::Double, Mode::Direct, period);
                    const Noise f = makeNoise(v, n, h, Precision::Float, Mode::Direct, period);
                    double worstD = 0, worstF = 0;
                    for (int i = 0; i < 3000; ++i) {
                        const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                        const double ref = specValue(h, v == Variant::ValueCubic, p, n, period);
                        worstD = std::max(worstD, std::fabs(d.eval(p) - ref));
                        worstF = std::max(worstF, std::fabs(f.eval(p) - ref));
                    }
                    EXPECT_LE(worstD, 1e-12) << toString(v) << " " << toString(h) << " " << n << "D";
                    // float: f rounded to float (3e-8) times |slope| <= 2 * 15/8, and 2H/(R-1) - 1
                    // rounded per corner; 2e-6 is the spec's float tolerance.
                    EXPECT_LE(worstF, 2e-6) << toString(v) << " " << toString(h) << " " << n << "D";
                }
}

// At a lattice point the value is the corner's 2 H / (R - 1) - 1, H computed from the spec's P.
TEST(Value, LatticeValuesAreTheScaledHash)
{
    std::mt19937_64 rng(22);
    std::uniform_int_distribution<int64_t> u(-100000000, 100000000);
    for (Variant v : kValueVariants)
        for (Hash h : kAllHashes)
            for (int n = 1; n <= 4; ++n)
                for (Precision prec : kBothPrecisions) {
                    const Noise noise = makeNoise(v, n, h, prec);
                    for (int i = 0; i < 500; ++i) {
                        int64_t K[4];
                        double p[4];
                        for (int a = 0; a < 4; ++a) {
                            K[a] = i == 0 ? -1 : (i == 1 ? int64_t(1e15) : u(rng));
                            p[a] = double(K[a]);
                        }
                        const double expect = 2.0 * double(specH(h, K, n)) / double(specRange(h) - 1) - 1.0;
                        ASSERT_NEAR(noise.eval(p), expect, prec == Precision::Double ? 1e-15 : 2.5e-7)  // float: H * (2/(R-1)) - 1, two roundings near 1
                            << toString(v) << " " << toString(h) << " " << n << "D at " << K[0];
                    }
                }
}

TEST(Value, RangeWithinMinusOneOne)
{
    std::mt19937_64 rng(23);
    std::uniform_real_distribution<double> u(-1e4, 1e4);
    for (Variant v : kValueVariants)
        for (Hash h : kAllHashes)
            for (int n = 1; n <= 4; ++n)
                for (Precision prec : kBothPrecisions) {
                    const Noise noise = makeNoise(v, n, h, prec);
                    double lo = 0, hi = 0;
                    for (int i = 0; i < 20000; ++i) {
                        const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
                        const double x = noise.eval(p);
                        lo = std::min(lo, x);
                        hi = std::max(hi, x);
                    }
                    EXPECT_GE(lo, -1.0) << toString(v) << " " << toString(h) << " " << n << "D";
                    EXPECT_LE(hi, 1.0) << toString(v) << " " << toString(h) << " " << n << "D " << toString(prec) << " " << (hi - 1.0);
                    EXPECT_LT(lo, -0.3);
                    EXPECT_GT(hi, 0.3);
                }
}

TEST(Value, LinearAndCubicDiffer)
{
    std::mt19937_64 rng(24);
    std::uniform_int_distribution<int64_t> u(-10000, 10000);
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n) {
            const Noise lin = makeNoise(Variant::ValueLinear, n, h), cub = makeNoise(Variant::ValueCubic, n, h);
            int differ = 0;
            for (int i = 0; i < 1000; ++i) {
                double lattice[4], centre[4], off[4];
                for (int a = 0; a < 4; ++a) {
                    lattice[a] = double(u(rng));
                    centre[a] = lattice[a] + 0.5;
                    off[a] = lattice[a] + 0.3;
                }
                // s(0) = 0 and s(1/2) = 1/2: the two agree exactly at lattice points and cell centres ...
                ASSERT_EQ(lin.eval(lattice), cub.eval(lattice));
                ASSERT_EQ(lin.eval(centre), cub.eval(centre));
                // ... and differ elsewhere (t = 0.3 against s(0.3) = 0.163) unless the corners agree.
                differ += std::fabs(lin.eval(off) - cub.eval(off)) > 1e-3;
            }
            EXPECT_GT(differ, 800) << toString(h) << " " << n << "D";
        }
}

// Bounds: corner values in [-1, 1], so a blend difference is <= 2; value-cubic
// |v'| <= 2 * 15/8, |v''| <= 2 * 5.78 = 11.6 per axis; value-linear is linear along each axis
// inside a cell (v'' = 0) with kinks at the faces by design.  h = 2^-20: value mismatch
// <= h^2 * 11.6 = 1.1e-11, slope mismatch <= 3h * 11.6 + 4e-16 / h = 3.4e-5.
TEST(Value, ContinuousAcrossCellFaces)
{
    for (Hash h : kAllHashes)
        for (int n = 1; n <= 4; ++n) {
            const FaceJumps lin = faceJumps(makeNoise(Variant::ValueLinear, n, h), probeFaces(), 30, 200 + n);
            const FaceJumps cub = faceJumps(makeNoise(Variant::ValueCubic, n, h), probeFaces(), 30, 300 + n);
            EXPECT_LE(lin.value, 2e-11) << toString(h) << " " << n << "D linear";
            EXPECT_LE(cub.value, 2e-11) << toString(h) << " " << n << "D cubic";
            EXPECT_LE(cub.slope, 4e-5) << toString(h) << " " << n << "D cubic";
            // Control: the slope check sees value-linear's kinks (corner values differ by O(1)).
            EXPECT_GT(lin.slope, 0.1) << toString(h) << " " << n << "D linear";
        }
}

TEST(Value, HashAndAxisPeriodsAreExact)
{
    std::mt19937_64 rng(25);
    for (Variant v : kValueVariants)
        for (Hash h : kAllHashes)
            for (int n = 1; n <= 4; ++n)
                for (Precision prec : kBothPrecisions) {
                    std::array<uint64_t, 4> period = {5, 0, 3, 48};
                    for (int a = n; a < 4; ++a) period[size_t(a)] = 0;
                    const Noise plain = makeNoise(v, n, h, prec);
                    const Noise looped = makeNoise(v, n, h, prec, Mode::Direct, period);
                    for (int a = 0; a < n; ++a)
                        for (int i = 0; i < 100; ++i) {
                            double p[4], q[4], r[4];
                            for (int b = 0; b < 4; ++b) p[b] = q[b] = r[b] = dyadic(rng);
                            if (hashInfo(h).periodic()) {
                                q[a] += double(hashPeriod(h));
                                ASSERT_EQ(plain.eval(p), plain.eval(q)) << toString(v) << " " << toString(h) << " axis " << a;
                            }
                            if (period[size_t(a)]) {
                                r[a] += 7.0 * double(period[size_t(a)]);
                                ASSERT_EQ(looped.eval(p), looped.eval(r)) << toString(v) << " " << toString(h) << " axis " << a;
                            }
                        }
                }
}

// The split of a coordinate a hair below 0 must land on lattice point 0, not on -1 (the bug
// fixed in lattice.h): value noise shows the difference as a jump of O(1).
TEST(Value, TinyNegativeCoordinateIsContinuous)
{
    for (Hash h : kAllHashes) {
        const Noise noise = makeNoise(Variant::ValueLinear, 1, h);
        const double zero = 0.0, tiny = -1e-300, small = -1e-12;
        EXPECT_NEAR(noise.eval(&tiny), noise.eval(&zero), 1e-12) << toString(h);
        EXPECT_NEAR(noise.eval(&small), noise.eval(&zero), 1e-11) << toString(h);
    }
}
