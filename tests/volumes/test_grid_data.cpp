/// @file test_grid_data.cpp  volumes/grid_data.h: a file's facts as JSON and a grid's active voxels, against OpenVDB's own reading.
#include "volumes_test_util.h"

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_data.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <set>
#include <tuple>

using namespace voxnoise;

namespace {

/// One frame of a small sphere with the temperature and velocity grids.
std::string writeFrame(const vntest::TempDir& dir)
{
    const std::string scene = dir.write("s.json", R"({
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.08},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.9, "height": {"enabled": false}},
  "density": {"coverage": 2.0}, "outputs": {"temperature": true}, "velocity": {"enabled": true},
  "animation": {"frames": [1, 1]}
})");
    const auto r = vntest::run("cloud " + scene + " -o " + (dir / "out") + " --quiet", dir);
    EXPECT_EQ(r.code, 0) << r.err;
    return dir / "out/cloud_0001.vdb";
}

}  // namespace

TEST(GridData, SparseGridsHoldEveryActiveVoxelOfTheFileFloatAndVec3)
{
    vntest::TempDir dir;
    const std::string file = writeFrame(dir);
    const auto f = vntest::readVdb(file);
    ASSERT_TRUE(f.density);
    const volumes::SparseGrid d = volumes::readSparseGrid(file, "density");
    EXPECT_EQ(d.type, "float");
    ASSERT_EQ(d.activeVoxels, f.density->activeVoxelCount());
    ASSERT_GT(d.activeVoxels, 500u);
    ASSERT_EQ(d.coords.size(), 3 * d.activeVoxels);
    ASSERT_EQ(d.values.size(), d.activeVoxels);
    auto acc = f.density->getConstAccessor();
    std::set<std::tuple<int, int, int>> seen;
    for (size_t n = 0; n < d.activeVoxels; ++n) {
        const openvdb::Coord c(d.coords[3 * n], d.coords[3 * n + 1], d.coords[3 * n + 2]);
        ASSERT_TRUE(acc.isValueOn(c)) << c;
        ASSERT_EQ(acc.getValue(c), d.values[n]) << c;
        seen.insert({c.x(), c.y(), c.z()});
    }
    EXPECT_EQ(seen.size(), d.activeVoxels) << "a voxel listed twice";
    const openvdb::CoordBBox box = f.density->evalActiveVoxelBoundingBox();
    EXPECT_EQ(d.indexMin[0], box.min().x());
    EXPECT_EQ(d.indexMax[2], box.max().z());

    const volumes::SparseGrid v = volumes::readSparseGrid(file, "velocity");
    EXPECT_EQ(v.type, "vec3s");
    EXPECT_EQ(v.components, 3);
    EXPECT_EQ(v.activeVoxels, d.activeVoxels);
    EXPECT_EQ(v.values.size(), 3 * v.activeVoxels);
    openvdb::Vec3SGrid::Ptr vel;
    for (auto& g : *f.grids)
        if (g->getName() == "velocity") vel = openvdb::gridPtrCast<openvdb::Vec3SGrid>(g);
    ASSERT_TRUE(vel);
    auto vacc = vel->getConstAccessor();
    for (size_t n = 0; n < v.activeVoxels; n += 97) {
        const openvdb::Vec3s want = vacc.getValue(openvdb::Coord(v.coords[3 * n], v.coords[3 * n + 1], v.coords[3 * n + 2]));
        for (int k = 0; k < 3; ++k) EXPECT_EQ(v.values[3 * n + size_t(k)], want[k]);
    }
    try {
        volumes::readSparseGrid(file, "smoke");
        FAIL() << "read a grid the file does not have";
    } catch (const io::InputError& e) {
        EXPECT_NE(std::string(e.what()).find("grid 'smoke' not found; the file has: density, temperature, velocity"),
                  std::string::npos)
            << e.what();
    }
}

TEST(GridData, TheJsonHoldsWhatInfoPrints)
{
    vntest::TempDir dir;
    const std::string file = writeFrame(dir);
    const auto f = vntest::readVdb(file);
    const nlohmann::json j = nlohmann::json::parse(volumes::describeVdbJson(file));
    EXPECT_EQ(j["file"], file);
    EXPECT_EQ(j["file_bytes"].get<uint64_t>(), std::filesystem::file_size(file));
    ASSERT_EQ(j["grids"].size(), 3u);
    const nlohmann::json& d = j["grids"][0];
    EXPECT_EQ(d["name"], "density");
    EXPECT_EQ(d["type"], "float");
    EXPECT_EQ(d["class"], "fog volume");
    EXPECT_EQ(d["active_voxels"].get<uint64_t>(), f.density->activeVoxelCount());
    const openvdb::CoordBBox box = f.density->evalActiveVoxelBoundingBox();
    EXPECT_EQ(d["index_bbox"][0][1].get<int>(), box.min().y());
    EXPECT_EQ(d["index_bbox"][1][0].get<int>(), box.max().x());
    EXPECT_DOUBLE_EQ(d["voxel_size"][0].get<double>(), 0.08);
    EXPECT_LT(d["value_range"][0].get<double>(), d["value_range"][1].get<double>());
    EXPECT_EQ(j["grids"][2]["type"], "vec3s");
    EXPECT_TRUE(j["grids"][2]["value_range"].is_null());
    EXPECT_EQ(j["metadata"]["voxnoise_frame"].get<int>(), 1);
    EXPECT_TRUE(j["metadata"]["voxnoise_scene"].is_string());
    for (const auto& [key, value] : j["metadata"].items())
        EXPECT_FALSE(value.is_string() && value.get<std::string>().find_first_not_of(' ') == std::string::npos) << key;

    // A damaged file is refused with grid_io's message.
    std::filesystem::copy_file(file, dir / "cut.vdb");
    std::filesystem::resize_file(dir / "cut.vdb", 200);
    EXPECT_THROW(volumes::describeVdbJson(dir / "cut.vdb"), io::InputError);
    EXPECT_THROW(volumes::readSparseGrid(dir / "cut.vdb", "density"), io::InputError);
}
