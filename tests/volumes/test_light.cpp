/// @file test_light.cpp  The sun's transmittance bake (volumes/light.h): Beer-Lambert through a slab, shadows, the sparse march against a dense one, the shell, empty-space skipping, determinism, the `light` grid files.
#include "volumes_test_util.h"

#include <voxnoise/volumes/light.h>

#include <gtest/gtest.h>

#include <voxnoise/io/error.h>

#include <openvdb/openvdb.h>

#include <cmath>
#include <random>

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

/// The former dense bake, kept as the reference: the midpoint march over the array, density
/// trilinear and 0 outside the box, from sample (i, j, k), until T < 1e-6 or the ray leaves the box.
float denseMarch(const DenseVolume& v, const SunLight& sun, int i, int j, int k)
{
    double d[3];
    sunDirection(sun, d);
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    auto at = [&](int a, int b, int c) -> double {
        if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) return 0.0;
        return v.values[(size_t(c) * size_t(ny) + size_t(b)) * size_t(nx) + size_t(a)];
    };
    auto sampleAt = [&](double x, double y, double z) {
        const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
        const int i0 = int(fx), j0 = int(fy), k0 = int(fz);
        const double tx = x - fx, ty = y - fy, tz = z - fz;
        const double c00 = at(i0, j0, k0) * (1 - tx) + at(i0 + 1, j0, k0) * tx;
        const double c10 = at(i0, j0 + 1, k0) * (1 - tx) + at(i0 + 1, j0 + 1, k0) * tx;
        const double c01 = at(i0, j0, k0 + 1) * (1 - tx) + at(i0 + 1, j0, k0 + 1) * tx;
        const double c11 = at(i0, j0 + 1, k0 + 1) * (1 - tx) + at(i0 + 1, j0 + 1, k0 + 1) * tx;
        return float((c00 * (1 - ty) + c10 * ty) * (1 - tz) + (c01 * (1 - ty) + c11 * ty) * tz);
    };
    const double perStep = sun.extinction * v.spacing;
    double tau = 0;
    for (double s = 0.5;; s += 1.0) {
        const double x = i + s * d[0], y = j + s * d[1], z = k + s * d[2];
        if (x < -1 || y < -1 || z < -1 || x > nx || y > ny || z > nz) break;
        tau += perStep * sampleAt(x, y, z);
        if (tau > 13.8) break;
    }
    return float(std::exp(-tau));
}

/// Two noisy blobs with a gap between them, in a 48 x 40 x 36 array of spacing 0.05.
DenseVolume blobs()
{
    DenseVolume v;
    v.dims = {48, 40, 36};
    v.spacing = 0.05;
    v.voxelSize = 0.05;
    v.values.assign(48 * 40 * 36, 0.0f);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.6f, 1.0f);
    for (int k = 0; k < 36; ++k)
        for (int j = 0; j < 40; ++j)
            for (int i = 0; i < 48; ++i) {
                const double a = std::hypot(i - 12.0, j - 14.0, k - 12.0), b = std::hypot(i - 36.0, j - 26.0, k - 22.0);
                float& x = v.values[(size_t(k) * 40 + size_t(j)) * 48 + size_t(i)];
                if (a < 9.0 || b < 8.0) x = u(rng) * float(std::min(1.0, 0.3 * (9.0 - std::min(a, b + 1.0))));
            }
    return v;
}

bool nearDensity(const DenseVolume& v, int i, int j, int k)
{
    for (int c = k - 1; c <= k + 1; ++c)
        for (int b = j - 1; b <= j + 1; ++b)
            for (int a = i - 1; a <= i + 1; ++a) {
                if (a < 0 || b < 0 || c < 0 || a >= v.dims[0] || b >= v.dims[1] || c >= v.dims[2]) continue;
                if (v.values[(size_t(c) * size_t(v.dims[1]) + size_t(b)) * size_t(v.dims[0]) + size_t(a)] > 0.0f) return true;
            }
    return false;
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
    // The shell: the empty sample just behind the far cube lies in both cubes' shadow (half a
    // sample, 9 full, half a sample of each cube: tau = 2 * 0.1 * 20), not at T = 1 as the former
    // dense bake left it; the empty sample in front of the near cube sees the sun (its midpoint
    // sample lies between two empty samples).
    EXPECT_NEAR(t[row + 4], std::exp(-2.0 * 0.1 * 20.0), 1e-5);
    EXPECT_EQ(t[row + 50], 1.0f);
    EXPECT_EQ(t[row + 2], 1.0f);  // two samples away: not baked
}

// The march through the sparse tree (leaf-level DDA, empty space skipped) gives, on every sample
// it bakes, the bits of the dense march over the whole array; it bakes the samples with density
// and their one-sample shell, and leaves the rest at 1.  Oblique suns, including from below.
TEST(Light, SparseMarchEqualsTheDenseMarchBitForBit)
{
    const DenseVolume v = blobs();
    for (const SunLight sun : {SunLight{300, 35, 2.0}, SunLight{47, 62, 6.0}, SunLight{160, -20, 4.0}}) {
        LightBakeStats st;
        const std::vector<float> t = bakeTransmittance(v, sun, &st);
        uint64_t lit = 0, baked = 0, darker = 0;
        for (int k = 0; k < v.dims[2]; ++k)
            for (int j = 0; j < v.dims[1]; ++j)
                for (int i = 0; i < v.dims[0]; ++i) {
                    const size_t idx = (size_t(k) * size_t(v.dims[1]) + size_t(j)) * size_t(v.dims[0]) + size_t(i);
                    lit += v.values[idx] > 0.0f;
                    if (!nearDensity(v, i, j, k)) {
                        ASSERT_EQ(t[idx], 1.0f) << i << " " << j << " " << k;
                        continue;
                    }
                    ++baked;
                    const float ref = denseMarch(v, sun, i, j, k);
                    ASSERT_EQ(t[idx], ref) << i << " " << j << " " << k << " sun " << sun.azimuth;
                    darker += ref < 0.8f;
                }
        EXPECT_EQ(st.litVoxels, lit);
        EXPECT_EQ(st.litVoxels + st.shellVoxels, baked);
        EXPECT_GT(darker, baked / 10);  // the blobs do shadow themselves: the comparison says something
        EXPECT_GT(st.memoryBytes, 0u);
    }
}

// Empty space is skipped: two thin slabs 300 samples apart along the sun (+x).  A march from the
// far slab crosses the gap in DDA steps of 8-voxel leaves, not in 300 density lookups.
TEST(Light, EmptySpaceBetweenPiecesIsSkipped)
{
    DenseVolume v;
    v.dims = {320, 8, 8};
    v.spacing = 0.01;
    v.values.assign(320 * 8 * 8, 0.0f);
    for (int k = 0; k < 8; ++k)
        for (int j = 0; j < 8; ++j)
            for (int i : {4, 5, 310, 311}) v.values[(size_t(k) * 8 + size_t(j)) * 320 + size_t(i)] = 1.0f;
    const SunLight sun{90, 0, 100.0};  // one sample of density 1: optical depth 1
    LightBakeStats st;
    const std::vector<float> t = bakeTransmittance(v, sun, &st);
    EXPECT_EQ(st.litVoxels, 4u * 64u);
    // Per baked voxel: its own slab and the other's (a few samples each), plus the widened DDA
    // intervals (one 8-voxel leaf and a voxel either side, per slab): under 40 lookups; a dense
    // march from the far slab would take over 300.
    EXPECT_LT(double(st.steps) / double(st.litVoxels + st.shellVoxels), 40.0);
    for (int i : {4, 5, 3, 6}) {
        const size_t idx = (4 * 8 + 4) * 320 + size_t(i);
        EXPECT_EQ(t[idx], denseMarch(v, sun, i, 4, 4)) << i;
    }
    // Shadowed by the near slab across the gap: half a sample of its own slab, then 0.5 + 1 + 0.5.
    EXPECT_NEAR(t[(4 * 8 + 4) * 320 + 5], std::exp(-2.5), 1e-6);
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

// The full-resolution bake, file to file: the `light` grid holds, at the density grid's own voxels
// (with its transform), what the array bake gives on the same lattice; the shell is active too.
TEST(Light, TheFileBakeWritesTheLightGridAtTheDensityVoxels)
{
    vntest::TempDir dir;
    const DenseVolume v = blobs();
    openvdb::initialize();
    auto density = openvdb::FloatGrid::create(0.0f);
    density->setName("density");
    auto xf = openvdb::math::Transform::createLinearTransform(v.spacing);
    xf->postTranslate(openvdb::Vec3d(-1.0, 0.5, 2.0));
    density->setTransform(xf);
    {
        auto acc = density->getAccessor();
        for (int k = 0; k < v.dims[2]; ++k)
            for (int j = 0; j < v.dims[1]; ++j)
                for (int i = 0; i < v.dims[0]; ++i) {
                    const float x = v.values[(size_t(k) * size_t(v.dims[1]) + size_t(j)) * size_t(v.dims[0]) + size_t(i)];
                    if (x > 0.0f) acc.setValue(openvdb::Coord(i, j, k), x);
                }
    }
    const std::string in = dir / "density.vdb", out = dir / "light.vdb";
    openvdb::io::File(in).write({density});
    const SunLight sun{300, 35, 2.0};
    const LightBakeStats st = bakeLightGrid(in, "density", sun, out);
    LightBakeStats dense;
    const std::vector<float> t = bakeTransmittance(v, sun, &dense);
    EXPECT_EQ(st.litVoxels, dense.litVoxels);
    EXPECT_EQ(st.steps, dense.steps);
    const auto f = vntest::readVdb(out);
    ASSERT_TRUE(f.grids);
    ASSERT_EQ(f.grids->size(), 1u);
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>((*f.grids)[0]);
    ASSERT_TRUE(g);
    EXPECT_EQ(g->getName(), "light");
    EXPECT_EQ(g->activeVoxelCount(), openvdb::Index64(st.litVoxels + st.shellVoxels));
    EXPECT_NEAR(g->indexToWorld(openvdb::Coord(0, 0, 0))[0], -1.0, 1e-12);
    uint64_t inside = 0;
    for (auto it = g->tree().cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= v.dims[0] || c.y() >= v.dims[1] || c.z() >= v.dims[2]) continue;
        ++inside;
        ASSERT_EQ(*it, t[(size_t(c.z()) * size_t(v.dims[1]) + size_t(c.y())) * size_t(v.dims[0]) + size_t(c.x())]) << c;
    }
    EXPECT_EQ(inside, st.litVoxels + st.shellVoxels);  // the blobs keep off the array's faces
    // A missing grid is bad input that names the file and the grid.
    try {
        bakeLightGrid(in, "temperature", sun, dir / "x.vdb");
        FAIL() << "no throw";
    } catch (const voxnoise::io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("temperature"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("density.vdb"), std::string::npos) << e.what();
    }
}
