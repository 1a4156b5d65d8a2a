/// @file test_displace_points.cpp  Tests of displace.h's batch noise: atPoints() and DisplacementVolume equal at() bit for bit.
#include <voxnoise/volumes/displace.h>

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <random>
#include <vector>

using namespace voxnoise;

namespace {

std::vector<volumes::Displacement> displacements()
{
    std::vector<volumes::Displacement> r;
    for (int k = 0; k < 4; ++k) {
        volumes::Displacement d;
        d.frequency = k == 0 ? 1.0 : 0.37 * k;
        d.offset = {0.3 * k, -1.7, 2.5 * k, 0.25};
        d.amplitude = 0.05 + 0.1 * k;
        d.fractal.kind = k == 2 ? noise::FractalKind::Ridged : (k == 3 ? noise::FractalKind::None : noise::FractalKind::Fbm);
        d.fractal.octaves = 4 + k;
        d.noise.hash = k == 1 ? noise::Hash::Pcg : noise::Hash::Bbs61;
        d.animated = k % 2 == 1;
        d.w = 1.75 * k;
        r.push_back(d);
    }
    return r;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(DisplacePoints, AtPointsEqualsAt)
{
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(-50.0, 50.0), big(-1e9, 1e9);
    std::vector<std::array<double, 3>> pts(3001);  // more than one chunk, a partial one
    for (size_t i = 0; i < pts.size(); ++i)
        for (double& x : pts[i]) x = i % 11 == 5 ? big(rng) : u(rng);
    for (const volumes::Displacement& d : displacements()) {
        const noise::Fractal f = d.makeFractal();
        std::vector<double> got(pts.size(), -1.0);
        d.atPoints(pts.data(), pts.size(), f, got.data());
        size_t bad = 0;
        for (size_t i = 0; i < pts.size(); ++i) bad += !sameBits(got[i], d.at(pts[i], f));
        EXPECT_EQ(bad, 0u) << "animated " << d.animated << " frequency " << d.frequency;
    }
}

TEST(DisplacePoints, VolumeVoxelsHoldAt)
{
    // Sampled at voxel centres (h = 1/4: index = world / h exactly), the trilinear sample is the
    // voxel itself, which must be float(at(centre)).
    const double h = 0.25;
    for (const volumes::Displacement& d : displacements()) {
        const volumes::DisplacementVolume vol(d, {-1.0, -0.5, 0.0}, {1.0, 0.75, 1.5}, h);
        const noise::Fractal f = d.makeFractal();
        size_t bad = 0, count = 0;
        for (int x = -4; x <= 4; ++x)
            for (int y = -2; y <= 3; ++y)
                for (int z = 0; z <= 6; ++z) {
                    const std::array<double, 3> p{x * h, y * h, z * h};
                    bad += !sameBits(vol.sample(p), double(float(d.at(p, f))));
                    ++count;
                }
        EXPECT_EQ(bad, 0u) << "of " << count << " voxels, animated " << d.animated;
    }
}
