/// @file test_velocity.cpp  velocity.h: the scene keys, the grid in the file, curl of the stated potential, divergence, determinism.
#include <voxnoise/io/error.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/velocity.h>

#include "volumes_test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

using namespace voxnoise::volumes;

namespace {

/// An animated sphere of 49^3 voxels with a velocity grid and the default wind; 4D modified noise.
const char* kScene = R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.05},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 3]},
  "velocity": {"enabled": true, "scale": 2.0}
})";

/// kScene with the members of @a extra merged in (RFC 7386 merge patch: nested objects merge).
Scene sceneWith(const std::string& extra = "")
{
    nlohmann::json j = nlohmann::json::parse(kScene);
    j.merge_patch(nlohmann::json::parse("{" + extra + "}"));
    return parseScene(j.dump(), "velocity.json");
}

openvdb::Vec3SGrid::Ptr velocityOf(const vntest::VdbFile& f)
{
    for (auto& g : *f.grids)
        if (g->getName() == "velocity") return openvdb::gridPtrCast<openvdb::Vec3SGrid>(g);
    return nullptr;
}

std::string sceneError(const std::string& text)
{
    try {
        parseScene(text, "bad.json");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(no error)";
}

/// The central-difference Jacobian of the stored grid at voxel @a c (h = one voxel); false where a
/// neighbour is inactive (its value is the background, not the field).
bool jacobian(const openvdb::Vec3SGrid& g, const openvdb::Coord& c, double vs, double J[3][3])
{
    auto acc = g.getConstAccessor();
    for (int b = 0; b < 3; ++b) {
        openvdb::Coord lo = c, hi = c;
        lo[b] -= 1;
        hi[b] += 1;
        openvdb::Vec3s vl, vh;
        if (!acc.probeValue(lo, vl) || !acc.probeValue(hi, vh)) return false;
        for (int a = 0; a < 3; ++a) J[a][b] = (double(vh[a]) - double(vl[a])) / (2.0 * vs);
    }
    return true;
}

double median(std::vector<double> v)
{
    if (v.empty()) return NAN;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
}

}  // namespace

// ---- the scene keys ----

TEST(VelocityScene, OffByDefaultWithStatedDefaults)
{
    const Scene s = defaultScene();
    EXPECT_FALSE(s.velocity);
    EXPECT_EQ(s.velocityScale, 1.0);
    EXPECT_EQ(s.velocityFrequency, 0.5);
    EXPECT_EQ(s.velocityOctaves, 2.0);
    EXPECT_TRUE(s.velocityWind);
    const Scene v = sceneWith();
    EXPECT_TRUE(v.velocity);
    EXPECT_EQ(v.velocityScale, 2.0);
}

TEST(VelocityScene, BadValuesNameTheKey)
{
    const std::pair<std::string, std::string> cases[] = {
        {R"({"velocity": {"enabled": "yes"}})", "/velocity/enabled: must be true or false"},
        {R"({"velocity": {"scale": -1}})", "/velocity/scale: must be in [0, 10000]"},
        {R"({"velocity": {"frequency": 0}})", "/velocity/frequency: must be in (0, 1000000]"},
        {R"({"velocity": {"octaves": 17}})", "/velocity/octaves: must be in (0, 16]"},
        {R"({"velocity": {"wind": 1}})", "/velocity/wind: must be true or false"},
        {R"({"velocity": {"speed": 1}})", "/velocity/speed: unknown key \"speed\"; allowed here: enabled, scale, frequency, octaves, wind"},
        {R"({"velocity": true})", "/velocity: must be an object"},
        {R"({"velocity": {"enabled": true}, "outputs": {"grid": "velocity"}})",
         "/outputs/grid: cannot be \"velocity\" while /velocity/enabled is true"},
        {R"({"velocity": {"enabled": true}, "noise": {"mode": "table"}})", "/noise/mode: \"table\" has no analytic gradient"},
        {R"({"velocity": {"enabled": true}, "noise": {"variant": "value-cubic"}})",
         "/noise/variant: \"value-cubic\" has no analytic gradient, which /velocity/enabled needs"},
    };
    for (const auto& [text, want] : cases) EXPECT_NE(sceneError(text).find(want), std::string::npos) << text << " -> " << sceneError(text);
}

// The same noises are fine without the velocity, and the gradient noises with it.
TEST(VelocityScene, GradientNoisesAccepted)
{
    EXPECT_NO_THROW(parseScene(R"({"noise": {"mode": "table"}})", "ok.json"));
    EXPECT_NO_THROW(parseScene(R"({"velocity": {"enabled": true}, "noise": {"mode": "factored"}})", "ok.json"));
    EXPECT_NO_THROW(parseScene(R"({"velocity": {"enabled": true}, "noise": {"mode": "rows"}})", "ok.json"));
    EXPECT_NO_THROW(parseScene(R"({"velocity": {"enabled": true}, "noise": {"variant": "improved"}})", "ok.json"));
}

TEST(VelocityScene, SetVelocityKeepsTheJsonInStep)
{
    Scene s = defaultScene();
    setVelocity(s, true);
    EXPECT_TRUE(s.velocity);
    EXPECT_TRUE(nlohmann::json::parse(s.json)["velocity"]["enabled"].get<bool>());
    EXPECT_TRUE(parseScene(s.json, "printed.json").velocity);
}

// ---- the grid ----

// The file holds a Vec3s grid "velocity" on exactly the density's active voxels, world units per
// second, and each stored value is VelocityModel::at's (the scalar gradients), bit for bit.
TEST(Velocity, GridOnTheDensitysActiveVoxelsEqualsTheScalarPath)
{
    const vntest::TempDir dir;
    const Scene s = sceneWith();
    const FrameStats st = writeFrame(s, 2, dir / "f.vdb");
    const auto f = vntest::readVdb(dir / "f.vdb");
    const auto vel = velocityOf(f);
    ASSERT_TRUE(vel);
    ASSERT_TRUE(f.density);
    EXPECT_EQ(vel->activeVoxelCount(), f.density->activeVoxelCount());
    EXPECT_EQ(vel->activeVoxelCount(), st.activeVoxels);
    EXPECT_GT(st.activeVoxels, 3000u);
    EXPECT_EQ(vel->metaValue<std::string>("voxnoise_velocity_unit"), "world units per second");
    EXPECT_NEAR(vel->transform().voxelSize()[0], 0.05, 1e-12);
    auto dacc = f.density->getConstAccessor();
    const VelocityModel model(s, 2);
    uint64_t checked = 0, mismatched = 0;
    double vmax = 0;
    for (auto it = vel->cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        EXPECT_TRUE(dacc.isValueOn(c)) << c;
        const openvdb::Vec3s v = *it;
        vmax = std::max(vmax, double(v.length()));
        if ((c.x() + 3 * c.y() + 7 * c.z()) % 17 != 0) continue;  // every 17th voxel through the scalar path
        const int64_t idx[3] = {c.x(), c.y(), c.z()};
        const auto w = model.at(idx);
        ++checked;
        if (std::memcmp(w.data(), v.asPointer(), sizeof w) != 0 && mismatched++ < 5)
            ADD_FAILURE() << "voxel " << c << ": file " << v << " scalar " << w[0] << "," << w[1] << "," << w[2];
    }
    EXPECT_GT(checked, 200u);
    EXPECT_EQ(mismatched, 0u);
    // Scale 2 over a normalised fBm: speeds of the order of the scale (|curl| of unit noise is a few).
    EXPECT_GT(vmax, 0.5);
    EXPECT_LT(vmax, 40.0);
}

// The issue's figure: the field is divergence-free analytically; on the stored grid the
// central-difference divergence is at most 1% of the central-difference Jacobian's Frobenius norm
// (median over the active voxels whose six neighbours are active).  Measured: see the output.
TEST(Velocity, StoredGridIsDivergenceFreeToOnePercent)
{
    const vntest::TempDir dir;
    for (const std::string& extra : {std::string(), std::string(R"("noise": {"precision": "double"})"),
                                    std::string(R"("domain": {"voxelSize": 0.04}, "velocity": {"frequency": 1.0, "octaves": 3})")}) {
        SCOPED_TRACE(extra);
        const Scene s = sceneWith(extra);
        writeFrame(s, 1, dir / "f.vdb");
        const auto vel = velocityOf(vntest::readVdb(dir / "f.vdb"));
        ASSERT_TRUE(vel);
        std::vector<double> ratio, div, frob;
        for (auto it = vel->cbeginValueOn(); it; ++it) {
            double J[3][3];
            if (!jacobian(*vel, it.getCoord(), s.voxelSize, J)) continue;
            double f2 = 0;
            for (auto& row : J)
                for (double x : row) f2 += x * x;
            const double d = std::fabs(J[0][0] + J[1][1] + J[2][2]);
            div.push_back(d);
            frob.push_back(std::sqrt(f2));
            ratio.push_back(d / std::sqrt(f2));
        }
        ASSERT_GT(ratio.size(), 2000u);
        const double medRatio = median(ratio), ofMedians = median(div) / median(frob);
        std::printf("divergence / |J|_F: median %.4f%%, median |div| / median |J|_F %.4f%% (%zu voxels; median |J|_F %.3g 1/s)\n",
                    100 * medRatio, 100 * ofMedians, ratio.size(), median(frob));
        EXPECT_LE(medRatio, 0.01);
        EXPECT_LE(ofMedians, 0.01);
        // Not trivially zero: a field without gradients would pass the ratio vacuously.
        EXPECT_GT(median(frob), 0.1);
    }
}

// The stored velocity is wind + curl psi of the potential velocity.h states, psi_c = (scale / Fv) N(q_c):
// against the curl of psi by central differences in double (h = 1e-4 world units, 2e-3 for float noise), at sampled
// active voxels, for float and double noise, 3D (static) and 4D.
TEST(Velocity, EqualsTheCurlOfTheStatedPotential)
{
    const vntest::TempDir dir;
    struct Case {
        std::string extra;
        double h;    ///< world units: small in double; in float large enough that the noise's rounding (~1e-7) over h stays small
        double tol;  ///< of |v - (wind + curl psi)| / scale: about h^2 N3 in double, 1e-7 / (h Fv) + h^2 N3 in float (N3: third derivatives of N)
    };
    const Case cases[] = {
        {R"("noise": {"precision": "double"})", 1e-4, 2e-5},
        {"", 2e-3, 2e-3},
        {R"("animation": {"evolution": 0.0})", 2e-3, 2e-3},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.extra);
        const Scene s = sceneWith(k.extra);
        writeFrame(s, 3, dir / "f.vdb");
        const auto vel = velocityOf(vntest::readVdb(dir / "f.vdb"));
        ASSERT_TRUE(vel);
        const VelocityModel model(s, 3);
        EXPECT_EQ(model.potential().dims(), s.noiseDims());
        const double h = k.h;
        double worst = 0;
        int n = 0;
        for (auto it = vel->cbeginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            if ((c.x() * 5 + c.y() * 11 + c.z() * 3) % 43 != 0) continue;
            const double p[3] = {c.x() * s.voxelSize, c.y() * s.voxelSize, c.z() * s.voxelSize};
            double d[3][3];  // d[comp][axis] = d psi_comp / d x_axis
            for (int comp = 0; comp < 3; ++comp)
                for (int a = 0; a < 3; ++a) {
                    double lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]};
                    lo[a] -= h;
                    hi[a] += h;
                    d[comp][a] = (model.psi(comp, hi) - model.psi(comp, lo)) / (2 * h);
                }
            const double curl[3] = {d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]};
            const openvdb::Vec3s v = *it;
            for (int a = 0; a < 3; ++a) worst = std::max(worst, std::fabs(double(v[a]) - (s.wind[size_t(a)] + curl[a])) / s.velocityScale);
            ++n;
        }
        EXPECT_GT(n, 100);
        std::printf("largest |v - (wind + curl psi)| / scale over %d voxels: %.3g\n", n, worst);
        EXPECT_LE(worst, k.tol);
    }
}

// velocity/wind false leaves the drift out: the difference of the two fields is the wind, voxel by voxel.
TEST(Velocity, WindKeyAddsTheDrift)
{
    const Scene with = sceneWith(), without = sceneWith(R"("velocity": {"wind": false})");
    const VelocityModel a(with, 2), b(without, 2);
    for (int64_t i = -10; i <= 10; i += 5) {
        const int64_t idx[3] = {i, 2 * i, -i};
        const auto va = a.at(idx), vb = b.at(idx);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(double(va[size_t(c)]) - double(vb[size_t(c)]), with.wind[size_t(c)], 1e-5);
    }
}

// Animated like the density: the field changes from frame to frame; with a loop of L frames frame
// f and f + L are the same, bit for bit.
TEST(Velocity, AnimatedAndLooping)
{
    const Scene s = sceneWith();
    const int64_t idx[3] = {3, -4, 5};
    const auto v1 = VelocityModel(s, 1).at(idx), v2 = VelocityModel(s, 2).at(idx);
    EXPECT_NE(std::memcmp(&v1, &v2, sizeof v1), 0);
    const Scene loop = sceneWith(R"("animation": {"frames": [1, 12], "loop": 8, "wind": [0, 0, 0], "evolution": 1.0})");
    const auto l1 = VelocityModel(loop, 1).at(idx), l9 = VelocityModel(loop, 9).at(idx), l2 = VelocityModel(loop, 2).at(idx);
    EXPECT_EQ(std::memcmp(&l1, &l9, sizeof l1), 0);
    EXPECT_NE(std::memcmp(&l1, &l2, sizeof l1), 0);
}

// Bit-identical files for 1 and 2 threads (the header's random UUID aside), for both writers, at
// full and half precision.
TEST(Velocity, SameBytesForAnyThreadCount)
{
    const vntest::TempDir dir;
    for (const std::string& extra : {std::string(), std::string(R"("outputs": {"half": true, "temperature": true})")}) {
        SCOPED_TRACE(extra);
        const Scene s = sceneWith(extra);
        {
            auto one = limitThreads(1);
            writeFrame(s, 2, dir / "t1.vdb");
        }
        {
            auto two = limitThreads(2);
            writeFrame(s, 2, dir / "t2.vdb");
        }
        EXPECT_EQ(vtest::vdbDifference(vntest::slurp(dir / "t1.vdb"), vntest::slurp(dir / "t2.vdb")), "");
        const auto a = velocityOf(vntest::readVdb(dir / "t1.vdb"));
        ASSERT_TRUE(a);
        EXPECT_GT(a->activeVoxelCount(), 0u);
        if (fastVdbWriterAvailable()) {
            const VdbWriter saved = vdbWriter();
            setVdbWriter(VdbWriter::OpenVdb);
            writeFrame(s, 2, dir / "ov.vdb");
            setVdbWriter(saved);
            // io::File writes the head padding entry empty, the fast writer to whole blocks.
            EXPECT_EQ(vtest::vdbDifference(vtest::unpaddedVdb(vntest::slurp(dir / "t1.vdb")), vtest::unpaddedVdb(vntest::slurp(dir / "ov.vdb"))),
                      "");
        }
    }
}

// Off (the default), the file has no velocity grid.
TEST(Velocity, NoGridWhenOff)
{
    const vntest::TempDir dir;
    writeFrame(sceneWith(R"("velocity": {"enabled": false})"), 1, dir / "f.vdb");
    const auto f = vntest::readVdb(dir / "f.vdb");
    EXPECT_FALSE(velocityOf(f));
    EXPECT_EQ(f.grids->size(), 1u);
}

// voxnoise cloud --velocity sets /velocity/enabled; the file and voxnoise info show the grid.
TEST(VelocityCli, SwitchWritesTheGrid)
{
    const vntest::TempDir dir;
    const std::string scene = dir.write("s.json", R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.08},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 1]}
})");
    auto r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --velocity --frames 1 --verbose", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("frame 1 velocity: curl noise at"), std::string::npos) << r.out;
    r = vntest::run("info " + (dir / "out/cloud_0001.vdb"), dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("velocity"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("vec3s"), std::string::npos) << r.out;
    const auto f = vntest::readVdb(dir / "out/cloud_0001.vdb");
    const auto vel = velocityOf(f);
    ASSERT_TRUE(vel);
    EXPECT_EQ(vel->activeVoxelCount(), f.density->activeVoxelCount());
    r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --print-scene --velocity", dir);
    EXPECT_TRUE(nlohmann::json::parse(r.out)["velocity"]["enabled"].get<bool>()) << r.out;
}

// Tiles (voxnoise cloud --tile, voxnoise merge) keep the velocity grid: the merged file is the
// untiled file's bytes, but the header's UUID.
TEST(VelocityCli, MergedTilesEqualTheUntiledFrame)
{
    const vntest::TempDir dir;
    nlohmann::json j = nlohmann::json::parse(kScene);
    j["domain"]["voxelSize"] = 0.03;  // 81^3 voxels: tiles of several blocks of leaves
    const std::string scene = dir.write("s.json", j.dump());
    auto r = vntest::run("cloud " + scene + " -o " + (dir / "ref") + " --frames 2 --quiet", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* t : {"1/2", "2/2"}) {
        r = vntest::run("cloud " + scene + " -o " + (dir / "tiles") + " --frames 2 --quiet --tile " + t, dir);
        ASSERT_EQ(r.code, 0) << r.err;
    }
    r = vntest::run("merge " + (dir / "tiles"), dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto f = vntest::readVdb(dir / "tiles/cloud_0002.vdb");
    ASSERT_TRUE(velocityOf(f));
    EXPECT_EQ(velocityOf(f)->activeVoxelCount(), f.density->activeVoxelCount());
    EXPECT_EQ(vtest::vdbDifference(vntest::slurp(dir / "ref/cloud_0002.vdb"), vntest::slurp(dir / "tiles/cloud_0002.vdb")), "");
}

namespace {

// A velocity grid is read as floats through its length ("velocity") and its components
// ("velocity.x", ".y", ".z"): `voxnoise slice` and `render` take it, voxel for voxel.
TEST(VelocityRead, SliceTakesTheLengthAndEachComponent)
{
    const vntest::TempDir dir;
    const Scene s = sceneWith();
    writeFrame(s, 2, dir / "f.vdb");
    const auto f = vntest::readVdb(dir / "f.vdb");
    const auto vel = velocityOf(f);
    ASSERT_TRUE(vel);
    const openvdb::CoordBBox box = vel->evalActiveVoxelBoundingBox();
    SlicePosition at;
    at.kind = SlicePosition::Kind::Index;
    at.index = (box.min().z() + box.max().z()) / 2;
    auto acc = vel->getConstAccessor();
    for (int view = -1; view < 3; ++view) {
        const std::string name = view < 0 ? "velocity" : "velocity." + std::string(1, char('x' + view));
        SCOPED_TRACE(name);
        const GridSlice sl = readSlice(dir / "f.vdb", name, 2, at);
        ASSERT_EQ(sl.width, box.dim().x());
        ASSERT_EQ(sl.height, box.dim().y());
        size_t moving = 0;
        for (int y = 0; y < sl.height; ++y)
            for (int x = 0; x < sl.width; ++x) {
                const openvdb::Vec3s v = acc.getValue(openvdb::Coord(sl.originX + x, sl.originY + y, at.index));
                const float want = view < 0 ? v.length() : v[view];
                ASSERT_EQ(sl.values[size_t(y) * size_t(sl.width) + size_t(x)], want) << x << ", " << y;
                moving += want != 0;
            }
        EXPECT_GT(moving, 100u);
    }
    try {
        readSlice(dir / "f.vdb", "velocity.w", 2, at);
        FAIL() << "no error";
    } catch (const voxnoise::io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("grid 'velocity.w' not found; the file has: density, velocity"), std::string::npos)
            << e.what();
    }
}

}  // namespace
