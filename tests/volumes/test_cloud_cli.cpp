/// @file test_cloud_cli.cpp  End to end: `voxnoise cloud` on small scenes, files read back with OpenVDB and checked
/// against noise/ evaluated at the voxel centres; determinism, loops, reruns, interrupted writes, `voxnoise info`.
#include "volumes_test_util.h"

#include <voxnoise/noise/fractal.h>
#include <voxnoise/version.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <csignal>
#include <thread>

#include <cstring>

#include <fcntl.h>
#include <sys/wait.h>

using namespace voxnoise;

namespace {

/// A small animated sphere: 61^3 voxel domain, fbm, erosion, height gradient, temperature grid.
const char* kSmallScene = R"({
  // comments are allowed
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.04},
  "noise": {"offset": [0.25, 1.5, -3.25, 0.5]},
  "fractal": {"kind": "fbm", "frequency": 2.0, "octaves": 5},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9, "falloff": 0.5,
            "height": {"enabled": true, "base": -0.6, "width": 0.3}},
  "density": {"amplitude": 2.5, "coverage": 1.3, "erosion": 0.3, "threshold": 0.02, "remap": [0.0, 0.7]},
  "animation": {"frames": [1, 4], "fps": 48, "evolution": 0.5, "wind": [0.2, 0.0, 0.1]},
  "outputs": {"temperature": true}
})";

double smooth01(double x) { return x <= 0 ? 0.0 : x >= 1 ? 1.0 : x * x * (3.0 - 2.0 * x); }
double clamp01(double x) { return x < 0 ? 0.0 : x > 1 ? 1.0 : x; }
/// docs/SCENES.md: sat(x) = 0 for x <= 0, x / sqrt(1 + x^2) above.
double sat(double x) { return x > 0 ? x / std::sqrt(1.0 + x * x) : 0.0; }

/// The density of docs/SCENES.md ("How density is made"), written again from the documentation:
/// sphere and blob shapes, noise through Fractal::eval (the point evaluator), not through volumes/.
struct Reference {
    const volumes::Scene& s;
    double t;
    std::unique_ptr<noise::Fractal> base, erosion;

    Reference(const volumes::Scene& scene, int frame) : s(scene)
    {
        t = s.loop > 0 ? double(((frame % s.loop) + s.loop) % s.loop) / s.fps : double(frame) / s.fps;
        const int dims = s.evolutionUsed != 0 ? 4 : 3;
        noise::NoiseSpec ns = s.noise;  // period[3] = K with a loop
        noise::FractalSpec fs = s.fractal;
        fs.footprint = s.voxelSize * s.frequency;
        base = std::make_unique<noise::Fractal>(ns, fs, dims);
        noise::FractalSpec es = s.fractal;
        es.kind = noise::FractalKind::Fbm;
        es.octaves = s.erosionOctaves;
        es.footprint = s.voxelSize * s.frequency * s.erosionFrequency;
        if (s.erosion > 0) erosion = std::make_unique<noise::Fractal>(ns, es, dims);
    }

    float noiseAt(const noise::Fractal& f, const openvdb::Coord& c, double freq, const double* extra) const
    {
        const int64_t x[3] = {c.x(), c.y(), c.z()};
        double q[4];
        const double step = s.voxelSize * freq;
        for (int a = 0; a < 3; ++a)  // docs/SCENES.md: the voxel's own index, whatever leaf or run it is in
            q[a] = ((s.offset[size_t(a)] + extra[a]) - (s.wind[size_t(a)] * t) * freq) + double(x[a]) * step;
        q[3] = (s.offset[3] + extra[3]) + s.evolutionUsed * t;
        return float(f.eval(q));
    }

    double envelope(const openvdb::Coord& c) const
    {
        const double p[3] = {double(c.x()) * s.voxelSize, double(c.y()) * s.voxelSize, double(c.z()) * s.voxelSize};
        auto sphere = [&](const volumes::Vec3& centre, double r) {
            const double dx = p[0] - centre[0], dy = p[1] - centre[1], dz = p[2] - centre[2];
            return std::sqrt(dx * dx + dy * dy + dz * dz) - r;
        };
        double sd = 0;
        if (s.shape == volumes::ShapeType::Sphere) {
            sd = sphere(s.center, s.radius);
        } else {
            // Blobs: the polynomial smooth union, folded in order (docs/SCENES.md).
            EXPECT_EQ(s.shape, volumes::ShapeType::Blobs);
            for (size_t i = 0; i < s.blobs.size(); ++i) {
                const double di = sphere(s.blobs[i].center, s.blobs[i].radius);
                if (i == 0 || s.blend <= 0) {
                    sd = i == 0 ? di : std::min(sd, di);
                    continue;
                }
                const double h = std::max(s.blend - std::fabs(sd - di), 0.0) / s.blend;
                sd = std::min(sd, di) - h * h * s.blend * 0.25;
            }
        }
        double e = smooth01(-sd / s.falloff);
        if (s.heightEnabled) e *= smooth01((p[2] - s.heightBase) / s.heightWidth);
        // The domain fade: the distance to the nearest boundary voxel centre over 8 voxels.
        double t = HUGE_VAL;
        for (int a = 0; a < 3; ++a) {
            const double lo = std::ceil(s.domainMin[size_t(a)] / s.voxelSize) * s.voxelSize;
            const double hi = std::floor(s.domainMax[size_t(a)] / s.voxelSize) * s.voxelSize;
            t = std::min({t, p[a] - lo, hi - p[a]});
        }
        return e * smooth01(t / (8 * s.voxelSize));
    }

    double density(const openvdb::Coord& c) const
    {
        static const double kZero[4] = {0, 0, 0, 0};
        static const double kErosion[4] = {19.19, 7.31, 13.71, 3.37};  // docs/SCENES.md
        const double e = envelope(c);
        const float n = noiseAt(*base, c, s.frequency, kZero);
        const bool signedSum = s.fractal.kind == noise::FractalKind::Fbm || s.fractal.kind == noise::FractalKind::None;
        const double nb = sat(signedSum ? 0.5 + 0.5 * (s.amplitude * double(n)) : s.amplitude * double(n));
        const double d1 = std::max(nb - (1.0 - s.coverage * e), 0.0);
        double d2 = d1;
        if (erosion) {
            const float m = noiseAt(*erosion, c, s.frequency * s.erosionFrequency, kErosion);
            d2 = std::max(d1 - s.erosion * clamp01(0.5 * (double(m) + 1.0)) * (1.0 - std::min(d1, 1.0)), 0.0);
        }
        const double r = sat((d2 - s.remap[0]) / (s.remap[1] - s.remap[0]));
        return s.scale * (s.contrast == 1.0 ? r : std::pow(r, s.contrast));
    }
};

uint64_t domainVoxels(const volumes::Scene& s) { return volumes::domainIndexBox(s).voxels(); }

openvdb::FloatGrid::Ptr gridOf(const vntest::VdbFile& f, const std::string& name)
{
    for (auto& g : *f.grids)
        if (g->getName() == name) return openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    return nullptr;
}

/// Mean |a - b| over the union of active voxels.
double meanDifference(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b)
{
    double sum = 0;
    uint64_t n = 0;
    auto ab = b.getConstAccessor();
    auto aa = a.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it, ++n) sum += std::fabs(double(*it) - double(ab.getValue(it.getCoord())));
    for (auto it = b.cbeginValueOn(); it; ++it)
        if (!aa.isValueOn(it.getCoord())) {
            sum += std::fabs(double(*it));
            ++n;
        }
    return n ? sum / double(n) : 0.0;
}

/// Compare the grid with the reference at sampled voxels all over the domain (skipped leaves included)
/// and at every active voxel of a few leaves.  Exact: the same double operations, then float.
void checkAgainstReference(const volumes::Scene& s, int frame, const openvdb::FloatGrid& grid, const openvdb::FloatGrid* temp)
{
    const Reference ref(s, frame);
    const volumes::IndexBox box = volumes::domainIndexBox(s);
    auto acc = grid.getConstAccessor();
    uint64_t state = 12345;
    auto next = [&state](int64_t lo, int64_t hi) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return lo + int64_t((state >> 33) % uint64_t(hi - lo + 1));
    };
    int checked = 0, active = 0, mismatches = 0;
    auto check = [&](const openvdb::Coord& c) {
        const float want = float(ref.density(c));
        const bool wantOn = want > float(s.threshold);
        float got = -1;
        const bool on = acc.probeValue(c, got);
        ++checked;
        active += wantOn;
        if (on != wantOn || (wantOn && got != want) || (!wantOn && got != 0.0f)) {
            if (++mismatches <= 5)
                ADD_FAILURE() << "frame " << frame << " voxel " << c << ": file " << got << (on ? " (on)" : " (off)")
                              << ", reference " << want << (wantOn ? " (on)" : " (off)");
        }
        if (temp && wantOn) {
            EXPECT_EQ(temp->getConstAccessor().getValue(c), float(ref.envelope(c))) << c;
        }
    };
    for (int i = 0; i < 3000; ++i)
        check(openvdb::Coord(int(next(box.lo[0], box.hi[0])), int(next(box.lo[1], box.hi[1])), int(next(box.lo[2], box.hi[2]))));
    int leaves = 0;
    for (auto it = grid.tree().cbeginLeaf(); it && leaves < 6; ++it, ++leaves)
        for (auto v = it->cbeginValueOn(); v; ++v) check(v.getCoord());
    EXPECT_EQ(mismatches, 0) << "of " << checked << " voxels";
    EXPECT_GT(active, 100) << "too few active voxels sampled for the check to mean something";
}

}  // namespace

TEST(CloudCli, EndToEndSmallSceneReadsBackWithNamesClassTransformAndMetadata)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    const volumes::Scene s = volumes::parseScene(kSmallScene, "small.json");
    const auto r = vntest::run("cloud " + scenePath + " -o " + (dir / "out") + " --threads 2 --verbose", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    // Plain lines (no TTY), one summary per frame, with (--verbose) the evaluated-vs-domain count.
    for (int f = 1; f <= 4; ++f) EXPECT_NE(r.out.find("frame " + std::to_string(f) + " ("), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("of " + std::to_string(domainVoxels(s)) + " domain voxels"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find('\r'), std::string::npos);

    const auto f = vntest::readVdb(dir / "out/cloud_0002.vdb");
    ASSERT_TRUE(f.density);
    ASSERT_EQ(f.grids->size(), 2u);
    const auto temp = gridOf(f, "temperature");
    ASSERT_TRUE(temp);
    EXPECT_EQ(f.density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_TRUE(f.density->transform().isLinear());
    EXPECT_EQ(f.density->transform().voxelSize(), openvdb::Vec3d(0.04));
    EXPECT_EQ(f.density->transform().indexToWorld(openvdb::Coord(10, -5, 3)), openvdb::Vec3d(0.4, -0.2, 0.12));
    EXPECT_EQ(f.density->background(), 0.0f);

    const auto& m = *f.meta;
    EXPECT_EQ(m.metaValue<std::string>("voxnoise_scene"), s.json);
    EXPECT_EQ(m.metaValue<int32_t>("voxnoise_frame"), 2);
    EXPECT_EQ(m.metaValue<double>("voxnoise_time"), 2.0 / 48.0);
    EXPECT_EQ(m.metaValue<double>("voxnoise_voxel_size"), 0.04);
    EXPECT_EQ(m.metaValue<std::string>("voxnoise_variant"), "modified");
    EXPECT_EQ(m.metaValue<std::string>("voxnoise_hash"), "bbs61");
    EXPECT_EQ(m.metaValue<std::string>("voxnoise_version"), VOXNOISE_VERSION_STRING);
    EXPECT_EQ(m.metaValue<int32_t>("voxnoise_noise_dims"), 4);
    EXPECT_EQ(m.metaValue<std::string>("creator").rfind("voxnoise", 0), 0u);

    // Density in range and sparse; temperature on the same voxels, in [0, 1].
    const auto mm = openvdb::tools::minMax(f.density->tree());
    EXPECT_GT(mm.min(), float(s.threshold));
    EXPECT_LE(mm.max(), float(s.scale));
    const uint64_t active = f.density->activeVoxelCount();
    EXPECT_GT(active, 1000u);
    EXPECT_LT(double(active), 0.35 * double(domainVoxels(s)));
    EXPECT_EQ(temp->activeVoxelCount(), active);
    const auto tm = openvdb::tools::minMax(temp->tree());
    EXPECT_GE(tm.min(), 0.0f);
    EXPECT_LE(tm.max(), 1.0f);
    // Every active voxel lies in the domain.
    const auto bbox = f.density->evalActiveVoxelBoundingBox();
    const auto box = volumes::domainIndexBox(s);
    for (int a = 0; a < 3; ++a) {
        EXPECT_GE(bbox.min()[a], box.lo[size_t(a)]);
        EXPECT_LE(bbox.max()[a], box.hi[size_t(a)]);
    }
}

TEST(CloudCli, VoxelValuesEqualNoiseAtTheVoxelCentres)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    const volumes::Scene s = volumes::parseScene(kSmallScene, "small.json");
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "out") + " --frames 3", dir).code, 0);
    const auto f = vntest::readVdb(dir / "out/cloud_0003.vdb");
    checkAgainstReference(s, 3, *f.density, gridOf(f, "temperature").get());

    // A static scene (3D noise), turbulence, no erosion, contrast, a box-free sphere without height.
    const std::string text = R"({"domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.04},
        "noise": {"seed": 7}, "fractal": {"kind": "turbulence", "frequency": 1.5, "octaves": 4.5},
        "shape": {"type": "sphere", "center": [0.1, 0, 0], "radius": 1.0, "falloff": 0.6, "height": {"enabled": false}},
        "density": {"erosion": 0, "contrast": 1.7, "scale": 2.0, "threshold": 0.05},
        "animation": {"frames": [5, 5], "evolution": 0, "wind": [0.3, 0.1, 0]}})";
    const volumes::Scene st = volumes::parseScene(text, "static.json");
    ASSERT_EQ(vntest::run("cloud " + dir.write("static.json", text) + " -o " + (dir / "st"), dir).code, 0);
    const auto g = vntest::readVdb(dir / "st/cloud_0005.vdb");
    EXPECT_EQ(g.meta->metaValue<int32_t>("voxnoise_noise_dims"), 3);
    checkAgainstReference(st, 5, *g.density, nullptr);

    // Blobs (the default cumulus's shape, per-leaf blob culling in the fill) at a coarse voxel size.
    const std::string blobs = R"({"domain": {"voxelSize": 0.1}, "animation": {"frames": [7, 7]}, "outputs": {"temperature": true}})";
    const volumes::Scene sb = volumes::parseScene(blobs, "blobs.json");
    ASSERT_EQ(vntest::run("cloud " + dir.write("blobs.json", blobs) + " -o " + (dir / "bl"), dir).code, 0);
    const auto h = vntest::readVdb(dir / "bl/cloud_0007.vdb");
    checkAgainstReference(sb, 7, *h.density, gridOf(h, "temperature").get());
}

TEST(CloudCli, FramesDifferAndChangeContinuouslyInTime)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "out"), dir).code, 0);
    openvdb::FloatGrid::Ptr g[5];
    for (int fr = 1; fr <= 4; ++fr) g[fr] = vntest::readVdb(dir / ("out/cloud_000" + std::to_string(fr) + ".vdb")).density;
    const double d12 = meanDifference(*g[1], *g[2]), d13 = meanDifference(*g[1], *g[3]), d14 = meanDifference(*g[1], *g[4]);
    EXPECT_GT(d12, 0.0);
    // One frame (1/48 s) moves the density a little; the change grows with the time between frames.
    EXPECT_LT(d12, 0.05);
    EXPECT_GT(d13, 1.3 * d12);
    EXPECT_GT(d14, 1.3 * d13 * 0.9);
    EXPECT_GT(d14, d12 * 2.0);
}

TEST(CloudCli, LoopFrameOneEqualsFrameOnePlusL)
{
    vntest::TempDir dir;
    const std::string text = R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.04},
        "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.8, "falloff": 0.4, "height": {"enabled": false}},
        "fractal": {"kind": "fbm", "frequency": 2.0},
        "animation": {"frames": [1, 4], "fps": 24, "loop": 3, "evolution": 8, "wind": [0, 0, 0]}})";
    const volumes::Scene s = volumes::parseScene(text, "loop.json");
    ASSERT_EQ(s.loopPeriod, 1u);
    const auto r = vntest::run("cloud " + dir.write("loop.json", text) + " -o " + (dir / "out"), dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto f1 = vntest::readVdb(dir / "out/cloud_0001.vdb").density;
    const auto f2 = vntest::readVdb(dir / "out/cloud_0002.vdb").density;
    const auto f4 = vntest::readVdb(dir / "out/cloud_0004.vdb").density;
    std::string why;
    EXPECT_TRUE(vntest::sameVoxels(*f1, *f4, &why)) << why;
    EXPECT_FALSE(vntest::sameVoxels(*f1, *f2));
    EXPECT_GT(f1->activeVoxelCount(), 1000u);
    // The last frame of the loop flows into the first: the step 3 -> 4 (= 1) is like any other step.
    const auto f3 = vntest::readVdb(dir / "out/cloud_0003.vdb").density;
    const double step12 = meanDifference(*f1, *f2), step34 = meanDifference(*f3, *f4);
    EXPECT_GT(step34, 0.0);
    EXPECT_LT(step34, 2.0 * step12);
    EXPECT_GT(step34, 0.5 * step12);
    // And the frames of the loop are the noise at the wrapped time (frame 4 -> phase 1).
    checkAgainstReference(s, 4, *f4, nullptr);
}

TEST(CloudCli, ThreadCountDoesNotChangeAnyVoxel)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "t1") + " --threads 1 --frames 1-2", dir).code, 0);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "t2") + " --threads 2 --frames 1-2", dir).code, 0);
    for (const char* name : {"cloud_0001.vdb", "cloud_0002.vdb"}) {
        const auto a = vntest::readVdb(dir / (std::string("t1/") + name));
        const auto b = vntest::readVdb(dir / (std::string("t2/") + name));
        std::string why;
        EXPECT_TRUE(vntest::sameVoxels(*a.density, *b.density, &why)) << name << ": " << why;
        EXPECT_TRUE(vntest::sameVoxels(*gridOf(a, "temperature"), *gridOf(b, "temperature"), &why)) << name << ": " << why;
    }
}

// Mode rows (docs/NOISE-SPEC.md, "Evaluation by x rows"): the fill's grid kernel, octave adds and
// early exit give the restated formula through the point evaluator in that mode, bit for bit, for
// any thread count; against mode direct the same cloud with other last bits.
TEST(CloudCli, ModeRowsGivesItsFormulaForAnyThreadCountAndOtherLastBitsThanDirect)
{
    vntest::TempDir dir;
    const std::string rows = R"({"domain": {"voxelSize": 0.05}, "noise": {"mode": "rows"}, "animation": {"frames": [7, 7]},
        "outputs": {"temperature": true}})";
    const std::string direct = R"({"domain": {"voxelSize": 0.05}, "noise": {"mode": "direct"}, "animation": {"frames": [7, 7]},
        "outputs": {"temperature": true}})";
    const volumes::Scene s = volumes::parseScene(rows, "rows.json");
    ASSERT_EQ(s.noise.mode, noise::Mode::Rows);
    const std::string rowsPath = dir.write("rows.json", rows);
    for (const char* threads : {"1", "2"}) {
        const auto r = vntest::run("cloud " + rowsPath + " -o " + (dir / (std::string("r") + threads)) + " --threads " + threads, dir);
        ASSERT_EQ(r.code, 0) << r.err;
    }
    ASSERT_EQ(vntest::run("cloud " + dir.write("direct.json", direct) + " -o " + (dir / "d"), dir).code, 0);
    const auto a = vntest::readVdb(dir / "r1/cloud_0007.vdb");
    const auto b = vntest::readVdb(dir / "r2/cloud_0007.vdb");
    const auto d = vntest::readVdb(dir / "d/cloud_0007.vdb");
    EXPECT_EQ(a.meta->metaValue<std::string>("voxnoise_mode"), "rows");
    std::string why;
    EXPECT_TRUE(vntest::sameVoxels(*a.density, *b.density, &why)) << why;
    checkAgainstReference(s, 7, *a.density, gridOf(a, "temperature").get());
    EXPECT_FALSE(vntest::sameVoxels(*a.density, *d.density));
    double worst = 0;
    uint64_t differ = 0, both = 0;
    auto acc = d.density->getConstAccessor();
    for (auto v = a.density->cbeginValueOn(); v; ++v) {
        float w = 0;
        if (!acc.probeValue(v.getCoord(), w)) continue;
        ++both;
        differ += w != *v ? 1 : 0;
        worst = std::max(worst, std::fabs(double(w) - double(*v)));
    }
    EXPECT_GT(both, 1000u);
    EXPECT_GT(differ, 0u);
    EXPECT_LT(worst, 1e-4) << differ << " of " << both << " voxels differ";
    char buf[120];
    std::snprintf(buf, sizeof buf, "max %.3e, %llu of %llu voxels differ", worst, (unsigned long long)differ,
                  (unsigned long long)both);
    RecordProperty("rows_vs_direct_density", buf);
}

TEST(CloudCli, RerunSkipsCompleteFramesAndForceRedoesThem)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    const std::string out = dir / "out";
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + out + " --frames 1-2", dir).code, 0);
    const auto t1 = std::filesystem::last_write_time(out + "/cloud_0001.vdb");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto r = vntest::run("cloud " + scenePath + " -o " + out + " --frames 1-3", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("frame 1 (1/3): cloud_0001.vdb is complete for this scene, skipped"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame 2 (2/3): "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("1 frame written, 2 skipped"), std::string::npos) << r.out;
    EXPECT_EQ(std::filesystem::last_write_time(out + "/cloud_0001.vdb"), t1);

    r = vntest::run("cloud " + scenePath + " -o " + out + " --frames 1 --force", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out.find(", skipped"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("1 frame written, 0 skipped"), std::string::npos) << r.out;
    EXPECT_NE(std::filesystem::last_write_time(out + "/cloud_0001.vdb"), t1);

    // Another scene in the same folder: the old files are not complete for it, and are only
    // overwritten with --force (CloudCli.AFolderOfAnotherScenesFramesIsRefusedUnlessForce).
    std::string other = kSmallScene;
    other.replace(other.find("\"threshold\": 0.02"), 17, "\"threshold\": 0.05");
    r = vntest::run("cloud " + dir.write("other.json", other) + " -o " + out + " --frames 1-2 --force", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("2 frames written, 0 skipped"), std::string::npos) << r.out;
    // A truncated file is redone, not trusted.
    std::filesystem::resize_file(out + "/cloud_0002.vdb", 100);
    r = vntest::run("cloud " + dir.write("other.json", other) + " -o " + out + " --frames 1-2", dir);
    EXPECT_NE(r.out.find("1 frame written, 1 skipped"), std::string::npos) << r.out;
    EXPECT_GT(vntest::readVdb(out + "/cloud_0002.vdb").density->activeVoxelCount(), 0u);
}

TEST(CloudCli, AFolderOfAnotherScenesFramesIsRefusedUnlessForce)
{
    vntest::TempDir dir;
    const std::string out = dir / "out";
    ASSERT_EQ(vntest::run("cloud " + dir.write("small.json", kSmallScene) + " -o " + out + " --frames 1-2", dir).code, 0);
    const std::string before = vtest::slurp(out + "/cloud_0001.vdb");
    std::string other = kSmallScene;
    other.replace(other.find("\"threshold\": 0.02"), 17, "\"threshold\": 0.05");
    const std::string otherPath = dir.write("other.json", other);
    auto r = vntest::run("cloud " + otherPath + " -o " + out + " --frames 1-3", dir);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find(out + "/cloud_0001.vdb holds a frame of a different scene"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("/density/threshold (this scene 0.05, the file's 0.02)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 4096u);
    EXPECT_EQ(vtest::slurp(out + "/cloud_0001.vdb"), before);  // untouched
    EXPECT_FALSE(std::filesystem::exists(out + "/cloud_0003.vdb"));  // nothing written at all

    // --force overwrites that scene's frames.
    r = vntest::run("cloud " + otherPath + " -o " + out + " --frames 1-3 --force", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("3 frames written"), std::string::npos) << r.out;
    EXPECT_EQ(vntest::readVdb(out + "/cloud_0001.vdb").meta->metaValue<std::string>("voxnoise_scene"),
              volumes::parseScene(other, "other.json").json);

    // A .vdb that voxnoise did not write, under a frame's name, is not overwritten either.
    {
        openvdb::initialize();
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName("density");
        g->tree().setValue(openvdb::Coord(1, 2, 3), 1.0f);
        openvdb::io::File(out + "/cloud_0004.vdb").write(openvdb::GridCPtrVec{g});
    }
    r = vntest::run("cloud " + otherPath + " -o " + out + " --frames 4", dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("cloud_0004.vdb is a .vdb file that voxnoise cloud did not write"), std::string::npos) << r.err;
    // A frame cut short in its header is a damaged frame of a killed run: redone, no refusal.
    std::filesystem::resize_file(out + "/cloud_0004.vdb", 40);
    r = vntest::run("cloud " + otherPath + " -o " + out + " --frames 4", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_GT(vntest::readVdb(out + "/cloud_0004.vdb").density->activeVoxelCount(), 0u);
}

/// True when some process holds a lock on part of @a file (fcntl F_OFD_GETLK over the whole file).
bool someoneLocks(const std::string& file)
{
    const int fd = ::open(file.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) return false;
    struct flock fl;
    std::memset(&fl, 0, sizeof fl);
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    const bool held = ::fcntl(fd, F_OFD_GETLK, &fl) == 0 && fl.l_type != F_UNLCK;
    ::close(fd);
    return held;
}

TEST(CloudCli, ASecondRunOfTheSameFramesRefusesOtherFramesShareTheFolder)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    const std::string out = dir / "out";
    // A first run, stopped (SIGSTOP) as soon as it holds its frames' lock: it holds it while the others run.
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const int null = ::open("/dev/null", O_WRONLY);
        ::dup2(null, 1);
        ::dup2(null, 2);
        ::execl(VOXNOISE_EXE, VOXNOISE_EXE, "cloud", scenePath.c_str(), "-o", out.c_str(), "--frames", "1-400", "--quiet",
                static_cast<char*>(nullptr));
        ::_exit(127);
    }
    bool held = false;
    for (int i = 0; i < 20000 && !held; ++i) {
        held = someoneLocks(out + "/.voxnoise.lock");
        if (!held) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ::kill(pid, SIGSTOP);
    ASSERT_TRUE(held) << "the first run never took its lock";

    auto r = vntest::run("cloud " + scenePath + " -o " + out + " --frames 3", dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("output folder " + out + " is in use by another voxnoise cloud run writing some of frames 3-3"),
              std::string::npos)
        << r.err;
    // Other frames (as the tasks of voxnoise farm) share the folder.
    r = vntest::run("cloud " + scenePath + " -o " + out + " --frames 401-402", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out + "/cloud_0402.vdb"));

    // Killed by SIGKILL, the first run leaves no stuck lock: the kernel drops it with the process.
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    EXPECT_FALSE(someoneLocks(out + "/.voxnoise.lock"));
    r = vntest::run("cloud " + scenePath + " -o " + out + " --frames 3", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(vntest::readVdb(out + "/cloud_0003.vdb").density->activeVoxelCount() > 0);
}

TEST(CloudCli, EmptyAndNoiseFreeFramesAreReportedWithWhy)
{
    vntest::TempDir dir;
    // The shape outside the domain: empty frames, exit 0, and a warning that says why.
    auto r = vntest::run("cloud " +
                             dir.write("outside.json", R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.1},
                               "shape": {"type": "sphere", "center": [9, 0, 0], "radius": 0.5}, "animation": {"frames": [1, 3]}})") +
                             " -o " + (dir / "outside") + " --quiet",
                         dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: frame 1 (" + (dir / "outside") + "/cloud_0001.vdb) has no active voxel: the shape"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("lies outside the domain"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("warning: 3 frames have no active voxel (the first: frame 1)"), std::string::npos) << r.err;
    EXPECT_EQ(vntest::readVdb(dir / "outside/cloud_0002.vdb").density->activeVoxelCount(), 0u);
    EXPECT_LT(r.err.size(), 4096u);

    // Nothing above the threshold: the other reason.
    r = vntest::run("cloud " +
                        dir.write("faint.json", R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.1},
                          "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.8}, "density": {"amplitude": 0.05, "threshold": 0.99},
                          "animation": {"frames": [1, 1]}})") +
                        " -o " + (dir / "faint"),
                    dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("has no active voxel: no voxel's density rises above /density/threshold 0.99"), std::string::npos) << r.err;

    // A voxel coarser than the band limit allows for the first octave: noise-free frames, and the fix.
    r = vntest::run("cloud " +
                        dir.write("coarse.json", R"({"domain": {"min": [-1, -1, -1], "max": [1, 1, 1], "voxelSize": 0.3},
                          "fractal": {"frequency": 2.0, "octaves": 4}, "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9},
                          "animation": {"frames": [1, 1]}})") +
                        " -o " + (dir / "coarse") + " --verbose",
                    dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: the band limit drops all 4 octaves of the base noise"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("use a /domain/voxelSize below 0.25"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("0 of 4 octaves"), std::string::npos) << r.out;

    // A normal scene warns of nothing.
    r = vntest::run("cloud " + dir.write("small.json", kSmallScene) + " -o " + (dir / "small") + " --frames 1", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

TEST(CloudCli, TinyVoxelSizeGetsTheRightAdvice)
{
    vntest::TempDir dir;
    const auto r = vntest::run("cloud " + dir.write("tiny.json", R"({"domain": {"voxelSize": 1e-300}})") + " -o " + (dir / "o"), dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("/domain/voxelSize: voxel size 1e-300 puts voxel indices on x beyond 2^30"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("use a voxel size of at least"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("smaller voxel size"), std::string::npos) << r.err;
}

TEST(CloudCli, BothVdbWritersGiveTheSameFilesButTheUuid)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    auto r = vntest::run("cloud " + scenePath + " -o " + (dir / "openvdb") + " --frames 1-2 --vdb-writer openvdb", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    r = vntest::run("cloud " + scenePath + " -o " + (dir / "default") + " --frames 1-2", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* name : {"cloud_0001.vdb", "cloud_0002.vdb"}) {
        const std::string a = dir / (std::string("openvdb/") + name), b = dir / (std::string("default/") + name);
        std::string why;
        const auto fa = vntest::readVdb(a), fb = vntest::readVdb(b);
        EXPECT_TRUE(vntest::sameVoxels(*fa.density, *fb.density, &why)) << name << ": " << why;
        // io::File writes the head padding entry empty, the fast writer to whole blocks.
        EXPECT_EQ(vtest::vdbDifference(vtest::unpaddedVdb(vtest::slurp(a)), vtest::unpaddedVdb(vtest::slurp(b))), "") << name;
    }
    if (volumes::fastVdbWriterAvailable()) {
        EXPECT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "fast") + " --frames 1 --vdb-writer fast", dir).code, 0);
    } else {
        r = vntest::run("cloud " + scenePath + " -o " + (dir / "fast") + " --frames 1 --vdb-writer fast", dir);
        EXPECT_EQ(r.code, 2);
        EXPECT_NE(r.err.find("verified against OpenVDB 10.0 only"), std::string::npos) << r.err;
    }
    // The debugging switch: openvdb-writer gives io::File's bytes; a word it does not know is named
    // in one line and ignored.
    ::setenv("VOXNOISE_DEBUG", "openvdb-writer,zip", 1);
    r = vntest::run("cloud " + scenePath + " -o " + (dir / "env") + " --frames 1", dir);
    ::unsetenv("VOXNOISE_DEBUG");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(vtest::vdbDifference(vtest::slurp(dir / "env/cloud_0001.vdb"), vtest::slurp(dir / "openvdb/cloud_0001.vdb")), "");
    EXPECT_NE(r.err.find("VOXNOISE_DEBUG: 'zip' is not a debugging switch"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("'openvdb-writer' is not"), std::string::npos) << r.err;
    r = vntest::run("cloud " + scenePath + " -o " + (dir / "bad") + " --frames 1 --vdb-writer zip", dir);
    EXPECT_EQ(r.code, 2);
}

namespace {

/// True when process @a pid has a handler for @a sig (bit sig - 1 of SigCgt in /proc/PID/status).
bool catchesSignal(pid_t pid, int sig)
{
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(in, line);)
        if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1u;
    return false;
}

}  // namespace

TEST(CloudCli, InterruptedRunsLeaveNoPartialOrTemporaryFile)
{
    vntest::TempDir dir;
    // Big enough that a kill lands during the run: 48 frames of a 135^3 domain (several seconds).
    const std::string text = R"({"domain": {"min": [-2, -2, -2], "max": [2, 2, 2], "voxelSize": 0.03},
        "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.8, "falloff": 0.6, "height": {"enabled": false}},
        "density": {"coverage": 2.0}, "animation": {"frames": [1, 48]}, "outputs": {"codec": "none"}})";
    const std::string scenePath = dir.write("big.json", text);
    const std::string out = dir / "out";
    std::filesystem::create_directories(out);
    // A leftover of a run killed by SIGKILL is removed by the next run.
    dir.write("out/.cloud_0001.vdb.tmp-999999", "partial");
    const volumes::Scene s = volumes::parseScene(text, "big.json");
    int interrupted = 0;
    for (int attempt = 0; attempt < 5; ++attempt) {
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            const int fd = ::open("/dev/null", O_WRONLY);
            ::dup2(fd, 1);
            ::dup2(fd, 2);
            ::execl(VOXNOISE_EXE, VOXNOISE_EXE, "cloud", scenePath.c_str(), "-o", out.c_str(), "--force", "--threads", "2",
                    static_cast<char*>(nullptr));
            ::_exit(127);
        }
        // Kill only once the run catches the signal (its handler is installed when its first file
        // is begun): under load a kill at a fixed delay can land while the program is still being
        // loaded, and then it dies of the signal with nothing tested.
        const int sig = attempt % 2 ? SIGINT : SIGTERM;
        for (int wait = 0; wait < 30000 && !catchesSignal(pid, sig); ++wait)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        std::this_thread::sleep_for(std::chrono::milliseconds(20 + 130 * attempt));
        ::kill(pid, sig);
        int status = 0;
        ::waitpid(pid, &status, 0);
        if (WIFEXITED(status) && WEXITSTATUS(status) >= 128) ++interrupted;
        for (const auto& e : std::filesystem::directory_iterator(out)) {
            const std::string name = e.path().filename().string();
            if (name == ".cloud_0001.vdb.tmp-999999") continue;  // the planted leftover, checked below
            if (name == ".voxnoise.lock") continue;               // the frames' lock file stays (its locks end with the run)
            EXPECT_NE(name[0], '.') << "temporary file left: " << name;
            // Every file that exists is complete: readable, with its frame's metadata.
            if (name[0] != '.') {
                const int frame = std::stoi(name.substr(6, 4));
                EXPECT_TRUE(volumes::parseScene(text, "big.json").json == s.json);
                vntest::VdbFile f;
                ASSERT_NO_THROW(f = vntest::readVdb(e.path().string())) << name;
                EXPECT_EQ(f.meta->metaValue<int32_t>("voxnoise_frame"), frame);
            }
        }
    }
    EXPECT_GE(interrupted, 1) << "no run was interrupted; the test did not test anything";
    // A run that completes removes the leftover of the killed one.
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + out + " --frames 1-2", dir).code, 0);
    EXPECT_FALSE(std::filesystem::exists(out + "/.cloud_0001.vdb.tmp-999999"));
}

#if !VOXNOISE_SANITIZED  // a sanitizer build links no proxy: ASan must own malloc (cmake/VoxnoiseDependency.cmake)
TEST(CloudCli, VoxnoiseAllocatesWithTbbmalloc)
{
    // tools/CMakeLists.txt links oneTBB's malloc proxy into voxnoise: every library's malloc and
    // free (OpenVDB's leaves, Blosc's buffers, libc's own) must bind to it, not to glibc.
    const vntest::TempDir dir;
    const std::string log = dir / "bindings.txt";
    const std::string cmd = "LD_DEBUG=bindings LD_DEBUG_OUTPUT='" + log + "' " + VOXNOISE_EXE + " --version > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    std::string bindings;
    for (const auto& e : std::filesystem::directory_iterator(dir.path))  // LD_DEBUG_OUTPUT appends .PID
        if (e.path().filename().string().rfind("bindings.txt", 0) == 0) bindings += vtest::slurp(e.path().string());
    int toProxy = 0, toGlibc = 0;
    size_t pos = 0;
    while ((pos = bindings.find('\n', pos + 1)) != std::string::npos) {
        const size_t start = bindings.rfind('\n', pos - 1) + 1;
        const std::string line = bindings.substr(start, pos - start);
        if (line.find("normal symbol `malloc'") == std::string::npos && line.find("normal symbol `free'") == std::string::npos)
            continue;
        const size_t to = line.find(" to ");
        if (line.substr(0, to).find("libtbbmalloc") != std::string::npos) continue;  // the proxy reaching glibc's free
        if (line.find("libtbbmalloc_proxy", to) != std::string::npos) ++toProxy;
        else if (line.find("libc.so", to) != std::string::npos) ++toGlibc;
    }
    EXPECT_GT(toProxy, 4) << bindings.substr(0, 2000);
    EXPECT_EQ(toGlibc, 0) << bindings.substr(0, 2000);
}
#endif

TEST(CloudCli, HalfFloatsAndNoCompression)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "full") + " --frames 1", dir).code, 0);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "half") + " --frames 1 --half", dir).code, 0);
    const auto full = vntest::readVdb(dir / "full/cloud_0001.vdb"), half = vntest::readVdb(dir / "half/cloud_0001.vdb");
    EXPECT_FALSE(full.density->saveFloatAsHalf());
    EXPECT_TRUE(half.density->saveFloatAsHalf());
    EXPECT_LT(std::filesystem::file_size(dir / "half/cloud_0001.vdb"), std::filesystem::file_size(dir / "full/cloud_0001.vdb"));
    EXPECT_EQ(half.density->activeVoxelCount(), full.density->activeVoxelCount());
    // Same voxels, values within half precision (11 bits).
    auto acc = half.density->getConstAccessor();
    for (auto it = full.density->cbeginValueOn(); it; ++it) {
        ASSERT_NEAR(acc.getValue(it.getCoord()), *it, 1e-3 * std::max(1.0f, *it));
    }
}

TEST(InfoCli, DescribesGridsBoundsVoxelsRangeAndMetadata)
{
    vntest::TempDir dir;
    const std::string scenePath = dir.write("small.json", kSmallScene);
    ASSERT_EQ(vntest::run("cloud " + scenePath + " -o " + (dir / "out") + " --frames 2", dir).code, 0);
    const std::string file = dir / "out/cloud_0002.vdb";
    const auto f = vntest::readVdb(file);
    const auto r = vntest::run("info " + file, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("grid 'density': float, class fog volume"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("grid 'temperature': float"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("active voxels:  " + std::to_string(f.density->activeVoxelCount()) + " "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("voxel size:     0.04 x 0.04 x 0.04"), std::string::npos) << r.out;
    const auto bbox = f.density->evalActiveVoxelBoundingBox();
    std::ostringstream bb;
    bb << bbox.min() << " .. " << bbox.max();
    EXPECT_NE(r.out.find("index bbox:     " + bb.str()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("world bbox:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("value range:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("memory:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("voxnoise_frame (int32): 2"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("voxnoise_version (string): " VOXNOISE_VERSION_STRING), std::string::npos) << r.out;
    const auto s = vntest::run("info " + file + " --scene", dir);
    ASSERT_EQ(s.code, 0);
    EXPECT_EQ(s.out, volumes::parseScene(kSmallScene, "x").json + "\n");
}
