/// @file test_suzanne.cpp  `voxnoise displace` on Blender 3.4's own Suzanne exports:
/// OBJ with UVs and normals (flat shaded: every corner splits), PLY (split at UV seams) and STL,
/// as export_suzanne.py wrote them (the ctest fixture; VOXNOISE_SUZANNE_DIR names its folder).
/// No seam opens, the surface stays as closed as it was, and the structure stays.
#include <voxnoise/io/mesh.h>

#include <gtest/gtest.h>

#include "cli_test_util.h"
#include "mesh_checks.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include <unistd.h>

namespace {

std::string suzanneDir()
{
    const char* d = std::getenv("VOXNOISE_SUZANNE_DIR");
    return d ? d : "";
}

size_t distinctPositions(const voxnoise::io::Mesh& m)
{
    const auto id = vmtest::positionIds(m);
    return *std::max_element(id.begin(), id.end()) + 1;
}

}  // namespace

class Suzanne : public ::testing::TestWithParam<std::string> {};

TEST_P(Suzanne, DisplacesWithoutCracks)
{
    const std::string ext = GetParam();
    ASSERT_FALSE(suzanneDir().empty()) << "VOXNOISE_SUZANNE_DIR is not set (ctest sets it)";
    const std::string in = suzanneDir() + "/suzanne" + ext;
    ASSERT_TRUE(std::filesystem::exists(in)) << in << " is missing: the fixture blender.ExportSuzanne did not run";
    std::string work = ::testing::TempDir() + "/voxnoise_suzanne" + ext.substr(1) + "_XXXXXX";  // not another user's
    ASSERT_NE(::mkdtemp(work.data()), nullptr) << work << ": " << std::strerror(errno);
    struct Remove {
        std::string dir;
        ~Remove() { std::error_code ec; std::filesystem::remove_all(dir, ec); }
    } remove{work};
    const std::string out = work + "/displaced" + ext;
    const auto r = vtest::runVoxnoise("displace --mesh " + in + " -o " + out + " --amplitude 0.05", work + "/");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto seen = voxnoise::io::readMesh(in), got = voxnoise::io::readMesh(out);
    // Suzanne has 507 vertices at 505 positions (two pairs coincide near the eyes).
    const size_t positions = distinctPositions(seen);
    EXPECT_EQ(positions, 505u);
    EXPECT_NE(r.out.find("505 positions (" + std::to_string(seen.points.size()) + " vertices"), std::string::npos) << r.out;
    ASSERT_EQ(got.triangles.size(), seen.triangles.size());
    EXPECT_EQ(got.triangles.size(), 968u);
    // Gap 0 at every position, and open edges only where the input has them (its eye rims).
    EXPECT_EQ(vmtest::outputPositionsPerGroup(seen, got), 1u);
    EXPECT_EQ(distinctPositions(got), positions);
    EXPECT_EQ(vmtest::openEdgesByPosition(got), vmtest::openEdgesByPosition(seen));
    EXPECT_GT(vmtest::largestCornerMove(seen, got), 0.005);
    if (ext == ".stl") return;
    ASSERT_EQ(seen.uvs.size(), seen.points.size()) << "Blender's default export has UVs";
    ASSERT_EQ(got.uvs.size(), got.points.size());
    ASSERT_EQ(got.normals.size(), got.points.size());
    // Blender writes Suzanne's quads as quads, and they come back as quads (a reader may split a
    // moved quad along the other diagonal, so the faces are compared, corner by corner).
    EXPECT_FALSE(seen.faceSizes.empty()) << "Blender's Suzanne has quads";
    EXPECT_EQ(got.faceSizes, seen.faceSizes);
    const auto cs = vmtest::faceCornerVertices(seen), cg = vmtest::faceCornerVertices(got);
    ASSERT_EQ(cg.size(), cs.size());
    for (size_t k = 0; k < cs.size(); ++k) ASSERT_EQ(got.uvs[cg[k]], seen.uvs[cs[k]]) << "face corner " << k;
    for (const auto& n : got.normals) EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-6);
    if (ext == ".ply") {
        EXPECT_EQ(got.points.size(), seen.points.size()) << "the PLY's vertices one for one";
    }
}

INSTANTIATE_TEST_SUITE_P(Exports, Suzanne, ::testing::Values(".obj", ".ply", ".stl"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param.substr(1); });
