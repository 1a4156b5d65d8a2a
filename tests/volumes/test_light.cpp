/// @file test_light.cpp  The sun's transmittance bake (volumes/light.h): Beer-Lambert through a slab, shadows, determinism, the `light` grid file.
#include "volumes_test_util.h"

#include <voxnoise/volumes/light.h>

#include <gtest/gtest.h>

#include <cmath>

using namespace voxnoise::volumes;

namespace {

/// A 20 x 20 x 40 volume of spacing 0.05 holding density @a rho where z index >= 10 (a slab 30
/// samples thick under the top), 0 below.
DenseVolume slab(float rho)
{
    DenseVolume v;
    v.dims = {20, 20, 40};
    v.spacing = 0.05;
    v.voxelSize = 0.05;
    v.values.assign(20 * 20 * 40, 0.0f);
    for (int k = 10; k < 40; ++k)
        for (int j = 0; j < 20; ++j)
            for (int i = 0; i < 20; ++i) v.values[(size_t(k) * 20 + size_t(j)) * 20 + size_t(i)] = rho;
    return v;
}

}  // namespace

TEST(Light, SunDirectionFollowsTheCameraConvention)
{
    double d[3];
    sunDirection(SunLight{0, 0, 1}, d);  // azimuth 0: towards -y (the camera's default side)
    EXPECT_NEAR(d[0], 0, 1e-12);
    EXPECT_NEAR(d[1], -1, 1e-12);
    sunDirection(SunLight{90, 0, 1}, d);
    EXPECT_NEAR(d[0], 1, 1e-12);
    sunDirection(SunLight{0, 90, 1}, d);
    EXPECT_NEAR(d[2], 1, 1e-12);
}

TEST(Light, BeerLambertThroughASlab)
{
    // The sun overhead: the march from sample k takes its midpoints at k + 0.5, ..., 39.5: full
    // density rho between samples of the slab, rho / 2 between the top sample and the empty
    // outside; so tau = extinction * rho * spacing * ((39 - k) + 0.5).
    const float rho = 0.8f;
    const DenseVolume v = slab(rho);
    const SunLight sun{0, 90, 3.0};
    LightBakeStats st;
    const std::vector<float> t = bakeTransmittance(v, sun, &st);
    EXPECT_EQ(st.litVoxels, 20u * 20u * 30u);
    for (int k = 10; k < 40; ++k) {
        const int above = 39 - k;  // full samples between this one and the top sample
        const double tau = 3.0 * rho * 0.05 * (above + 0.5);
        const float got = t[(size_t(k) * 20 + 10) * 20 + 10];
        EXPECT_NEAR(got, std::exp(-tau), 1e-5 + 1e-3 * std::exp(-tau)) << "k " << k;
    }
    // Empty samples are not baked (T = 1), and deeper is darker.
    EXPECT_EQ(t[(5 * 20 + 10) * 20 + 10], 1.0f);
    EXPECT_LT(t[(12 * 20 + 10) * 20 + 10], t[(30 * 20 + 10) * 20 + 10]);
    // No extinction: no shadow.
    for (float x : bakeTransmittance(v, SunLight{0, 90, 0.0})) EXPECT_EQ(x, 1.0f);
}

TEST(Light, ABlockerCastsAShadowTowardsTheSunsOtherSide)
{
    // Two cubes on the x axis, the sun at +x (azimuth 90, elevation 0): the cube further from the
    // sun lies in the other's shadow, the near one does not.
    DenseVolume v;
    v.dims = {60, 10, 10};
    v.spacing = 0.1;
    v.values.assign(60 * 10 * 10, 0.0f);
    auto put = [&](int i0, int i1) {
        for (int k = 2; k < 8; ++k)
            for (int j = 2; j < 8; ++j)
                for (int i = i0; i < i1; ++i) v.values[(size_t(k) * 10 + size_t(j)) * 60 + size_t(i)] = 1.0f;
    };
    put(5, 15);   // far from the sun
    put(40, 50);  // near the sun
    const std::vector<float> t = bakeTransmittance(v, SunLight{90, 0, 2.0});
    const size_t row = (5 * 10 + 5) * 60;
    // The near cube's sunny face: half a sample of density 1 (the midpoint between it and the outside).
    EXPECT_NEAR(t[row + 49], std::exp(-2.0 * 0.1 * 0.5), 1e-5);
    // The far cube's sunny face: its own half sample, then the near cube's 10 samples (9 full, 2 halves).
    EXPECT_NEAR(t[row + 14], std::exp(-2.0 * 0.1 * 10.5), 1e-5);
    EXPECT_LT(t[row + 14], 0.2 * t[row + 49]);
    // The same bits for any thread count: each voxel's march is its own (bake twice).
    EXPECT_EQ(t, bakeTransmittance(v, SunLight{90, 0, 2.0}));
}

TEST(Light, TheLightGridFileHoldsTheBake)
{
    vntest::TempDir dir;
    DenseVolume v = slab(0.5f);
    v.origin = {1.0, 2.0, 3.0};
    const std::vector<float> t = bakeTransmittance(v, SunLight{0, 90, 2.0});
    writeLightGrid(dir / "light.vdb", v, t);
    const auto f = vntest::readVdb(dir / "light.vdb");
    ASSERT_TRUE(f.grids);
    ASSERT_EQ(f.grids->size(), 1u);
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>((*f.grids)[0]);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->getName(), "light");
    EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(20 * 20 * 30));
    EXPECT_EQ(g->tree().getValue(openvdb::Coord(10, 10, 20)), t[(20 * 20 + 10) * 20 + 10]);
    const openvdb::Vec3d w = g->indexToWorld(openvdb::Coord(0, 0, 0));
    EXPECT_NEAR(w[0], 1.0, 1e-12);
    EXPECT_NEAR(w[2], 3.0, 1e-12);
}
