/// @file render_test_util.h  Running the voxnoise command line from the render tests.
#pragma once

#include "cli_test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace vrtest {

using vtest::Result;

/// A folder named @a name under GoogleTest's temporary folder, created if needed.
inline std::string testDir(const std::string& name)
{
    const std::string d = ::testing::TempDir() + "/" + name;
    std::system(("mkdir -p " + d).c_str());
    return d;
}

/// Run `voxnoise ARGS`, its standard output and error captured in files of @a dir.
inline Result run(const std::string& args, const std::string& dir) { return vtest::runVoxnoise(args, dir + "/"); }

}  // namespace vrtest
