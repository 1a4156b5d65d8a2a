/// @file farm_util.h  Helpers of the scale-out tests: running the CLI, scenes, comparing grids voxel for voxel.
#pragma once

#include "cli_test_util.h"

#include <openvdb/openvdb.h>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace farmtest {

using vtest::Result;
using vtest::slurp;

inline std::string tempDir(const std::string& name)
{
    const std::string d = ::testing::TempDir() + "/voxnoise_farm_" + std::to_string(::getpid()) + "_" + name;
    std::system(("rm -rf '" + d + "' && mkdir -p '" + d + "'").c_str());
    return d;
}

inline Result run(const std::string& args, const std::string& dir) { return vtest::runVoxnoise(args, dir + "/."); }

/// A small animated scene: the default cumulus at a coarse voxel, frames 1-4.
inline std::string writeScene(const std::string& dir, double voxel)
{
    const std::string p = dir + "/scene.json";
    std::ofstream(p) << "{ // small scene for the farm tests\n  \"domain\": {\"voxelSize\": " << voxel
                     << "},\n  \"animation\": {\"frames\": [1, 4]}\n}\n";
    return p;
}

inline openvdb::FloatGrid::Ptr readDensity(const std::string& file)
{
    openvdb::initialize();
    openvdb::io::File f(file);
    f.open();
    auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("density"));
    f.close();
    return g;
}

/// Topology and values identical: same active voxels with the same bits, same leaf and tile counts.
inline ::testing::AssertionResult sameGrid(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b)
{
    if (a.activeVoxelCount() != b.activeVoxelCount())
        return ::testing::AssertionFailure() << "active voxels " << a.activeVoxelCount() << " vs " << b.activeVoxelCount();
    if (a.tree().leafCount() != b.tree().leafCount())
        return ::testing::AssertionFailure() << "leaves " << a.tree().leafCount() << " vs " << b.tree().leafCount();
    if (a.tree().activeTileCount() != b.tree().activeTileCount())
        return ::testing::AssertionFailure() << "active tiles differ";
    auto acc = b.getConstAccessor();
    for (auto it = a.cbeginValueOn(); it; ++it) {
        float v = 0;
        if (!acc.probeValue(it.getCoord(), v))
            return ::testing::AssertionFailure() << "voxel " << it.getCoord() << " inactive in the second grid";
        if (std::memcmp(&v, &*it, sizeof v) != 0)
            return ::testing::AssertionFailure() << "voxel " << it.getCoord() << ": " << *it << " vs " << v;
    }
    return ::testing::AssertionSuccess();
}

}  // namespace farmtest
