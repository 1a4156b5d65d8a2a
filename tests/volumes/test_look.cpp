/// @file test_look.cpp  The look figures of a frame (volumes/src/look_stats.h) for every example and the default: no plateau, no cut by the domain, no slab.
#include "volumes_test_util.h"
#include "look_stats.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <fstream>
#include <random>
#include <vector>
#include <limits>
#include <set>
#include <string>
#include <utility>

using namespace voxnoise::volumes;

namespace {

/// The scene at twice its voxel size (an eighth of the voxels: the test stays fast; the shape,
/// the transfer and the fade width in voxels are the same).
Scene coarse(Scene s)
{
    s.voxelSize *= 2;
    return s;
}

void expectLooksLikeACloud(const FrameStats& st)
{
    ASSERT_GT(st.activeVoxels, 1000u);
    // At most 5% of the active voxels within 1e-3 of the top value (a clamp gave 39-46%).
    EXPECT_LE(double(st.maxValueVoxels), 0.05 * double(st.activeVoxels)) << st.maxValueVoxels << " of " << st.activeVoxels;
    EXPECT_EQ(st.boundaryVoxels, 0u);  // the domain box cuts nothing
    EXPECT_GT(st.outlineCover, 0.0);
    EXPECT_LE(st.outlineCover, 0.90);  // seen from above, not a slab
}

}  // namespace

TEST(Look, EveryExampleAndTheDefaultLookLikeClouds)
{
    {
        SCOPED_TRACE("default");
        expectLooksLikeACloud(fillFrame(coarse(defaultScene()), 1));
    }
    for (const char* name : {"cumulus", "stratus", "loop", "wispy"}) {
        SCOPED_TRACE(name);
        const std::string path = std::string(VOXNOISE_SOURCE_DIR) + "/examples/" + name + ".json";
        const Scene s = parseScene(vntest::slurp(path), path);
        for (int frame : {1, 24}) expectLooksLikeACloud(fillFrame(coarse(s), frame));
    }
}

TEST(Look, TheFiguresSeeASlabAndAShapeLargerThanTheDomain)
{
    // A box as wide as the domain (the old stratus): seen from above it fills its rectangle, and
    // the domain fade still leaves its boundary voxels empty.
    const Scene slab = parseScene(R"({"domain": {"min": [-2, -2, 0], "max": [2, 2, 1], "voxelSize": 0.05},
        "fractal": {"kind": "fbm", "octaves": 3}, "animation": {"frames": [1, 1]},
        "shape": {"type": "box", "center": [0, 0, 0.5], "size": [6, 6, 0.5], "falloff": 0.2, "height": {"enabled": false}},
        "density": {"amplitude": 1.0, "coverage": 1.6, "erosion": 0}})", "slab.json");
    const FrameStats st = fillFrame(slab, 1);
    ASSERT_GT(st.activeVoxels, 1000u);
    EXPECT_GT(st.outlineCover, 0.95);
    EXPECT_EQ(st.boundaryVoxels, 0u);
    EXPECT_LE(double(st.maxValueVoxels), 0.05 * double(st.activeVoxels));
}

TEST(Look, TheFrameLinePrintsTheFigures)
{
    vntest::TempDir dir;
    const auto r = vntest::run("cloud -o " + (dir / "out") + " --frames 1 --verbose", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("frame 1 look: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("% of active voxels at the top value (within 1e-3), 0 boundary voxels above 1e-3, outline from above "),
              std::string::npos)
        << r.out;
}

TEST(Look, WispyKeepsEveryOctaveItAsksFor)
{
    // examples/wispy.json says its voxels keep 3 octaves of the base noise and 2 of the erosion
    // noise: the band limit drops none of those it asks for (it asked for 7 and got "3 of 7, 4 dropped").
    const std::string path = std::string(VOXNOISE_SOURCE_DIR) + "/examples/wispy.json";
    const Scene s = parseScene(vntest::slurp(path), path);
    Scene one = s;
    one.domainMax = {0.2, 0.2, 0.2};  // the octave counts do not depend on the domain: a small one
    one.domainMin = {-0.2, -0.2, -0.2};
    const FrameStats st = fillFrame(one, 1);
    EXPECT_EQ(st.octavesRequested, 3);
    EXPECT_EQ(st.octaves, st.octavesRequested);
    EXPECT_EQ(st.erosionOctavesRequested, 2);
    EXPECT_EQ(st.erosionOctaves, st.erosionOctavesRequested);
}

namespace {

/// The three figures again, from a frame file read back with OpenVDB (tiles made voxels): what
/// the fill's LookAccumulator must give, though it sees the leaves only while they are made.
FrameStats figuresOfFile(const std::string& file, const Scene& s)
{
    const vntest::VdbFile f = vntest::readVdb(file);
    openvdb::FloatGrid::Ptr g = f.density->deepCopy();
    g->tree().voxelizeActiveTiles();
    const IndexBox box = domainIndexBox(s);
    float top = -std::numeric_limits<float>::infinity();
    for (auto it = g->cbeginValueOn(); it; ++it) top = std::max(top, *it);
    FrameStats st;
    std::set<std::pair<int, int>> columns;
    for (auto it = g->cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        st.maxValueVoxels += *it >= top - 1e-3f ? 1 : 0;
        bool face = false;
        for (int a = 0; a < 3; ++a) face = face || c[a] == box.lo[size_t(a)] || c[a] == box.hi[size_t(a)];
        st.boundaryVoxels += face && *it > 1e-3f ? 1 : 0;
        columns.insert({c.x(), c.y()});
    }
    int x0 = INT32_MAX, x1 = INT32_MIN, y0 = INT32_MAX, y1 = INT32_MIN;
    for (const auto& [x, y] : columns) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    st.outlineCover = columns.empty() ? -1 : double(columns.size()) / (double(x1 - x0 + 1) * double(y1 - y0 + 1));
    return st;
}

}  // namespace

TEST(Look, TheFillsFiguresAreThoseOfTheFileItWrites)
{
    // The default, and a cloud so dense that its core saturates to one float value (a plateau: many
    // voxels at the top, constant leaves stored as tiles), at a coarse voxel size.
    const char* scenes[] = {
        R"({"domain": {"voxelSize": 0.04}, "animation": {"frames": [1, 1]}})",
        R"({"domain": {"voxelSize": 0.04}, "animation": {"frames": [1, 1]}, "density": {"amplitude": 100.0, "remap": [0.0, 0.0001]}})",
    };
    for (const char* text : scenes) {
        SCOPED_TRACE(text);
        vntest::TempDir dir;
        const std::string scenePath = dir / "scene.json";
        std::ofstream(scenePath) << text;
        const auto r = vntest::run("cloud " + scenePath + " -o " + (dir / "out") + " --frames 1 --quiet", dir);
        ASSERT_EQ(r.code, 0) << r.err;
        const Scene s = parseScene(text, "scene.json");
        const FrameStats fill = fillFrame(s, 1);
        const FrameStats file = figuresOfFile(dir / "out/cloud_0001.vdb", s);
        ASSERT_GT(fill.activeVoxels, 1000u);
        EXPECT_EQ(fill.maxValueVoxels, file.maxValueVoxels);
        EXPECT_EQ(fill.boundaryVoxels, file.boundaryVoxels);
        EXPECT_EQ(fill.outlineCover, file.outlineCover);
    }
}

TEST(Look, TheLeafFiguresEqualAVoxelByVoxelCount)
{
    // LookAccumulator::addLeaf against the figures' definitions counted voxel by voxel, on leaves
    // that cross every face of a small domain (the fill's fade keeps real frames' faces empty,
    // so only this exercises the boundary count), with plateaus near the top.
    IndexBox domain;
    domain.lo = {-5, 3, 0};
    domain.hi = {20, 18, 11};
    std::mt19937 rng(14);
    std::uniform_int_distribution<int> coord(-12, 24), coin(0, 3);
    std::uniform_real_distribution<float> value(0.0f, 1.0f);
    LookAccumulator look(domain);
    uint64_t boundary = 0;
    std::vector<float> actives;
    std::set<std::pair<int64_t, int64_t>> columns;
    for (int leaf = 0; leaf < 400; ++leaf) {
        const openvdb::Coord o(coord(rng), coord(rng), coord(rng));
        float values[512];
        uint8_t on[512];
        for (int v = 0; v < 512; ++v) {
            const int64_t c[3] = {int64_t(o.x()) + (v >> 6), int64_t(o.y()) + ((v >> 3) & 7), int64_t(o.z()) + (v & 7)};
            bool inside = true;
            for (int a = 0; a < 3; ++a) inside = inside && c[a] >= domain.lo[size_t(a)] && c[a] <= domain.hi[size_t(a)];
            on[v] = inside && coin(rng) != 0 ? 1 : 0;
            const int kind = coin(rng);
            values[v] = on[v] ? (kind == 0 ? 0.5e-3f : kind == 1 ? 0.9995f : value(rng)) : 0.0f;
            if (!on[v]) continue;
            actives.push_back(values[v]);
            bool face = false;
            for (int a = 0; a < 3; ++a) face = face || c[a] == domain.lo[size_t(a)] || c[a] == domain.hi[size_t(a)];
            boundary += face && values[v] > 1e-3f ? 1 : 0;
            columns.insert({c[0], c[1]});
        }
        look.addLeaf(o, values, on);
    }
    ASSERT_FALSE(actives.empty());
    const float top = *std::max_element(actives.begin(), actives.end());
    uint64_t atTop = 0;
    for (float x : actives) atTop += x >= top - 1e-3f ? 1 : 0;
    int64_t x0 = INT64_MAX, x1 = INT64_MIN, y0 = INT64_MAX, y1 = INT64_MIN;
    for (const auto& [x, y] : columns) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
    FrameStats st;
    look.finish(top, st);
    EXPECT_GT(boundary, 100u);
    EXPECT_EQ(st.boundaryVoxels, boundary);
    EXPECT_GT(atTop, 100u);
    EXPECT_EQ(st.maxValueVoxels, atTop);
    EXPECT_DOUBLE_EQ(st.outlineCover, double(columns.size()) / (double(x1 - x0 + 1) * double(y1 - y0 + 1)));
}
