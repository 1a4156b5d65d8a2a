/// @file cli_test_util.h  Running the voxnoise command line from the tests (every module's tests use it).
#pragma once

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

#include "vdb_bytes.h"

namespace vtest {

struct Result {
    int code;  ///< exit status; -1 when the command did not exit (killed by a signal)
    std::string out, err;
};

inline std::string slurp(const std::string& f)
{
    std::ifstream s(f, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
}

/// Run `voxnoise ARGS` with no terminal (plain output lines) and no standard input; standard
/// output and error are captured through @a outPrefix + "stdout.txt" / "stderr.txt".
inline Result runVoxnoise(const std::string& args, const std::string& outPrefix)
{
    const std::string out = outPrefix + "stdout.txt", err = outPrefix + "stderr.txt";
    const std::string cmd = std::string(VOXNOISE_EXE) + " " + args + " > '" + out + "' 2> '" + err + "' < /dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

}  // namespace vtest
