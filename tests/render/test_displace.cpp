/// @file test_displace.cpp  voxnoise displace end to end: vertex path equals the noise, volume path is
/// closed and manifold, EXR maps tile; plus the displacement helpers of volumes/displace.h.
#include <voxnoise/io/mesh.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <gtest/gtest.h>

#include "mesh_checks.h"
#include "render_test_util.h"

#include <algorithm>

#include <cmath>
#include <fstream>
#include <sstream>

using voxnoise::volumes::TriMesh;

namespace {

std::string dir()
{
    static const std::string d = vrtest::testDir("voxnoise_displace_test");
    return d;
}

using vrtest::Result;
Result run(const std::string& args) { return vrtest::run(args, dir()); }

/// A unit sphere: an octahedron subdivided and projected, written with unique points.
TriMesh sphere(int levels)
{
    TriMesh m;
    m.points = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    voxnoise::volumes::subdivide(m, levels);
    for (auto& p : m.points) {
        const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        for (double& x : p) x /= l;
    }
    voxnoise::volumes::computeNormals(m);
    return m;
}

void writeObj(const TriMesh& m, const std::string& path)
{
    std::ofstream o(path);
    o.precision(17);
    for (const auto& p : m.points) o << "v " << p[0] << " " << p[1] << " " << p[2] << "\n";
    for (const auto& t : m.triangles) o << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

TriMesh readObj(const std::string& path) { return voxnoise::io::readMesh(path); }

}  // namespace

TEST(Displace, VerticesMoveByTheNoiseAtTheirOriginalPosition)
{
    const TriMesh in = sphere(3);
    writeObj(in, dir() + "/sphere.obj");
    const Result r = run("displace --mesh " + dir() + "/sphere.obj -o " + dir() + "/sphere_d.obj --amplitude 0.1");
    ASSERT_EQ(r.code, 0) << r.err;
    const TriMesh out = readObj(dir() + "/sphere_d.obj");
    ASSERT_EQ(out.points.size(), in.points.size());
    ASSERT_EQ(out.triangles.size(), in.triangles.size());
    // The command sees the input as io::readMesh reads it: Assimp keeps 32-bit floats, so positions
    // are within a float ulp (1.2e-7 at radius 1), and compared to 1e-6, still 1e4 times below the
    // displacement itself.  Vertex order is the order of first use by the faces (Assimp gives OBJ
    // faces a vertex per corner, readMesh welds them); face order is the file's, so the vertices
    // are compared corner by corner.
    TriMesh seen = readObj(dir() + "/sphere.obj");
    ASSERT_EQ(seen.points.size(), in.points.size());
    // The direction: the corner-angle normal of the position (positionNormals); the value: the
    // point evaluator's, which the batch path gives to a float rounding.  The file is Y-up (.obj):
    // the noise is sampled at the scene point (x, -z, y).
    const auto groups = voxnoise::volumes::groupByPosition(seen);
    const auto normals = voxnoise::volumes::positionNormals(seen, groups);
    const auto disp = voxnoise::volumes::Displacement::fromScene(voxnoise::volumes::defaultScene(), 0.1, 1);
    const auto fractal = disp.makeFractal();
    double worst = 0, moved = 0;
    for (size_t t = 0; t < seen.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) {
            const size_t i = seen.triangles[t][size_t(c)], o = out.triangles[t][size_t(c)];
            const auto& p = seen.points[i];
            const double d = disp.at({p[0], -p[2], p[1]}, fractal);
            const auto& n = normals[groups.groupOf[i]];
            moved = std::max(moved, std::fabs(d));
            for (int a = 0; a < 3; ++a)
                worst = std::max(worst, std::fabs(out.points[o][size_t(a)] - (p[size_t(a)] + d * n[size_t(a)])));
        }
    EXPECT_LT(worst, 1e-6);
    EXPECT_GT(moved, 1e-2) << "the noise should move the vertices";
}

TEST(Displace, VolumePathGivesClosedManifoldMesh)
{
    writeObj(sphere(3), dir() + "/sphere.obj");
    const Result r = run("displace --mesh " + dir() + "/sphere.obj -o " + dir() + "/sphere_v.obj --volume --amplitude 0.3 "
                         "--voxel-size 0.04 --vdb " + dir() + "/sphere_v.vdb");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("|grad phi| before rebuild"), std::string::npos) << r.out;
    const TriMesh out = readObj(dir() + "/sphere_v.obj");
    EXPECT_GT(out.triangles.size(), size_t(1000));
    EXPECT_EQ(voxnoise::volumes::countNonManifoldEdges(out), 0u);
    std::ifstream vdb(dir() + "/sphere_v.vdb");
    EXPECT_TRUE(vdb.good());
}

TEST(Displace, LibraryVolumePathRebuildsADistanceField)
{
    const auto disp = voxnoise::volumes::Displacement::fromScene(voxnoise::volumes::defaultScene(), 0.3, 1);
    const auto r = voxnoise::volumes::displaceThroughVolume(sphere(2), disp, 0.05, "");
    // Subtracting a noise breaks |grad phi| = 1; the rebuild restores it near the surface.
    EXPECT_GT(std::max(r.gradMaxBefore - 1, 1 - r.gradMinBefore), std::max(r.gradMaxAfter - 1, 1 - r.gradMinAfter));
    EXPECT_NEAR(r.gradMinAfter, 1.0, 0.5);
    EXPECT_NEAR(r.gradMaxAfter, 1.0, 0.5);
}

TEST(Displace, FoldOversAreCounted)
{
    TriMesh a = sphere(1), b = a;
    EXPECT_EQ(voxnoise::volumes::countFoldOvers(a, b), 0u);
    std::swap(b.points[size_t(b.triangles[0][1])], b.points[size_t(b.triangles[0][2])]);
    EXPECT_GT(voxnoise::volumes::countFoldOvers(a, b), 0u);
}

namespace {
std::vector<float> readExr(const std::string& path, int& w, int& h)
{
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    w = dw.max.x - dw.min.x + 1;
    h = dw.max.y - dw.min.y + 1;
    std::vector<float> px(size_t(w) * size_t(h));
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(px.data()), sizeof(float), sizeof(float) * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return px;
}

/// Largest jump across the wrap (last column to first, last row to first) over the largest jump between neighbours.
double seamRatio(const std::vector<float>& px, int w, int h)
{
    double inner = 0, seam = 0;
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const float v = px[size_t(j) * size_t(w) + size_t(i)];
            const float right = px[size_t(j) * size_t(w) + size_t((i + 1) % w)];
            const float down = px[size_t((j + 1) % h) * size_t(w) + size_t(i)];
            const double dx = std::fabs(right - v), dy = std::fabs(down - v);
            ((i == w - 1) ? seam : inner) = std::max((i == w - 1) ? seam : inner, dx);
            ((j == h - 1) ? seam : inner) = std::max((j == h - 1) ? seam : inner, dy);
        }
    return seam / inner;
}
}  // namespace

TEST(Displace, TileableExrMapHasNoSeam)
{
    // The default scene's frequency is 0.6 lattice units per world unit: extent 5 gives 3 whole units.
    Result r = run("displace --map " + dir() + "/tile.exr --map-size 96x96 --extent 5 --tileable");
    ASSERT_EQ(r.code, 0) << r.err;
    int w = 0, h = 0;
    const auto tiled = readExr(dir() + "/tile.exr", w, h);
    ASSERT_EQ(w, 96);
    ASSERT_EQ(h, 96);
    EXPECT_LT(seamRatio(tiled, w, h), 1.0) << "the wrap must be no larger a jump than any neighbour step";
    r = run("displace --map " + dir() + "/plain.exr --map-size 96x96 --extent 5");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto plain = readExr(dir() + "/plain.exr", w, h);
    EXPECT_GT(seamRatio(plain, w, h), 1.5) << "without --tileable the map should not wrap (so the check can fail)";
}

TEST(Displace, BadInputIsRefused)
{
    Result r = run("displace --map " + dir() + "/x.exr --extent 4.1 --tileable");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("whole number"), std::string::npos) << r.err;
    r = run("displace --mesh " + dir() + "/none.obj -o " + dir() + "/o.obj");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("none.obj': no such file"), std::string::npos) << r.err;
    writeObj(sphere(1), dir() + "/s1.obj");
    r = run("displace --mesh " + dir() + "/s1.obj -o " + dir() + "/o.txt");
    EXPECT_EQ(r.code, 2);
    r = run("displace --mesh " + dir() + "/s1.obj -o " + dir() + "/o.obj --amplitude nan");
    EXPECT_NE(r.code, 0);
}

// ---- meshes with UV seams and split normals, through the files and the command.

namespace {

size_t countLines(const std::string& path, const std::string& prefix)
{
    std::ifstream f(path);
    std::string line;
    size_t n = 0;
    while (std::getline(f, line)) n += line.compare(0, prefix.size(), prefix) == 0;
    return n;
}

size_t distinctPositions(const TriMesh& m)
{
    const auto id = vmtest::positionIds(m);
    return id.empty() ? 0 : *std::max_element(id.begin(), id.end()) + 1;
}

}  // namespace

TEST(Displace, SeamsStayClosedAndTheStructureStaysInEveryFormat)
{
    const std::pair<const char*, TriMesh> meshes[] = {{"cube", vmtest::cubeWithFaceUvs()}, {"uvsphere", vmtest::uvSphere(12, 24)}};
    for (const auto& [name, mesh] : meshes)
        for (const std::string ext : {".obj", ".ply", ".stl"}) {
            SCOPED_TRACE(std::string(name) + ext);
            const std::string in = dir() + "/" + name + ext, out = dir() + "/" + name + "_d" + ext;
            voxnoise::io::writeMesh(mesh, in);
            const Result r = run("displace --mesh " + in + " -o " + out + " --amplitude 0.15");
            ASSERT_EQ(r.code, 0) << r.err;
            const TriMesh seen = voxnoise::io::readMesh(in), got = voxnoise::io::readMesh(out);
            const size_t positions = distinctPositions(seen);
            EXPECT_EQ(positions, name == std::string("cube") ? 8u : 11u * 24u + 2u);
            EXPECT_NE(r.out.find(std::to_string(positions) + " positions (" + std::to_string(seen.points.size()) + " vertices"),
                      std::string::npos) << r.out;
            ASSERT_EQ(got.triangles.size(), seen.triangles.size());
            // Gap 0: the vertices of one input position are at one output position, and watertight.
            EXPECT_EQ(vmtest::outputPositionsPerGroup(seen, got), 1u);
            EXPECT_EQ(distinctPositions(got), positions);
            EXPECT_EQ(vmtest::openEdgesByPosition(got), 0u);
            // The points moved (else the checks above say nothing).
            EXPECT_GT(vmtest::largestCornerMove(seen, got), 0.01);
            if (ext == ".stl") continue;  // positions only
            // UVs corner by corner as they were (the seam keeps its two sides), normals unit.
            ASSERT_EQ(got.uvs.size(), got.points.size());
            ASSERT_EQ(got.normals.size(), got.points.size());
            for (size_t t = 0; t < seen.triangles.size(); ++t)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(got.uvs[got.triangles[t][size_t(c)]], seen.uvs[seen.triangles[t][size_t(c)]]) << "triangle " << t;
            for (const auto& n : got.normals) EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-6);
            if (ext == ".ply") {
                EXPECT_EQ(got.points.size(), seen.points.size()) << "a PLY's vertices are kept one for one";
            } else {
                // OBJ: one v per position, the UVs as in the input, one (smooth) vn per position.
                EXPECT_EQ(countLines(out, "v "), positions);
                EXPECT_EQ(countLines(out, "vt "), countLines(in, "vt "));
                EXPECT_EQ(countLines(out, "vn "), positions);
            }
        }
}

TEST(Displace, UpAxisDecidesWhereTheNoiseIsSampled)
{
    // The same surface as a Y-up OBJ and as a Z-up PLY: one result, turned.
    TriMesh yUp = vmtest::uvSphere(10, 20);
    for (auto& p : yUp.points) p = {p[0] + 0.3, p[1] * 1.5, p[2] - 0.2};
    TriMesh zUp = yUp;
    voxnoise::volumes::toSceneFrame(zUp, voxnoise::volumes::UpAxis::Y);
    voxnoise::io::writeMesh(yUp, dir() + "/up_y.obj");
    voxnoise::io::writeMesh(zUp, dir() + "/up_z.ply");
    ASSERT_EQ(run("displace --mesh " + dir() + "/up_y.obj -o " + dir() + "/up_y_d.obj --amplitude 0.2").code, 0);
    ASSERT_EQ(run("displace --mesh " + dir() + "/up_z.ply -o " + dir() + "/up_z_d.ply --amplitude 0.2").code, 0);
    ASSERT_EQ(run("displace --mesh " + dir() + "/up_y.obj -o " + dir() + "/up_y_as_z.obj --amplitude 0.2 --up z").code, 0);
    TriMesh a = voxnoise::io::readMesh(dir() + "/up_y_d.obj");
    const TriMesh b = voxnoise::io::readMesh(dir() + "/up_z_d.ply"), c = voxnoise::io::readMesh(dir() + "/up_y_as_z.obj");
    voxnoise::volumes::toSceneFrame(a, voxnoise::volumes::UpAxis::Y);
    ASSERT_EQ(a.triangles.size(), b.triangles.size());
    double same = 0, other = 0;
    for (size_t t = 0; t < a.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) {
            const auto& pa = a.points[a.triangles[t][size_t(k)]];
            const auto& pb = b.points[b.triangles[t][size_t(k)]];
            auto pc = c.points[c.triangles[t][size_t(k)]];
            pc = {pc[0], -pc[2], pc[1]};
            for (int i = 0; i < 3; ++i) {
                same = std::max(same, std::fabs(pa[size_t(i)] - pb[size_t(i)]));
                other = std::max(other, std::fabs(pa[size_t(i)] - pc[size_t(i)]));
            }
        }
    EXPECT_LT(same, 1e-5) << "a Y-up OBJ is displaced as its Z-up turn (float files: 1e-5)";
    EXPECT_GT(other, 1e-2) << "--up z samples the noise elsewhere";
    const Result r = run("displace --mesh " + dir() + "/up_y.obj -o " + dir() + "/x.obj --up x");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--up must be y or z"), std::string::npos) << r.err;
}

TEST(Displace, FoldOverAdviceFollowsTheOptionsUsed)
{
    // fBm (signed) at 6 x the size of a unit octahedron sphere: the surface must fold.
    writeObj(sphere(1), dir() + "/coarse.obj");
    std::ofstream(dir() + "/fbm.json") << R"({"fractal": {"kind": "fbm"}})";
    const std::string base = "displace " + dir() + "/fbm.json --mesh " + dir() + "/coarse.obj -o " + dir() + "/coarse_d.obj --amplitude 6";
    Result r = run(base + " --subdivide 2");
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_NE(r.err.find("flipped"), std::string::npos) << r.out << r.err;
    // Edges of a fifth of a noise feature: one more level is worth a try, never the level used.
    EXPECT_NE(r.err.find("try --subdivide 3 "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("--subdivide 2 "), std::string::npos) << "never the level already used\n" << r.err;
    EXPECT_NE(r.err.find("--amplitude (now 6"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--volume"), std::string::npos) << r.err;
    // Edges already far below the noise's features: subdividing is not advised at all.
    r = run(base + " --subdivide 4");
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_NE(r.err.find("flipped"), std::string::npos) << r.out << r.err;
    EXPECT_EQ(r.err.find("--subdivide"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--amplitude (now 6"), std::string::npos) << r.err;
}

TEST(Displace, KeepHardEdgesKeepsTheCubesFacesApart)
{
    voxnoise::io::writeMesh(vmtest::cubeWithFaceUvs(), dir() + "/hard.obj");
    Result r = run("displace --mesh " + dir() + "/hard.obj -o " + dir() + "/hard_smooth.obj --amplitude 0.15");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(countLines(dir() + "/hard_smooth.obj", "vn "), 8u) << "smooth: one normal per corner";
    r = run("displace --mesh " + dir() + "/hard.obj -o " + dir() + "/hard_kept.obj --amplitude 0.15 --keep-hard-edges");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(countLines(dir() + "/hard_kept.obj", "v "), 8u) << "still one point per corner";
    EXPECT_GT(countLines(dir() + "/hard_kept.obj", "vn "), 8u) << "the faces keep normals of their own";
    const TriMesh got = voxnoise::io::readMesh(dir() + "/hard_kept.obj");
    EXPECT_EQ(vmtest::openEdgesByPosition(got), 0u);
}
