/// @file cmd_cloud.cpp  `voxnoise cloud`: run a scene (default: an animated cumulus) into one .vdb file per frame.
#include "command.h"

#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <optional>
#include <string>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace voxnoise::tools {

namespace {

struct CloudOptions {
    std::string scene, output = "out", frames, maxMemory, tile, vdbWriter;
    int threads = 0;
    bool half = false, force = false, quiet = false, printScene = false, reference = false;
    bool velocity = false;  ///< --velocity: sets /velocity/enabled
};

std::string mib(uint64_t b)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(b) / 1048576.0);
    return buf;
}

/// x with two decimals ("1.28").
std::string fixed(double x)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", x);
    return buf;
}

std::string rate(double perSecond)
{
    char buf[32];
    if (perSecond >= 1e6) std::snprintf(buf, sizeof buf, "%.2f M", perSecond / 1e6);
    else std::snprintf(buf, sizeof buf, "%.0f ", perSecond);
    return buf;
}

/// "8G", "512M", "100K", "123" (bytes); throws UsageError.
uint64_t parseBytes(const std::string& text)
{
    static const std::regex re(R"(^\s*([0-9]+(\.[0-9]+)?)\s*([kKmMgGtT]?)(i?[bB])?\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        throw UsageError("--max-memory: '" + text + "' is not a size; use e.g. 8G, 512M or a number of bytes");
    double v = std::stod(m[1].str());
    const char unit = m[3].str().empty() ? ' ' : char(std::toupper(m[3].str()[0]));
    const int shift = unit == 'K' ? 10 : unit == 'M' ? 20 : unit == 'G' ? 30 : unit == 'T' ? 40 : 0;
    v *= std::ldexp(1.0, shift);
    if (!(v >= 1)) throw UsageError("--max-memory: must be at least 1 byte, got '" + text + "'");
    return uint64_t(std::min(v, 1.8e19));
}

uint64_t halfTheRam()
{
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) / 2 : (uint64_t(4) << 30);
}

void parseFrames(const std::string& text, int& a, int& b)
{
    static const std::regex re(R"(^\s*(-?[0-9]+)\s*(?:(?:-|\.\.|:)\s*(-?[0-9]+))?\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re))
        throw UsageError("--frames: '" + text + "' is not a frame range; use A-B (e.g. 1-48) or one frame number");
    try {
        a = std::stoi(m[1].str());
        b = m[2].matched ? std::stoi(m[2].str()) : a;
    } catch (const std::exception&) {
        throw UsageError("--frames: '" + text + "' is out of range");
    }
    if (b < a) throw UsageError("--frames: first frame " + std::to_string(a) + " is after last frame " + std::to_string(b));
}

class Progress {
public:
    Progress(bool tty, bool quiet, int total) : mTty(tty && !quiet), mQuiet(quiet), mTotal(total) {}
    void line(const std::string& text)
    {
        if (mQuiet) return;
        if (mTty) std::fprintf(stderr, "\r\033[K");
        std::printf("%s\n", text.c_str());
        std::fflush(stdout);
    }
    void bar(int done, double voxelsPerSecond, double eta)
    {
        if (!mTty) return;
        const int width = 30, filled = mTotal > 0 ? done * width / mTotal : width;
        std::string b(size_t(filled), '#');
        b.resize(size_t(width), '.');
        std::fprintf(stderr, "\r\033[K[%s] frame %d/%d  %svoxels/s  ETA %.0f s", b.c_str(), done, mTotal,
                     rate(voxelsPerSecond).c_str(), eta);
        std::fflush(stderr);
    }
    /// Inside a frame (from a fill thread; the fill calls one at a time): its leaves done and an ETA.
    void leaves(int frame, uint64_t done, uint64_t total, double seconds)
    {
        if (!mTty) return;
        const double eta = done > 0 ? seconds * double(total - std::min(done, total)) / double(done) : 0.0;
        std::fprintf(stderr, "\r\033[Kframe %d: %llu of %llu leaves (%.0f%%)  ETA %.0f s", frame,
                     static_cast<unsigned long long>(done), static_cast<unsigned long long>(total),
                     100.0 * double(done) / double(std::max<uint64_t>(1, total)), eta);
        std::fflush(stderr);
    }
    bool tty() const { return mTty; }
    void done()
    {
        if (mTty) std::fprintf(stderr, "\r\033[K");
    }

private:
    bool mTty, mQuiet;
    int mTotal;
};

/// Locks on the frame files a run writes: one byte each of DIR/.voxnoise.lock, by Linux
/// open-file-description locks (fcntl F_OFD_SETLK), which the kernel drops when the process ends,
/// however it ends, so a crash or kill -9 cannot leave one stuck. A folder-wide lock
/// (io::DirectoryLock) would also refuse the tasks of `voxnoise farm`, which write other frames
/// or tiles of the same folder at the same time.
class FrameLock {
public:
    explicit FrameLock(const std::string& dir) : mPath((std::filesystem::path(dir) / ".voxnoise.lock").string()) {}
    ~FrameLock()
    {
        if (mFd >= 0) ::close(mFd);
    }
    FrameLock(const FrameLock&) = delete;
    FrameLock& operator=(const FrameLock&) = delete;

    /// False when another process holds the lock of any of frames @a first..@a last of @a tile.
    bool tryLock(int first, int last, const volumes::Tile& tile)
    {
        mFd = ::open(mPath.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (mFd < 0) throw io::IoError(io::fileMessage(mPath, "cannot create the lock file", errno));
        // The file stays (removing it would race with a run that just opened it); it says what it is,
        // so no empty file is left in the output folder.  The locks are on bytes past its end.
        struct stat st;
        if (::fstat(mFd, &st) == 0 && st.st_size == 0) {
            static const char kText[] = "voxnoise cloud: lock of the frames being written in this folder (safe to delete when no run is active)\n";
            if (::pwrite(mFd, kText, sizeof kText - 1, 0) < 0)
                throw io::IoError(io::fileMessage(mPath, "cannot write the lock file", errno));
        }
        // Byte (slot << 32) + frame + 2^31: the frames of one tiling side by side, one range per run.
        const int64_t slot = tile.tiled() ? (int64_t(tile.count) << 12) + tile.index : 0;
        struct flock fl;
        std::memset(&fl, 0, sizeof fl);
        fl.l_type = F_WRLCK;
        fl.l_whence = SEEK_SET;
        fl.l_start = off_t((slot << 32) + int64_t(first) + (int64_t(1) << 31));
        fl.l_len = off_t(int64_t(last) - int64_t(first) + 1);
        if (::fcntl(mFd, F_OFD_SETLK, &fl) == 0) return true;
        if (errno == EAGAIN || errno == EACCES) return false;
        throw io::IoError(io::fileMessage(mPath, "cannot lock", errno));
    }
    const std::string& path() const { return mPath; }

private:
    std::string mPath;
    int mFd = -1;
};

void warn(const std::string& text) { std::fprintf(stderr, "voxnoise cloud: warning: %s\n", text.c_str()); }

std::string num(double v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

/// --vdb-writer, else VOXNOISE_VDB_WRITER: who writes the .vdb bytes (fill.h, VdbWriter).
void chooseVdbWriter(const std::string& option)
{
    const char* env = std::getenv("VOXNOISE_VDB_WRITER");
    const std::string text = !option.empty() ? option : env ? env : "";
    if (text.empty()) return;
    try {
        volumes::setVdbWriter(volumes::parseVdbWriter(text));
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string(option.empty() ? "VOXNOISE_VDB_WRITER" : "--vdb-writer") + ": " + e.what());
    }
}

/// The band limit drops the octaves finer than a voxel: where it drops them all, the frames hold
/// the shape without its noise, and the fix is a finer voxel (or a lower frequency).
void warnAboutDroppedOctaves(const volumes::Scene& scene, const volumes::FrameStats& st)
{
    const double cell = 0.5 / scene.frequency;  // octave 0 is kept while voxelSize * frequency < 1/2
    if (st.octavesRequested > 0 && st.octaves == 0)
        warn("the band limit drops all " + std::to_string(st.octavesRequested) +
             " octaves of the base noise: a voxel of " + num(scene.voxelSize) + " is coarser than half the first octave's "
             "lattice cell at /fractal/frequency " + num(scene.frequency) + ", so the frames hold the shape without noise; "
             "use a /domain/voxelSize below " + num(cell) + ", a lower /fractal/frequency, or /fractal/bandLimit false");
    if (st.erosionOctavesRequested > 0 && st.erosionOctaves == 0)
        warn("the band limit drops all " + std::to_string(st.erosionOctavesRequested) +
             " octaves of the erosion noise (voxel " + num(scene.voxelSize) + ", erosion frequency " +
             num(scene.frequency * scene.erosionFrequency) + "): no erosion; use a /domain/voxelSize below " +
             num(cell / scene.erosionFrequency) + " or a lower /density/erosionFrequency");
}

/// Why a frame holds no active voxel.
std::string emptyFrameReason(const volumes::Scene& scene, const volumes::MemoryEstimate& est)
{
    if (est.leaves == 0) {
        double lo[3], hi[3];
        volumes::shapeBounds(scene, lo, hi);
        return "the shape (bounds " + num(lo[0]) + "," + num(lo[1]) + "," + num(lo[2]) + " .. " + num(hi[0]) + "," +
               num(hi[1]) + "," + num(hi[2]) + ") lies outside the domain (" + num(scene.domainMin[0]) + "," +
               num(scene.domainMin[1]) + "," + num(scene.domainMin[2]) + " .. " + num(scene.domainMax[0]) + "," +
               num(scene.domainMax[1]) + "," + num(scene.domainMax[2]) + "); move the shape (/shape/center or /shape/blobs) into the domain, or enlarge /domain";
    }
    return "no voxel's density rises above /density/threshold " + num(scene.threshold) +
           "; lower the threshold, or raise the density or the shape's size";
}

int runCloud(const CloudOptions& o)
{
    using namespace voxnoise::volumes;
    const auto t0 = std::chrono::steady_clock::now();
    if (o.reference) {
        // The key table of docs/SCENES.md, made from the one schema the parser uses.
        std::cout << "| key | type | default | range | meaning |\n|---|---|---|---|---|\n";
        for (const KeyDoc& k : sceneReference()) {
            std::string def = k.defaultValue;
            if (def.size() > 40) def = "(see below)";
            std::cout << "| `" << k.path << "` | " << k.type << " | `" << def << "` | " << k.range << " | " << k.meaning << " |\n";
        }
        return kExitOk;
    }
    Scene scene;
    try {
        scene = loadSceneFile(o.scene);
    } catch (const SceneError& e) {
        throw UsageError(e.what());
    }
    if (o.half) setHalf(scene, true);
    if (o.velocity) setVelocity(scene, true);
    chooseVdbWriter(o.vdbWriter);
    if (o.printScene) {
        std::cout << scene.json << "\n";
        return kExitOk;
    }
    int first = scene.frameStart, last = scene.frameEnd;
    if (!o.frames.empty()) parseFrames(o.frames, first, last);
    if (o.threads < 0) throw UsageError("--threads: must be 0 (all cores) or more, got " + std::to_string(o.threads));
    const uint64_t budget = o.maxMemory.empty() ? halfTheRam() : parseBytes(o.maxMemory);

    // The output folder: created if needed, and writable, before any work.  The memory bound
    // depends on it (framesStream probes its file system); a refused run leaves no folder it made.
    std::optional<io::MadeFolders> made;
    try {
        made.emplace(o.output);
    } catch (const io::IoError& e) {
        throw UsageError(e.what(), kExitFailure);
    }
    if (::access(o.output.c_str(), W_OK) != 0)
        throw UsageError(io::fileMessage(o.output, "the output folder is not writable", errno), kExitFailure);

    const MemoryEstimate est = estimateMemory(scene, framesStream(scene, o.output), o.threads);
    const uint64_t domainVoxels = domainIndexBox(scene).voxels();
    if (est.bytes > budget) {
        throw UsageError("the scene needs up to " + mib(est.bytes) + " per frame (" + std::to_string(est.leaves) +
                         " leaves of the shape's bounding box in a domain of " + std::to_string(domainVoxels) +
                         " voxels" + (est.streamed ? ", streamed to the file" : "") + "), more than the budget of " +
                         mib(budget) + "; use a larger /domain/voxelSize, a smaller shape, or raise --max-memory" +
                         streamingHint(scene, est, budget, o.output, o.threads));
    }
    made->keep();  // from here the folder is the run's (its lock file, its frames)

    Tile tile;
    if (!o.tile.empty()) {
        try {
            tile = parseTile(o.tile);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
    }
    // One run per frame file at a time (a second would remove the first one's temporary files and
    // write the same frames); runs of other frames or tiles, as a farm's tasks, share the folder.
    FrameLock lock(o.output);
    try {
        if (!lock.tryLock(first, last, tile))
            throw UsageError("output folder " + o.output + " is in use by another voxnoise cloud run writing some of frames " +
                             std::to_string(first) + "-" + std::to_string(last) + (tile.tiled() ? " (tile " + o.tile + ")" : "") +
                             " (it holds their lock in " + lock.path() + "); wait for that run to end, or use another -o folder");
    } catch (const io::IoError& e) {
        throw UsageError(e.what(), kExitFailure);
    }

    auto threads = limitThreads(o.threads);
    installInterruptCleanup();

    const int total = last - first + 1;
    Progress progress(::isatty(STDERR_FILENO) != 0, o.quiet, total);
    {
        const IndexBox box = domainIndexBox(scene);
        std::ostringstream h;
        h << "scene " << (o.scene.empty() ? "(default cumulus)" : o.scene) << ": domain " << (box.hi[0] - box.lo[0] + 1)
          << " x " << (box.hi[1] - box.lo[1] + 1) << " x " << (box.hi[2] - box.lo[2] + 1) << " = " << domainVoxels
          << " voxels of " << scene.voxelSize << "; " << scene.noiseDims() << "D " << noise::toString(scene.noise.variant)
          << " noise (" << noise::toString(scene.noise.hash) << "), " << noise::toString(scene.fractal.kind)
          << "; estimated memory up to " << mib(est.bytes) << " per frame" << (est.streamed ? ", streamed" : "")
          << " (budget " << mib(budget) << ")";
        progress.line(h.str());
        if (scene.loop > 0)
            progress.line("loop: " + std::to_string(scene.loop) + " frames span " + std::to_string(scene.loopPeriod) +
                          " lattice units of w (evolution " + std::to_string(scene.evolutionUsed) + " per second)");
    }

    // Leftovers of runs killed without their signal handlers (SIGKILL) go first.
    auto outputFile = [&](int frame) {
        return tilePath((std::filesystem::path(o.output) / framePath(scene.path, frame)).string(), tile);
    };
    // Frames of another scene (or files voxnoise did not write) under this run's names are kept
    // unless --force: a run into the wrong folder must not destroy another scene's frames.
    if (!o.force)
        for (int frame = first; frame <= last; ++frame)
            if (const std::string why = otherSceneInFile(outputFile(frame), scene); !why.empty()) throw UsageError(why);
    for (int frame = first; frame <= last; ++frame) removeStaleTemporaries(outputFile(frame));
    int emptyFrames = 0, firstEmpty = 0;
    int written = 0, skipped = 0;
    double activeSum = 0;
    const auto loopStart = std::chrono::steady_clock::now();
    // Frame k's file is written in the background while frame k + 1 fills; this reports each
    // frame once its file is complete, in order.
    auto report = [&](const FrameStats& st, const std::string& file) {
        if (written == 0) warnAboutDroppedOctaves(scene, st);  // the same for every frame
        if (st.activeVoxels == 0 && emptyFrames++ == 0) {
            firstEmpty = st.frame;
            warn("frame " + std::to_string(st.frame) + " (" + file + ") has no active voxel: " + emptyFrameReason(scene, est));
        }
        ++written;
        activeSum += double(st.activeVoxels);
        const double secs = st.fillSeconds + st.writeSeconds;
        // The base noise's work against its least (issue 14, target 4: docs/PERFORMANCE.md).
        std::string work = "; " + std::to_string(st.undecidedVoxels) + " undecided by the envelope (" +
                           fixed(double(st.voxelsEvaluated) / double(std::max<uint64_t>(1, st.undecidedVoxels))) + "x)";
        if (st.voxelOctaves > 0)
            work += ", " + std::to_string(st.voxelOctaves) + " voxel-octaves, " + std::to_string(st.voxelOctavesSaved) +
                    " saved by the early exit";
        char buf[1024];
        std::snprintf(buf, sizeof buf,
                      "frame %d (%d/%d, t=%.4g s): %llu active voxels (%.1f%% of the domain), noise at %llu of %llu domain "
                      "voxels (%.1f%%; %d of %d octaves, %d dropped by the band limit%s%s), %s, fill %.3f s + write %.3f s, "
                      "%sactive voxels/s, value %.3g..%.3g -> %s (%s)",
                      st.frame, st.frame - first + 1, total, st.time, static_cast<unsigned long long>(st.activeVoxels),
                      100.0 * double(st.activeVoxels) / double(std::max<uint64_t>(1, st.domainVoxels)),
                      static_cast<unsigned long long>(st.voxelsEvaluated), static_cast<unsigned long long>(st.domainVoxels),
                      100.0 * double(st.voxelsEvaluated) / double(std::max<uint64_t>(1, st.domainVoxels)), st.octaves,
                      st.octavesRequested, st.octavesRequested - st.octaves, work.c_str(),
                      st.erosionOctavesRequested > 0
                          ? ("; erosion at " + std::to_string(st.erosionVoxels) + " voxels, " +
                             std::to_string(st.erosionOctaves) + " of " + std::to_string(st.erosionOctavesRequested) + " octaves")
                                .c_str()
                          : "; no erosion noise",
                      mib(st.memoryBytes).c_str(), st.fillSeconds, st.writeSeconds,
                      rate(double(st.activeVoxels) / std::max(1e-9, secs)).c_str(), st.minValue, st.maxValue, file.c_str(),
                      mib(st.fileBytes).c_str());
        progress.line(buf);
        if (st.activeVoxels > 0) {  // the look figures (docs/SCENES.md, "What a frame looks like")
            std::snprintf(buf, sizeof buf,
                          "frame %d look: %.2f%% of active voxels at the top value (within 1e-3), %llu boundary voxels "
                          "above 1e-3, outline from above %.1f%% of its bounding rectangle",
                          st.frame, 100.0 * double(st.maxValueVoxels) / double(st.activeVoxels),
                          static_cast<unsigned long long>(st.boundaryVoxels), 100.0 * st.outlineCover);
            progress.line(buf);
        }
        if (scene.velocity && st.activeVoxels > 0) {  // the velocity grid's cost (velocity.h), CPU time over the threads
            std::snprintf(buf, sizeof buf,
                          "frame %d velocity: curl noise at %llu active voxels (%d of %d octaves), %.3f s CPU (%.0f ns per "
                          "active voxel; the density's noise %.0f ns)",
                          st.frame, static_cast<unsigned long long>(st.activeVoxels), st.velocityOctaves,
                          st.velocityOctavesRequested, st.velocityCpuSeconds,
                          1e9 * st.velocityCpuSeconds / double(st.activeVoxels), 1e9 * st.noiseCpuSeconds / double(st.activeVoxels));
            progress.line(buf);
        }
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - loopStart).count();
        const int processed = written + skipped;
        progress.bar(processed, activeSum / std::max(1e-9, elapsed), elapsed / written * double(total - processed));
    };
    FrameSequenceWriter writer(report);
    if (progress.tty())  // a terminal and not --quiet: leaves done and an ETA once a frame takes more than a second
        writer.setProgress([&progress](int frame, uint64_t done, uint64_t all, double secs) { progress.leaves(frame, done, all, secs); });
    for (int frame = first; frame <= last; ++frame) {
        const std::string file = outputFile(frame);
        if (!o.force && writer.alreadyComplete(scene, frame, file, tile)) {
            ++skipped;
            progress.line("frame " + std::to_string(frame) + ": " + file + " is complete for this scene, skipped (--force redoes it)");
            continue;
        }
        writer.submit(scene, frame, file, tile);
    }
    writer.finish();
    progress.done();
    if (emptyFrames > 1)
        warn(std::to_string(emptyFrames) + " frames have no active voxel (the first: frame " + std::to_string(firstEmpty) + ")");
    const auto end = std::chrono::steady_clock::now();
    const double total_s = std::chrono::duration<double>(end - t0).count();
    const double frames_s = std::chrono::duration<double>(end - loopStart).count();
    // The frame loop alone (fill, allocation, compression and file writing of every frame, from
    // the first fill to the last rename) is what tests/bench/bench_ax.sh compares with vdb_ax.
    char perFrame[64] = "";
    if (written > 0) std::snprintf(perFrame, sizeof perFrame, ", %.2f ms per frame written", frames_s * 1e3 / written);
    char buf[512];
    std::snprintf(buf, sizeof buf, "%d frame%s written, %d skipped, into %s in %.2f s (frame loop %.3f s%s)", written,
                  written == 1 ? "" : "s", skipped, o.output.c_str(), total_s, frames_s, perFrame);
    progress.line(buf);
    return kExitOk;
}

}  // namespace

CommandSetup cloudCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto o = std::make_shared<CloudOptions>();
        sub.add_option("SCENE", o->scene, "Scene JSON file (comments allowed); without it, the default animated cumulus");
        sub.add_option("-o,--output", o->output, "Output folder (created if needed)")->capture_default_str();
        sub.add_option("--frames", o->frames, "Frame range A-B (or one frame A); default: the scene's /animation/frames");
        sub.add_option("--threads", o->threads, "Worker threads of the fill, 0 = all cores (the voxels are the same for any count); the previous frame's tree and file are made on one more thread beside them")
            ->capture_default_str();
        sub.add_flag("--half", o->half, "Store 16-bit floats (sets /outputs/half)");
        sub.add_flag("--velocity", o->velocity, "Also write a 'velocity' grid, curl noise for motion blur (sets /velocity/enabled)");
        sub.add_flag("--force", o->force, "Redo frames whose file is already complete, and overwrite frames of another scene");
        sub.add_flag("--quiet", o->quiet, "Print nothing but errors and warnings");
        sub.add_flag("--print-scene", o->printScene, "Print the scene that would run, every default filled in, and exit");
        sub.add_flag("--scene-reference", o->reference, "Print the table of scene keys (Markdown) and exit")->group("");
        sub.add_option("--max-memory", o->maxMemory, "Memory budget per frame, e.g. 8G (default: half the RAM)");
        sub.add_option("--vdb-writer", o->vdbWriter,
                       "Who writes the .vdb bytes: fast (the project's own serialiser, built only for the OpenVDB 10.0 it is "
                       "verified against; the default there) or openvdb (openvdb::io::File); the same bytes but the header's "
                       "UUID. Default: $VOXNOISE_VDB_WRITER, else fast where built")
            ->check(CLI::IsMember({"fast", "openvdb"}));
        sub.add_option("--tile", o->tile,
                       "I/N: fill only spatial tile I of N (runs of leaves cut by estimated work) into NAME.tileIIII-of-NNNN.vdb; "
                       "join them with voxnoise merge");
        sub.footer("Writes one .vdb per frame (names end in the zero-padded frame number, e.g. out/cloud_0001.vdb),\n"
                   "each to a temporary file renamed when complete; a rerun skips complete frames.  A folder holding\n"
                   "frames of another scene under these names is refused (exit 2) unless --force.  One run per frame\n"
                   "file at a time: a run whose frames another run is writing refuses (exit 2, in use; the locks in\n"
                   "DIR/.voxnoise.lock end with the process).  Frames with no active voxel, or whose octaves the band\n"
                   "limit drops, are reported with a warning on stderr (also with --quiet).\n"
                   "Scene keys: docs/SCENES.md.  Start a new scene from: voxnoise cloud --print-scene > my.json\n"
                   "Environment: VOXNOISE_VDB_WRITER=openvdb|fast, as --vdb-writer; VOXNOISE_DIRECT_IO=0: the frames'\n"
                   "files through the page cache (default: 4 MiB blocks with O_DIRECT where the file system takes it);\n"
                   "VOXNOISE_STREAM=0: a one-grid frame written after its fill, not streamed while it is filled.\n"
                   "Exit codes: 0 ok, 1 failure (e.g. unwritable folder), 2 bad input (scene, options, a folder of\n"
                   "another scene's frames, a folder in use by another run).");
        return [o]() -> int { return runCloud(*o); };
    };
}

}  // namespace voxnoise::tools
