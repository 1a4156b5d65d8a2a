/// @file volumes_test_util.h  Running the voxnoise command line from tests, temporary folders, reading .vdb files back.
#pragma once

#include "cli_test_util.h"

#include <gtest/gtest.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

namespace vntest {

using vtest::Result;
using vtest::slurp;

/// A fresh folder for one test, removed at the end.
struct TempDir {
    std::filesystem::path path;
    TempDir()
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        path = std::filesystem::temp_directory_path() /
               ("vn_vol_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + std::to_string(::getpid()));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
    std::string operator/(const std::string& name) const { return (path / name).string(); }
    std::string write(const std::string& name, const std::string& text) const
    {
        std::ofstream(path / name) << text;
        return (path / name).string();
    }
};

/// Run `voxnoise ARGS` (no TTY: plain output lines).
inline Result run(const std::string& args, const TempDir& dir) { return vtest::runVoxnoise(args, dir / "_"); }

struct VdbFile {
    openvdb::FloatGrid::Ptr density;
    openvdb::GridPtrVecPtr grids;
    openvdb::MetaMap::Ptr meta;
};

inline VdbFile readVdb(const std::string& file)
{
    openvdb::initialize();
    openvdb::io::File f(file);
    f.open();
    VdbFile v;
    v.meta = f.getMetadata();
    v.grids = f.getGrids();
    for (auto& g : *v.grids)
        if (g->getName() == "density") v.density = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    f.close();
    return v;
}

/// Every active voxel of @a a has the same value active in @a b and the other way round.
template <class GridT>
bool sameVoxels(const GridT& a, const GridT& b, std::string* why = nullptr)
{
    if (a.activeVoxelCount() != b.activeVoxelCount()) {
        if (why) *why = "active counts " + std::to_string(a.activeVoxelCount()) + " vs " + std::to_string(b.activeVoxelCount());
        return false;
    }
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it) {
        for (auto c = it.getBoundingBox().begin(); c; ++c) {
            typename GridT::ValueType v = openvdb::zeroVal<typename GridT::ValueType>();
            if (!acc.probeValue(*c, v) || v != *it) {
                if (why) {
                    std::ostringstream s;
                    s << "voxel " << *c << ": " << *it << " vs " << v;
                    *why = s.str();
                }
                return false;
            }
        }
    }
    return true;
}

}  // namespace vntest
