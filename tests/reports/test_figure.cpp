/// @file test_figure.cpp  `voxnoise report figure` (report/figure.h): the gradients on a lattice plane, the slices' statistics, the files.
#include "report/figure.h"
#include "report/report_io.h"

#include <voxnoise/io/image.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace voxnoise::report;

namespace {

FigureOptions small()
{
    FigureOptions o;
    o.pixels = 64;
    return o;
}

const SliceStats& sliceOf(const FigureReport& r, const std::string& noise, bool integer)
{
    for (const SliceStats& s : r.slices)
        if (s.noise == noise && (s.z == std::floor(s.z)) == integer) return s;
    ADD_FAILURE() << noise;
    return r.slices.front();
}

}  // namespace

TEST(Figure, CornerGradientsProjectToOneLengthEdgeGradientsToTwo)
{
    const FigureReport r = runFigure(small());
    ASSERT_EQ(r.slices.size(), 8u);
    for (const char* n : {"modified perm289", "modified bbs61"}) {
        const SliceStats& s = sliceOf(r, n, true);
        EXPECT_EQ(s.latticePoints, 49u);  // the inner lattice points of 8 x 8 cells
        EXPECT_EQ(s.gradLengths, 1) << n;
        EXPECT_NEAR(s.gradMax / s.gradMin, 1.0, 1e-6) << n;
        EXPECT_EQ(s.axisAligned, 0.0) << n;
    }
    // Improved noise: (+-1, +-1, 0) -> length sqrt 2, (+-1, 0, +-1) and (0, +-1, +-1) -> the axis vectors.
    const SliceStats& im = sliceOf(r, "improved", true);
    EXPECT_EQ(im.gradLengths, 2);
    EXPECT_NEAR(im.gradMax / im.gradMin, std::sqrt(2.0), 1e-4);
    EXPECT_GT(im.axisAligned, 0.4);
    EXPECT_LT(im.axisAligned, 0.9);
    // Perlin 1985's random gradients: many lengths.
    EXPECT_GT(sliceOf(r, "perlin1985", true).gradLengths, 5);
    EXPECT_EQ(r.verdict.rfind("Borne out", 0), 0u) << r.verdict;
}

TEST(Figure, SliceStatisticsAreThoseOfTheirValues)
{
    const FigureReport r = runFigure(small());
    for (const SliceStats& s : r.slices) {
        SCOPED_TRACE(s.noise + " z " + std::to_string(s.z));
        ASSERT_EQ(s.values.size(), 64u * 64u);
        EXPECT_EQ(std::accumulate(s.histogram.begin(), s.histogram.end(), size_t(0)), s.samples);
        double sum = 0, sum2 = 0, lo = HUGE_VAL, hi = -HUGE_VAL;
        for (float v : s.values) {
            sum += v;
            sum2 += double(v) * v;
            lo = std::min(lo, double(v));
            hi = std::max(hi, double(v));
        }
        const double mean = sum / double(s.values.size());
        EXPECT_NEAR(s.mean, mean, 1e-6);
        EXPECT_NEAR(s.variance, sum2 / double(s.values.size()) - mean * mean, 1e-6);
        EXPECT_NEAR(s.minValue, lo, 1e-6);
        EXPECT_NEAR(s.maxValue, hi, 1e-6);
        EXPECT_GE(s.minValue, -1.0);
        EXPECT_LE(s.maxValue, 1.0);
        EXPECT_GT(s.variance, 0.005);  // a noise, not a constant, also on the lattice plane
    }
    ASSERT_EQ(r.modes.size(), 2u);
    for (const ModeDiff& d : r.modes) EXPECT_LT(d.maxAbs, 1e-12) << d.dims;  // factored is direct re-associated
}

TEST(Figure, CommandWritesThePictureAndTheNumbers)
{
    std::string t = "/tmp/voxnoise-test-figure-" + std::to_string(getpid()) + "-XXXXXX";
    const std::string dir = mkdtemp(t.data());
    const auto r = runProcess({VOXNOISE_EXE, "report", "figure", "-o", dir}, "");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("Borne out"), std::string::npos) << r.out;
    const voxnoise::io::Image img = voxnoise::io::readPng(dir + "/figure.png");
    // 256-pixel slices: labels of caps 12 pixels, a band of 4 caps and 2 gaps above, 9 caps left.
    const int cap = 12, head = 4 * cap + 2 * 8, left = 9 * cap;
    EXPECT_EQ(img.width, left + 4 * 256 + 5 * 8);
    EXPECT_EQ(img.height, head + 2 * (256 + 4 + 64) + 3 * 8);
    // Text in the title band, above each of the four columns and left of each row: dark pixels
    // where the picture itself is white.
    auto inked = [&](int x0, int y0, int x1, int y1) {
        int n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) n += img.rgba[(size_t(y) * size_t(img.width) + size_t(x)) * 4] < 100;
        return n;
    };
    EXPECT_GT(inked(0, 0, img.width, 2 * cap), 200) << "no title";
    for (int col = 0; col < 4; ++col) {
        const int x0 = left + 8 + col * (256 + 8);
        EXPECT_GT(inked(x0, 2 * cap, x0 + 256, head), 40) << "no name above column " << col;
    }
    for (int row = 0; row < 2; ++row) {
        const int y0 = head + 8 + row * (256 + 4 + 64 + 8);
        EXPECT_GT(inked(0, y0, left, y0 + 256), 20) << "no z left of row " << row;
    }
    std::ifstream f(dir + "/figure.md");
    std::stringstream md;
    md << f.rdbuf();
    EXPECT_NE(md.str().find("| modified bbs61 | 3 |"), std::string::npos) << md.str();
    EXPECT_NE(md.str().find("Direct against factored"), std::string::npos);
    std::remove((dir + "/figure.png").c_str());
    std::remove((dir + "/figure.md").c_str());
    rmdir(dir.c_str());
}
