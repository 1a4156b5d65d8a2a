/// @file report_io.h  Shared helpers of `voxnoise report`: the machine line, number formatting, timing, files.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace voxnoise::report {

/// "CPU model, N cores, batch SIMD target, OS" for the top of a report.
std::string machineDescription();
/// The current time as "YYYY-MM-DD HH:MM UTC".
std::string utcNow();

/// %.3g (or %.<digits>g) of @a v; "nan"/"inf" as printf writes them.
std::string num(double v, int digits = 3);
/// A CSV field: quoted when it holds a comma, quote or newline.
std::string csvField(const std::string& s);
/// A Markdown table cell: '|' escaped, newlines as spaces.
std::string mdCell(const std::string& s);

/// The folder of the running executable (/proc/self/exe), with a trailing '/'.
std::string selfDir();

/// Writes @a text to @a path through an io::AtomicFile; throws io::IoError naming the file and the cause.
void writeText(const std::string& path, const std::string& text);

/// CPU seconds used by this process so far (all its threads; CLOCK_PROCESS_CPUTIME_ID).  The host is
/// shared (PERFORMANCE-NOTES.md: wall-clock medians move by up to 1.6x), and CPU time does not count
/// the time other processes hold the core (cache and SMT sharing still show).
double cpuSeconds();
/// Median CPU seconds (cpuSeconds) per call of @a fn over @a reps samples, each sample repeating the call for
/// at least 30 ms of CPU time, after one untimed warm-up call.
double medianSeconds(const std::function<void()>& fn, int reps);

/// Result of running a program: exit code (-1 if it could not run or died), stdout, stderr.
struct ProcessResult {
    int code = -1;
    std::string out, err;
};
/// Runs @a argv (no shell) with @a input on stdin; captures stdout and stderr.
ProcessResult runProcess(const std::vector<std::string>& argv, const std::string& input);

}  // namespace voxnoise::report
