/// @file test_scene_render.cpp  Tests of scene_render.h's PNG output: VTK's pixels written by io::writePng, rows top to bottom.
#include "render_test_util.h"

#include <voxnoise/io/image.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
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

namespace {

/// Mean luminance (0..255) of the columns [x0, x1) over the rows [y0, y1).
double bandLuminance(const voxnoise::io::Image& img, int x0, int x1, int y0, int y1)
{
    double sum = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const uint8_t* p = &img.rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4];
            sum += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
        }
    return sum / double((x1 - x0) * (y1 - y0));
}

}  // namespace

TEST(ScenePng, TheLitCloudIsBrighterOnItsSunnySide)
{
    // A dense sphere seen from -y (camera azimuth 0, elevation 0); the sun at +x (azimuth 90,
    // elevation 0) lights the right half, the left half lies in the sphere's own shadow. The sky
    // gradient is vertical, so the two bands of the same rows see the same background: the
    // difference is the light.
    const std::string dir = vrtest::testDir("lit");
    const std::string scene = dir + "/ball.json";
    std::ofstream(scene) << R"({"domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.05},
        "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "falloff": 0.3, "height": {"enabled": false}},
        "fractal": {"octaves": 2}, "density": {"coverage": 2.0, "erosion": 0}, "animation": {"frames": [1, 1]}})";
    ASSERT_EQ(vrtest::run("cloud " + scene + " -o " + dir + "/out --quiet", dir).code, 0);
    const std::string vdb = dir + "/out/cloud_0001.vdb";
    const std::string view = " --size 160x120 --camera 0,0";
    const vrtest::Result lit = vrtest::run("render " + vdb + " -o " + dir + "/lit.png" + view + " --sun 90,0 --extinction 3", dir);
    ASSERT_EQ(lit.code, 0) << lit.err;
    EXPECT_NE(lit.out.find("ns per voxel"), std::string::npos) << lit.out;
    const vrtest::Result flat = vrtest::run("render " + vdb + " -o " + dir + "/flat.png" + view, dir);
    ASSERT_EQ(flat.code, 0) << flat.err;
    const voxnoise::io::Image a = voxnoise::io::readPng(dir + "/lit.png"), b = voxnoise::io::readPng(dir + "/flat.png");
    // The sphere's image spans about x 50..110, y 30..90 (radius 1 at distance 3.4 x 1.08 in a
    // 30-degree view): bands a sixth of the width either side of the centre, the middle rows.
    const double litSun = bandLuminance(a, 90, 104, 50, 70), litShadow = bandLuminance(a, 56, 70, 50, 70);
    const double flatRight = bandLuminance(b, 90, 104, 50, 70), flatLeft = bandLuminance(b, 56, 70, 50, 70);
    std::printf("lit: sunny side %.1f, shadow side %.1f; unlit: right %.1f, left %.1f (luminance, 0..255)\n", litSun, litShadow,
                flatRight, flatLeft);
    EXPECT_GT(litSun, litShadow + 35.0);  // the stated margin: 35 of 255 (measured 182 against 137 on llvmpipe)
    EXPECT_LT(std::fabs(flatRight - flatLeft), 10.0);  // without the sun the two sides match (250, 251)
}

TEST(ScenePng, CyclesWithoutBlenderSaysSoAndExitsOne)
{
    const std::string dir = vrtest::testDir("cycles_none");
    const std::string scene = dir + "/ball.json";
    std::ofstream(scene) << R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.1},
        "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.8, "height": {"enabled": false}}, "animation": {"frames": [1, 1]}})";
    ASSERT_EQ(vrtest::run("cloud " + scene + " -o " + dir + "/out --quiet", dir).code, 0);
    setenv("VOXNOISE_BLENDER", "/nonexistent/blender", 1);
    const vrtest::Result r = vrtest::run("render " + dir + "/out/cloud_0001.vdb -o " + dir + "/c.png --engine cycles", dir);
    unsetenv("VOXNOISE_BLENDER");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("--engine cycles needs Blender 3.4"), std::string::npos) << r.err;
    EXPECT_FALSE(std::ifstream(dir + "/c.png").good());  // nothing written
    // A misspelt engine is bad usage.
    EXPECT_EQ(vrtest::run("render " + dir + "/out/cloud_0001.vdb --engine povray", dir).code, 2);
}
