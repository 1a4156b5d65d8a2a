/// @file run.h  The frame-run service of `voxnoise cloud` and `voxnoise.cloud()`: a scene's frames into one folder.
///
/// runFrames does, in order: checks the frame range and the thread count; makes the output folder
/// (taken back when the run is refused); bounds a frame's memory against the budget; locks the
/// frames' files (io::FolderLock: one run per file at a time, runs of other frames, tiles or file
/// names beside it); refuses files of another scene unless forced; removes the temporaries of runs
/// killed by kill -9; then writes the frames through FrameSequenceWriter (fill.h), skipping those
/// already complete for this scene unless forced, and projects the range's total file size from
/// the first frame written against the folder's free space.  It reports to a RunListener and
/// prints nothing: the command line and the Python module each present what it reports.
/// Errors: io::InputError (std::invalid_argument) for bad input, io::IoError for a failure while
/// working; messages name the caller's options through RunNames.
#pragma once

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/tiles.h>

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::volumes {

/// The frame numbers a run writes: 0 to 1,000,000 (the range /animation/frames accepts), so that
/// the file names sort and carry no sign.
constexpr int kMaxFrame = 1000000;

/// How the caller names its options in messages (the command line's by default).
struct RunNames {
    std::string output = "-o", frames = "--frames", threads = "--threads", force = "--force",
                maxMemory = "--max-memory";
};

struct RunOptions {
    std::string output = "out";  ///< the folder (made if needed)
    int first = 1, last = 1;     ///< the frames, inclusive
    int threads = 0;             ///< the fill's threads, 0 = every core
    bool force = false;          ///< redo complete frames, overwrite another scene's frames, ignore the disk estimate
    uint64_t maxMemory = 0;      ///< the budget of one frame in bytes; 0 = half the RAM
    Tile tile;                   ///< one spatial tile of each frame (tiles.h), or the whole frame
    /// Report progress inside a frame's fill (RunListener::leaves) once it takes more than a second.
    bool leafProgress = false;
};

/// What the run found before its first frame.
struct RunPlan {
    MemoryEstimate estimate;
    uint64_t budget = 0;
    uint64_t domainVoxels = 0;
    IndexBox domain;
    int first = 0, last = 0;
    std::string lockPath;
    std::string notStreamed;  ///< why the frames are not streamed to their files (whyNotStreamed), or ""
};

/// One frame, written or skipped (its file complete already for this scene).
struct FrameReport {
    FrameStats stats;  ///< stats.frame only, for a skipped frame
    std::string file;
    bool skipped = false;
    int done = 0, total = 0;  ///< frames reported so far (this one included) of the range
    double seconds() const { return stats.fillSeconds + stats.writeSeconds; }
};

/// How the run went.
struct RunSummary {
    int written = 0, skipped = 0;
    int emptyFrames = 0, firstEmpty = 0;  ///< frames without an active voxel, and the first of them
    uint64_t fileBytes = 0, activeVoxels = 0;  ///< summed over the frames written
    double seconds = 0;      ///< the whole run
    double loopSeconds = 0;  ///< the frame loop: from the first fill to the last rename
    bool stopped = false;    ///< the listener stopped it
    std::string output;
};

/// Receives what a run reports, on the thread that called runFrames, in frame order.
class RunListener {
public:
    virtual ~RunListener() = default;
    virtual void started(const RunPlan&) {}
    /// Something the user should know that does not stop the run (one sentence, no prefix).
    virtual void warning(const std::string&) {}
    /// A frame is complete (or skipped).  False stops the run: no frame after the one in flight
    /// (the frame filled while this one was written) is started.
    virtual bool frame(const FrameReport&) { return true; }
    /// Inside a fill (RunOptions::leafProgress): leaves done of all, seconds so far; from one of
    /// the fill's threads, one call at a time.
    virtual void leaves(int /*frame*/, uint64_t /*done*/, uint64_t /*total*/, double /*seconds*/) {}
};

/// Run the frames of @a scene as described above.
RunSummary runFrames(const Scene& scene, const RunOptions& options, RunListener& listener, const RunNames& names = {});

/// "A-B", "A..B", "A:B" or "A": the frames of @a text; throws io::InputError naming @a option.
/// The range itself is checked by runFrames.
void parseFrameRange(const std::string& text, int& first, int& last, const std::string& option = "--frames");

/// "8G", "512M", "100K", "1.5GiB", "123" (bytes); throws io::InputError naming @a option.
uint64_t parseByteSize(const std::string& text, const std::string& option = "--max-memory");

/// Half the RAM: the default memory budget of a frame.
uint64_t halfTheRam();

/// One line of at most about 120 characters for a frame: "frame 12 (12/48): 1234567 active
/// voxels, cloud_0012.vdb, 4.2 MiB, 0.53 s", or the skip.
std::string frameLine(const FrameReport& report);

/// The frame's counters (noise work, octaves, erosion, memory, times, value range), its look
/// figures and the velocity grid's cost: one line each.
std::vector<std::string> frameDetails(const Scene& scene, const FrameReport& report);

/// The scene and what a frame needs: domain, noise, memory bound against the budget, the loop.
std::vector<std::string> describeRun(const Scene& scene, const std::string& sceneName, const RunPlan& plan);

/// "N frames written, M skipped, into OUT in T s (frame loop L s, X ms per frame written), S in
/// all, V active voxels per frame written".
std::string summaryLine(const RunSummary& summary);

/// "4.2 MiB", "70.1 GiB": a byte count for a person.
std::string byteText(uint64_t bytes);

}  // namespace voxnoise::volumes
