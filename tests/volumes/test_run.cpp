/// @file test_run.cpp  volumes/run.h: the frame-run service, through runFrames and through `voxnoise cloud`.
#include "volumes_test_util.h"

#include <voxnoise/io/error.h>
#include <voxnoise/io/folder_lock.h>
#include <voxnoise/volumes/run.h>
#include <voxnoise/volumes/scene.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/statvfs.h>

using namespace voxnoise;
using namespace voxnoise::volumes;

namespace {

/// A small static sphere, fast to fill: 31^3 voxels.
const char* kTiny = R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.08},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9, "height": {"enabled": false}},
  "density": {"coverage": 1.5},
  "animation": {"frames": [1, 6]}
})";

std::vector<std::string> lines(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

/// Counts the frames reported and stops the run at frame @a stopAt.
struct Stopper : RunListener {
    int stopAt = 0;
    std::vector<int> frames;
    std::vector<std::string> warnings;
    bool frame(const FrameReport& r) override
    {
        frames.push_back(r.stats.frame);
        return r.stats.frame != stopAt;
    }
    void warning(const std::string& text) override { warnings.push_back(text); }
};

}  // namespace

TEST(RunFrames, ByDefaultOneShortLinePerFrameAndASummaryTheCountersWithVerbose)
{
    vntest::TempDir dir;
    const std::string scene = dir.write("tiny.json", kTiny);
    auto r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --frames 1-3", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    auto out = lines(r.out);
    if (!volumes::fastVdbWriterAvailable()) {  // a build without the fast back-end streams nothing, and says so first
        ASSERT_FALSE(out.empty());
        EXPECT_EQ(out[0].rfind("frames not streamed to their files: ", 0), 0u) << out[0];
        out.erase(out.begin());
    }
    ASSERT_EQ(out.size(), 4u) << r.out;  // three frames, one summary
    for (int f = 1; f <= 3; ++f) {
        const std::string& l = out[size_t(f - 1)];
        EXPECT_LE(l.size(), 120u) << l;
        EXPECT_EQ(l.rfind("frame " + std::to_string(f) + " (" + std::to_string(f) + "/3): ", 0), 0u) << l;
        EXPECT_NE(l.find(" active voxels, cloud_000" + std::to_string(f) + ".vdb, "), std::string::npos) << l;
        EXPECT_NE(l.find(" KiB, "), std::string::npos) << l;
        EXPECT_EQ(l.back(), 's') << l;
    }
    EXPECT_EQ(out[3].rfind("3 frames written, 0 skipped, into " + (dir / "out"), 0), 0u) << out[3];
    EXPECT_NE(out[3].find(" in all, "), std::string::npos) << out[3];
    EXPECT_EQ(r.out.find("undecided by the envelope"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("look:"), std::string::npos) << r.out;

    r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --frames 1-3 --force --verbose", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("scene " + scene + ": domain 31 x 31 x 31"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("undecided by the envelope"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame 3 look: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("fill "), std::string::npos) << r.out;
}

TEST(RunFrames, NegativeFramesAndFramesPastTheScenesRangeAreRefused)
{
    vntest::TempDir dir;
    const std::string scene = dir.write("tiny.json", kTiny);
    auto r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --frames -5--3", dir);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("--frames: frame -5 of -5--3 is negative; frame numbers run from 0 to 1000000"), std::string::npos)
        << r.err;
    r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --frames 1000001", dir);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("--frames: frame 1000001 of 1000001-1000001 is past 1000000"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "a refused run left its output folder";
    // The scene's own range is held to the same bounds.
    r = vntest::run("cloud " + dir.write("neg.json", R"({"animation": {"frames": [-5, -3]}})") + " -o " + (dir / "out"), dir);
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("/animation/frames"), std::string::npos) << r.err;
    // Frame 0 and 1000000 are frames.
    r = vntest::run("cloud " + scene + " -o " + (dir / "edge") + " --frames 0 --quiet", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "edge/cloud_0000.vdb"));
}

TEST(RunFrames, RunsOfScenesWithOtherFileNamesShareAFolderThatIsLocked)
{
    vntest::TempDir dir;
    const std::string out = dir / "out";
    std::filesystem::create_directories(out);
    // Another run writing frames 1-6 of cloud_####.vdb holds their lock.
    io::FolderLock held(out);
    ASSERT_TRUE(held.tryLock("cloud_####.vdb", 1, 6));
    const std::string same = dir.write("tiny.json", kTiny);
    auto r = vntest::run("cloud " + same + " -o " + out + " --frames 2", dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("is in use by another voxnoise cloud run writing some of frames 2-2 of cloud_####.vdb"),
              std::string::npos)
        << r.err;
    std::string other = kTiny;
    other.insert(other.rfind('}'), R"(, "outputs": {"path": "other_####.vdb"})");
    r = vntest::run("cloud " + dir.write("other.json", other) + " -o " + out + " --frames 2 --quiet", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out + "/other_0002.vdb"));
    EXPECT_FALSE(std::filesystem::exists(out + "/cloud_0002.vdb"));
}

TEST(RunFrames, AListenerThatStopsTheRunStartsNoFrameAfterTheOneInFlight)
{
    vntest::TempDir dir;
    const Scene scene = parseScene(kTiny, "tiny.json");
    RunOptions o;
    o.output = dir / "out";
    o.first = 1;
    o.last = 6;
    o.threads = 2;
    Stopper stop;
    stop.stopAt = 2;
    const RunSummary s = runFrames(scene, o, stop);
    EXPECT_TRUE(s.stopped);
    // Frame 3 fills while frame 2 is written, so it completes; frame 4 is never started.
    EXPECT_EQ(stop.frames, (std::vector<int>{1, 2, 3}));
    EXPECT_EQ(s.written, 3);
    for (int f = 1; f <= 6; ++f)
        EXPECT_EQ(std::filesystem::exists(o.output + "/cloud_000" + std::to_string(f) + ".vdb"), f <= 3) << f;
    EXPECT_TRUE(stop.warnings.empty());
}

TEST(RunFrames, ARangeWhoseFilesWouldNotFitTheDiskIsRefusedAfterTheFirstFrame)
{
    vntest::TempDir dir;
    const std::string out = dir / "out";
    // Finer voxels than kTiny's, so that a million frames exceed any disk this suite runs on.
    std::string fine = kTiny;
    fine.replace(fine.find("\"voxelSize\": 0.08"), 17, "\"voxelSize\": 0.03");
    const std::string scene = dir.write("fine.json", fine);
    auto r = vntest::run("cloud " + scene + " -o " + out + " --frames 1-1000000", dir);
    struct statvfs st;
    ASSERT_EQ(::statvfs(out.c_str(), &st), 0);
    const uint64_t freeBytes = uint64_t(st.f_bavail) * uint64_t(st.f_frsize);
    const uint64_t frameBytes = std::filesystem::file_size(out + "/cloud_0001.vdb");
    // A frame of this scene is kilobytes: a million of them are more than this disk holds.
    ASSERT_GT(frameBytes * 1000000, freeBytes) << "the disk is too large for this test's range";
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("frames 1-1000000 need about "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("free in " + out + "; write fewer frames (--frames), free some space, or use --force"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(std::filesystem::exists(out + "/cloud_0003.vdb")) << "a frame was started after the refusal";
}

TEST(RunFrames, ALargeRangeThatFitsIsNamedInAWarning)
{
    vntest::TempDir dir;
    const Scene scene = parseScene(kTiny, "tiny.json");
    RunOptions o;
    o.output = dir / "out";
    o.first = 1;
    o.last = 1000000;
    o.force = true;  // past the disk's free space: a warning, not a refusal
    Stopper stop;
    stop.stopAt = 1;
    runFrames(scene, o, stop);
    ASSERT_EQ(stop.warnings.size(), 1u);
    EXPECT_NE(stop.warnings[0].find("frames 1-1000000 need about "), std::string::npos) << stop.warnings[0];
    EXPECT_NE(stop.warnings[0].find("1000000 frames of about "), std::string::npos) << stop.warnings[0];
}

TEST(RunFrames, ParsersOfFramesAndSizesNameTheCallersOption)
{
    int a = 0, b = 0;
    parseFrameRange("3-7", a, b);
    EXPECT_EQ(a, 3);
    EXPECT_EQ(b, 7);
    parseFrameRange(" 5 ", a, b);
    EXPECT_EQ(a, 5);
    EXPECT_EQ(b, 5);
    parseFrameRange("-5--3", a, b);  // parsed; runFrames refuses it
    EXPECT_EQ(a, -5);
    EXPECT_EQ(b, -3);
    try {
        parseFrameRange("1-x", a, b, "frames");
        FAIL() << "accepted 1-x";
    } catch (const io::InputError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("frames: '1-x' is not a frame range", 0), 0u) << e.what();
    }
    EXPECT_EQ(parseByteSize("8G"), uint64_t(8) << 30);
    EXPECT_EQ(parseByteSize("1.5KiB"), 1536u);
    EXPECT_THROW(parseByteSize("lots"), io::InputError);
    EXPECT_EQ(byteText(512), "512 bytes");
    EXPECT_EQ(byteText(uint64_t(3) << 29), "1.5 GiB");
}

TEST(RunFrames, MessagesNameTheCallersOptions)
{
    vntest::TempDir dir;
    const Scene scene = parseScene(kTiny, "tiny.json");
    RunOptions o;
    o.output = dir / "out";
    o.maxMemory = 1000;
    RunNames names;
    names.maxMemory = "max_memory";
    RunListener quiet;
    try {
        runFrames(scene, o, quiet, names);
        FAIL() << "ran over the budget";
    } catch (const io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("raise max_memory"), std::string::npos) << e.what();
        EXPECT_EQ(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
    }
    o.maxMemory = 0;
    o.first = 4;
    o.last = 2;
    names.frames = "frames";
    EXPECT_THROW(runFrames(scene, o, quiet, names), io::InputError);
}

TEST(RunFrames, FindsTheFramesAndStaleTemporariesOfItsOwnNamesInTheFolder)
{
    vntest::TempDir dir;
    const std::string out = dir / "out";
    // Digits right before the frame number, and a neighbour whose name differs only in them.
    std::string a = kTiny;
    a.insert(a.rfind('}'), R"(, "outputs": {"path": "shot2####.vdb"})");
    ASSERT_EQ(vntest::run("cloud " + dir.write("a.json", a) + " -o " + out + " --frames 1-2 --quiet", dir).code, 0);
    std::string b = a;
    b.replace(b.find("\"coverage\": 1.5"), 15, "\"coverage\": 1.4");
    auto r = vntest::run("cloud " + dir.write("b.json", b) + " -o " + out + " --frames 2-3", dir);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(out + "/shot20002.vdb holds a frame of a different scene"), std::string::npos) << r.err;
    // A run's stale temporaries go; another name's stay.
    const std::string stale = out + "/.shot20003.vdb.tmp-12345", others = out + "/.shot30003.vdb.tmp-12345";
    std::ofstream(stale) << "x";
    std::ofstream(others) << "x";
    r = vntest::run("cloud " + dir.write("a.json", a) + " -o " + out + " --frames 3 --quiet", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(std::filesystem::exists(stale));
    EXPECT_TRUE(std::filesystem::exists(others));
    EXPECT_TRUE(std::filesystem::exists(out + "/shot20003.vdb"));
}
