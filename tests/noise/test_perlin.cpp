/// @file test_perlin.cpp  Tests of perlin.h: Perlin 2002 reference values, 4D, slices, and Perlin 1985's gradients.
#include <voxnoise/noise/perlin.h>

#include "properties.h"
#include "spec_reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

using namespace voxnoise::noise;
using namespace voxnoise::noise::testref;

TEST(Perlin, PermutationIsPerlinsTableOf0To255)
{
    const int* p = perlinPermutation();
    std::set<int> seen;
    for (int i = 0; i < 256; ++i) {
        ASSERT_GE(p[i], 0);
        ASSERT_LE(p[i], 255);
        seen.insert(p[i]);
        EXPECT_EQ(p[i + 256], p[i]) << "the second half repeats the first, as in ImprovedNoise.java";
    }
    EXPECT_EQ(seen.size(), 256u);
    // First and last entries of the published table (Perlin, ImprovedNoise.java).
    const int head[] = {151, 160, 137, 91, 90, 15, 131, 13, 201, 95};
    for (int i = 0; i < 10; ++i) EXPECT_EQ(p[i], head[i]);
    EXPECT_EQ(p[254], 156);
    EXPECT_EQ(p[255], 180);
}

TEST(Perlin, ImprovedReferenceValues)
{
    struct Row {
        double p[3], v;
    };
    // docs/NOISE-SPEC.md, the golden values of improved in 3D.
    const Row rows[] = {{{3.14, 42, 7}, 0.13691995878400012},
                        {{-4.2, 10, 6}, 0.14208000000000043},
                        {{0.1, 0.1, 0.1}, 0.1861607143544832},
                        {{0.5, 0.5, 0.5}, -0.25}};
    const Noise d = makeNoise(Variant::Improved, 3, Hash::Bbs61, Precision::Double);
    const Noise f = makeNoise(Variant::Improved, 3, Hash::Bbs61, Precision::Float);
    for (const Row& r : rows) {
        EXPECT_NEAR(d.eval(r.p), r.v, 1e-12) << r.p[0];
        EXPECT_NEAR(f.eval(r.p), r.v, 2e-6) << r.p[0];
    }
}

TEST(Perlin, ImprovedLowDimensionsAreSlices)
{
    std::mt19937_64 rng(31);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    for (Precision prec : kBothPrecisions) {
        const Noise n1 = makeNoise(Variant::Improved, 1, Hash::Bbs61, prec);
        const Noise n2 = makeNoise(Variant::Improved, 2, Hash::Bbs61, prec);
        const Noise n3 = makeNoise(Variant::Improved, 3, Hash::Bbs61, prec);
        for (int i = 0; i < 5000; ++i) {
            const double x = u(rng), y = u(rng);
            const double p1[1] = {x}, p2[2] = {x, y}, q1[3] = {x, 0, 0}, q2[3] = {x, y, 0};
            ASSERT_EQ(n1.eval(p1), n3.eval(q1));
            ASSERT_EQ(n2.eval(p2), n3.eval(q2));
        }
    }
}

TEST(Perlin, GradientNoisesAreZeroAtLatticePoints)
{
    std::mt19937_64 rng(32);
    std::uniform_int_distribution<int64_t> u(-1000000, 1000000);
    for (Variant v : {Variant::Improved, Variant::Perlin1985})
        for (int n = 1; n <= variantInfo(v).maxDims; ++n)
            for (Precision prec : kBothPrecisions) {
                const Noise noise = makeNoise(v, n, Hash::Bbs61, prec);
                for (int i = 0; i < 2000; ++i) {
                    double p[4];
                    for (double& c : p) c = double(u(rng));
                    ASSERT_EQ(noise.eval(p), 0.0) << toString(v) << " " << n << "D";
                }
            }
}

// Bounds for improved (3 gradient terms of +-1 at most in 4D, |dot| <= 3): |v'| <= 15/8 * 6 + 1,
// |v''| <= 5.78 * 6 + 2 * 15/8 * 2 = 42; perlin1985 (unit gradients, cubic fade |s'| <= 3/2,
// |s''| <= 6, times 2/sqrt(n) <= 2): |v''| <= 2 (6 * 2 sqrt(3) + 2 * 3/2 * 2) = 54.  h = 2^-20:
// value mismatch <= h^2 * 54 = 5e-11; slope mismatch <= 3h * 54 + 4e-15 / h = 1.6e-4.  Perlin 1985's
// cubic fade makes v'' jump at faces, but v' stays continuous.
TEST(Perlin, ContinuousValueAndSlopeAcrossCellFaces)
{
    for (Variant v : {Variant::Improved, Variant::Perlin1985})
        for (int n = 1; n <= variantInfo(v).maxDims; ++n) {
            const FaceJumps j = faceJumps(makeNoise(v, n), probeFaces(), 40, 400 + n);
            EXPECT_LE(j.value, 6e-11) << toString(v) << " " << n << "D";
            EXPECT_LE(j.slope, 1.7e-4) << toString(v) << " " << n << "D";
        }
}

TEST(Perlin, PeriodicWith256)
{
    std::mt19937_64 rng(33);
    for (Variant v : {Variant::Improved, Variant::Perlin1985})
        for (int n = 1; n <= variantInfo(v).maxDims; ++n)
            for (Precision prec : kBothPrecisions) {
                const Noise noise = makeNoise(v, n, Hash::Bbs61, prec);
                for (int a = 0; a < n; ++a)
                    for (int i = 0; i < 200; ++i) {
                        double p[4], q[4];
                        for (int b = 0; b < 4; ++b) p[b] = q[b] = double(int64_t(rng() % 100000) - 50000) / 512.0;
                        q[a] -= 256.0 * 3;
                        ASSERT_EQ(noise.eval(p), noise.eval(q)) << toString(v) << " " << n << "D axis " << a;
                    }
            }
}

namespace {

// The generator documented in perlin.h, written again from its comment: SplitMix64 seeded with
// 1985 (Steele, Lea, Flood 2014), u = (next >> 11) * 2^-53 * 2 - 1 in [-1, 1), rejection of
// |g|^2 > 1 or < 1e-4, normalisation; 1D keeps the sign.
std::vector<double> documentedGradients(int n)
{
    uint64_t state = 1985;
    auto next = [&] {
        uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    };
    std::vector<double> g;
    for (int i = 0; i < 256; ++i) {
        double v[3], len2;
        do {
            len2 = 0;
            for (int a = 0; a < n; ++a) {
                v[a] = double(next() >> 11) / 9007199254740992.0 * 2.0 - 1.0;
                len2 += v[a] * v[a];
            }
        } while (len2 > 1.0 || len2 < 1e-4);
        for (int a = 0; a < n; ++a) g.push_back(n == 1 ? (v[0] < 0 ? -1.0 : 1.0) : v[a] / std::sqrt(len2));
    }
    return g;
}

}  // namespace

TEST(Perlin, Perlin1985GradientsAreUnitAndDocumented)
{
    for (int n = 1; n <= 3; ++n) {
        const double* g = perlinGradients(n);
        const std::vector<double> doc = documentedGradients(n);
        int positive = 0;
        for (int i = 0; i < 256; ++i) {
            double len2 = 0;
            for (int a = 0; a < n; ++a) {
                len2 += g[i * n + a] * g[i * n + a];
                EXPECT_EQ(g[i * n + a], doc[size_t(i * n + a)]) << n << "D gradient " << i;
            }
            EXPECT_NEAR(len2, 1.0, 1e-15) << n << "D gradient " << i;
            positive += g[i * n] > 0;
        }
        // A generator that is not uniform in direction would show in the x signs.
        EXPECT_GT(positive, 96) << n << "D";
        EXPECT_LT(positive, 160) << n << "D";
    }
}

TEST(Perlin, Perlin1985RangeWithinMinusOneOne)
{
    std::mt19937_64 rng(34);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    for (int n = 1; n <= 3; ++n)
        for (Precision prec : kBothPrecisions) {
            const Noise noise = makeNoise(Variant::Perlin1985, n, Hash::Bbs61, prec);
            double lo = 0, hi = 0;
            for (int i = 0; i < 100000; ++i) {
                const double p[3] = {u(rng), u(rng), u(rng)};
                const double v = noise.eval(p);
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
            std::printf("perlin1985 %dD %s over 1e5 samples: min %.6f max %.6f\n", n, toString(prec), lo, hi);
            EXPECT_GE(lo, -1.0);
            EXPECT_LE(hi, 1.0);
            EXPECT_LT(lo, -0.3);
            EXPECT_GT(hi, 0.3);
        }
}

// Range of improved: not fixed by the spec (it is Perlin's reference, unscaled); measured and
// printed, and bounded by the sum of the gradient terms (2 in 3D, 3 in 4D) times the fade weights.
TEST(Perlin, ImprovedRangeMeasured)
{
    std::mt19937_64 rng(35);
    std::uniform_real_distribution<double> u(-1e3, 1e3);
    for (int n : {3, 4}) {
        const Noise noise = makeNoise(Variant::Improved, n, Hash::Bbs61, Precision::Double);
        double lo = 0, hi = 0;
        for (int i = 0; i < 200000; ++i) {
            const double p[4] = {u(rng), u(rng), u(rng), u(rng)};
            const double v = noise.eval(p);
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        std::printf("improved %dD over 2e5 samples: min %.6f max %.6f\n", n, lo, hi);
        EXPECT_GE(lo, -double(n - 1));
        EXPECT_LE(hi, double(n - 1));
    }
}
