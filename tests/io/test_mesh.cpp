/// @file test_mesh.cpp  io::readMesh / io::writeMesh: round trips keep vertices, faces, UVs and
/// normals; damaged files are InputErrors that name the file; failed writes leave nothing.
#include <voxnoise/io/error.h>
#include <voxnoise/io/mesh.h>

#include <gtest/gtest.h>

#include "io_test_util.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <vector>

using voxnoise::io::InputError;
using voxnoise::io::IoError;
using voxnoise::io::Mesh;
using voxnoise::io::readMesh;
using voxnoise::io::writeMesh;

namespace {

/// A folder per test (ctest runs each test in a process of its own, side by side).
std::string dir()
{
    // One per test also when the tests run in one process (gtest_filter): a folder is made empty
    // on the first call of each test.
    static std::map<std::string, std::string> made;
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    auto it = made.find(name);
    if (it == made.end()) it = made.emplace(name, iotest::testDir("voxnoise_io_mesh_" + name)).first;
    return it->second;
}

/// The message of the InputError that reading @a path throws ("" when it reads).
std::string readError(const std::string& path)
{
    try {
        readMesh(path);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

void expectSameCorners(const Mesh& a, const Mesh& b, bool uvs, bool normals, double tol)
{
    ASSERT_EQ(a.triangles.size(), b.triangles.size());
    for (size_t t = 0; t < a.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) {
            const uint32_t i = a.triangles[t][size_t(c)], j = b.triangles[t][size_t(c)];
            for (int k = 0; k < 3; ++k) ASSERT_NEAR(a.points[i][size_t(k)], b.points[j][size_t(k)], tol) << t << " " << c;
            if (uvs) {
                for (int k = 0; k < 2; ++k) ASSERT_NEAR(a.uvs[i][size_t(k)], b.uvs[j][size_t(k)], tol) << t << " " << c;
            }
            if (normals) {
                for (int k = 0; k < 3; ++k) ASSERT_NEAR(a.normals[i][size_t(k)], b.normals[j][size_t(k)], tol) << t << " " << c;
            }
        }
}

/// The vertices that triangles use (the sphere's first and last pole copies are not used).
std::set<uint32_t> usedVertices(const Mesh& m)
{
    std::set<uint32_t> used;
    for (const auto& t : m.triangles) used.insert(t.begin(), t.end());
    return used;
}

}  // namespace

TEST(MeshIo, ObjRoundTripKeepsVerticesFacesUvsAndSeams)
{
    const Mesh s = iotest::uvSphere(6, 12);
    writeMesh(s, dir() + "/s.obj");
    const Mesh r = readMesh(dir() + "/s.obj");
    // The seam (u = 0 and u = 1 at one position) and the poles (one position, many u) stay
    // separate vertices: as many as the faces use (OBJ keeps no unused vertex).
    EXPECT_EQ(r.points.size(), usedVertices(s).size());
    EXPECT_GT(r.points.size(), usedVertices(s).size() - 12 - 2 * 11) << "seams and poles must not be merged";
    ASSERT_EQ(r.uvs.size(), r.points.size());
    ASSERT_EQ(r.normals.size(), r.points.size());
    expectSameCorners(s, r, true, true, 1e-6);
    // The reader gives vertices in the order the faces first use them, and the writer writes them
    // in mesh order: a second round trip gives the same mesh exactly.
    writeMesh(r, dir() + "/s2.obj");
    const Mesh r2 = readMesh(dir() + "/s2.obj");
    EXPECT_EQ(r2.triangles, r.triangles);
    EXPECT_EQ(r2.points, r.points);
    EXPECT_EQ(r2.uvs, r.uvs);
}

TEST(MeshIo, PlyRoundTripKeepsTheVertexOrder)
{
    const Mesh s = iotest::uvSphere(6, 12);
    writeMesh(s, dir() + "/s.ply");
    const Mesh r = readMesh(dir() + "/s.ply");
    EXPECT_EQ(r.triangles, s.triangles);  // PLY is indexed: the file's vertices, in its order
    ASSERT_EQ(r.points.size(), s.points.size());
    ASSERT_EQ(r.uvs.size(), s.points.size());
    ASSERT_EQ(r.normals.size(), s.points.size());
    for (size_t i = 0; i < s.points.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(r.points[i][size_t(k)], double(float(s.points[i][size_t(k)])));  // binary floats: exact
            EXPECT_EQ(r.normals[i][size_t(k)], double(float(s.normals[i][size_t(k)])));
        }
    expectSameCorners(s, r, true, true, 1e-7);
}

TEST(MeshIo, StlRoundTripMergesCornersByPosition)
{
    const Mesh s = iotest::uvSphere(6, 12);
    writeMesh(s, dir() + "/s.stl");
    const Mesh r = readMesh(dir() + "/s.stl");
    // STL has positions only: the seam and pole copies, which differ by UV alone, become one.
    std::set<std::array<float, 3>> distinct;
    for (uint32_t i : usedVertices(s)) distinct.insert({float(s.points[i][0]), float(s.points[i][1]), float(s.points[i][2])});
    EXPECT_EQ(r.points.size(), distinct.size());
    EXPECT_TRUE(r.uvs.empty());
    EXPECT_TRUE(r.normals.empty()) << "facet normals are not vertex normals";
    expectSameCorners(s, r, false, false, 1e-7);
    std::ifstream f(dir() + "/s.stl", std::ios::binary | std::ios::ate);
    EXPECT_EQ(size_t(f.tellg()), 84 + 50 * s.triangles.size()) << "binary STL";
}

TEST(MeshIo, ObjWithVtVnAndPolygons)
{
    const std::string p = dir() + "/quad.obj";
    std::ofstream(p) << "# a quad, a shared position with two UVs, and a line\n"
                        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                        "vn 0 0 2\n"
                        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
                        "f 3/5/1 2/2/1 4/4/1\n"
                        "l 1 3\n";
    const Mesh m = readMesh(p);
    EXPECT_EQ(m.triangles.size(), 3u);  // the quad as two triangles, and one more
    EXPECT_EQ(m.points.size(), 5u);     // position 3 twice: UVs (1, 1) and (0.5, 0.5)
    ASSERT_EQ(m.uvs.size(), 5u);
    ASSERT_EQ(m.normals.size(), 5u);
    EXPECT_EQ(m.skippedPrimitives, 1u) << "the line is reported, not lost silently";
    std::set<std::pair<double, double>> uvs;
    for (const auto& uv : m.uvs) uvs.insert({uv[0], uv[1]});
    EXPECT_EQ(uvs.size(), 5u);
    EXPECT_TRUE(uvs.count({0.5, 0.5}));
    for (const auto& n : m.normals) EXPECT_EQ(n, (Mesh::Vec3{0, 0, 2})) << "the file's normals, as written";
    // Negative (relative) indices are OBJ too.
    std::ofstream(dir() + "/rel.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n";
    EXPECT_EQ(readMesh(dir() + "/rel.obj").triangles.size(), 1u);
}

/// A cube of six quads, each with UVs of its own (24 vertices at 8 positions), as Blender writes it.
std::string quadCubeObj()
{
    std::string s = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
    const int faces[6][4] = {{1, 4, 3, 2}, {5, 6, 7, 8}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 4, 8, 7}, {4, 1, 5, 8}};
    for (const auto& f : faces) {
        s += "f";
        for (int c = 0; c < 4; ++c) s += " " + std::to_string(f[c]) + "/" + std::to_string(c + 1);
        s += "\n";
    }
    return s;
}

/// The corners' positions of each face, face by face.
std::vector<std::vector<Mesh::Vec3>> facePositions(const Mesh& m)
{
    std::vector<std::vector<Mesh::Vec3>> out;
    size_t at = 0;
    for (uint32_t n : m.faceSizes) {
        out.emplace_back();
        for (uint32_t c = 0; c < n; ++c) out.back().push_back(m.points[m.faceCorners[at + c]]);
        at += n;
    }
    return out;
}

TEST(MeshIo, QuadsComeBackAsQuadsInObjAndPly)
{
    const std::string p = dir() + "/cube.obj";
    std::ofstream(p) << quadCubeObj();
    const Mesh m = readMesh(p);
    ASSERT_EQ(m.faceSizes, std::vector<uint32_t>(6, 4u)) << "the file's six quads";
    EXPECT_EQ(m.faceCorners.size(), 24u);
    EXPECT_EQ(m.triangles.size(), 12u) << "and their triangulation";
    EXPECT_EQ(m.points.size(), 20u);  // 8 positions; the per-face UVs split them where they differ
    for (const char* ext : {".obj", ".ply"}) {
        SCOPED_TRACE(ext);
        const std::string q = dir() + "/cube_out" + ext;
        writeMesh(m, q);
        const Mesh back = readMesh(q);
        EXPECT_EQ(back.faceSizes, m.faceSizes);
        EXPECT_EQ(back.triangles.size(), 12u);
        EXPECT_EQ(facePositions(back), facePositions(m)) << "the same faces, corner by corner, in order";
        if (std::string(ext) == ".obj") {
            // In the text: six `f` lines of four corners, no triangle.
            std::ifstream in(q);
            int quads = 0, other = 0;
            for (std::string line; std::getline(in, line);)
                if (line.rfind("f ", 0) == 0) {
                    int corners = 0;
                    for (size_t i = 1; i < line.size(); ++i) corners += line[i - 1] == ' ' && line[i] != ' ';
                    (corners == 4 ? quads : other)++;
                }
            EXPECT_EQ(quads, 6);
            EXPECT_EQ(other, 0);
        }
    }
    // STL holds triangles only.
    writeMesh(m, dir() + "/cube_out.stl");
    const Mesh stl = readMesh(dir() + "/cube_out.stl");
    EXPECT_TRUE(stl.faceSizes.empty());
    EXPECT_EQ(stl.triangles.size(), 12u);
    // A mesh of triangles only has no faces of its own.
    std::ofstream(dir() + "/tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    EXPECT_TRUE(readMesh(dir() + "/tri.obj").faceSizes.empty());
}

TEST(MeshIo, PlyVertexColoursAreKept)
{
    const std::string p = dir() + "/col.ply";
    std::ofstream(p) << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                        "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
                        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                        "0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 128\n0 1 0 51 102 153 255\n4 0 1 2 3\n";
    const Mesh m = readMesh(p);
    ASSERT_EQ(m.colors.size(), 4u);
    EXPECT_FLOAT_EQ(m.colors[0][0], 1.0f);
    EXPECT_FLOAT_EQ(m.colors[1][1], 1.0f);
    EXPECT_NEAR(m.colors[2][3], 128 / 255.0, 1e-6);
    EXPECT_NEAR(m.colors[3][2], 153 / 255.0, 1e-6);
    ASSERT_EQ(m.faceSizes, std::vector<uint32_t>{4u});
    writeMesh(m, dir() + "/col_out.ply");
    const Mesh back = readMesh(dir() + "/col_out.ply");
    ASSERT_EQ(back.colors.size(), 4u);
    for (size_t i = 0; i < 4; ++i)
        for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(back.colors[i][k], m.colors[i][k], 0.5 / 255 + 1e-6) << i << " " << k;
    EXPECT_EQ(back.faceSizes, m.faceSizes);
}

TEST(MeshIo, FacesAndColoursThatDoNotAddUpAreRefusedByTheWriter)
{
    Mesh m;
    m.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    m.faceSizes = {4};
    m.faceCorners = {0, 1, 2};  // one corner short
    EXPECT_THROW(writeMesh(m, dir() + "/bad.obj"), IoError);
    m.faceCorners = {0, 1, 2, 7};  // out of range
    EXPECT_THROW(writeMesh(m, dir() + "/bad.obj"), IoError);
    m.faceCorners = {0, 1, 2, 3};
    m.colors = {{1, 0, 0, 1}};  // one colour for four vertices
    EXPECT_THROW(writeMesh(m, dir() + "/bad.ply"), IoError);
    EXPECT_FALSE(std::filesystem::exists(dir() + "/bad.obj"));
    EXPECT_FALSE(std::filesystem::exists(dir() + "/bad.ply"));
}

TEST(MeshIo, DamagedFilesAreInputErrorsNamingTheFile)
{
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"empty.obj", ""},
        {"past.obj", tri + "f 1 2 4\n"},
        {"negative.obj", tri + "f 1 2 -4\n"},
        {"zero.obj", tri + "f 0 1 2\n"},
        {"nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"huge.obj", "v 0 0 1e30\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"nofaces.obj", tri},
        {"indexpast.obj", tri + "f 1 2 4\n"},
        {"indexzero.obj", tri + "f 0 1 2\n"},
        {"relativepast.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n"},
        {"uvpast.obj", tri + "vt 0 0\nf 1/1 2/2 3/1\n"},
        {"notindex.obj", tri + "f 1 2 x\n"},
        {"lines.obj", tri + "l 1 2\n"},
        {"garbage.stl", iotest::garbage(1000, 7)},
        {"short.stl", "abc"},
        {"nosolidend.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"},
        {"binarytext.stl", "solid x\n" + std::string(200, '\x01')},
        {"garbage.ply", iotest::garbage(1000, 8)},
        {"noheader.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"},
        {"endincomment.ply", "ply\nformat ascii 1.0\ncomment see end_header\nelement vertex 3\n"},
        {"extrawords.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float property float x\nend_header\n0\n1\n2\n"},
        {"version.ply", "ply\nformat ascii 2.0\nelement vertex 3\nproperty float x\nend_header\n0\n1\n2\n"},
        {"trailing.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n1\n2\n3\n"},
        {"unknownline.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nproperty float x\nend_header\n0\n1\n2\n"},
        {"bigcount.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                             std::string(64, '\0')},
        {"asciishort.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n"},
        {"asciipast.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"},
    };
    for (const auto& [name, bytes] : cases) {
        const std::string p = dir() + "/" + name;
        std::ofstream(p, std::ios::binary) << bytes;
        const std::string e = readError(p);
        EXPECT_NE(e.find(p), std::string::npos) << name << ": " << (e.empty() ? "read without error" : e);
        EXPECT_LT(e.size(), 1024u) << e;
    }
    EXPECT_NE(readError(dir() + "/missing.obj").find("no such file"), std::string::npos);
    EXPECT_NE(readError(dir()).find("folder"), std::string::npos);
}

TEST(MeshIo, FuzzFindingsAreInputErrors)
{
    // Inputs on which Assimp aborted the process (an ai_assert in Triangulate) or leaked, found by
    // tests/fuzz/fuzz_mesh.cpp; kept in its seed corpus.
    // crash_ply_end_header_inside_a_comment.ply: "end_header" inside a comment line, then lines no
    // PLY header has and binary bytes; Assimp's reader read past its buffer (SIGSEGV under ASan).
    // leak_ply_ascii_declaration_with_extra_words.ply: "property float property float x" and bytes
    // after the last vertex; Assimp leaked.  leak_obj_index_out_of_range.obj: faces naming vertices
    // the file does not have; Assimp threw "OBJ: vertex index out of range" and leaked its meshes.
    for (const char* name : {"crash_ply_faces_without_corners.ply", "leak_ply_ascii_not_a_number.ply", "leak_stl_ascii_bad_keyword.stl",
                             "crash_ply_end_header_inside_a_comment.ply", "leak_ply_ascii_declaration_with_extra_words.ply",
                             "leak_obj_index_out_of_range.obj"}) {
        const std::string p = std::string(VOXNOISE_SOURCE_DIR) + "/tests/fuzz/corpus/mesh/" + name;
        ASSERT_FALSE(iotest::slurp(p).empty()) << p;
        const std::string e = readError(p);
        EXPECT_NE(e.find(name), std::string::npos) << name << ": " << (e.empty() ? "read without error" : e);
    }
}

TEST(MeshIo, BinaryStlMustHaveExactlyItsSize)
{
    const Mesh s = iotest::uvSphere(4, 8);
    writeMesh(s, dir() + "/t.stl");
    std::string bytes = iotest::slurp(dir() + "/t.stl");
    std::ofstream(dir() + "/t1.stl", std::ios::binary) << bytes.substr(0, bytes.size() - 1);
    EXPECT_NE(readError(dir() + "/t1.stl").find("bytes"), std::string::npos);
    std::ofstream(dir() + "/t2.stl", std::ios::binary) << bytes << 'x';
    EXPECT_NE(readError(dir() + "/t2.stl"), "");
    // A binary header that says "solid" is still binary when the size fits (the rule Assimp uses).
    std::memcpy(&bytes[0], "solid", 5);
    std::ofstream(dir() + "/t3.stl", std::ios::binary) << bytes;
    EXPECT_EQ(readMesh(dir() + "/t3.stl").triangles.size(), s.triangles.size());
}

TEST(MeshIo, TruncatedBinaryPlyIsRefusedAtEveryOffset)
{
    writeMesh(iotest::uvSphere(4, 8), dir() + "/t.ply");
    const std::string bytes = iotest::slurp(dir() + "/t.ply");
    for (size_t cut = 1; cut < bytes.size(); cut += 7) {
        std::ofstream(dir() + "/cut.ply", std::ios::binary) << bytes.substr(0, cut);
        EXPECT_NE(readError(dir() + "/cut.ply"), "") << "cut at " << cut << " of " << bytes.size();
    }
}

TEST(MeshIo, WriterRefusesBadMeshesAndNamesAndLeavesNothing)
{
    Mesh m = iotest::uvSphere(4, 8);
    EXPECT_THROW(writeMesh(m, dir() + "/x.txt"), InputError);
    EXPECT_TRUE(voxnoise::io::isWritableMeshPath("a/B.OBJ"));
    EXPECT_FALSE(voxnoise::io::isWritableMeshPath("a.obj/b"));
    Mesh nan = m;
    nan.points[3][1] = std::nan("");
    try {
        writeMesh(nan, dir() + "/nan.obj");
        ADD_FAILURE() << "a NaN coordinate was written";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("nan.obj"), std::string::npos) << e.what();
    }
    Mesh past = m;
    past.triangles[0][2] = uint32_t(m.points.size());
    EXPECT_THROW(writeMesh(past, dir() + "/past.ply"), IoError);
    EXPECT_THROW(writeMesh(m, dir() + "/no/such/folder/m.obj"), IoError);
    for (const auto& e : std::filesystem::directory_iterator(dir())) {
        const std::string name = e.path().filename().string();
        EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
        EXPECT_NE(name, "nan.obj");
        EXPECT_NE(name, "past.ply");
    }
}
