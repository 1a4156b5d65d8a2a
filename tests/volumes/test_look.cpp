/// @file test_look.cpp  The look figures of a frame (volumes/src/look_stats.h) for every example and the default: no plateau, no cut by the domain, no slab.
#include "volumes_test_util.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <gtest/gtest.h>

#include <string>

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
    const auto r = vntest::run("cloud -o " + (dir / "out") + " --frames 1", dir);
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
