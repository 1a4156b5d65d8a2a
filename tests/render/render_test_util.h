/// @file render_test_util.h  Running the voxnoise command line from the render tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include <sys/wait.h>

namespace vrtest {

struct Result {
    int code;
    std::string out, err;
};

/// A folder named @a name under GoogleTest's temporary folder, created if needed.
inline std::string testDir(const std::string& name)
{
    const std::string d = ::testing::TempDir() + "/" + name;
    std::system(("mkdir -p " + d).c_str());
    return d;
}

/// Run `voxnoise ARGS`, its standard output and error captured in files of @a dir.
inline Result run(const std::string& args, const std::string& dir)
{
    const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
    const int status = std::system((std::string(VOXNOISE_EXE) + " " + args + " > " + out + " 2> " + err).c_str());
    auto slurp = [](const std::string& f) {
        std::ifstream s(f);
        return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
    };
    return {WEXITSTATUS(status), slurp(out), slurp(err)};
}

}  // namespace vrtest
