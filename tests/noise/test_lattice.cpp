/// @file test_lattice.cpp  Tests of lattice.h: fade curves, lerp and the double-precision lattice split.
#include <voxnoise/noise/lattice.h>

#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace voxnoise::noise;

TEST(Lattice, QuinticFadeIsThePolynomialAndFlatAtTheEnds)
{
    EXPECT_EQ(fadeQuintic(0.0), 0.0);
    EXPECT_EQ(fadeQuintic(1.0), 1.0);
    EXPECT_EQ(fadeQuintic(0.5), 0.5);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 1000; ++i) {
        const double t = u(rng);
        EXPECT_NEAR(fadeQuintic(t), 6 * std::pow(t, 5) - 15 * std::pow(t, 4) + 10 * std::pow(t, 3), 4e-15);
        // Float Horner form: near t = 1, t (6t - 15) is about -9 and rounds by up to half an ulp
        // of 8..16 (4.8e-7) before + 10 cancels it to about 1; 1.5e-6 allows three such roundings.
        EXPECT_NEAR(double(fadeQuintic(float(t))), fadeQuintic(double(float(t))), 1.5e-6);
    }
    // s'(t) = 30 t^2 (t - 1)^2 and s''(t) = 60 t (2t - 1)(t - 1) vanish at 0 and 1: finite
    // differences of width h see only the O(h^2) and O(h) remainders.
    const double h = 1e-5;
    EXPECT_LT(std::fabs((fadeQuintic(h) - fadeQuintic(0.0)) / h), 1e-9);
    EXPECT_LT(std::fabs((fadeQuintic(1.0) - fadeQuintic(1.0 - h)) / h), 1e-9);
    EXPECT_LT(std::fabs((fadeQuintic(2 * h) - 2 * fadeQuintic(h) + fadeQuintic(0.0)) / (h * h)), 1e-2);
}

TEST(Lattice, CubicFadeIsPerlin1985s)
{
    EXPECT_EQ(fadeCubic(0.0), 0.0);
    EXPECT_EQ(fadeCubic(1.0), 1.0);
    EXPECT_EQ(fadeCubic(0.5), 0.5);
    for (double t : {0.1, 0.25, 0.7, 0.99}) EXPECT_NEAR(fadeCubic(t), 3 * t * t - 2 * t * t * t, 1e-15);
}

TEST(Lattice, LerpArgumentOrder)
{
    EXPECT_EQ(lerp(0.0, 3.0, 7.0), 3.0);
    EXPECT_EQ(lerp(1.0, 3.0, 7.0), 7.0);
    EXPECT_EQ(lerp(0.25, 3.0, 7.0), 4.0);
}

namespace {

// floor(p) mod m computed independently of lattice.h.
uint64_t refFloorMod(double p, uint64_t m)
{
    // long double has a 64-bit significand here (x86-64): every integer below 2^64 and every
    // remainder is exact, and fmodl is exact by definition.
    long double r = std::fmod(std::floor(static_cast<long double>(p)), static_cast<long double>(m));
    if (r < 0) r += static_cast<long double>(m);
    return static_cast<uint64_t>(r);
}

void expectSplit(double p, uint64_t period, uint64_t ring)
{
    const AxisSplit s = splitAxis(p, period, ring);
    const double f = p - std::floor(p);
    EXPECT_EQ(s.f, f) << p;
    uint64_t a = refFloorMod(p, period ? period : ring);
    uint64_t b = (a + 1) % (period ? period : ring);
    if (period) {
        a %= ring;
        b %= ring;
    }
    EXPECT_EQ(s.i0, a) << "p = " << p << " period " << period << " ring " << ring;
    EXPECT_EQ(s.i1, b) << "p = " << p << " period " << period << " ring " << ring;
}

}  // namespace

TEST(Lattice, SplitReducesTheCellOnIntegers)
{
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(-1e6, 1e6);
    const uint64_t rings[] = {61, 289, 256, uint64_t(1) << 32};
    for (uint64_t ring : rings)
        for (uint64_t period : {uint64_t(0), uint64_t(1), uint64_t(5), uint64_t(48), uint64_t(61), uint64_t(1000003)})
            for (int i = 0; i < 300; ++i) expectSplit(u(rng), period, ring);
    // Large magnitudes: 1e9, 1e15 (+0.25 is exact there), the int64 path's limit, and beyond
    // int64 where the split falls back to an exact fmod.
    for (double p : {1e9 + 0.25, -1e9 - 0.75, 1e15 + 0.25, -1e15 - 0.25, 4.5e18, -4.5e18, 4.7e18, 9.3e18, 1e19, -1e19,
                     1.8e19, -1.8e19, 4294967296.0, -4294967296.0, 4294967295.5, -0.5, -1.0, 0.0})
        for (uint64_t ring : rings)
            for (uint64_t period : {uint64_t(0), uint64_t(7), uint64_t(48)}) expectSplit(p, period, ring);
}

TEST(Lattice, SplitFractionIsInZeroOne)
{
    for (double p : {-1e-300, -1e-17, -5e-324, -0.0, 0.0, 1e-300, -1.0 + 1e-17, 0.9999999999999999})
        for (uint64_t ring : {uint64_t(61), uint64_t(1) << 32}) {
            const AxisSplit s = splitAxis(p, 0, ring);
            EXPECT_GE(s.f, 0.0) << p;
            EXPECT_LT(s.f, 1.0) << p;
        }
}

// A coordinate a hair below a lattice point, p = -1e-300: p - floor(p) = 1 - 1e-300 rounds to 1.
// The nearest representable split is the lattice point 0 itself (cell 0, f = 0), not cell -1 with
// f = 0 (a whole unit away, which value noise would show as a jump).
TEST(Lattice, SplitOfATinyNegativeIsTheNearestLatticePoint)
{
    for (uint64_t ring : {uint64_t(61), uint64_t(289), uint64_t(256), uint64_t(1) << 32})
        for (double p : {-1e-300, -1e-17, -5e-324}) {
            const AxisSplit s = splitAxis(p, 0, ring);
            EXPECT_EQ(s.f, 0.0) << p;
            EXPECT_EQ(s.i0, 0u) << "p = " << p << " ring " << ring;
            EXPECT_EQ(s.i1, 1u) << "p = " << p << " ring " << ring;
            const AxisSplit q = splitAxis(61.0 - 1e-15 * 0.001, 0, ring);  // 61 - 1e-18 == 61.0 in double
            EXPECT_EQ(q.f, 0.0);
        }
    // Same one below a lattice point k != 0, where the rounding happens in p - floor(p) too.
    const double below = std::nextafter(-3.0, 0.0);  // -3 + 4.4e-16: cell -3, f = 1 - 4.4e-16 < 1 (exact)
    const AxisSplit s = splitAxis(below, 0, 61);
    EXPECT_LT(s.f, 1.0);
    EXPECT_EQ(s.i0, 58u);
}
