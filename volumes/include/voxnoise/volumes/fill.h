/// @file fill.h  Fill one frame of a scene into sparse OpenVDB grids and write it as one .vdb file.
///
/// The fill visits only the leaves that the shape envelope, with the noise at its amplitude bound,
/// can lift above the threshold: first 64^3 blocks, then 8^3 leaves.  Surviving leaves are grouped
/// in runs of up to 8 along x, one noise::evalGrid call per run (plus one for the erosion noise per
/// stretch of leaves where the base noise leaves a voxel that erosion can still decide); envelope
/// and composition run as vectorised loops over each leaf.  A voxel's value depends on its own
/// index only, so the grid is bit-identical for any number of threads, tile or grouping.
/// OpenVDB stays inside the .cpp files.
#pragma once

#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/tiles.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

namespace voxnoise::volumes {

struct FrameStats {
    int frame = 0;
    double time = 0;
    int noiseDims = 3;
    uint64_t domainVoxels = 0;     ///< voxels whose centres lie in the domain
    uint64_t leavesTested = 0;     ///< leaves inside the shape's bounding box
    uint64_t leavesEvaluated = 0;  ///< leaves where some voxel's envelope lets the noise pass: base noise evaluated
    uint64_t voxelsEvaluated = 0;  ///< base-noise evaluations (the evaluated x slices of those leaves, 64 voxels each)
    uint64_t erosionVoxels = 0;    ///< erosion-noise evaluations
    uint64_t activeVoxels = 0;
    uint64_t activeLeaves = 0;
    int octaves = 0, octavesRequested = 0;                ///< base fractal, after / before the band limit
    int erosionOctaves = 0, erosionOctavesRequested = 0;  ///< 0 / 0 when erosion is off
    double minValue = 0, maxValue = 0;                    ///< over active voxels
    uint64_t memoryBytes = 0;                             ///< grids in memory (Grid::memUsage)
    uint64_t fileBytes = 0;
    double fillSeconds = 0, writeSeconds = 0;
    double noiseCpuSeconds = 0;  ///< evalGrid time summed over the worker threads (part of fill)
    double allocCpuSeconds = 0;  ///< density leaf allocation + first touch, summed over the threads
};

/// Upper bound of the memory of one frame, from the leaves the shape's bounding box touches.
struct MemoryEstimate {
    uint64_t leaves = 0;
    uint64_t bytes = 0;
};
MemoryEstimate estimateMemory(const Scene& scene);

/// Fill one frame in memory and drop it (benchmarks, tests of the statistics).
/// With @a tile, only the leaves of that tile (tiles.h) are filled.
FrameStats fillFrame(const Scene& scene, int frame, const Tile& tile = Tile{});

/// Fill one frame and write it to @a file through an io::AtomicFile (io/atomic_file.h), so that
/// @a file is either absent or complete.  Throws io::IoError naming the file and the cause (and
/// leaves no temporary file) when writing fails.
/// A tiled write also stores the tile ("voxnoise_tile" = "I/N") in the file's metadata.
FrameStats writeFrame(const Scene& scene, int frame, const std::string& file, const Tile& tile = Tile{});

/// Writes a sequence of frames: each frame is filled on the calling thread (TBB inside) while
/// the previous one is compressed and written on a background thread, so that the file writing
/// of frame k overlaps the noise of frame k+1.  The files are writeFrame's, byte for byte, and as
/// atomic.  @a done runs on the calling thread (inside submit / finish), in frame order, once a
/// file is complete; a write's error is rethrown by the next submit or by finish.  The scene
/// must outlive finish().
class FrameSequenceWriter {
public:
    using Done = std::function<void(const FrameStats& stats, const std::string& file)>;
    explicit FrameSequenceWriter(Done done);
    ~FrameSequenceWriter();  ///< waits for a write still running (call finish() for its result)
    FrameSequenceWriter(const FrameSequenceWriter&) = delete;
    FrameSequenceWriter& operator=(const FrameSequenceWriter&) = delete;

    void submit(const Scene& scene, int frame, const std::string& file, const Tile& tile = Tile{});
    /// Wait for the write in flight, if any (its done() runs here); submit may follow.
    void finish();

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// True when @a file is a readable .vdb written by voxnoise for this scene (same full scene
/// JSON) and this frame: a rerun skips it.
bool frameComplete(const std::string& file, const Scene& scene, int frame);

/// io::removeStaleTemporaries: leftovers ".NAME.tmp-*" of @a file from a run killed by kill -9.
int removeStaleTemporaries(const std::string& file);

/// io::temporaryPath: the temporary file an atomic write of @a file goes through.
std::string temporaryPath(const std::string& file);

/// io::installInterruptCleanup: on SIGINT, SIGTERM and SIGHUP remove every temporary file being
/// written, then exit 128 + the signal.
void installInterruptCleanup();

/// `voxnoise info`: grids, class, bounding boxes, voxel size, active voxels, memory, value
/// range and metadata of a .vdb file.  Throws std::runtime_error when it cannot be read.
void describeVdb(const std::string& file, std::ostream& out);
/// The scene JSON stored in a voxnoise .vdb file ("" when it has none).
std::string sceneOfVdb(const std::string& file);

/// Keep memory that a frame frees for the next one (glibc: no mmap per large block, no trimming
/// of the heap).  First touch of fresh memory costs about 10 us a page on these machines, and a
/// frame's tree nodes alone (a 32^3 internal node is 256 KiB) are fresh pages every frame
/// otherwise.  Process-wide; `voxnoise cloud` calls it once before the first frame.
void keepFreedMemory();

/// Limit the fill to @a threads worker threads (0 = all cores) while the handle lives.
std::shared_ptr<void> limitThreads(int threads);

}  // namespace voxnoise::volumes
