/// @file test_crosscheck.cpp  Tests of crosscheck.h, render.h and png.h, and of `voxnoise crosscheck` end to end.
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/png.h>
#include <voxnoise/gpu/render.h>

#include <voxnoise/noise/hash.h>
#include <voxnoise/noise/lattice.h>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

using namespace voxnoise;
using namespace voxnoise::gpu;

namespace {

const PairStats& pair(const CrosscheckReport& r, const std::string& a, const std::string& b)
{
    for (const auto& p : r.pairs)
        if (p.a == a && p.b == b) return p;
    throw std::runtime_error("no pair " + a + " / " + b);
}

void expectAllPass(const CrosscheckReport& r)
{
    EXPECT_TRUE(r.pass()) << reportText(r);
    for (const auto& p : r.pairs) {
        EXPECT_LE(p.maxAbs, p.tolerance) << p.a << " vs " << p.b;
        EXPECT_GT(p.count, 1000u);
    }
}

int runCli(const std::string& args, std::string* output = nullptr)
{
    // One file per process and call: ctest runs the tests of this binary in parallel processes.
    static int calls = 0;
    const std::string out = ::testing::TempDir() + "voxnoise_crosscheck_out_" + std::to_string(getpid()) + "_" +
                            std::to_string(calls++) + ".txt";
    const int status = std::system((std::string(VOXNOISE_EXE) + " crosscheck " + args + " > " + out + " 2>&1").c_str());
    if (output) {
        std::ifstream f(out);
        output->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    }
    std::remove(out.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

CrosscheckConfig smallConfig()
{
    CrosscheckConfig c;
    c.vertices = 6000;
    return c;
}

}  // namespace

TEST(Crosscheck, DefaultScenePairsWithinTolerance)
{
    GlContext ctx;
    const CrosscheckReport r = runCrosscheck(ctx, CrosscheckConfig{});
    expectAllPass(r);
    EXPECT_TRUE(r.tablePaths);
    EXPECT_EQ(r.pairs.size(), 6u);
    // The table really approximates: its error against double is far above float rounding.
    EXPECT_GT(pair(r, "gpu-table", "cpu-double").maxAbs, 1e-4);
    for (const char* path : {"cpu-double", "cpu-float", "cpu-table", "gpu-analytic", "gpu-table"})
        EXPECT_GT(r.nsPerVertex.at(path), 0.0) << path;
}

TEST(Crosscheck, FourDimensionalScenePairsWithinTolerance)
{
    GlContext ctx;
    CrosscheckConfig c = smallConfig();
    c.dims = 4;
    c.time = 3.25;
    c.noise.hash = noise::Hash::Perm289;
    c.noise.tableRes = 8;
    c.shape = "plane";
    expectAllPass(runCrosscheck(ctx, c));
}

TEST(Crosscheck, PcgComparesAnalyticPathsOnly)
{
    GlContext ctx;
    CrosscheckConfig c = smallConfig();
    c.noise.hash = noise::Hash::Pcg;
    const CrosscheckReport r = runCrosscheck(ctx, c);
    expectAllPass(r);
    EXPECT_FALSE(r.tablePaths);
    EXPECT_EQ(r.pairs.size(), 3u);
}

TEST(Crosscheck, PerturbedTexelIsCaught)
{
    GlContext ctx;
    CrosscheckConfig c = smallConfig();
    // The texel nearest to vertex 0's octave-0 lookup (the sphere's pole, p = (0, 0, 1) * scale),
    // computed by the spec's sampling rule: x -> i = X r + floor(f r - 0.5), y row offset by P(Z).
    const int r = c.noise.tableRes, W = 61 * r;
    const double q[3] = {0.0, 0.0, 1.0 * c.scale};
    noise::AxisSplit s[3];
    for (int a = 0; a < 3; ++a) s[a] = noise::splitAxis(q[a], 0, 61);
    const uint32_t row = (s[1].i0 + noise::HashBbs61::perm(s[2].i0)) % 61u;
    const double ux = s[0].f * r - 0.5, uy = s[1].f * r - 0.5;
    const int ix = int(((int64_t(s[0].i0) * r + int64_t(std::floor(ux)) + (ux - std::floor(ux) > 0.5)) % W + W) % W);
    const int iy = int(((int64_t(row) * r + int64_t(std::floor(uy)) + (uy - std::floor(uy) > 0.5)) % W + W) % W);
    c.patchTable = [&](GpuNoise& g) { g.perturbTexel(ix, iy, 0, 0.5f); };
    const CrosscheckReport rep = runCrosscheck(ctx, c);
    EXPECT_FALSE(rep.pass());
    const PairStats& p = pair(rep, "gpu-table", "cpu-table");
    EXPECT_FALSE(p.pass) << reportText(rep);
    EXPECT_GT(p.maxAbs, 100 * p.tolerance);
    EXPECT_TRUE(pair(rep, "gpu-analytic", "cpu-float").pass);  // only the table was touched
}

TEST(Crosscheck, WrongHashBitIsCaught)
{
    GlContext ctx;
    for (int bit : {0, 2}) {
        CrosscheckConfig c = smallConfig();
        c.analyticOptions.testFlipHashBit = bit;
        const CrosscheckReport rep = runCrosscheck(ctx, c);
        EXPECT_FALSE(rep.pass());
        EXPECT_FALSE(pair(rep, "gpu-analytic", "cpu-float").pass) << "bit " << bit;
        EXPECT_FALSE(pair(rep, "gpu-analytic", "cpu-double").pass) << "bit " << bit;
        EXPECT_TRUE(pair(rep, "cpu-float", "cpu-double").pass);
        EXPECT_TRUE(pair(rep, "gpu-table", "cpu-table").pass);
    }
}

TEST(Crosscheck, RenderedPngIsNotBlank)
{
    GlContext ctx;
    CrosscheckConfig c = smallConfig();
    c.pngPath = ::testing::TempDir() + "voxnoise_crosscheck_" + std::to_string(getpid()) + ".png";
    c.imageSize = 128;
    std::remove(c.pngPath.c_str());
    const CrosscheckReport rep = runCrosscheck(ctx, c);
    const Image img = readPng(c.pngPath);
    ASSERT_EQ(img.width, 128);
    ASSERT_EQ(img.height, 128);
    // A flat or empty frame has luminance variance ~0; a lit, displaced sphere on a dark ground
    // has hundreds (0..255 scale).
    EXPECT_GT(lumaVariance(img), 100.0);
    EXPECT_NEAR(lumaVariance(img), rep.imageVariance, 1e-9);
    // The centre pixel is the sphere, the corner the background.
    const auto px = [&](int x, int y) { return int(img.rgba[4 * (size_t(y) * 128 + size_t(x))]) + img.rgba[4 * (size_t(y) * 128 + size_t(x)) + 2]; };
    EXPECT_NE(px(64, 64), px(1, 1));
}

TEST(Crosscheck, ComparePairStatistics)
{
    const PairStats s = comparePair("a", "b", {1.0, 2.0, 0.0, -1.0}, {1.0, 2.5, 0.001, -1.0}, 0.4, "");
    EXPECT_DOUBLE_EQ(s.maxAbs, 0.5);
    EXPECT_EQ(s.worst, 1u);
    EXPECT_DOUBLE_EQ(s.rms, std::sqrt((0.25 + 1e-6) / 4));
    EXPECT_DOUBLE_EQ(s.maxRel, 0.2);  // 0.5 / 2.5; the 0.001 / max(0.001, 0.01) term is 0.1
    EXPECT_FALSE(s.pass);
    EXPECT_FALSE(comparePair("a", "b", {std::nan("")}, {0.0}, 1.0, "").pass);
}

TEST(CrosscheckCli, WritesJsonAndPngAndExitsZero)
{
    const std::string tag = std::to_string(getpid());
    const std::string json = ::testing::TempDir() + "voxnoise_cc_" + tag + "_" + std::to_string(::getpid()) + ".json",
                      png = ::testing::TempDir() + "voxnoise_cc_" + tag + "_" + std::to_string(::getpid()) + ".png";
    std::string out;
    ASSERT_EQ(runCli("--vertices 4000 --image-size 96 --json " + json + " --png " + png, &out), 0) << out;
    EXPECT_NE(out.find("gpu-table"), std::string::npos) << out;
    std::ifstream f(json);
    const nlohmann::json j = nlohmann::json::parse(f);
    ASSERT_GE(j["pairs"].size(), 6u);
    for (const auto& p : j["pairs"]) {
        for (const char* k : {"a", "b", "max_abs", "rms", "max_rel", "tolerance", "pass"}) EXPECT_TRUE(p.contains(k)) << k;
        EXPECT_TRUE(p["pass"].get<bool>());
        EXPECT_LE(p["max_abs"].get<double>(), p["tolerance"].get<double>());
    }
    EXPECT_GT(j["timings"]["gpu-table_ns_per_vertex"].get<double>(), 0.0);
    EXPECT_GT(lumaVariance(readPng(png)), 100.0);
}

TEST(CrosscheckCli, BadInputExitsTwoWithMessage)
{
    std::string out;
    EXPECT_EQ(runCli("--dims 5", &out), 2);
    EXPECT_NE(out.find("--dims"), std::string::npos) << out;
    EXPECT_EQ(runCli("--table-res 0", &out), 2);
    EXPECT_EQ(runCli("--hash nope", &out), 2);
    EXPECT_NE(out.find("bbs61"), std::string::npos) << out;
    EXPECT_EQ(runCli("--mesh /nonexistent/file.obj", &out), 2);
    EXPECT_NE(out.find("/nonexistent/file.obj"), std::string::npos) << out;
    EXPECT_EQ(runCli("--fractal ridged", &out), 2);
    EXPECT_EQ(runCli("--mesh x.obj --vertices 100", &out), 2);
    EXPECT_NE(out.find("--vertices"), std::string::npos) << out;
}

TEST(CrosscheckCli, ObjMesh)
{
    // A unit cube as 6 quads, without normals (computed from the faces).
    const std::string obj = ::testing::TempDir() + "voxnoise_cube_" + std::to_string(getpid()) + ".obj";
    {
        std::ofstream f(obj);
        f << "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
             "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
    }
    const Mesh m = fromIoMesh(voxnoise::io::readMesh(obj));
    EXPECT_EQ(m.vertexCount(), 8u);
    EXPECT_EQ(m.indices.size(), 36u);
    // Corner normals point outwards, near the corner's diagonal (the fan triangulation weights the
    // three faces unevenly), and have unit length.
    for (size_t i = 0; i < 8; ++i) {
        double dot = 0, len = 0;
        for (int a = 0; a < 3; ++a) {
            dot += m.normals[3 * i + size_t(a)] * m.positions[3 * i + size_t(a)] / std::sqrt(3.0);
            len += double(m.normals[3 * i + size_t(a)]) * m.normals[3 * i + size_t(a)];
        }
        EXPECT_GT(dot, 0.8) << i;
        EXPECT_NEAR(len, 1.0, 1e-6) << i;
    }
    std::string out;
    EXPECT_EQ(runCli("--mesh " + obj, &out), 0) << out;
    EXPECT_NE(out.find("8 vertices"), std::string::npos) << out;
}
