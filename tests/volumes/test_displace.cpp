/// @file test_displace.cpp  volumes/displace.h on the vertex path: vertices at one position move as
/// one point (no seam opens), normals by corner angle, the structure kept, the up-axis frames.
///
/// The meshes are made here with the splits that real files have: a cube with a UV
/// square per face and a normal per face (24 vertices at 8 positions), and a UV sphere with its
/// seam (a column of vertices twice, u = 0 and u = 1) and a pole vertex per segment.  Blender's
/// Suzanne is checked in tests/blender/check_displace.py.
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>

#include <gtest/gtest.h>

#include "mesh_checks.h"

#include <cmath>
#include <set>

using voxnoise::volumes::TriMesh;
namespace vol = voxnoise::volumes;
using vmtest::cubeWithFaceUvs;
using vmtest::uvSphere;

namespace {

vol::Displacement strongNoise()
{
    vol::Displacement d = vol::Displacement::fromScene(vol::defaultScene(), 0.2, 1);
    d.frequency = 1.7;
    return d;
}

}  // namespace

TEST(DisplaceMesh, TestMeshesHaveTheSplitsOfRealFiles)
{
    const TriMesh cube = cubeWithFaceUvs();
    EXPECT_EQ(cube.points.size(), 24u);
    EXPECT_EQ(vol::groupByPosition(cube).size(), 8u);
    EXPECT_EQ(vmtest::openEdgesByPosition(cube), 0u);
    EXPECT_GT(vol::countNonManifoldEdges(cube), 0u) << "by vertex index the cube is 6 separate squares";
    const TriMesh s = uvSphere(12, 24);
    // 11 inner rings of 25 columns (the seam column twice) and 24 copies of each pole.
    EXPECT_EQ(s.points.size(), 11u * 25u + 2u * 24u);
    EXPECT_EQ(vol::groupByPosition(s).size(), 11u * 24u + 2u);
    EXPECT_EQ(vmtest::openEdgesByPosition(s), 0u);
}

TEST(DisplaceMesh, CornerAngleNormalsIgnoreHowFacesAreSplit)
{
    // A cube corner sees three faces at 90 degrees each, however each square is cut into two
    // triangles: the normal is the diagonal.  (By area, the corner touched by both triangles of
    // a square would weigh that face twice.)
    const TriMesh cube = cubeWithFaceUvs();
    const auto g = vol::groupByPosition(cube);
    const auto n = vol::positionNormals(cube, g);
    for (size_t i = 0; i < g.size(); ++i)
        for (int a = 0; a < 3; ++a)
            EXPECT_NEAR(n[i][size_t(a)], g.positions[i][size_t(a)] / std::sqrt(3.0), 1e-15) << "corner " << i;
}

TEST(DisplaceMesh, NoSeamOpensOnTheCubeAndTheUvSphere)
{
    for (const TriMesh& in : {cubeWithFaceUvs(), uvSphere(12, 24)}) {
        TriMesh out = in;
        vol::VertexDisplaceStats st;
        vol::displaceVertices(out, strongNoise(), &st);
        EXPECT_EQ(st.positions, vol::groupByPosition(in).size());
        EXPECT_GT(st.dMax - st.dMin, 0.01) << "the noise must move the points apart, or the check is empty";
        // Every group of input vertices at one position has exactly one output position.
        EXPECT_EQ(vmtest::outputPositionsPerGroup(in, out), 1u);
        EXPECT_EQ(vmtest::openEdgesByPosition(out), 0u) << "watertight as the input was";
        // The structure: vertices, triangles, UVs as they were; normals present and unit.
        ASSERT_EQ(out.points.size(), in.points.size());
        EXPECT_EQ(out.triangles, in.triangles);
        EXPECT_EQ(out.uvs, in.uvs);
        ASSERT_EQ(out.normals.size(), out.points.size());
        for (const auto& v : out.normals) EXPECT_NEAR(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 1.0, 1e-12);
        // One normal per position: the split normals of the input are one smooth normal now.
        const auto g = vol::groupByPosition(out);
        std::vector<std::set<std::array<double, 3>>> normalsAt(g.size());
        for (size_t i = 0; i < out.points.size(); ++i) normalsAt[g.groupOf[i]].insert(out.normals[i]);
        for (const auto& s : normalsAt) EXPECT_EQ(s.size(), 1u);
    }
}

TEST(DisplaceMesh, PointsMoveAlongTheirNormalByTheNoise)
{
    const TriMesh in = uvSphere(10, 20);
    TriMesh out = in;
    const vol::Displacement disp = strongNoise();
    const auto d = vol::displaceVertices(out, disp);
    const auto g = vol::groupByPosition(in);
    const auto n = vol::positionNormals(in, g);
    const auto f = disp.makeFractal();
    for (size_t i = 0; i < in.points.size(); ++i) {
        // The batch path's value is at()'s, the point evaluator's double sum times the amplitude.
        const auto& p = in.points[i];
        EXPECT_EQ(d[i], disp.at(p, f)) << "vertex " << i;
        for (int a = 0; a < 3; ++a)
            EXPECT_EQ(out.points[i][size_t(a)], p[size_t(a)] + d[i] * n[g.groupOf[i]][size_t(a)]) << "vertex " << i;
    }
}

TEST(DisplaceMesh, BatchDisplacementIsTheSameForAnyChunking)
{
    // 10,000 points: three chunks of the parallel loop, the last one partial.
    const vol::Displacement disp = strongNoise();
    const auto f = disp.makeFractal();
    std::vector<double> xyz(3 * 10000);
    for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = std::sin(double(i) * 0.37) * 3.0;
    std::vector<double> all(10000), one(1);
    vol::displacementAt(disp, f, xyz.data(), 10000, all.data());
    for (size_t i = 0; i < 10000; i += 97) {
        vol::displacementAt(disp, f, xyz.data() + 3 * i, 1, one.data());
        EXPECT_EQ(one[0], all[i]) << "point " << i;
    }
}

TEST(DisplaceMesh, UpAxisFramesAreExactAndTurnYUpIntoZUp)
{
    EXPECT_EQ(vol::conventionalUpAxis("a/suzanne.OBJ"), vol::UpAxis::Y);
    EXPECT_EQ(vol::conventionalUpAxis("x.glb"), vol::UpAxis::Y);
    EXPECT_EQ(vol::conventionalUpAxis("x.ply"), vol::UpAxis::Z);
    EXPECT_EQ(vol::conventionalUpAxis("x.stl"), vol::UpAxis::Z);
    TriMesh m = uvSphere(6, 12);
    const TriMesh before = m;
    m.points[0] = {0.25, 1.5, -0.75};  // a Y-up file's point: 1.5 up, 0.75 along -z (Blender's +y)
    const auto p = m.points[0];
    vol::toSceneFrame(m, vol::UpAxis::Y);
    EXPECT_EQ(m.points[0], (std::array<double, 3>{0.25, 0.75, 1.5})) << "the Blender point, z up";
    vol::fromSceneFrame(m, vol::UpAxis::Y);
    EXPECT_EQ(m.points[0], p);
    m.points[0] = before.points[0];
    EXPECT_EQ(m.points, before.points);
    EXPECT_EQ(m.normals, before.normals);
}

TEST(DisplaceMesh, IsolatedAndDegeneratePointsStayPut)
{
    TriMesh m = cubeWithFaceUvs();
    m.points.push_back({5, 5, 5});  // used by no triangle
    m.uvs.push_back({0, 0});
    m.normals.push_back({0, 0, 1});
    m.points.push_back({1, 1, 1});  // a degenerate triangle at a cube corner
    m.uvs.push_back({0, 0});
    m.normals.push_back({0, 0, 1});
    const uint32_t c = uint32_t(m.points.size() - 1);
    m.triangles.push_back({c, c, c});
    TriMesh out = m;
    vol::displaceVertices(out, strongNoise());
    EXPECT_EQ(out.points[c - 1], m.points[c - 1]) << "no face gives it a direction";
    EXPECT_EQ(vmtest::outputPositionsPerGroup(m, out), 1u) << "the degenerate corner moves with the cube's corner";
}

TEST(DisplaceMesh, HardEdgesStayHardWhenAsked)
{
    // The cube's corners have three normals (hard edges): kept apart, each vertex's normal is that
    // of its own (moved) square; the UV sphere's seam has one normal per position: still smooth.
    const TriMesh cube = cubeWithFaceUvs();
    TriMesh out = cube;
    vol::displaceVertices(out, strongNoise(), nullptr, true);
    EXPECT_EQ(vmtest::outputPositionsPerGroup(cube, out), 1u) << "the positions stay shared";
    const auto g = vol::groupByPosition(out);
    std::vector<std::set<std::array<double, 3>>> normalsAt(g.size());
    for (size_t i = 0; i < out.points.size(); ++i) normalsAt[g.groupOf[i]].insert(out.normals[i]);
    for (const auto& s : normalsAt) EXPECT_EQ(s.size(), 3u) << "three faces meet at each corner";
    for (size_t t = 0; t < out.triangles.size(); ++t) {
        // The moved square is nearly flat: its vertices' normals are within a few degrees of the
        // triangle's own normal, and far from the smooth corner normal (55 degrees away).
        const auto& a = out.points[out.triangles[t][0]];
        const auto& b = out.points[out.triangles[t][1]];
        const auto& c = out.points[out.triangles[t][2]];
        const std::array<double, 3> u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        std::array<double, 3> n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (double& x : n) x /= len;
        for (uint32_t k : out.triangles[t]) {
            const auto& m = out.normals[k];
            EXPECT_GT(m[0] * n[0] + m[1] * n[1] + m[2] * n[2], 0.95) << "triangle " << t;
        }
    }
    const TriMesh s = uvSphere(12, 24);
    TriMesh smooth = s;
    vol::displaceVertices(smooth, strongNoise(), nullptr, true);
    const auto gs = vol::groupByPosition(smooth);
    std::vector<std::set<std::array<double, 3>>> at(gs.size());
    for (size_t i = 0; i < smooth.points.size(); ++i) at[gs.groupOf[i]].insert(smooth.normals[i]);
    for (const auto& n : at) EXPECT_EQ(n.size(), 1u) << "a UV seam with one normal is no hard edge";
}

TEST(DisplaceMesh, SubdividedSeamsStayClosed)
{
    // subdivide() gives each side of a seam midpoints of its own (their UVs differ), at the same
    // position: bit-identical sums, so they are one point for the displacement.
    for (TriMesh in : {cubeWithFaceUvs(), uvSphere(6, 12)}) {
        vol::subdivide(in, 2);
        EXPECT_EQ(vmtest::openEdgesByPosition(in), 0u);
        TriMesh out = in;
        vol::displaceVertices(out, strongNoise());
        EXPECT_EQ(vmtest::outputPositionsPerGroup(in, out), 1u);
        EXPECT_EQ(vmtest::openEdgesByPosition(out), 0u);
    }
}

TEST(DisplaceMesh, QuadsAndColoursGoThroughTheVertexPath)
{
    // The cube's faces as the quads a file gives (io::Mesh::faceSizes), and a colour per vertex.
    TriMesh in = cubeWithFaceUvs();
    for (uint32_t f = 0; f < 6; ++f) {
        in.faceSizes.push_back(4);
        for (uint32_t k = 0; k < 4; ++k) in.faceCorners.push_back(4 * f + k);
    }
    for (size_t i = 0; i < in.points.size(); ++i) in.colors.push_back({float(i) / 24.0f, 0.5f, 1.0f, 1.0f});
    TriMesh out = in;
    vol::displaceVertices(out, strongNoise());
    EXPECT_EQ(out.faceSizes, in.faceSizes) << "the quads stay quads";
    EXPECT_EQ(out.faceCorners, in.faceCorners);
    EXPECT_EQ(out.colors, in.colors) << "colours are not the displacement's to change";
    EXPECT_GT(vmtest::largestCornerMove(in, out), 0.0);
    // Subdivision makes triangles: the quads are dropped, and the colours follow the new vertices.
    TriMesh sub = in;
    vol::subdivide(sub, 1);
    EXPECT_TRUE(sub.faceSizes.empty());
    EXPECT_TRUE(sub.faceCorners.empty());
    ASSERT_EQ(sub.colors.size(), sub.points.size());
    // The midpoint of vertices 0 and 1 (one edge of the first face) has the mean of their colours.
    bool found = false;
    for (size_t i = in.points.size(); i < sub.points.size(); ++i) {
        const auto& p = sub.points[i];
        const auto& a = in.points[0];
        const auto& b = in.points[1];
        if (p[0] == 0.5 * (a[0] + b[0]) && p[1] == 0.5 * (a[1] + b[1]) && p[2] == 0.5 * (a[2] + b[2]) &&
            sub.uvs[i][0] == 0.5 * (in.uvs[0][0] + in.uvs[1][0]) && sub.uvs[i][1] == 0.5 * (in.uvs[0][1] + in.uvs[1][1])) {
            EXPECT_FLOAT_EQ(sub.colors[i][0], 0.5f * (in.colors[0][0] + in.colors[1][0]));
            found = true;
        }
    }
    EXPECT_TRUE(found) << "no midpoint of the first edge";
}
