/// @file cmd_cloud.cpp  `voxnoise cloud`: run a scene (default: an animated cumulus) into one .vdb file per frame.
///
/// The run itself (checks, folder lock, rerun skip, the frame loop) is volumes::runFrames (run.h),
/// which Python's voxnoise.cloud() calls too; this file parses the options and prints the reports.
#include "command.h"

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/run.h>
#include <voxnoise/volumes/scene.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

namespace voxnoise::tools {

namespace {

struct CloudOptions {
    std::string scene, output = "out", frames, maxMemory, tile, vdbWriter;
    int threads = 0;
    bool half = false, force = false, quiet = false, verbose = false, printScene = false, reference = false;
    bool velocity = false;  ///< --velocity: sets /velocity/enabled
};

std::string rate(double perSecond)
{
    char buf[32];
    if (perSecond >= 1e6) std::snprintf(buf, sizeof buf, "%.2f M", perSecond / 1e6);
    else std::snprintf(buf, sizeof buf, "%.0f ", perSecond);
    return buf;
}

void warn(const std::string& text) { std::fprintf(stderr, "voxnoise cloud: warning: %s\n", text.c_str()); }

/// What a run prints: a line per frame (with --verbose its counters too), the progress bar on a
/// terminal, warnings on stderr (also with --quiet).
class CloudPrinter : public volumes::RunListener {
public:
    CloudPrinter(const volumes::Scene& scene, const CloudOptions& o)
        : mScene(scene), mO(o), mTty(::isatty(STDERR_FILENO) != 0 && !o.quiet)
    {
    }
    bool tty() const { return mTty; }

    void line(const std::string& text)
    {
        if (mO.quiet) return;
        if (mTty) std::fprintf(stderr, "\r\033[K");
        std::printf("%s\n", text.c_str());
        std::fflush(stdout);
    }
    void started(const volumes::RunPlan& plan) override
    {
        mStart = std::chrono::steady_clock::now();
        if (!plan.notStreamed.empty()) line("frames not streamed to their files: " + plan.notStreamed + "; each frame is held in memory until it is written");
        if (!mO.verbose) return;
        for (const std::string& l : volumes::describeRun(mScene, mO.scene.empty() ? "(default cumulus)" : mO.scene, plan)) line(l);
    }
    void warning(const std::string& text) override
    {
        if (mTty) std::fprintf(stderr, "\r\033[K");
        warn(text);
    }
    bool frame(const volumes::FrameReport& r) override
    {
        line(volumes::frameLine(r));
        if (mO.verbose)
            for (const std::string& l : volumes::frameDetails(mScene, r)) line(l);
        if (!r.skipped) {
            ++mWritten;
            mActive += double(r.stats.activeVoxels);
        }
        if (mTty && mWritten > 0) {
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
            bar(r.done, r.total, mActive / std::max(1e-9, elapsed), elapsed / mWritten * double(r.total - r.done));
        }
        return true;
    }
    /// Inside a frame (from a fill thread; the fill calls one at a time): its leaves done and an ETA.
    void leaves(int frame, uint64_t done, uint64_t total, double seconds) override
    {
        const double eta = done > 0 ? seconds * double(total - std::min(done, total)) / double(done) : 0.0;
        std::fprintf(stderr, "\r\033[Kframe %d: %llu of %llu leaves (%.0f%%)  ETA %.0f s", frame,
                     static_cast<unsigned long long>(done), static_cast<unsigned long long>(total),
                     100.0 * double(done) / double(std::max<uint64_t>(1, total)), eta);
        std::fflush(stderr);
    }
    void done()
    {
        if (mTty) std::fprintf(stderr, "\r\033[K");
    }

private:
    void bar(int done, int total, double voxelsPerSecond, double eta)
    {
        const int width = 30, filled = total > 0 ? done * width / total : width;
        std::string b(size_t(filled), '#');
        b.resize(size_t(width), '.');
        std::fprintf(stderr, "\r\033[K[%s] frame %d/%d  %svoxels/s  ETA %.0f s", b.c_str(), done, total,
                     rate(voxelsPerSecond).c_str(), eta);
        std::fflush(stderr);
    }

    const volumes::Scene& mScene;
    const CloudOptions& mO;
    bool mTty;
    int mWritten = 0;
    double mActive = 0;
    std::chrono::steady_clock::time_point mStart = std::chrono::steady_clock::now();
};

/// --vdb-writer: who writes the .vdb bytes (fill.h, VdbWriter); unset, the default (VOXNOISE_DEBUG's
/// openvdb-writer, else fast where built).
void chooseVdbWriter(const std::string& option)
{
    if (option.empty()) return;
    try {
        volumes::setVdbWriter(volumes::parseVdbWriter(option));
    } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--vdb-writer: ") + e.what());
    }
}

void printReference()
{
    // The key table of docs/SCENES.md, made from the one schema the parser uses.
    std::cout << "| key | type | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const volumes::KeyDoc& k : volumes::sceneReference()) {
        std::string def = k.defaultValue;
        if (def.size() > 40) def = "(see below)";
        std::cout << "| `" << k.path << "` | " << k.type << " | `" << def << "` | " << k.range << " | " << k.meaning << " |\n";
    }
}

int runCloud(const CloudOptions& o)
{
    using namespace voxnoise::volumes;
    if (o.reference) {
        printReference();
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
    RunOptions run;
    run.output = o.output;
    run.first = scene.frameStart;
    run.last = scene.frameEnd;
    if (!o.frames.empty()) parseFrameRange(o.frames, run.first, run.last);
    run.threads = o.threads;
    run.force = o.force;
    run.maxMemory = o.maxMemory.empty() ? 0 : parseByteSize(o.maxMemory);
    if (!o.tile.empty()) {
        try {
            run.tile = parseTile(o.tile);
        } catch (const std::invalid_argument& e) {
            throw UsageError(e.what());
        }
    }
    CloudPrinter printer(scene, o);
    run.leafProgress = printer.tty();  // a terminal and not --quiet: leaves done and an ETA once a frame takes more than a second
    installInterruptCleanup();
    const RunSummary summary = runFrames(scene, run, printer);
    printer.done();
    printer.line(summaryLine(summary));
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
        sub.add_flag("--verbose", o->verbose,
                     "Also print the scene's domain and memory bound, and per frame the fill's counters (noise work, "
                     "octaves, erosion, memory, fill and write times, value range), the look figures and the velocity cost");
        sub.add_flag("--print-scene", o->printScene, "Print the scene that would run, every default filled in, and exit");
        sub.add_flag("--scene-reference", o->reference, "Print the table of scene keys (Markdown) and exit")->group("");
        sub.add_option("--max-memory", o->maxMemory, "Memory budget per frame, e.g. 8G (default: half the RAM)");
        sub.add_option("--vdb-writer", o->vdbWriter,
                       "Who writes the .vdb bytes: fast (the project's own serialiser, built only for the OpenVDB 10.0 it is "
                       "verified against; the default there) or openvdb (openvdb::io::File); the same bytes but the header's "
                       "UUID. Default: fast where built")
            ->check(CLI::IsMember({"fast", "openvdb"}));
        sub.add_option("--tile", o->tile,
                       "I/N: fill only spatial tile I of N (runs of leaves cut by estimated work) into NAME.tileIIII-of-NNNN.vdb; "
                       "join them with voxnoise merge");
        sub.footer("Writes one .vdb per frame (names end in the zero-padded frame number, e.g. out/cloud_0001.vdb),\n"
                   "each to a temporary file renamed when complete; a rerun skips complete frames.  Prints one line\n"
                   "per frame (frame, active voxels, file, size, seconds) and a summary; --verbose adds the counters.\n"
                   "Frames are 0 to 1000000.  Once the first frame is written, a range whose files would not fit the\n"
                   "folder's free space is refused (exit 2) unless --force.  A folder holding frames of another\n"
                   "scene under these names is refused (exit 2) unless --force.  One run per frame file at a time\n"
                   "(other frames, tiles or file names share the folder): a run whose files another run is writing\n"
                   "refuses (exit 2, in use; the locks in DIR/.voxnoise.lock end with the process).  Frames with no\n"
                   "active voxel, or whose octaves the band limit drops, are reported with a warning on stderr (also\n"
                   "with --quiet).\n"
                   "Scene keys: docs/SCENES.md.  Start a new scene from: voxnoise cloud --print-scene > my.json\n"
                   "Environment: VOXNOISE_DEBUG=no-stream,no-direct-io,openvdb-writer (any of them): frames written after\n"
                   "their fill, not streamed; files through the page cache, not O_DIRECT; io::File writes the bytes.\n"
                   "A run whose frames are not streamed says why in one line.\n"
                   "Exit codes: 0 ok, 1 failure (e.g. unwritable folder), 2 bad input (scene, options, a folder of\n"
                   "another scene's frames, a folder in use by another run).");
        return [o]() -> int { return runCloud(*o); };
    };
}

}  // namespace voxnoise::tools
