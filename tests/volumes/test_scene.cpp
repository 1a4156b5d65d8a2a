/// @file test_scene.cpp  Scene parsing and validation: defaults, round trip, and bad scenes with their messages.
#include "volumes_test_util.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <vector>

using namespace voxnoise::volumes;

TEST(Scene, DefaultIsAnAnimatedCumulusOf48Frames)
{
    const Scene s = defaultScene();
    EXPECT_EQ(s.frameStart, 1);
    EXPECT_EQ(s.frameEnd, 48);
    EXPECT_TRUE(s.animated());
    EXPECT_EQ(s.noiseDims(), 4);
    EXPECT_EQ(s.shape, ShapeType::Blobs);
    EXPECT_GE(s.blobs.size(), 3u);
    EXPECT_EQ(s.grid, "density");
    EXPECT_EQ(s.path, "cloud_####.vdb");
    // Small enough for a 2-core machine: at most 256 voxels across.
    const IndexBox b = domainIndexBox(s);
    for (int a = 0; a < 3; ++a) EXPECT_LE(b.hi[size_t(a)] - b.lo[size_t(a)] + 1, 256);
}

TEST(Scene, PrintedSceneParsesBackToTheSameScene)
{
    const Scene s = defaultScene();
    const Scene t = parseScene(s.json, "printed");
    EXPECT_EQ(s.json, t.json);
    // Comments are allowed, and a partial scene keeps the other defaults.
    const Scene u = parseScene("// a comment\n{ /* inline */ \"density\": {\"threshold\": 0.1} }", "c.json");
    EXPECT_EQ(u.threshold, 0.1);
    EXPECT_EQ(u.voxelSize, s.voxelSize);
}

// /noise/mode defaults to rows for modified noise (the fastest grids) and to direct for the other
// variants, which have that form only; a mode given is kept, and the printed scene says which.
TEST(Scene, ModeDefaultsToRowsForModifiedNoiseAndDirectOtherwise)
{
    using voxnoise::noise::Mode;
    auto printedMode = [](const Scene& s) { return nlohmann::json::parse(s.json)["noise"]["mode"].get<std::string>(); };
    const Scene d = defaultScene();
    EXPECT_EQ(d.noise.mode, Mode::Rows);
    EXPECT_EQ(printedMode(d), "rows");
    const Scene direct = parseScene(R"({"noise": {"mode": "direct"}})", "d.json");
    EXPECT_EQ(direct.noise.mode, Mode::Direct);
    EXPECT_EQ(printedMode(direct), "direct");
    for (const char* variant : {"improved", "value-linear", "value-cubic"}) {  // the 4D ones (the scene is animated)
        const Scene v = parseScene(std::string(R"({"noise": {"variant": ")") + variant + "\"}}", "v.json");
        EXPECT_EQ(v.noise.mode, Mode::Direct) << variant;
        EXPECT_EQ(printedMode(v), "direct") << variant;
        EXPECT_EQ(parseScene(v.json, "printed").json, v.json) << variant;  // the printed scene parses back
    }
    // Another variant with a mode given is the error it was (modes are modified noise's).
    EXPECT_THROW(parseScene(R"({"noise": {"variant": "improved", "mode": "rows"}})", "bad.json"), SceneError);
}

TEST(Scene, StaticSceneUses3DNoise)
{
    const Scene s = parseScene(R"({"animation": {"evolution": 0, "wind": [1, 0, 0]}})", "s.json");
    EXPECT_FALSE(s.animated());
    EXPECT_EQ(s.noiseDims(), 3);
}

TEST(Scene, LoopSnapsEvolutionToWholePeriods)
{
    const Scene s = parseScene(R"({"animation": {"loop": 48, "fps": 24, "evolution": 0.8, "wind": [0, 0, 0]}})", "l.json");
    // 48 frames at 24 fps = 2 s; 0.8 / s -> 1.6 lattice units, rounded to K = 2.
    EXPECT_EQ(s.loopPeriod, 2u);
    EXPECT_DOUBLE_EQ(s.evolutionUsed, 1.0);
    EXPECT_EQ(s.noise.period[3], 2u);
    EXPECT_EQ(frameTime(s, 1), frameTime(s, 49));
    EXPECT_NE(frameTime(s, 1), frameTime(s, 2));
}

TEST(Scene, FramePathPadsTheHashRun)
{
    EXPECT_EQ(framePath("cloud_####.vdb", 7), "cloud_0007.vdb");
    EXPECT_EQ(framePath("c#.vdb", 12), "c12.vdb");
    EXPECT_EQ(framePath("x_######_y.vdb", -3), "x_-00003_y.vdb");
}

TEST(Scene, ErrorsCarryPathAndLine)
{
    try {
        parseScene("{\n  \"density\": {\n    \"threshold\": 0.1,\n    \"treshold\": 2\n  }\n}", "bad.json");
        FAIL() << "no error";
    } catch (const SceneError& e) {
        EXPECT_EQ(e.path, "/density/treshold");
        EXPECT_EQ(e.line, 4);
        EXPECT_NE(std::string(e.what()).find("bad.json:4: /density/treshold"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("threshold"), std::string::npos) << e.what();
    }
}

TEST(Scene, DeepOrBrokenTextIsRefusedWithoutRunningOutOfStackOrLooping)
{
    // The line scanner (volumes/src/json_lines.cpp) recursed once per level: 100 kB of '['
    // overflowed the stack after minutes (tests/fuzz/fuzz_json_lines.cpp). Now both the broken
    // and the well-formed deep text are a SceneError naming the file.
    // "[/]" and "[1, /x]" made it loop forever (a '/' that starts no comment was read as an empty value).
    const std::string open(200000, '['), close(200000, ']');
    for (const std::string& text : {open, "{\"shapes\": " + open + close + "}", std::string("[/]"), std::string("{\"a\": [1, /x]}")}) {
        try {
            parseScene(text, "deep.json");
            FAIL() << "no error";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("deep.json"), std::string::npos) << e.what();
        }
    }
}

TEST(Scene, ReferenceListsEveryKeyOnce)
{
    const auto ref = sceneReference();
    EXPECT_GT(ref.size(), 40u);
    const nlohmann::json j = nlohmann::json::parse(defaultScene().json);
    for (const auto& k : ref) {
        EXPECT_TRUE(j.contains(nlohmann::json::json_pointer(k.path))) << k.path;
        EXPECT_FALSE(k.meaning.empty()) << k.path;
    }
}

namespace {

struct BadScene {
    const char* name;
    std::string text;
    std::vector<std::string> expect;  ///< substrings of the one-line message
    std::string extraArgs;
};

}  // namespace

TEST(SceneCli, BadScenesAreRejectedBeforeAnyWorkWithPathLineAndWhatIsAllowed)
{
    const std::vector<BadScene> cases = {
        {"unknown root key", "{\n  \"domian\": {}\n}", {"bad.json:2:", "/domian", "unknown key", "domain"}, ""},
        {"unknown key", "{\n  \"density\": {\n    \"treshold\": 0.1\n  }\n}", {"bad.json:3:", "/density/treshold", ", threshold"}, ""},
        {"wrong type", "{\"domain\": {\"voxelSize\": \"0.1\"}}", {"/domain/voxelSize", "must be a number", "(0, 1000000]"}, ""},
        {"out of range", "{\"density\": {\n\"threshold\": -1}}", {"bad.json:2:", "/density/threshold", "[0, 1000]", "got -1"}, ""},
        {"unknown variant", "{\"noise\": {\"variant\": \"simplex\"}}", {"/noise/variant", "\"simplex\"", "allowed:", "modified", "improved"}, ""},
        {"empty domain", "{\"domain\": {\"min\": [0, 0, 0], \"max\": [1, 0, 1]}}", {"/domain/max", "on y", "empty domain"}, ""},
        {"voxel larger than domain", "{\"domain\": {\"min\": [0.01, 0, 0], \"max\": [0.02, 1, 1], \"voxelSize\": 0.5}}", {"/domain/voxelSize", "no voxel centre"}, ""},
        {"memory budget", "{\"domain\": {\"voxelSize\": 0.005}}", {"needs up to", "budget of 64.0 MiB", "--max-memory"}, "--max-memory 64M"},
        {"loop with wind", "{\"animation\": {\"loop\": 24, \"wind\": [1, 0, 0]}}", {"/animation/wind", "must be [0, 0, 0]", "loop"}, ""},
        {"loop without periods", "{\"noise\": {\"variant\": \"improved\"}, \"animation\": {\"loop\": 24, \"wind\": [0, 0, 0]}}", {"/noise/variant", "axis periods", "modified"}, ""},
        {"animated 3D-only noise", "{\"noise\": {\"variant\": \"perlin1985\"}}", {"/noise/variant", "no 4D", "evolution"}, ""},
        {"frames reversed", "{\"animation\": {\"frames\": [10, 1]}}", {"/animation/frames", "after last frame"}, ""},
        {"remap reversed", "{\"density\": {\"remap\": [0.5, 0.2]}}", {"/density/remap", "greater than low"}, ""},
        {"path without frame", "{\"outputs\": {\"path\": \"cloud.vdb\"}}", {"/outputs/path", "run of '#'"}, ""},
        {"invalid JSON", "{\n  \"domain\": {\n    \"min\": [0, 0, ]\n  }\n}", {"bad.json:3:", "not valid JSON"}, ""},
        {"short vector", "{\"shape\": {\"center\": [1, 2]}}", {"/shape/center", "array of 3"}, ""},
        {"blob without radius", "{\"shape\": {\"blobs\": [{\"center\": [0, 0, 0]}]}}", {"/shape/blobs/0", "radius"}, ""},
        {"fractional integer", "{\"animation\": {\"loop\": 2.5}}", {"/animation/loop", "an integer"}, ""},
        {"non-finite", "{\"density\": {\"scale\": 1e999}}", {"/density/scale", "finite"}, ""},
        {"bad codec", "{\"outputs\": {\"codec\": \"zip\"}}", {"/outputs/codec", "blosc, none"}, ""},
        {"section not an object", "{\"shape\": 3}", {"/shape", "must be an object"}, ""},
    };
    vntest::TempDir dir;
    for (const BadScene& c : cases) {
        SCOPED_TRACE(c.name);
        const std::string scene = dir.write("bad.json", c.text);
        const std::string out = dir / "out";
        const auto r = vntest::run("cloud " + scene + " -o " + out + " --frames 1 " + c.extraArgs, dir);
        EXPECT_EQ(r.code, 2) << r.err;
        for (const auto& s : c.expect) EXPECT_NE(r.err.find(s), std::string::npos) << "missing '" << s << "' in: " << r.err;
        // One line, and no work done: no frame lines, no output folder.
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_EQ(r.out.find("frame"), std::string::npos) << r.out;
        EXPECT_FALSE(std::filesystem::exists(out));
    }
}

// The budget follows the streamed bound.  At voxel 0.01 the default cloud
// needs up to 143 MiB streamed and 589 MiB not (peak RSS 82 and 101 MB): a 300 MiB budget runs
// a streamed frame and refuses an unstreamed one (VOXNOISE_DEBUG=no-stream), leaving no folder.
TEST(SceneCli, TheMemoryBudgetFollowsTheStreamedBound)
{
    vntest::TempDir dir;
    const std::string scene = dir.write("s.json", "{\"domain\": {\"voxelSize\": 0.01}}");
    const Scene s = parseScene("{\"domain\": {\"voxelSize\": 0.01}}", "s.json");
    const MemoryEstimate streamed = estimateMemory(s, true, 2), whole = estimateMemory(s, false, 2);
    EXPECT_TRUE(streamed.streamed);
    EXPECT_FALSE(whole.streamed);
    EXPECT_EQ(streamed.leaves, whole.leaves);
    EXPECT_LT(streamed.bytes, 300u << 20);
    EXPECT_GT(whole.bytes, 300u << 20);
    std::filesystem::create_directories(dir / "probe");
    const bool streams = framesStream(s, dir / "probe");
    EXPECT_TRUE(std::filesystem::is_empty(dir / "probe")) << "the probe's temporary is left";
    const std::string out = dir / "out";
    const auto r = vntest::run("cloud " + scene + " -o " + out + " --frames 1 --threads 2 --max-memory 300M --verbose", dir);
    if (streams) {  // ext4, XFS
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_NE((r.out + r.err).find("per frame, streamed (budget 300.0 MiB)"), std::string::npos) << r.out << r.err;
        EXPECT_TRUE(std::filesystem::exists(out + "/cloud_0001.vdb"));
    } else {  // tmpfs, btrfs: the whole frame is held
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find("needs up to"), std::string::npos) << r.err;
    }
    ::setenv("VOXNOISE_DEBUG", "no-stream", 1);
    const std::string out2 = dir / "new/out";
    const auto refused = vntest::run("cloud " + scene + " -o " + out2 + " --frames 1 --threads 2 --max-memory 300M", dir);
    ::unsetenv("VOXNOISE_DEBUG");
    EXPECT_EQ(refused.code, 2) << refused.err;
    char need[64];
    std::snprintf(need, sizeof need, "needs up to %.1f MiB", double(whole.bytes) / (1024.0 * 1024.0));
    EXPECT_NE(refused.err.find(need), std::string::npos) << refused.err;
    EXPECT_EQ(refused.err.find("streamed"), std::string::npos) << refused.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "new")) << "a refused run left the folders it made";
    // On a file system that cannot stream (tmpfs), the refusal says where the frames would fit.
    const std::string shm = "/dev/shm/vn_budget_" + std::to_string(::getpid());
    std::filesystem::create_directories(shm);
    if (!framesStream(s, shm)) {
        const auto there = vntest::run("cloud " + scene + " -o " + shm + "/out --frames 1 --threads 2 --max-memory 300M", dir);
        EXPECT_EQ(there.code, 2) << there.err;
        EXPECT_NE(there.err.find("or write to a folder on ext4 or XFS (there the frames are streamed to their files and need up to"),
                  std::string::npos)
            << there.err;
        EXPECT_FALSE(std::filesystem::exists(shm + "/out"));
    }
    std::filesystem::remove_all(shm);
}

TEST(SceneCli, BadCommandLinesExitNonZeroWithOneLine)
{
    vntest::TempDir dir;
    const std::string scene = dir.write("s.json", "{\"domain\": {\"voxelSize\": 0.2}}");
    struct Case {
        std::string args, expect;
        int code;
    };
    const std::string notADir = dir.write("file.txt", "x");
    const std::vector<Case> cases = {
        {"cloud " + (dir / "missing.json") + " -o " + (dir / "o"), "scene file not found", 2},
        {"cloud " + scene + " -o " + (dir / "o") + " --frames 5-1", "--frames: first frame 5 is after last frame 1", 2},
        {"cloud " + scene + " -o " + (dir / "o") + " --frames abc", "is not a frame range", 2},
        {"cloud " + scene + " -o " + (dir / "o") + " --max-memory lots", "is not a size", 2},
        {"cloud " + scene + " -o " + notADir + "/sub --frames 1", "cannot create output folder", 1},
        {"info " + (dir / "nothing.vdb"), "no such file", 2},
        {"info " + notADir, "not a .vdb file", 2},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.args);
        const auto r = vntest::run(c.args, dir);
        EXPECT_EQ(r.code, c.code) << r.err;
        EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "o"));
}

TEST(SceneCli, PrintSceneFillsEveryDefaultAndRunsAsIs)
{
    vntest::TempDir dir;
    const auto r = vntest::run("cloud --print-scene", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out, defaultScene().json + "\n");
    const std::string scene = dir.write("p.json", r.out);
    const auto r2 = vntest::run("cloud " + scene + " --print-scene --half", dir);
    ASSERT_EQ(r2.code, 0) << r2.err;
    const auto j = nlohmann::json::parse(r2.out);
    EXPECT_EQ(j["outputs"]["half"], true);
    EXPECT_EQ(j["domain"], nlohmann::json::parse(r.out)["domain"]);
}

TEST(SceneCli, ExampleScenesRunAndMakeSparseClouds)
{
    vntest::TempDir dir;
    for (const char* name : {"cumulus", "stratus", "loop", "wispy"}) {
        SCOPED_TRACE(name);
        const std::string path = std::string(VOXNOISE_SOURCE_DIR) + "/examples/" + name + ".json";
        const Scene s = parseScene(vntest::slurp(path), path);
        const auto r = vntest::run("cloud " + path + " -o " + (dir / name) + " --frames 1 --quiet", dir);
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_TRUE(r.out.empty()) << r.out;  // --quiet
        const auto f = vntest::readVdb(dir / (std::string(name) + "/" + framePath(s.path, 1)));
        ASSERT_TRUE(f.density);
        const double active = double(f.density->activeVoxelCount());
        EXPECT_GT(active, 10000.0);
        EXPECT_LT(active, 0.5 * double(domainIndexBox(s).voxels()));
    }
    // The cumulus example is the default scene spelled out.
    const std::string cumulus = std::string(VOXNOISE_SOURCE_DIR) + "/examples/cumulus.json";
    EXPECT_EQ(parseScene(vntest::slurp(cumulus), cumulus).json, defaultScene().json);
}

TEST(SceneCli, ReferenceDocumentListsEveryKey)
{
    const std::string doc = vntest::slurp(std::string(VOXNOISE_SOURCE_DIR) + "/docs/SCENES.md");
    ASSERT_FALSE(doc.empty());
    for (const auto& k : sceneReference()) EXPECT_NE(doc.find("`" + k.path + "`"), std::string::npos) << k.path;
}

// ---- one source for the defaults: the schema ----

namespace {

/// Every field of two scenes, by name, so that a field that differs is named.
void expectSameScene(const Scene& a, const Scene& b)
{
#define VN_SAME(field) EXPECT_EQ(a.field, b.field) << #field
    VN_SAME(domainMin);
    VN_SAME(domainMax);
    VN_SAME(voxelSize);
    VN_SAME(noise.variant);
    VN_SAME(noise.hash);
    VN_SAME(noise.mode);
    VN_SAME(noise.tableRes);
    VN_SAME(noise.precision);
    VN_SAME(noise.period);
    VN_SAME(seed);
    VN_SAME(offset);
    VN_SAME(fractal.kind);
    VN_SAME(fractal.octaves);
    VN_SAME(fractal.lacunarity);
    VN_SAME(fractal.gain);
    VN_SAME(fractal.ridgeOffset);
    VN_SAME(fractal.ridgeGain);
    VN_SAME(fractal.normalize);
    VN_SAME(fractal.footprint);
    VN_SAME(frequency);
    VN_SAME(bandLimit);
    VN_SAME(shape);
    VN_SAME(center);
    VN_SAME(radius);
    VN_SAME(radii);
    VN_SAME(size);
    ASSERT_EQ(a.blobs.size(), b.blobs.size());
    for (size_t i = 0; i < a.blobs.size(); ++i) {
        VN_SAME(blobs[i].center);
        VN_SAME(blobs[i].radius);
    }
    VN_SAME(blend);
    VN_SAME(falloff);
    VN_SAME(heightEnabled);
    VN_SAME(heightBase);
    VN_SAME(heightWidth);
    VN_SAME(amplitude);
    VN_SAME(coverage);
    VN_SAME(erosion);
    VN_SAME(erosionFrequency);
    VN_SAME(erosionOctaves);
    VN_SAME(remap);
    VN_SAME(contrast);
    VN_SAME(scale);
    VN_SAME(threshold);
    VN_SAME(frameStart);
    VN_SAME(frameEnd);
    VN_SAME(fps);
    VN_SAME(wind);
    VN_SAME(evolution);
    VN_SAME(loop);
    VN_SAME(path);
    VN_SAME(grid);
    VN_SAME(temperature);
    VN_SAME(codec);
    VN_SAME(half);
    VN_SAME(loopPeriod);
    VN_SAME(evolutionUsed);
    VN_SAME(json);
#undef VN_SAME
}

double referenceNumber(const std::string& path)
{
    for (const KeyDoc& k : sceneReference())
        if (k.path == path) return nlohmann::json::parse(k.defaultValue).get<double>();
    ADD_FAILURE() << path << " is not in the reference table";
    return 0;
}

}  // namespace

TEST(Scene, DefaultConstructedEqualsTheSceneParsedFromEmptyObject)
{
    const Scene constructed;
    expectSameScene(constructed, parseScene("{}", "empty.json"));
    expectSameScene(constructed, parseScene("  {\n}\n", "blank.json"));
    expectSameScene(constructed, defaultScene());
}

TEST(Scene, DefaultsAreTheReferenceTable)
{
    // The keys where the header and the schema once disagreed (domain min y, height base and
    // width, evolution) and a few others: the struct's value is the table's (docs/SCENES.md).
    const Scene s;
    EXPECT_EQ(s.domainMin[1], nlohmann::json::parse(sceneReference()[0].defaultValue)[1].get<double>());
    EXPECT_EQ(s.heightBase, referenceNumber("/shape/height/base"));
    EXPECT_EQ(s.heightWidth, referenceNumber("/shape/height/width"));
    EXPECT_EQ(s.evolution, referenceNumber("/animation/evolution"));
    EXPECT_EQ(s.voxelSize, referenceNumber("/domain/voxelSize"));
    EXPECT_EQ(s.threshold, referenceNumber("/density/threshold"));
    EXPECT_EQ(s.fps, referenceNumber("/animation/fps"));
    EXPECT_EQ(s.frequency, referenceNumber("/fractal/frequency"));
    // The scene's own JSON is complete, so a printed default scene reads back to itself.
    expectSameScene(s, parseScene(s.json, "printed.json"));
}
