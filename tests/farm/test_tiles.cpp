/// @file test_tiles.cpp  Spatial tiles (volumes/tiles.h): partition, voxnoise cloud --tile and voxnoise merge.
#include "farm_util.h"

#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/tiles.h>

#include <algorithm>
#include <set>
#include <vector>

using namespace farmtest;
namespace vv = voxnoise::volumes;

// tileRange: every item in exactly one tile, tiles in order and contiguous, and each tile's work
// within one item of the mean (the cut is by the work before an item, in integers).
TEST(Tiles, RangesCoverEveryItemOnceBalancedByWork)
{
    std::vector<std::vector<uint64_t>> works = {{}, {0, 0, 0}, {5}, std::vector<uint64_t>(1000, 1)};
    uint64_t x = 12345;
    std::vector<uint64_t> uneven;
    for (int i = 0; i < 5000; ++i) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        uneven.push_back((x >> 40) % 97 * ((i / 700) % 3));  // stretches of no work, as empty space
    }
    works.push_back(uneven);
    for (const auto& work : works) {
        uint64_t total = 0, largest = 0;
        for (uint64_t w : work) {
            total += w;
            largest = std::max(largest, w);
        }
        for (int n : {1, 2, 3, 7, 16}) {
            size_t next = 0;
            for (int i = 1; i <= n; ++i) {
                const auto [first, last] = vv::tileRange(work, {i, n});
                ASSERT_LE(first, last);
                if (first < last) {
                    ASSERT_EQ(first, next) << "tile " << i << "/" << n;
                    next = last;
                }
                uint64_t w = 0;
                for (size_t k = first; k < last; ++k) w += work[k];
                EXPECT_LE(double(w), double(total) / n + double(largest)) << "tile " << i << "/" << n;
            }
            EXPECT_EQ(next, total == 0 && n > 0 ? (work.empty() ? 0 : work.size()) : work.size()) << n << " tiles";
        }
    }
}

TEST(Tiles, ParseAndNames)
{
    EXPECT_EQ(vv::parseTile("3/8").index, 3);
    EXPECT_THROW(vv::parseTile("0/8"), std::invalid_argument);
    EXPECT_THROW(vv::parseTile("9/8"), std::invalid_argument);
    EXPECT_THROW(vv::parseTile("3"), std::invalid_argument);
    EXPECT_EQ(vv::tilePath("out/cloud_0001.vdb", {3, 8}), "out/cloud_0001.tile0003-of-0008.vdb");
    EXPECT_EQ(vv::tilePath("out/cloud_0001.vdb", {1, 1}), "out/cloud_0001.vdb");
}

class TileMerge : public ::testing::TestWithParam<int> {};

TEST_P(TileMerge, MergedTilesEqualTheUntiledFrameBitForBit)
{
    const int n = GetParam();
    const std::string dir = tempDir("merge" + std::to_string(n));
    // voxel 0.03: 267 x 201 x 134 voxels, 3 x 3 x 2 = 18 partition blocks.
    const std::string scene = writeScene(dir, 0.03);
    Result r = run("cloud " + scene + " -o " + dir + "/ref --frames 2 --quiet", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    for (int i = 1; i <= n; ++i) {
        r = run("cloud " + scene + " -o " + dir + "/tiles --frames 2 --quiet --tile " + std::to_string(i) + "/" + std::to_string(n), dir);
        ASSERT_EQ(r.code, 0) << r.err;
    }
    r = run("merge " + dir + "/tiles", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    auto ref = readDensity(dir + "/ref/cloud_0002.vdb");
    auto merged = readDensity(dir + "/tiles/cloud_0002.vdb");
    EXPECT_GT(ref->activeVoxelCount(), 100000u);
    EXPECT_TRUE(sameGrid(*ref, *merged));
    // Merge and cloud write through the same serialiser: the files are the same bytes, but the
    // header's random UUID.
    EXPECT_EQ(vtest::vdbDifference(slurp(dir + "/ref/cloud_0002.vdb"), slurp(dir + "/tiles/cloud_0002.vdb")), "");
    // No tile is the whole frame: each holds a strict part of the active voxels.
    if (n > 1) {
        auto t1 = readDensity(dir + "/tiles/cloud_0002.tile0001-of-" + std::string(4 - std::to_string(n).size(), '0') +
                              std::to_string(n) + ".vdb");
        EXPECT_LT(t1->activeVoxelCount(), ref->activeVoxelCount());
    }
}

INSTANTIATE_TEST_SUITE_P(Tiles, TileMerge, ::testing::Values(2, 3, 8, 16));

TEST(Tiles, IncompleteOrMismatchedSetIsRefused)
{
    const std::string dir = tempDir("incomplete");
    const std::string scene = writeScene(dir, 0.05);
    ASSERT_EQ(run("cloud " + scene + " -o " + dir + " --frames 1 --quiet --tile 1/3", dir).code, 0);
    ASSERT_EQ(run("cloud " + scene + " -o " + dir + " --frames 1 --quiet --tile 3/3", dir).code, 0);
    Result r = run("merge " + dir, dir);
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("tile(s) 2 of 3 are missing"), std::string::npos) << r.err;
    std::ifstream merged(dir + "/cloud_0001.vdb");
    EXPECT_FALSE(merged.good()) << "an incomplete set must not produce a frame";
    // Tile 2 from another scene: refused as a mismatch.
    const std::string other = dir + "/other.json";
    std::ofstream(other) << "{\"domain\": {\"voxelSize\": 0.05}, \"animation\": {\"frames\": [1, 4]}, \"noise\": {\"seed\": 7}}\n";
    ASSERT_EQ(run("cloud " + other + " -o " + dir + " --frames 1 --quiet --tile 2/3", dir).code, 0);
    r = run("merge " + dir, dir);
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.err.find("different scene"), std::string::npos) << r.err;
    r = run("cloud " + scene + " -o " + dir + " --tile 4/3", dir);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("1 <= I <= N"), std::string::npos) << r.err;
}
