/// @file test_grids.cpp  grids.h: the grid channels drive the file's grids, every channel streams,
/// and a run that cannot stream says why in one line.
#include "volumes_test_util.h"
#include "frame_writer.h"  // streamable (volumes/src)
#include "grids.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/io/File.h>

#include <cstdlib>
#include <string>

using namespace voxnoise;

namespace {

/// A small scene with every channel on.
const char* kEveryGrid = R"({"domain": {"min": [-1.2, -1.2, 0], "max": [1.2, 1.2, 2.4], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 1.2], "radius": 1.0}, "animation": {"frames": [1, 4]},
  "outputs": {"temperature": true, "grid": "smoke"}, "velocity": {"enabled": true}})";

/// Both grids of one channel hold the same voxels (the channel's value type).
std::string differentVoxels(const openvdb::GridBase::Ptr& a, const openvdb::GridBase::Ptr& b)
{
    std::string why;
    if (a->type() != b->type()) return "types " + a->type() + " vs " + b->type();
    if (auto fa = openvdb::gridPtrCast<openvdb::FloatGrid>(a)) {
        if (!vntest::sameVoxels(*fa, *openvdb::gridPtrCast<openvdb::FloatGrid>(b), &why)) return why;
    } else if (!vntest::sameVoxels(*openvdb::gridPtrCast<openvdb::Vec3SGrid>(a), *openvdb::gridPtrCast<openvdb::Vec3SGrid>(b), &why)) {
        return why;
    }
    return "";
}

struct EnvScope {
    explicit EnvScope(const char* name, const char* value) : mName(name) { ::setenv(name, value, 1); }
    ~EnvScope() { ::unsetenv(mName); }
    const char* mName;
};

}  // namespace

// The file's grids are the scene's channels in the rows' order, each with the row's name, value
// type, class and unit, and the channels off are absent.
TEST(Grids, TheChannelRowsMakeTheFilesGrids)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kEveryGrid, "every.json");
    const auto channels = volumes::detail::channelsOf(s);
    ASSERT_EQ(channels.size(), volumes::detail::gridChannels().size());  // every row on in this scene
    const std::string file = dir / "every.vdb";
    volumes::writeFrame(s, 1, file);
    const auto v = vntest::readVdb(file);
    ASSERT_EQ(v.grids->size(), channels.size());
    for (size_t g = 0; g < channels.size(); ++g) {
        const volumes::detail::GridChannel& c = *channels[g];
        const openvdb::GridBase& grid = *(*v.grids)[g];
        SCOPED_TRACE(c.name);
        EXPECT_EQ(grid.getName(), volumes::detail::gridName(c, s));
        EXPECT_EQ(grid.valueType(), c.type == volumes::detail::ValueType::Float ? "float" : "vec3s");
        EXPECT_EQ(grid.getGridClass(), c.gridClass);
        EXPECT_EQ(bool(grid.getMetadata<openvdb::StringMetadata>("voxnoise_" + grid.getName() + "_unit")), c.unit != nullptr);
        EXPECT_EQ(grid.activeVoxelCount(), (*v.grids)[0]->activeVoxelCount()) << "every channel is on the density's voxels";
    }
    EXPECT_EQ((*v.grids)[0]->getName(), "smoke");  // the density row takes the scene's name

    const volumes::Scene plain = volumes::parseScene("{}", "plain.json");
    ASSERT_EQ(volumes::detail::channelsOf(plain).size(), 1u);
    EXPECT_EQ(volumes::detail::channelsOf(plain)[0], &volumes::detail::gridChannels()[0]);
}

// Every channel streams: a frame of density, temperature and velocity written while it is filled
// (each grid's leaves to the file or its scratch file, batch by batch) has the bytes of the same
// frame written after its fill, and every grid the same voxels.
TEST(Grids, AFrameOfEveryGridStreamsToTheBytesOfOneNotStreamed)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kEveryGrid, "every.json");
    EXPECT_EQ(volumes::detail::streamable(s), volumes::fastVdbWriterAvailable());
    if (const std::string why = volumes::whyNotStreamed(s, dir.path.string()); !why.empty()) {
        // Nothing streams: the build has no fast back-end (VOXNOISE_FAST_IO), or the folder's file
        // system cannot put a head in front (tmpfs); the run says which.
        EXPECT_TRUE(!volumes::fastVdbWriterAvailable() || why.find("file system") != std::string::npos) << why;
        return;
    }
    EXPECT_EQ(volumes::whyNotStreamed(s, dir.path.string()), "");
    for (int frame : {1, 3}) {
        SCOPED_TRACE(frame);
        const std::string streamed = dir / "streamed.vdb", whole = dir / "whole.vdb";
        volumes::writeFrame(s, frame, streamed);
        {
            const EnvScope off("VOXNOISE_DEBUG", "no-stream");
            EXPECT_FALSE(volumes::framesStream(s, dir.path.string()));
            volumes::writeFrame(s, frame, whole);
        }
        EXPECT_EQ(vtest::vdbDifference(vtest::slurp(streamed), vtest::slurp(whole)), "");
        const auto a = vntest::readVdb(streamed), b = vntest::readVdb(whole);
        ASSERT_EQ(a.grids->size(), 3u);
        ASSERT_EQ(b.grids->size(), 3u);
        for (size_t g = 0; g < 3; ++g) EXPECT_EQ(differentVoxels((*a.grids)[g], (*b.grids)[g]), "") << (*a.grids)[g]->getName();
        // And through the sequence writer (the files of `voxnoise cloud`).
        const std::string seqFile = dir / "sequence.vdb";
        volumes::FrameSequenceWriter seq([](const volumes::FrameStats&, const std::string&) {});
        seq.submit(s, frame, seqFile);
        seq.finish();
        EXPECT_EQ(vtest::vdbDifference(vtest::slurp(seqFile), vtest::slurp(whole)), "");
    }
    // The streamed bound counts every channel: more than the density's alone.
    const volumes::Scene density = volumes::parseScene(R"({"domain": {"min": [-1.2, -1.2, 0], "max": [1.2, 1.2, 2.4], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 1.2], "radius": 1.0}})", "d.json");
    EXPECT_GT(volumes::estimateMemory(s, true, 2).bytes, volumes::estimateMemory(density, true, 2).bytes);
    EXPECT_TRUE(volumes::estimateMemory(s, true, 2).streamed);
}

// A run whose frames cannot stream prints why, one line for the run (not per frame); one that
// streams prints no such line, and --quiet prints nothing.
TEST(Grids, ARunThatCannotStreamSaysWhyOnce)
{
    const vntest::TempDir dir;
    const std::string scene = dir.write("s.json", kEveryGrid);
    auto count = [](const std::string& text, const std::string& what) {
        size_t n = 0;
        for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
        return n;
    };
    const std::string line = "frames not streamed to their files: ";
    const auto half = vntest::run("cloud " + scene + " --half --frames 1-3 -o " + (dir / "half"), dir);
    ASSERT_EQ(half.code, 0) << half.err;
    // Without the fast back-end (VOXNOISE_FAST_IO) the reason is the build's, whatever the scene.
    const std::string halfWhy = volumes::fastVdbWriterAvailable() ? "half floats (--half)" : "this build has no fast writer";
    EXPECT_EQ(count(half.out, line + halfWhy), 1u) << half.out;
    const auto none = vntest::run("cloud " + scene + " --frames 1-2 --vdb-writer openvdb -o " + (dir / "openvdb"), dir);
    ASSERT_EQ(none.code, 0) << none.err;
    EXPECT_EQ(count(none.out, line), 1u) << none.out;
    EXPECT_EQ(count(none.out, "OpenVDB"), 1u) << none.out;
    const auto quiet = vntest::run("cloud " + scene + " --half --frames 1 --quiet -o " + (dir / "quiet"), dir);
    EXPECT_EQ(quiet.out + quiet.err, "");
    const volumes::Scene s = volumes::parseScene(kEveryGrid, "s.json");
    if (volumes::framesStream(s, dir.path.string())) {
        const auto streamed = vntest::run("cloud " + scene + " --frames 1-2 -o " + (dir / "streamed"), dir);
        ASSERT_EQ(streamed.code, 0) << streamed.err;
        EXPECT_EQ(count(streamed.out, line), 0u) << streamed.out;
    }
}
