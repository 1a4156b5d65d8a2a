/// @file test_transfer.cpp  The density transfer (transfer.h): smooth saturation, monotonic in the noise, exactly 0 below noiseAtMost.
#include <gtest/gtest.h>

#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/transfer.h>

#include <cmath>
#include <cstring>
#include <vector>

using namespace voxnoise::volumes;

TEST(Transfer, SaturationIsSmoothIncreasingAndBelowOne)
{
    EXPECT_EQ(saturate(-1.0), 0.0);
    EXPECT_EQ(saturate(0.0), 0.0);
    EXPECT_FALSE(std::signbit(saturate(-0.0)));
    EXPECT_NEAR(saturate(1e-4) / 1e-4, 1.0, 1e-7);  // slope 1 at 0: the edges keep the linear ramp
    double prev = 0;
    for (double x = 0.01; x < 50; x *= 1.1) {
        const double y = saturate(x);
        ASSERT_GT(y, prev) << x;  // strictly increasing: no plateau
        ASSERT_LT(y, 1.0) << x;
        ASSERT_NEAR(saturateInverse(y), x, 1e-9 * (1 + x * x * x)) << x;
        prev = y;
    }
    EXPECT_EQ(saturateInverse(1.0), INFINITY);
    EXPECT_EQ(saturateInverse(-0.5), 0.0);
}

namespace {
std::vector<TransferParams> paramSets()
{
    std::vector<TransferParams> out;
    for (const char* text : {"{}", R"({"fractal": {"kind": "fbm"}, "density": {"contrast": 1.6, "scale": 0.7, "erosion": 0.6}})",
                             R"({"fractal": {"kind": "ridged"}, "density": {"coverage": 0.8, "remap": [0.1, 0.4]}})"}) {
        const Scene s = parseScene(text, "t.json");
        out.push_back(DensityModel(s, 1).transferParams());
    }
    return out;
}
}  // namespace

TEST(Transfer, NonDecreasingInNoiseAndEnvelope)
{
    for (const TransferParams& c : paramSets())
        for (bool erode : {false, true})
            for (double m : {-1.0, 0.0, 0.7})
                for (double e = 0; e <= 1.0; e += 0.05) {
                    double prev = -1;
                    for (double n = -3; n <= 3; n += 0.01) {
                        const double d = densityTransfer(c, e, n, m, erode);
                        ASSERT_GE(d, prev) << "e " << e << " n " << n;
                        ASSERT_GE(d, 0.0);
                        ASSERT_LT(d, c.scale);
                        ASSERT_GE(densityTransfer(c, std::min(1.0, e + 0.05), n, m, erode), d);
                        if (erode) {
                            ASSERT_LE(d, densityTransfer(c, e, n, m, false));  // erosion only removes
                        }
                        prev = d;
                    }
                    // Where the envelope is 0 there is no density, whatever the noise (nb < 1).
                    ASSERT_EQ(densityTransfer(c, 0.0, 1e6, m, erode), 0.0);
                }
}

TEST(Transfer, NoiseAtMostIsTheThresholdOfTheDensity)
{
    for (const TransferParams& c : paramSets())
        for (double level : {0.0, 0.02, 0.3})
            for (double e = 0.05; e <= 1.0; e += 0.05) {
                const double n0 = noiseAtMost(c, e, level);
                if (std::isinf(n0)) {
                    // +inf: no noise value lifts the density above level; -inf: every one does.
                    const double d = densityTransfer(c, e, n0 > 0 ? 1e6 : -1e6, 0, false);
                    if (n0 > 0) EXPECT_LE(d, level + 1e-12);
                    else EXPECT_GT(d, level);
                    continue;
                }
                EXPECT_LE(densityTransfer(c, e, n0 - 1e-9, 0, false), level + 1e-12) << e << " " << level;
                EXPECT_LE(densityTransfer(c, e, n0 - 1e-9, 0.9, true), level + 1e-12);
                EXPECT_GT(densityTransfer(c, e, n0 + 1e-6, 0, false), level) << e << " " << level;
                if (level == 0.0) {
                    EXPECT_EQ(densityTransfer(c, e, n0 - 1e-9, 0, false), 0.0);
                }
            }
}

// The fill's per-voxel limit (NoiseLimit, its per-octave early exit) is noiseAtMost, bit for bit,
// for every parameter set, levels below 0, at 0, between and at or above the scale, and envelopes
// from 0 to 1 (with the ends and values that put nbMax at 0 and 1).
TEST(Transfer, NoiseLimitIsNoiseAtMostBitForBit)
{
    int finite = 0;
    for (const TransferParams& c : paramSets())
        for (double level : {-0.1, 0.0, 1e-4, 0.02, 0.3, c.scale, c.scale * 2})
            for (int i = 0; i <= 4000; ++i) {
                const NoiseLimit lim(c, level);
                const double e = i == 4000 ? 1.0 : i / 4000.0 + (i % 7) * 1e-17;
                const double want = noiseAtMost(c, e, level), got = lim.at(e);
                uint64_t a, b;
                std::memcpy(&a, &want, 8);
                std::memcpy(&b, &got, 8);
                ASSERT_EQ(a, b) << "level " << level << " e " << e << ": " << want << " vs " << got;
                finite += std::isfinite(want) ? 1 : 0;
            }
    // The vectorised loop of the fill (noiseLimits) gives at()'s bits, NaN included.
    for (const TransferParams& c : paramSets())
        for (double level : {0.0, 0.02, 0.3}) {
            const NoiseLimit lim(c, level);
            std::vector<double> e, out(1003);
            for (int i = 0; i < 1000; ++i) e.push_back(i / 999.0);
            e.push_back(NAN);
            e.push_back(-0.5);
            e.push_back(3.0);
            noiseLimits(lim, e.data(), e.size(), out.data());
            for (size_t i = 0; i < e.size(); ++i) {
                const double want = lim.at(e[i]);
                uint64_t a, b;
                std::memcpy(&a, &want, 8);
                std::memcpy(&b, &out[i], 8);
                ASSERT_EQ(a, b) << "level " << level << " e " << e[i];
            }
        }
    EXPECT_GT(finite, 10000);  // the finite branch is what the fill's early exit reads
}

TEST(Transfer, ComposeIsTheTransferBitForBit)
{
    const Scene s = parseScene(R"({"fractal": {"kind": "fbm"}, "density": {"contrast": 1.3, "erosion": 0.5}})", "t.json");
    const DensityModel m(s, 2);
    const TransferParams c = m.transferParams();
    for (double e : {0.0, 0.3, 1.0})
        for (float n : {-0.9f, -0.1f, 0.0f, 0.4f, 1.3f})
            for (float er : {-0.5f, 0.8f}) {
                const double a = m.compose(e, n, er), b = densityTransfer(c, e, double(n), double(er), true);
                EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << a << " vs " << b;
            }
}
