/// @file test_writer.cpp  FrameSequenceWriter: frames filled while the previous file is written.
#include "volumes_test_util.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/io/File.h>
#include <openvdb/tools/Count.h>

#include <vector>

using namespace voxnoise;

namespace {

const char* kSmall = R"({"domain": {"min": [-1.2, -1.2, 0], "max": [1.2, 1.2, 2.4], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 1.2], "radius": 1.0}, "animation": {"frames": [1, 4]}})";

}  // namespace

// The writer builds the file itself (leaf data compressed once, in parallel: vdb_serialize.cpp);
// its bytes must be those OpenVDB's io::File writes for the same grids and metadata, the delayed-load
// sizes and the statistics included, all but the header's random UUID.
TEST(Writer, FilesHaveTheBytesOfOpenVdbsWriter)
{
    const vntest::TempDir dir;
    const std::string small = kSmall;
    const std::string body = small.substr(1, small.size() - 2);
    const std::pair<const char*, std::string> cases[] = {
        {"blosc", small},
        {"temperature, half", "{" + body + R"(, "outputs": {"temperature": true, "half": true}})"},
        {"codec none, temperature", "{" + body + R"(, "outputs": {"codec": "none", "temperature": true}})"},
        {"default cumulus", "{}"},
    };
    for (const auto& [name, json] : cases) {
        SCOPED_TRACE(name);
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const std::string ours = dir / "ours.vdb", theirs = dir / "theirs.vdb";
        const volumes::FrameStats st = volumes::writeFrame(s, 1, ours);
        ASSERT_GT(st.activeLeaves, 1u);

        openvdb::io::File in(ours);
        in.open(/*delayLoad=*/false);
        const openvdb::GridPtrVecPtr grids = in.getGrids();
        const openvdb::MetaMap::Ptr meta = in.getMetadata();
        in.close();
        ASSERT_EQ(grids->size(), s.temperature ? 2u : 1u);
        openvdb::io::File out(theirs);
        out.setCompression(s.codec == volumes::Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK
                                                            : openvdb::io::COMPRESS_NONE);
        out.write(*grids, *meta);
        out.close();

        EXPECT_EQ(vtest::vdbDifference(vtest::slurp(ours), vtest::slurp(theirs)), "");
    }
}

// The per-frame summary (active voxels, leaves, value range) is gathered in the leaf loop; it must
// be what OpenVDB computes on the written grid.
TEST(Writer, FrameStatsAreThoseOfTheWrittenGrid)
{
    const vntest::TempDir dir;
    for (const char* json : {kSmall, "{}"}) {
        const volumes::Scene s = volumes::parseScene(json, "case.json");
        const std::string file = dir / "stats.vdb";
        const volumes::FrameStats st = volumes::writeFrame(s, 2, file);
        const auto grid = vntest::readVdb(file).density;
        ASSERT_TRUE(grid);
        const auto mm = openvdb::tools::minMax(grid->tree());
        EXPECT_EQ(st.activeVoxels, grid->activeVoxelCount());
        EXPECT_EQ(st.activeLeaves, grid->tree().leafCount());
        EXPECT_EQ(st.minValue, double(mm.min()));
        EXPECT_EQ(st.maxValue, double(mm.max()));
        EXPECT_GT(st.maxValue, st.minValue);
    }
}

TEST(Writer, SequenceGivesWriteFrameFilesInOrder)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kSmall, "small.json");
    std::vector<int> order;
    {
        volumes::FrameSequenceWriter w([&](const volumes::FrameStats& st, const std::string& file) {
            order.push_back(st.frame);
            EXPECT_TRUE(std::filesystem::exists(file)) << file;  // complete when reported
            EXPECT_GT(st.fileBytes, 0u);
            EXPECT_GT(st.activeVoxels, 0u);
        });
        for (int f = 1; f <= 4; ++f) w.submit(s, f, dir / ("seq_" + std::to_string(f) + ".vdb"));
        w.finish();
    }
    EXPECT_EQ(order, (std::vector<int>{1, 2, 3, 4}));
    for (int f = 1; f <= 4; ++f) {
        const std::string one = dir / ("one_" + std::to_string(f) + ".vdb");
        volumes::writeFrame(s, f, one);
        std::string why;
        EXPECT_TRUE(vntest::sameVoxels(*vntest::readVdb(one).density,
                                       *vntest::readVdb(dir / ("seq_" + std::to_string(f) + ".vdb")).density, &why))
            << "frame " << f << ": " << why;
        EXPECT_TRUE(volumes::frameComplete(dir / ("seq_" + std::to_string(f) + ".vdb"), s, f));
    }
    // No temporary file is left.
    for (const auto& e : std::filesystem::directory_iterator(dir.path))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

TEST(Writer, AWriteErrorReachesTheCallerAndLeavesNothing)
{
    const vntest::TempDir dir;
    const volumes::Scene s = volumes::parseScene(kSmall, "small.json");
    int reported = 0;
    volumes::FrameSequenceWriter w([&](const volumes::FrameStats&, const std::string&) { ++reported; });
    w.submit(s, 1, dir / "missing_folder/cloud_0001.vdb");  // the write fails in the background
    EXPECT_THROW(w.finish(), std::runtime_error);
    EXPECT_EQ(reported, 0);
    w.submit(s, 2, dir / "cloud_0002.vdb");  // the writer goes on after an error
    w.finish();
    EXPECT_EQ(reported, 1);
    EXPECT_FALSE(std::filesystem::exists(dir / "missing_folder"));
}
