/// @file cli_test_util.h  Running the voxnoise command line from the tests (every module's tests use it).
#pragma once

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

namespace vtest {

/// Where two .vdb files' bytes differ, leaving out the header's random UUID (Archive::writeHeader:
/// 36 characters after the magic, the versions and the offsets flag); empty when they do not.
inline std::string vdbDifference(const std::string& a, const std::string& b)
{
    constexpr size_t kUuidAt = 8 + 4 + 4 + 4 + 1, kUuidBytes = 36;
    if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
    if (a.size() < kUuidAt + kUuidBytes) return "shorter than a header: " + std::to_string(a.size()) + " bytes";
    for (size_t i = 0; i < a.size(); ++i) {
        if (i == kUuidAt) i += kUuidBytes;
        if (a[i] != b[i]) return "first differing byte at offset " + std::to_string(i) + " of " + std::to_string(a.size());
    }
    return "";
}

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
