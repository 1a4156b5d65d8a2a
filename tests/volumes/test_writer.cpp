/// @file test_writer.cpp  FrameSequenceWriter: frames filled while the previous file is written.
#include "volumes_test_util.h"

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <vector>

using namespace voxnoise;

namespace {

const char* kSmall = R"({"domain": {"min": [-1.2, -1.2, 0], "max": [1.2, 1.2, 2.4], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 1.2], "radius": 1.0}, "animation": {"frames": [1, 4]}})";

}  // namespace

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
