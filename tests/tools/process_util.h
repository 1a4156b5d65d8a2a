/// @file process_util.h  Running an executable from a test without a shell: exact exit code or signal,
/// captured output, a time limit, and a scratch folder per test.
#pragma once

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

namespace vtest {

struct Proc {
    int code = -1;    ///< exit status; -1 when it did not exit
    int signal = 0;   ///< the signal that ended it (0: none); SIGKILL also when it ran past the limit
    bool timedOut = false;
    std::string out, err;
};

inline std::string readAll(const std::string& path)
{
    std::ifstream s(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
}

inline void writeFile(const std::string& path, const std::string& bytes)
{
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
}

inline bool exists(const std::string& path)
{
    struct stat st;
    return ::stat(path.c_str(), &st) == 0;
}

/// Every file below @a dir (recursive), leaving out the test's own capture files and lock files.
inline std::vector<std::string> listFiles(const std::string& dir)
{
    std::vector<std::string> out;
    std::error_code ec;
    for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != std::filesystem::end(it);
         it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (it->is_directory(ec) || name.rfind(".proc-", 0) == 0 || name == ".voxnoise.lock" || name == "in") continue;
        out.push_back(it->path().string());
    }
    return out;
}

/// A fresh folder under the test temporary folder, removed at the end.
struct TempDir {
    std::string path;
    explicit TempDir(const std::string& name)
    {
        path = std::filesystem::temp_directory_path().string() + "/vn_" + name + "_" + std::to_string(::getpid());
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir()
    {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

/// Run @a argv (argv[0] the executable) with standard input from @a stdinPath (default /dev/null)
/// and standard output to @a stdoutPath (default: captured); killed after @a limitSeconds.
inline Proc runProcess(const std::vector<std::string>& argv, const std::string& scratch, const std::string& stdinPath = "/dev/null",
                       const std::string& stdoutPath = "", int limitSeconds = 120)
{
    static int counter = 0;
    const std::string base = scratch + "/.proc-" + std::to_string(counter++);
    const std::string outPath = stdoutPath.empty() ? base + ".out" : stdoutPath, errPath = base + ".err";
    std::vector<char*> args;
    std::vector<std::string> copy = argv;
    for (auto& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int in = ::open(stdinPath.c_str(), O_RDONLY);
        const int out = ::open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int err = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (in < 0 || out < 0 || err < 0) ::_exit(126);
        ::dup2(in, 0);
        ::dup2(out, 1);
        ::dup2(err, 2);
        ::execv(args[0], args.data());
        ::_exit(127);
    }
    Proc r;
    int status = 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(limitSeconds);
    for (;;) {
        const pid_t w = ::waitpid(pid, &status, WNOHANG);
        if (w == pid) break;
        if (std::chrono::steady_clock::now() > until) {
            r.timedOut = true;
            ::kill(pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
    if (stdoutPath.empty()) r.out = readAll(outPath);
    r.err = readAll(errPath);
    ::unlink(base.c_str());
    ::unlink((base + ".out").c_str());
    ::unlink(errPath.c_str());
    return r;
}

}  // namespace vtest
