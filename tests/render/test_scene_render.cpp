/// @file test_scene_render.cpp  Tests of scene_render.h's PNG output: VTK's pixels written by io::writePng, rows top to bottom.
#include "render_test_util.h"

#include <voxnoise/io/image.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <string>

namespace {

/// The mean colour of row @a y.
std::array<double, 3> rowMean(const voxnoise::io::Image& img, int y)
{
    std::array<double, 3> m{0, 0, 0};
    for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) m[size_t(c)] += img.rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4 + size_t(c)];
    for (double& v : m) v /= img.width;
    return m;
}

}  // namespace

TEST(ScenePng, TheSkyIsLightAtTheTopAndDarkAtTheBottom)
{
    const std::string dir = vrtest::testDir("scene_png");
    const std::string obj = dir + "/tetra.obj", png = dir + "/far.png";
    std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    // Seen from 200 units the mesh is a few pixels: the rows are the background gradient, from
    // Background (0.36, 0.55, 0.82) at the bottom to Background2 (0.78, 0.87, 0.97) at the top.
    const vrtest::Result r = vrtest::run("render --mesh " + obj + " -o " + png + " --size 64x48 --camera 35,20,200", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const voxnoise::io::Image img = voxnoise::io::readPng(png);  // libpng, not VTK's reader
    ASSERT_EQ(img.width, 64);
    ASSERT_EQ(img.height, 48);
    const auto top = rowMean(img, 0), bottom = rowMean(img, img.height - 1);
    EXPECT_NEAR(top[0], 0.78 * 255, 12);
    EXPECT_NEAR(top[2], 0.97 * 255, 12);
    EXPECT_NEAR(bottom[0], 0.36 * 255, 12);
    EXPECT_NEAR(bottom[2], 0.82 * 255, 12);
    for (size_t i = 3; i < img.rgba.size(); i += 4) ASSERT_EQ(img.rgba[i], 255) << "opaque";
}
