/// @file test_render.cpp  End-to-end tests of voxnoise render / slice (tools/render) through the real command line.
#include <openvdb/openvdb.h>

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfChannelList.h>

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

#include <gtest/gtest.h>

#include "render_test_util.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace {

std::string tmpDir()
{
    static const std::string dir = vrtest::testDir("voxnoise_render_test");
    return dir;
}

using vrtest::Result;
Result run(const std::string& args) { return vrtest::run(args, tmpDir()); }

/// A fog ball with structured values, written once; returns its path.
const std::string& ballFile()
{
    static const std::string path = [] {
        openvdb::initialize();
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        grid->setTransform(openvdb::math::Transform::createLinearTransform(0.5));
        auto acc = grid->getAccessor();
        for (int i = -20; i <= 22; ++i)
            for (int j = -18; j <= 20; ++j)
                for (int k = -16; k <= 18; ++k) {
                    const double r = std::sqrt(double(i * i + j * j + k * k)) / 18.0;
                    if (r < 1) acc.setValue(openvdb::Coord(i, j, k), float((1 - r) * (0.7 + 0.3 * std::sin(0.37 * i + 0.11 * j * k))));
                }
        const std::string p = tmpDir() + "/ball.vdb";
        openvdb::io::File(p).write({grid});
        return p;
    }();
    return path;
}

openvdb::FloatGrid::Ptr readBall()
{
    openvdb::io::File f(ballFile());
    f.open();
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("density"));
    f.close();
    return g;
}

vtkSmartPointer<vtkImageData> readPng(const std::string& path)
{
    vtkNew<vtkPNGReader> r;
    r->SetFileName(path.c_str());
    r->Update();
    vtkSmartPointer<vtkImageData> img = r->GetOutput();
    return img;
}

double pixelStdDev(vtkImageData* img)
{
    int dims[3];
    img->GetDimensions(dims);
    const int nc = img->GetNumberOfScalarComponents();
    double sum = 0, sum2 = 0;
    size_t n = 0;
    for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x) {
            auto* p = static_cast<unsigned char*>(img->GetScalarPointer(x, y, 0));
            for (int c = 0; c < std::min(nc, 3); ++c, ++n) {
                sum += p[c];
                sum2 += double(p[c]) * p[c];
            }
        }
    const double m = sum / double(n);
    return std::sqrt(std::max(0.0, sum2 / double(n) - m * m));
}

std::string fileBytes(const std::string& path)
{
    std::ifstream s(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
}

}  // namespace

// pixel (x, y) holds voxel (x, y, K) for z, (K, x, y) for x, (x, K, y) for y; data window = index window.
TEST(Slice, ExrHoldsExactVoxelValuesOnEveryAxis)
{
    auto grid = readBall();
    const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
    auto acc = grid->getConstAccessor();
    for (int axis = 0; axis < 3; ++axis) {
        const char name = char('x' + axis);
        const int k = 3 - axis;
        const std::string exr = tmpDir() + "/slice_" + name + ".exr";
        const Result r = run("slice " + ballFile() + " --axis " + std::string(1, name) + " --index " + std::to_string(k) +
                             " -o " + exr);
        ASSERT_EQ(r.code, 0) << r.err;
        Imf::InputFile in(exr.c_str());
        const Imath::Box2i dw = in.header().dataWindow();
        const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
        EXPECT_EQ(dw.min.x, box.min()[u]);
        EXPECT_EQ(dw.min.y, box.min()[v]);
        EXPECT_EQ(dw.max.x, box.max()[u]);
        EXPECT_EQ(dw.max.y, box.max()[v]);
        const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
        std::vector<float> px(size_t(w) * size_t(h));
        Imf::FrameBuffer fb;
        char* base = reinterpret_cast<char*>(px.data()) - (ptrdiff_t(dw.min.y) * w + dw.min.x) * ptrdiff_t(sizeof(float));
        fb.insert("Y", Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * size_t(w)));
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        size_t nonzero = 0;
        for (int y = dw.min.y; y <= dw.max.y; ++y)
            for (int x = dw.min.x; x <= dw.max.x; ++x) {
                openvdb::Coord c;
                c[axis] = k;
                c[u] = x;
                c[v] = y;
                const float expect = acc.getValue(c);
                const float got = px[size_t(y - dw.min.y) * size_t(w) + size_t(x - dw.min.x)];
                ASSERT_EQ(got, expect) << name << " pixel " << x << "," << y;
                nonzero += got != 0;
            }
        EXPECT_GT(nonzero, size_t(100)) << "the slice should cut through the ball";
    }
}

TEST(Slice, PngIsNotBlankAndNeedsNoDisplay)
{
    const std::string png = tmpDir() + "/slice.png";
    const Result r = run("slice " + ballFile() + " --axis y --at 0.5 -o " + png);  // DISPLAY is irrelevant here
    ASSERT_EQ(r.code, 0) << r.err;
    auto img = readPng(png);
    int dims[3];
    img->GetDimensions(dims);
    EXPECT_GT(dims[0], 200);
    EXPECT_GT(pixelStdDev(img), 20.0);
}

TEST(Slice, OutOfRangeIndexAndUnknownGridAreRefused)
{
    Result r = run("slice " + ballFile() + " --axis z --index 500 -o " + tmpDir() + "/bad.exr");
    EXPECT_EQ(r.code, 2);  // bad input
    EXPECT_NE(r.err.find("outside the active voxels"), std::string::npos) << r.err;
    r = run("slice " + ballFile() + " --grid temperature -o " + tmpDir() + "/bad.png");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("the file has: density"), std::string::npos) << r.err;
    r = run("slice " + ballFile() + " --axis w");
    EXPECT_EQ(r.code, 2);
    r = run("slice " + tmpDir() + "/missing.vdb");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("missing.vdb': no such file"), std::string::npos) << r.err;
}

TEST(Render, VolumeCoversPlausibleFractionAndIsDeterministic)
{
    const std::string a = tmpDir() + "/render_a.png", b = tmpDir() + "/render_b.png";
    Result r = run("render " + ballFile() + " -o " + a + " --size 320x240");
    ASSERT_EQ(r.code, 0) << r.err;
    r = run("render " + ballFile() + " -o " + b + " --size 320x240");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(fileBytes(a), fileBytes(b)) << "the same input must give the same image";
    auto img = readPng(a);
    int dims[3];
    img->GetDimensions(dims);
    ASSERT_EQ(dims[0], 320);
    ASSERT_EQ(dims[1], 240);
    // The background is a blue gradient (blue > red by at least 40); the cloud is whitish.
    size_t cloud = 0;
    for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x) {
            auto* p = static_cast<unsigned char*>(img->GetScalarPointer(x, y, 0));
            if (int(p[2]) - int(p[0]) < 30) ++cloud;
        }
    const double frac = double(cloud) / (double(dims[0]) * dims[1]);
    EXPECT_GT(frac, 0.05);
    EXPECT_LT(frac, 0.9);
}

TEST(Render, MeshIsShaded)
{
    const std::string obj = tmpDir() + "/tetra.obj", png = tmpDir() + "/tetra.png";
    std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    const Result r = run("render --mesh " + obj + " -o " + png + " --size 200x160");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_GT(pixelStdDev(readPng(png)), 10.0);
}

TEST(Render, BadArgumentsAreRefused)
{
    Result r = run("render " + ballFile() + " --size 10x");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--size"), std::string::npos) << r.err;
    r = run("render " + ballFile() + " --camera 10,100");
    EXPECT_EQ(r.code, 2);
    r = run("render " + tmpDir() + "/nothing_####.vdb");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("no files match"), std::string::npos) << r.err;
}

namespace {
/// Rows and columns of @a img that hold mesh pixels (the mesh's warm colour has red above blue;
/// the sky behind it has blue above red).
std::pair<int, int> meshExtent(vtkImageData* img)
{
    int dims[3];
    img->GetDimensions(dims);
    int x0 = dims[0], x1 = -1, y0 = dims[1], y1 = -1;
    for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x) {
            auto* p = static_cast<unsigned char*>(img->GetScalarPointer(x, y, 0));
            if (p[0] > p[2] + 8) {
                x0 = std::min(x0, x), x1 = std::max(x1, x);
                y0 = std::min(y0, y), y1 = std::max(y1, y);
            }
        }
    return {x1 - x0 + 1, y1 - y0 + 1};
}
}  // namespace

TEST(Render, MeshStandsUpByItsFormatsUpAxis)
{
    // A post 2 tall along y, as a Y-up OBJ holds a standing object; seen from the side (azimuth
    // 0, elevation 0, z up) it must stand, and read as Z-up it lies along y, seen end on.
    const std::string obj = tmpDir() + "/post.obj";
    std::ofstream f(obj);
    for (int i = 0; i < 8; ++i) f << "v " << ((i & 1) ? 0.1 : -0.1) << " " << ((i & 2) ? 2.0 : 0.0) << " " << ((i & 4) ? 0.1 : -0.1) << "\n";
    // The 6 faces of the box.
    f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
    f.close();
    Result r = run("render --mesh " + obj + " -o " + tmpDir() + "/post_y.png --size 200x200 --camera 0,0");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto standing = meshExtent(readPng(tmpDir() + "/post_y.png"));
    r = run("render --mesh " + obj + " -o " + tmpDir() + "/post_z.png --size 200x200 --camera 0,0 --up z");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lying = meshExtent(readPng(tmpDir() + "/post_z.png"));
    EXPECT_GT(standing.second, 3 * standing.first) << standing.first << " x " << standing.second;
    EXPECT_LT(lying.second, 2 * lying.first) << lying.first << " x " << lying.second;
    r = run("render --mesh " + obj + " --up w");
    EXPECT_EQ(r.code, 2);
}
