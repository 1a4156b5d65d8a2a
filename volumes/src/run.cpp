/// @file run.cpp  runFrames: the checks, the lock and the frame loop of a cloud run; the text of its reports.
#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>
#include <voxnoise/io/folder_lock.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/volumes/run.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <regex>
#include <sstream>

#include <sys/statvfs.h>
#include <unistd.h>

namespace voxnoise::volumes {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string num(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

std::string mib(uint64_t b)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(b) / 1048576.0);
    return buf;
}

std::string rate(double perSecond)
{
    char buf[32];
    if (perSecond >= 1e6) std::snprintf(buf, sizeof buf, "%.2f M", perSecond / 1e6);
    else std::snprintf(buf, sizeof buf, "%.0f ", perSecond);
    return buf;
}

/// The library's messages name the command line's options; the caller's names replace them.
std::string renamed(std::string text, const RunNames& names)
{
    const std::pair<const char*, const std::string*> table[] = {
        {"--force", &names.force}, {"--max-memory", &names.maxMemory}, {"--threads", &names.threads}, {"--frames", &names.frames}};
    for (const auto& [from, to] : table)
        for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to->size()))
            text.replace(at, std::strlen(from), *to);
    return text;
}

/// Bytes the user may still write under @a dir (0 when unknown).
uint64_t freeBytes(const std::string& dir)
{
    struct statvfs st;
    if (::statvfs(dir.c_str(), &st) != 0) return 0;
    return uint64_t(st.f_bavail) * uint64_t(st.f_frsize);
}

/// A range's total at or above this is worth a warning even where it fits.
constexpr uint64_t kLargeRangeBytes = uint64_t(10) << 30;

/// The band limit drops the octaves finer than a voxel: where it drops them all, the frames hold
/// the shape without its noise, and the fix is a finer voxel (or a lower frequency).
void warnAboutDroppedOctaves(const Scene& scene, const FrameStats& st, RunListener& listener)
{
    const double cell = 0.5 / scene.frequency;  // octave 0 is kept while voxelSize * frequency < 1/2
    if (st.octavesRequested > 0 && st.octaves == 0)
        listener.warning("the band limit drops all " + std::to_string(st.octavesRequested) +
                         " octaves of the base noise: a voxel of " + num(scene.voxelSize) +
                         " is coarser than half the first octave's lattice cell at /fractal/frequency " +
                         num(scene.frequency) + ", so the frames hold the shape without noise; use a /domain/voxelSize below " +
                         num(cell) + ", a lower /fractal/frequency, or /fractal/bandLimit false");
    if (st.erosionOctavesRequested > 0 && st.erosionOctaves == 0)
        listener.warning("the band limit drops all " + std::to_string(st.erosionOctavesRequested) +
                         " octaves of the erosion noise (voxel " + num(scene.voxelSize) + ", erosion frequency " +
                         num(scene.frequency * scene.erosionFrequency) + "): no erosion; use a /domain/voxelSize below " +
                         num(cell / scene.erosionFrequency) + " or a lower /density/erosionFrequency");
}

/// Why a frame holds no active voxel.
std::string emptyFrameReason(const Scene& scene, const MemoryEstimate& est)
{
    if (est.leaves == 0) {
        double lo[3], hi[3];
        shapeBounds(scene, lo, hi);
        return "the shape (bounds " + num(lo[0]) + "," + num(lo[1]) + "," + num(lo[2]) + " .. " + num(hi[0]) + "," +
               num(hi[1]) + "," + num(hi[2]) + ") lies outside the domain (" + num(scene.domainMin[0]) + "," +
               num(scene.domainMin[1]) + "," + num(scene.domainMin[2]) + " .. " + num(scene.domainMax[0]) + "," +
               num(scene.domainMax[1]) + "," + num(scene.domainMax[2]) +
               "); move the shape (/shape/center or /shape/blobs) into the domain, or enlarge /domain";
    }
    return "no voxel's density rises above /density/threshold " + num(scene.threshold) +
           "; lower the threshold, or raise the density or the shape's size";
}

void checkRange(const RunOptions& o, const RunNames& names)
{
    const std::string range = std::to_string(o.first) + "-" + std::to_string(o.last);
    if (o.last < o.first)
        throw io::InputError(names.frames + ": first frame " + std::to_string(o.first) + " is after last frame " +
                             std::to_string(o.last));
    if (o.first < 0)
        throw io::InputError(names.frames + ": frame " + std::to_string(o.first) + " of " + range +
                             " is negative; frame numbers run from 0 to " + std::to_string(kMaxFrame) +
                             " (the range /animation/frames accepts)");
    if (o.last > kMaxFrame)
        throw io::InputError(names.frames + ": frame " + std::to_string(o.last) + " of " + range + " is past " +
                             std::to_string(kMaxFrame) + ", the last frame a scene can have (/animation/frames)");
    if (o.threads < 0)
        throw io::InputError(names.threads + ": must be 0 (all cores) or more, got " + std::to_string(o.threads));
}

/// The memory bound of a frame against the budget, on the folder's file system (whyNotStreamed
/// probes it).
RunPlan planRun(const Scene& scene, const RunOptions& o, const RunNames& names)
{
    RunPlan plan;
    plan.first = o.first;
    plan.last = o.last;
    plan.budget = o.maxMemory > 0 ? o.maxMemory : halfTheRam();
    plan.notStreamed = whyNotStreamed(scene, o.output);
    plan.estimate = estimateMemory(scene, plan.notStreamed.empty(), o.threads);
    plan.domain = domainIndexBox(scene);
    plan.domainVoxels = plan.domain.voxels();
    const MemoryEstimate& est = plan.estimate;
    if (est.bytes > plan.budget)
        throw io::InputError(renamed("the scene needs up to " + mib(est.bytes) + " per frame (" + std::to_string(est.leaves) +
                                         " leaves of the shape's bounding box in a domain of " +
                                         std::to_string(plan.domainVoxels) + " voxels" +
                                         (est.streamed ? ", streamed to the file" : "") + "), more than the budget of " +
                                         mib(plan.budget) +
                                         "; use a larger /domain/voxelSize, a smaller shape, or raise --max-memory" +
                                         streamingHint(scene, est, plan.budget, o.output, o.threads),
                                     names));
    return plan;
}

/// The range's total file size from the first frame written, against the folder's free space:
/// an error message where it does not fit (and the run is not forced), else a warning or nothing.
std::string checkDiskSpace(const RunOptions& o, const FrameReport& r, const RunNames& names, RunListener& listener)
{
    const uint64_t left = uint64_t(r.total - r.done + 1);  // this frame's file is on the disk already
    const uint64_t need = r.stats.fileBytes * uint64_t(r.total - r.done);
    const uint64_t free = freeBytes(o.output);
    const std::string range = std::to_string(o.first) + "-" + std::to_string(o.last);
    const std::string what = "frames " + range + " need about " + byteText(r.stats.fileBytes * left) + " (" +
                             std::to_string(left) + " frames of about " + byteText(r.stats.fileBytes) + ", as frame " +
                             std::to_string(r.stats.frame) + "'s file)";
    if (free > 0 && need > free) {
        const std::string text = what + ", more than the " + byteText(free) + " free in " + o.output;
        if (!o.force)
            return text + "; write fewer frames (" + names.frames + "), free some space, or use " + names.force +
                   " to write until the disk is full";
        listener.warning(text + "; the disk will fill before the last frame");
    } else if (need >= kLargeRangeBytes) {
        listener.warning(what + (free > 0 ? "; " + byteText(free) + " free in " + o.output : std::string()));
    }
    return "";
}

/// The frame loop: skip, submit, report; stops where the listener or the disk check says so.
class FrameLoop {
public:
    FrameLoop(const Scene& scene, const RunOptions& o, const RunNames& names, const RunPlan& plan, RunListener& listener)
        : mScene(scene), mO(o), mNames(names), mPlan(plan), mListener(listener), mTotal(o.last - o.first + 1)
    {
    }

    RunSummary run()
    {
        mSummary.output = mO.output;
        const auto start = Clock::now();
        FrameSequenceWriter writer([this](const FrameStats& st, const std::string& file) { written(st, file); });
        if (mO.leafProgress)
            writer.setProgress([this](int frame, uint64_t done, uint64_t all, double secs) { mListener.leaves(frame, done, all, secs); });
        for (int frame = mO.first; frame <= mO.last && !mStop; ++frame) {
            const std::string file = outputFile(frame);
            if (!mO.force && writer.alreadyComplete(mScene, frame, file, mO.tile)) {
                FrameReport r;
                r.stats.frame = frame;
                r.file = file;
                r.skipped = true;
                ++mSummary.skipped;
                report(r);
                continue;
            }
            writer.submit(mScene, frame, file, mO.tile);
        }
        writer.finish();  // the frame in flight completes
        mSummary.loopSeconds = since(start);
        mSummary.stopped = mStop;
        if (!mDiskError.empty()) throw io::InputError(mDiskError);
        if (mSummary.emptyFrames > 1)
            mListener.warning(std::to_string(mSummary.emptyFrames) + " frames have no active voxel (the first: frame " +
                              std::to_string(mSummary.firstEmpty) + ")");
        return mSummary;
    }

    std::string outputFile(int frame) const
    {
        return tilePath((std::filesystem::path(mO.output) / framePath(mScene.path, frame)).string(), mO.tile);
    }

private:
    void written(const FrameStats& st, const std::string& file)
    {
        if (mSummary.written == 0) warnAboutDroppedOctaves(mScene, st, mListener);  // the same for every frame
        if (st.activeVoxels == 0 && mSummary.emptyFrames++ == 0) {
            mSummary.firstEmpty = st.frame;
            mListener.warning("frame " + std::to_string(st.frame) + " (" + file +
                              ") has no active voxel: " + emptyFrameReason(mScene, mPlan.estimate));
        }
        ++mSummary.written;
        mSummary.fileBytes += st.fileBytes;
        mSummary.activeVoxels += st.activeVoxels;
        FrameReport r;
        r.stats = st;
        r.file = file;
        report(r);
        if (mSummary.written == 1) {
            mDiskError = checkDiskSpace(mO, r, mNames, mListener);
            if (!mDiskError.empty()) mStop = true;
        }
    }

    void report(FrameReport& r)
    {
        r.done = ++mDone;
        r.total = mTotal;
        if (!mListener.frame(r)) mStop = true;
    }

    const Scene& mScene;
    const RunOptions& mO;
    const RunNames& mNames;
    const RunPlan& mPlan;
    RunListener& mListener;
    const int mTotal;
    int mDone = 0;
    bool mStop = false;
    std::string mDiskError;
    RunSummary mSummary;
};

/// The files of a run's frames that are in its folder already: frames (in order) and the
/// temporaries ".NAME.tmp-*" of runs killed by kill -9.  One listing of the folder, so that a
/// range of a million frames costs what its files do.
struct FolderFiles {
    std::vector<int> frames;
    std::vector<std::string> temporaries;
};

FolderFiles findRunFiles(const Scene& scene, const FrameLoop& loop, const RunOptions& o)
{
    namespace fs = std::filesystem;
    FolderFiles found;
    const fs::path pattern = fs::path(tilePath((fs::path(o.output) / scene.path).string(), o.tile));
    const std::string name = pattern.filename().string();
    const size_t h0 = name.find('#'), h1 = name.find_last_of('#');
    if (h0 == std::string::npos) {  // the frame number in a folder's name: frame by frame
        std::error_code ec;
        for (int frame = o.first; frame <= o.last; ++frame) {
            const std::string file = loop.outputFile(frame);
            if (fs::exists(file, ec)) found.frames.push_back(frame);
            const std::string prefix = "." + fs::path(file).filename().string() + ".tmp-";
            for (const auto& e : fs::directory_iterator(fs::path(file).parent_path(), ec))
                if (e.path().filename().string().rfind(prefix, 0) == 0) found.temporaries.push_back(e.path().string());
        }
        return found;
    }
    const std::string prefix = name.substr(0, h0), suffix = name.substr(h1 + 1);
    auto frameOf = [&](const std::string& file) -> int {
        if (file.size() <= prefix.size() + suffix.size() || file.compare(0, prefix.size(), prefix) != 0 ||
            file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0)
            return -1;
        const std::string digits = file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
        if (digits.size() > 10 || !std::all_of(digits.begin(), digits.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
            return -1;
        const long long frame = std::stoll(digits);
        if (frame < o.first || frame > o.last || fs::path(loop.outputFile(int(frame))).filename().string() != file) return -1;
        return int(frame);
    };
    std::error_code ec;
    const fs::path dir = pattern.parent_path();
    for (const auto& entry : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
        const std::string file = entry.path().filename().string();
        const size_t tmp = file.find(".tmp-");
        if (file[0] == '.' && tmp != std::string::npos && tmp > 1) {
            if (frameOf(file.substr(1, tmp - 1)) >= 0) found.temporaries.push_back(entry.path().string());
        } else if (const int frame = frameOf(file); frame >= 0) {
            found.frames.push_back(frame);
        }
    }
    std::sort(found.frames.begin(), found.frames.end());
    return found;
}

}  // namespace

RunSummary runFrames(const Scene& scene, const RunOptions& o, RunListener& listener, const RunNames& names)
{
    const auto t0 = Clock::now();
    checkRange(o, names);
    // The output folder: made if needed, and writable, before any work; a refused run leaves no
    // folder it made.
    io::MadeFolders made(o.output);
    if (::access(o.output.c_str(), W_OK) != 0)
        throw io::IoError(io::fileMessage(o.output, "the output folder is not writable", errno));
    RunPlan plan = planRun(scene, o, names);
    made.keep();  // from here the folder is the run's (its lock file, its frames)

    // One run per frame file at a time (a second would remove the first one's temporary files and
    // write the same frames); runs of other frames, tiles or file names share the folder.
    io::FolderLock lock(o.output);
    const std::string series = tilePath(scene.path, o.tile);
    plan.lockPath = lock.path();
    if (!lock.tryLock(series, o.first, o.last))
        throw io::InputError("output folder " + o.output + " is in use by another voxnoise cloud run writing some of frames " +
                             std::to_string(o.first) + "-" + std::to_string(o.last) + " of " + series + " (it holds their lock in " +
                             lock.path() + "); wait for that run to end, or use another " + names.output + " folder");
    auto threads = limitThreads(o.threads);

    FrameLoop loop(scene, o, names, plan, listener);
    const FolderFiles files = findRunFiles(scene, loop, o);
    // Frames of another scene (or files voxnoise did not write) under this run's names are kept
    // unless forced: a run into the wrong folder must not destroy another scene's frames.
    if (!o.force)
        for (const int frame : files.frames)
            if (const std::string why = otherSceneInFile(loop.outputFile(frame), scene); !why.empty())
                throw io::InputError(renamed(why, names));
    // Leftovers of runs killed without their signal handlers (SIGKILL) go first.
    std::error_code ec;
    for (const std::string& t : files.temporaries) std::filesystem::remove(t, ec);
    listener.started(plan);
    RunSummary summary = loop.run();
    summary.seconds = since(t0);
    return summary;
}

void parseFrameRange(const std::string& text, int& first, int& last, const std::string& option)
{
    static const std::regex re(R"(^\s*(-?[0-9]+)\s*(?:(?:-|\.\.|:)\s*(-?[0-9]+))?\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        throw io::InputError(option + ": '" + text + "' is not a frame range; use A-B (e.g. 1-48) or one frame number");
    try {
        first = std::stoi(m[1].str());
        last = m[2].matched ? std::stoi(m[2].str()) : first;
    } catch (const std::exception&) {
        throw io::InputError(option + ": '" + text + "' is out of range");
    }
}

uint64_t parseByteSize(const std::string& text, const std::string& option)
{
    static const std::regex re(R"(^\s*([0-9]+(\.[0-9]+)?)\s*([kKmMgGtT]?)(i?[bB])?\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        throw io::InputError(option + ": '" + text + "' is not a size; use e.g. 8G, 512M or a number of bytes");
    double v = std::stod(m[1].str());
    const char unit = m[3].str().empty() ? ' ' : char(std::toupper(m[3].str()[0]));
    const int shift = unit == 'K' ? 10 : unit == 'M' ? 20 : unit == 'G' ? 30 : unit == 'T' ? 40 : 0;
    v *= std::ldexp(1.0, shift);
    if (!(v >= 1)) throw io::InputError(option + ": must be at least 1 byte, got '" + text + "'");
    return uint64_t(std::min(v, 1.8e19));
}

uint64_t halfTheRam()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : (uint64_t(4) << 30);
}

std::string byteText(uint64_t b)
{
    static const char* const kUnits[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    double v = double(b);
    int u = 0;
    while (v >= 1024.0 && u < 4) {
        v /= 1024.0;
        ++u;
    }
    char buf[32];
    if (u == 0) std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(b));
    else std::snprintf(buf, sizeof buf, "%.1f %s", v, kUnits[u]);
    return buf;
}

std::string frameLine(const FrameReport& r)
{
    const std::string name = std::filesystem::path(r.file).filename().string();
    char buf[256];
    if (r.skipped) {
        std::snprintf(buf, sizeof buf, "frame %d (%d/%d): %s is complete for this scene, skipped", r.stats.frame, r.done,
                      r.total, name.c_str());
    } else {
        std::snprintf(buf, sizeof buf, "frame %d (%d/%d): %llu active voxels, %s, %s, %.2f s", r.stats.frame, r.done,
                      r.total, static_cast<unsigned long long>(r.stats.activeVoxels), name.c_str(),
                      byteText(r.stats.fileBytes).c_str(), r.seconds());
    }
    return buf;
}

std::vector<std::string> frameDetails(const Scene& scene, const FrameReport& r)
{
    std::vector<std::string> out;
    if (r.skipped) return out;
    const FrameStats& st = r.stats;
    // The base noise's work against its least (docs/PERFORMANCE.md).
    char ratio[32];
    std::snprintf(ratio, sizeof ratio, "%.2f", double(st.voxelsEvaluated) / double(std::max<uint64_t>(1, st.undecidedVoxels)));
    std::string work = "; " + std::to_string(st.undecidedVoxels) + " undecided by the envelope (" + ratio + "x)";
    if (st.voxelOctaves > 0)
        work += ", " + std::to_string(st.voxelOctaves) + " voxel-octaves, " + std::to_string(st.voxelOctavesSaved) +
                " saved by the early exit";
    const std::string erosion = st.erosionOctavesRequested > 0
                                    ? "; erosion at " + std::to_string(st.erosionVoxels) + " voxels, " +
                                          std::to_string(st.erosionOctaves) + " of " + std::to_string(st.erosionOctavesRequested) +
                                          " octaves"
                                    : std::string("; no erosion noise");
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "frame %d (t=%.4g s): %.1f%% of the domain active, noise at %llu of %llu domain voxels (%.1f%%; %d of %d "
                  "octaves, %d dropped by the band limit%s%s), %s, fill %.3f s + write %.3f s, %sactive voxels/s, value "
                  "%.3g..%.3g",
                  st.frame, st.time, 100.0 * double(st.activeVoxels) / double(std::max<uint64_t>(1, st.domainVoxels)),
                  static_cast<unsigned long long>(st.voxelsEvaluated), static_cast<unsigned long long>(st.domainVoxels),
                  100.0 * double(st.voxelsEvaluated) / double(std::max<uint64_t>(1, st.domainVoxels)), st.octaves,
                  st.octavesRequested, st.octavesRequested - st.octaves, work.c_str(), erosion.c_str(),
                  mib(st.memoryBytes).c_str(), st.fillSeconds, st.writeSeconds,
                  rate(double(st.activeVoxels) / std::max(1e-9, r.seconds())).c_str(), st.minValue, st.maxValue);
    out.emplace_back(buf);
    if (st.activeVoxels > 0) {  // the look figures (docs/SCENES.md, "What a frame looks like")
        std::snprintf(buf, sizeof buf,
                      "frame %d look: %.2f%% of active voxels at the top value (within 1e-3), %llu boundary voxels "
                      "above 1e-3, outline from above %.1f%% of its bounding rectangle",
                      st.frame, 100.0 * double(st.maxValueVoxels) / double(st.activeVoxels),
                      static_cast<unsigned long long>(st.boundaryVoxels), 100.0 * st.outlineCover);
        out.emplace_back(buf);
    }
    if (scene.velocity && st.activeVoxels > 0) {  // the velocity grid's cost (velocity.h), CPU time over the threads
        std::snprintf(buf, sizeof buf,
                      "frame %d velocity: curl noise at %llu active voxels (%d of %d octaves), %.3f s CPU (%.0f ns per "
                      "active voxel; the density's noise %.0f ns)",
                      st.frame, static_cast<unsigned long long>(st.activeVoxels), st.velocityOctaves,
                      st.velocityOctavesRequested, st.velocityCpuSeconds, 1e9 * st.velocityCpuSeconds / double(st.activeVoxels),
                      1e9 * st.noiseCpuSeconds / double(st.activeVoxels));
        out.emplace_back(buf);
    }
    return out;
}

std::vector<std::string> describeRun(const Scene& scene, const std::string& sceneName, const RunPlan& plan)
{
    std::vector<std::string> out;
    const IndexBox& box = plan.domain;
    std::ostringstream h;
    h << "scene " << sceneName << ": domain " << (box.hi[0] - box.lo[0] + 1) << " x " << (box.hi[1] - box.lo[1] + 1)
      << " x " << (box.hi[2] - box.lo[2] + 1) << " = " << plan.domainVoxels << " voxels of " << scene.voxelSize << "; "
      << scene.noiseDims() << "D " << noise::toString(scene.noise.variant) << " noise (" << noise::toString(scene.noise.hash)
      << "), " << noise::toString(scene.fractal.kind) << "; estimated memory up to " << mib(plan.estimate.bytes)
      << " per frame" << (plan.estimate.streamed ? ", streamed" : "") << " (budget " << mib(plan.budget) << ")";
    out.push_back(h.str());
    if (scene.loop > 0)
        out.push_back("loop: " + std::to_string(scene.loop) + " frames span " + std::to_string(scene.loopPeriod) +
                      " lattice units of w (evolution " + std::to_string(scene.evolutionUsed) + " per second)");
    return out;
}

std::string summaryLine(const RunSummary& s)
{
    // The frame loop alone (fill, allocation, compression and file writing of every frame, from
    // the first fill to the last rename) is what tests/bench/bench_ax.sh compares with vdb_ax.
    char perFrame[64] = "";
    if (s.written > 0) std::snprintf(perFrame, sizeof perFrame, ", %.2f ms per frame written", s.loopSeconds * 1e3 / s.written);
    char buf[1024];
    std::snprintf(buf, sizeof buf, "%d frame%s written, %d skipped, into %s in %.2f s (frame loop %.3f s%s)", s.written,
                  s.written == 1 ? "" : "s", s.skipped, s.output.c_str(), s.seconds, s.loopSeconds, perFrame);
    std::string line = buf;
    if (s.written > 0)
        line += "; " + byteText(s.fileBytes) + " in all, " +
                std::to_string(s.activeVoxels / uint64_t(s.written)) + " active voxels per frame on average";
    return line;
}

}  // namespace voxnoise::volumes
