/// @file report_io.cpp  Shared helpers of `voxnoise report` (machine line, formatting, timing, processes).
#include "report_io.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/noise/batch.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace voxnoise::report {

std::string machineDescription()
{
    std::string model = "unknown CPU";
    std::ifstream cpu("/proc/cpuinfo");
    std::string line;
    while (std::getline(cpu, line)) {
        if (line.rfind("model name", 0) == 0) {
            const size_t c = line.find(':');
            if (c != std::string::npos) model = line.substr(c + 2);
            break;
        }
    }
    utsname u{};
    uname(&u);
    std::ostringstream s;
    s << model << ", " << std::thread::hardware_concurrency() << " cores, batch SIMD target " << noise::batchTarget()
      << ", " << u.sysname << " " << u.release;
    return s.str();
}

std::string utcNow()
{
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
    return buf;
}

std::string num(double v, int digits)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

std::string csvField(const std::string& s)
{
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) {
        if (c == '"') q += '"';
        q += c;
    }
    return q + "\"";
}

std::string mdCell(const std::string& s)
{
    std::string o;
    for (char c : s) {
        if (c == '|') o += "\\|";
        else if (c == '\n') o += ' ';
        else o += c;
    }
    return o;
}

std::string selfDir()
{
    char self[4096];
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) return "./";
    self[n] = '\0';
    std::string dir(self);
    return dir.substr(0, dir.rfind('/') + 1);
}

void writeText(const std::string& path, const std::string& text)
{
    io::AtomicFile f(path);
    f.write(text);
    f.commit(/*allowEmpty=*/text.empty());  // an empty stdin for a child run is what was asked for
}

double cpuSeconds()
{
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double medianSeconds(const std::function<void()>& fn, int reps)
{
    fn();  // warm-up: tables, caches, page faults of the output buffers
    std::vector<double> t;
    for (int r = 0; r < std::max(1, reps); ++r) {
        // Each sample repeats the call for at least 30 ms of CPU time, so that calls of a
        // millisecond are not timed at the resolution of the scheduler's interference.
        const double a = cpuSeconds();
        int calls = 0;
        double b = a;
        do {
            fn();
            ++calls;
            b = cpuSeconds();
        } while (b - a < 0.03);
        t.push_back((b - a) / calls);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

namespace {
std::string slurp(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
}  // namespace

ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& input)
{
    ProcessResult r;
    char tmpl[] = "/tmp/voxnoise-report-XXXXXX";
    if (!mkdtemp(tmpl)) return r;
    const std::string dir = tmpl, in = dir + "/in", out = dir + "/out", err = dir + "/err";
    writeText(in, input);
    const pid_t pid = fork();
    if (pid == 0) {
        const int fi = open(in.c_str(), O_RDONLY), fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644),
                  fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fi < 0 || fo < 0 || fe < 0) _exit(127);
        dup2(fi, 0);
        dup2(fo, 1);
        dup2(fe, 2);
        std::vector<char*> a;
        for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
        a.push_back(nullptr);
        execv(a[0], a.data());
        _exit(127);
    }
    if (pid > 0) {
        int status = 0;
        if (waitpid(pid, &status, 0) == pid && WIFEXITED(status)) r.code = WEXITSTATUS(status);
        r.out = slurp(out);
        r.err = slurp(err);
    }
    for (const auto& f : {in, out, err}) std::remove(f.c_str());
    rmdir(dir.c_str());
    return r;
}

}  // namespace voxnoise::report
