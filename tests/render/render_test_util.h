/// @file render_test_util.h  Running the voxnoise command line from the render tests.
#pragma once

#include "cli_test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <vector>

#include <unistd.h>
#include <string>

namespace vrtest {

using vtest::Result;

/// A folder named @a name and this process's id under GoogleTest's temporary folder, created if
/// needed and removed at exit. ctest runs each test case as a process of its own, two at a time:
/// a shared folder let one case's files be overwritten by another's (seen as a flaky
/// Displace.VolumePathGivesClosedManifoldMesh under -j2).
inline std::string testDir(const std::string& name)
{
    const std::string d = ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
    std::filesystem::create_directories(d);
    static std::vector<std::string>* made = [] {
        static std::vector<std::string> v;
        std::atexit([] {
            std::error_code ec;
            for (const auto& dir : v) std::filesystem::remove_all(dir, ec);
        });
        return &v;
    }();
    made->push_back(d);
    return d;
}

/// Run `voxnoise ARGS`, its standard output and error captured in files of @a dir.
inline Result run(const std::string& args, const std::string& dir) { return vtest::runVoxnoise(args, dir + "/"); }

}  // namespace vrtest
