/// @file test_density.cpp  The density model: shape distances, envelope and density bounds that make leaf skipping safe.
#include <gtest/gtest.h>

#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/transfer.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

using namespace voxnoise::volumes;

namespace {
Scene sceneWith(const std::string& shape)
{
    return parseScene(R"({"shape": )" + shape + R"(, "domain": {"min": [-3, -3, -3], "max": [3, 3, 3], "voxelSize": 0.1}})", "t.json");
}
}  // namespace

TEST(Density, ShapeDistancesHaveTheRightSignAndAreOneLipschitz)
{
    const std::vector<Scene> scenes = {
        sceneWith(R"({"type": "sphere", "center": [0.2, 0, 0], "radius": 1.1})"),
        sceneWith(R"({"type": "ellipsoid", "center": [0, 0.3, 0], "radii": [1.5, 0.5, 1.0]})"),
        sceneWith(R"({"type": "box", "center": [0, 0, 0.1], "size": [2, 1, 0.5]})"),
        sceneWith(R"({"type": "blobs", "blend": 0.6, "blobs": [{"center": [0, 0, 0], "radius": 1}, {"center": [1.2, 0, 0], "radius": 0.7}]})"),
    };
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-3, 3), dir(-1, 1);
    for (const Scene& s : scenes) {
        const bool blobs = s.shape == ShapeType::Blobs;
        const double inside[3] = {blobs ? 0.0 : s.center[0], blobs ? 0.0 : s.center[1], blobs ? 0.0 : s.center[2]};
        EXPECT_LT(shapeDistance(s, inside), 0);
        const double far[3] = {2.9, 2.9, 2.9};
        EXPECT_GT(shapeDistance(s, far), 0);
        for (int i = 0; i < 2000; ++i) {
            const double p[3] = {u(rng), u(rng), u(rng)};
            const double q[3] = {p[0] + 0.3 * dir(rng), p[1] + 0.3 * dir(rng), p[2] + 0.3 * dir(rng)};
            const double dist = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            ASSERT_LE(std::fabs(shapeDistance(s, p) - shapeDistance(s, q)), dist * (1 + 1e-9) + 1e-12);
        }
        // Outside the shape's bounds the envelope is 0.
        double lo[3], hi[3];
        shapeBounds(s, lo, hi);
        for (int i = 0; i < 2000; ++i) {
            const double p[3] = {u(rng), u(rng), u(rng)};
            bool in = true;
            for (int a = 0; a < 3; ++a) in = in && p[a] >= lo[a] && p[a] <= hi[a];
            if (!in) {
                ASSERT_EQ(shapeEnvelope(s, p), 0.0);
            }
        }
    }
}

TEST(Density, BoundsHoldForEveryPointOfABox)
{
    const Scene s = defaultScene();
    const DensityModel m(s, 1);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-4, 4), w(0, 1);
    for (int i = 0; i < 300; ++i) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = u(rng);
            hi[a] = lo[a] + 0.8 * w(rng);
        }
        const double eb = m.envelopeBound(lo, hi);
        for (int k = 0; k < 50; ++k) {
            const double p[3] = {lo[0] + w(rng) * (hi[0] - lo[0]), lo[1] + w(rng) * (hi[1] - lo[1]), lo[2] + w(rng) * (hi[2] - lo[2])};
            const double e = shapeEnvelope(s, p);
            ASSERT_LE(e, eb);
            // Any noise value the fractal can give, at its amplitude bound or inside it.
            const double b = m.base().amplitudeBound();
            for (float n : {float(-b), 0.0f, float(0.5 * b), float(b)})
                for (float er : {-1.0f, 0.0f, 1.0f}) ASSERT_LE(m.compose(e, n, er), m.densityBound(eb));
        }
    }
}

// The fill's slice test e >= supportEnvelope(threshold) gives densityBound(e) > threshold's answer:
// at the edge itself (the edge passes, the double below it does not), on 20,000 random envelopes
// and on doubles near the edge, for the default scene, the examples' thresholds and a threshold
// no envelope reaches (+inf) or every one does (-inf).
TEST(Density, SupportEnvelopeIsTheEdgeOfTheSliceTest)
{
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> w(0, 1);
    for (const char* json : {"{}", R"({"density": {"threshold": 0.2}})", R"({"density": {"threshold": 0.001, "coverage": 0.6}})",
                             R"({"fractal": {"kind": "fbm"}, "density": {"threshold": 0.05}})"}) {
        const Scene s = parseScene(json, "s.json");
        const DensityModel m(s, 3);
        const double edge = m.supportEnvelope(s.threshold);
        ASSERT_GT(edge, 0.0) << json;
        ASSERT_LE(edge, 1.0) << json;
        EXPECT_GT(m.densityBound(edge), s.threshold) << json;
        EXPECT_LE(m.densityBound(std::nextafter(edge, 0.0)), s.threshold) << json;
        auto same = [&](double e) { return (e >= edge) == (m.densityBound(e) > s.threshold); };
        for (int i = 0; i < 20000; ++i) ASSERT_TRUE(same(w(rng))) << json;
        double e = edge;
        for (int i = 0; i < 200; ++i, e = std::nextafter(e, 1.0)) ASSERT_TRUE(same(e)) << json;
        e = edge;
        for (int i = 0; i < 200; ++i, e = std::nextafter(e, 0.0)) ASSERT_TRUE(same(e)) << json;
    }
    const Scene s = defaultScene();
    const DensityModel m(s, 1);
    EXPECT_EQ(m.supportEnvelope(1e9), std::numeric_limits<double>::infinity());
    EXPECT_EQ(m.supportEnvelope(-1.0), -std::numeric_limits<double>::infinity());
}

TEST(Density, SkippingFollowsTheShapeNotTheDomain)
{
    // The same sphere in a domain 8x larger: the noise work stays the same.
    const std::string base = R"({"shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.8, "height": {"enabled": false}},
        "animation": {"frames": [1, 1]}, "domain": {"voxelSize": 0.05, )";
    const Scene small = parseScene(base + R"("min": [-1, -1, -1], "max": [1, 1, 1]}})", "a");
    const Scene big = parseScene(base + R"("min": [-2, -2, -2], "max": [2, 2, 2]}})", "b");
    const FrameStats a = fillFrame(small, 1), b = fillFrame(big, 1);
    EXPECT_EQ(a.activeVoxels, b.activeVoxels);
    EXPECT_EQ(a.voxelsEvaluated, b.voxelsEvaluated);
    EXPECT_LT(double(b.voxelsEvaluated), 0.25 * double(b.domainVoxels));
    EXPECT_GT(a.activeVoxels, 0u);
    // The band limit drops octaves above Nyquist: 0.05 voxels at frequency 1 leave 4 of 6.
    EXPECT_EQ(b.octavesRequested, 6);
    EXPECT_LT(b.octaves, b.octavesRequested);
}

TEST(Density, ErosionOffComputesNoErosionNoise)
{
    const Scene s = parseScene(R"({"density": {"erosion": 0}, "animation": {"frames": [1, 1]}})", "e");
    const FrameStats st = fillFrame(s, 1);
    EXPECT_EQ(st.erosionVoxels, 0u);
    EXPECT_EQ(st.erosionOctavesRequested, 0);
    EXPECT_GT(st.activeVoxels, 0u);
}

/// docs/SCENES.md "How density is made", written out here independently of volumes/.
static double refCompose(const Scene& s, double e, float n, float m)
{
    const bool signedSum = s.fractal.kind == voxnoise::noise::FractalKind::Fbm || s.fractal.kind == voxnoise::noise::FractalKind::None;
    auto sat = [](double x) { return x > 0 ? x / std::sqrt(1.0 + x * x) : 0.0; };
    const double nb = sat(signedSum ? 0.5 + 0.5 * (s.amplitude * double(n)) : s.amplitude * double(n));
    const double d1 = std::max(nb - (1.0 - s.coverage * e), 0.0);
    double d2 = d1;
    if (s.erosion > 0) d2 = std::max(d1 - s.erosion * clamp01(0.5 * (double(m) + 1.0)) * (1.0 - std::min(d1, 1.0)), 0.0);
    const double r = sat((d2 - s.remap[0]) / (s.remap[1] - s.remap[0]));
    return s.scale * (s.contrast == 1.0 ? r : std::pow(r, s.contrast));
}

TEST(Density, LeafLoopsGiveTheScalarBits)
{
    // The vectorised leaf loops against the point function (leafEnvelope vs shapeEnvelope) and
    // against the documented formula (composeMany), bit for bit, for every shape, with and without
    // the height gradient, blend 0, contrast and erosion.
    const std::vector<Scene> scenes = {
        sceneWith(R"({"type": "sphere", "center": [0.2, 0, 1], "radius": 1.1})"),
        sceneWith(R"({"type": "ellipsoid", "center": [0, 0.3, 1], "radii": [1.5, 0.7, 0.9], "height": {"enabled": false}})"),
        sceneWith(R"({"type": "box", "center": [0, 0, 1], "size": [1.2, 2.0, 0.8], "falloff": 0.3})"),
        sceneWith(R"({"type": "blobs", "blend": 0, "blobs": [{"center": [0, 0, 1], "radius": 0.7}, {"center": [0.5, 0.2, 1.2], "radius": 0.5}]})"),
        defaultScene(),
        parseScene(R"({"density": {"contrast": 1.7, "erosion": 0.6}, "fractal": {"kind": "fbm"}})", "c.json"),
    };
    std::mt19937_64 rng(7);
    for (const Scene& s : scenes) {
        const DensityModel m(s, 3);
        for (int leaf = 0; leaf < 40; ++leaf) {
            const int64_t origin[3] = {int64_t(rng() % 80) - 40, int64_t(rng() % 80) - 40, int64_t(rng() % 60)};
            double e[512], d[512], dm[512];
            leafEnvelope(s, origin, nullptr, 0, e);
            float n[512], mm[512];
            std::uniform_real_distribution<float> u(-1.2f, 1.2f);
            for (int v = 0; v < 512; ++v) {
                n[v] = u(rng);
                mm[v] = u(rng);
            }
            m.composeMany(e, n, nullptr, 512, d);
            m.composeMany(e, n, mm, 512, dm);
            // The two-stage composition of the fill (the coverage stage kept, then the erosion's
            // rest): the same bits as composeMany without and with erosion.
            double dk[512], d1[512], de[512];
            m.composeManyKeep(e, n, 512, dk, d1);
            ASSERT_EQ(std::memcmp(dk, d, sizeof d), 0);
            if (m.erosion()) {
                m.composeEroded(d1, mm, 512, de);
                ASSERT_EQ(std::memcmp(de, dm, sizeof dm), 0);
            } else {
                EXPECT_THROW(m.composeEroded(d1, mm, 512, de), std::logic_error);
            }
            for (int v = 0; v < 512; ++v) {
                const double p[3] = {double(origin[0] + (v >> 6)) * s.voxelSize, double(origin[1] + ((v >> 3) & 7)) * s.voxelSize,
                                     double(origin[2] + (v & 7)) * s.voxelSize};
                const double want = shapeEnvelope(s, p);
                ASSERT_EQ(std::memcmp(&e[v], &want, sizeof want), 0) << "envelope at voxel " << v << ": " << e[v] << " vs " << want;
                const double wd = refCompose(s, want, n[v], -1.0f), wm = refCompose(s, want, n[v], mm[v]);
                ASSERT_EQ(std::memcmp(&d[v], &wd, sizeof wd), 0) << d[v] << " vs " << wd;
                ASSERT_EQ(std::memcmp(&dm[v], &wm, sizeof wm), 0) << dm[v] << " vs " << wm;
            }
        }
        // The blob list of relevantBlobs gives the same bits as all blobs.
        if (s.shape == ShapeType::Blobs) {
            const int64_t origin[3] = {8, -16, 40};
            const double lo[3] = {8 * s.voxelSize, -16 * s.voxelSize, 40 * s.voxelSize};
            const double hi[3] = {15 * s.voxelSize, -9 * s.voxelSize, 47 * s.voxelSize};
            uint16_t list[64];
            const int count = relevantBlobs(s, lo, hi, list);
            double all[512], some[512];
            leafEnvelope(s, origin, nullptr, 0, all);
            leafEnvelope(s, origin, list, count, some);
            EXPECT_EQ(std::memcmp(all, some, sizeof all), 0);
        }
    }
}

// DisplacementVolume (the grid `voxnoise crosscheck` compares the GPU displacement with): the
// batch sample gives the single-point bits, at a voxel centre the stored float of Displacement::at
// (up to the index transform's rounding),
// and everywhere a value within the amplitude.

TEST(Displacement, VolumeSamplesInBatchAsOneByOne)
{
    Displacement d;
    d.amplitude = 0.2;
    d.frequency = 2.0;
    const double h = 0.05;
    const DisplacementVolume vol(d, {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}, h);
    const voxnoise::noise::Fractal f = d.makeFractal();
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    std::vector<double> xyz(3 * 5000), batch(5000);
    for (double& v : xyz) v = u(rng);
    for (int i = 0; i < 100; ++i) {  // voxel centres among them
        for (int a = 0; a < 3; ++a) xyz[size_t(3 * i + a)] = std::round(xyz[size_t(3 * i + a)] / h) * h;
    }
    vol.sample(xyz.data(), 5000, batch.data());
    for (size_t i = 0; i < 5000; ++i) {
        const std::array<double, 3> p{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
        const double one = vol.sample(p);
        ASSERT_EQ(std::memcmp(&one, &batch[i], sizeof one), 0) << i;
        if (i < 100) {
            EXPECT_NEAR(batch[i], double(float(d.at(p, f))), 1e-6) << i;
        }
        EXPECT_LE(std::fabs(batch[i]), d.amplitude * 1.0001);
    }
}
