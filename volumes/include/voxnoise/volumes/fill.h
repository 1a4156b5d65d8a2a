/// @file fill.h  Fill one frame of a scene into sparse OpenVDB grids and write it as one .vdb file.
///
/// The fill visits only the leaves that the shape envelope, with the noise at its amplitude bound,
/// can lift above the threshold: first 64^3 blocks, then 8^3 leaves.  Surviving leaves are grouped
/// in runs of up to 8 along x, one noise::evalGrid call per run (plus one for the erosion noise per
/// stretch of leaves where the base noise leaves a voxel that erosion can still decide); envelope
/// and composition run as vectorised loops over each leaf.  A voxel's value depends on its own
/// index only, so the grid is bit-identical for any number of threads, tile or grouping.
/// OpenVDB stays inside the .cpp files.
///
/// The stages, in volumes/src/: leaf_candidates (which leaves the shape can fill, their orders),
/// octave_plan (the base noise octave by octave and its early exit), fill_kernels (the leaf
/// loops), fill.cpp (runs and their passes; the finished leaves go to a LeafSink, leaf_sink.h),
/// frame_grids (the trees, statistics, memory estimate) and frame_writer (the file: serialising,
/// streaming, the atomic write, FrameSequenceWriter).
#pragma once

#include <voxnoise/volumes/grid_io.h>  // frameComplete, describeVdb, sceneOfVdb: reading lives there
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
    uint64_t voxelsEvaluated = 0;  ///< base-noise voxels evaluated: the first octave's boxes (the x slices of those leaves where the fractal is evaluated whole)
    uint64_t erosionVoxels = 0;    ///< erosion-noise evaluations
    /// Base noise: the voxels the envelope cannot decide (inside the domain,
    /// where the noise at its bound could lift the density above the threshold: the least any fill
    /// must evaluate), the voxel-octaves evaluated (the boxes the batch kernel ran over, octave by
    /// octave) and those the per-octave early exit saved (a voxel that stops after k of K octaves
    /// saves K - k).  Without the octave-wise sum (OctavePlan, volumes/src/octave_plan.h) the last two are 0.
    uint64_t undecidedVoxels = 0;
    uint64_t voxelOctaves = 0, voxelOctavesSaved = 0;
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
    double velocityCpuSeconds = 0;  ///< the velocity leaves (velocity.h), summed over the threads (part of fill)
    int velocityOctaves = 0, velocityOctavesRequested = 0;  ///< the potential's, after / before its band limit (0: no velocity)
    // How the frame looks (look_stats.h): a plateau, a cut by the domain box, a slab seen from above.
    uint64_t maxValueVoxels = 0;  ///< active voxels within 1e-3 of maxValue
    uint64_t boundaryVoxels = 0;  ///< active voxels on the domain's faces with density above 1e-3
    double outlineCover = -1;     ///< columns holding density / their bounding rectangle (-1: not measured)
};

/// Upper bound of the memory of one frame, from the leaves the shape's bounding box touches
/// (per grid channel: where the fill serialises its leaves, each costs its file bytes at most and a leaf node
/// without values; where the frame is streamed to its file, a leaf node without values and its
/// bookkeeping, and a few batches of bytes: volumes/src/frame_grids.cpp).
struct MemoryEstimate {
    uint64_t leaves = 0;
    uint64_t bytes = 0;
    bool streamed = false;  ///< the bound of a frame streamed to its file (framesStream)
};
/// @a streamed: the frames go to their files as they are filled (framesStream); @a threads: the
/// fill's threads (0: every core), which hold a chunk of bytes each per batch in flight.
MemoryEstimate estimateMemory(const Scene& scene, bool streamed = false, int threads = 0);

/// Whether the frames of @a scene written into @a folder (which exists) are streamed to their
/// files as they are filled, every grid of the frame (the fill serialises the leaves: Blosc, no
/// half floats, the fast writer; VOXNOISE_DEBUG=no-stream turns it off), on a file system that can put
/// the file's head in front of its leaves and hold scratch files (probed with a temporary file in
/// @a folder, which is removed).
bool framesStream(const Scene& scene, const std::string& folder);

/// Why the frames are not streamed, in a few words for one line ("half floats (--half) are
/// written by OpenVDB's leaf code"); "" where framesStream is true.
std::string whyNotStreamed(const Scene& scene, const std::string& folder);

/// For a refusal of @a est (not streamed) over @a budget: where the frames would stream and fit
/// (the scene streams but @a folder's file system cannot), the advice to write to ext4 or XFS with
/// the streamed bound, as ", or write ..."; empty otherwise.
std::string streamingHint(const Scene& scene, const MemoryEstimate& est, uint64_t budget, const std::string& folder,
                          int threads);

/// Fill one frame in memory and drop it (benchmarks, tests of the statistics).
/// With @a tile, only the leaves of that tile (tiles.h) are filled.
FrameStats fillFrame(const Scene& scene, int frame, const Tile& tile = Tile{});

/// Fill one frame and write it to @a file through an io::AtomicFile (io/atomic_file.h), so that
/// @a file is either absent or complete.  Throws io::IoError naming the file and the cause (and
/// leaves no temporary file) when writing fails.
/// A tiled write also stores the tile ("voxnoise_tile" = "I/N") in the file's metadata.
FrameStats writeFrame(const Scene& scene, int frame, const std::string& file, const Tile& tile = Tile{});

/// Who makes the bytes of every .vdb the project writes (cloud frames, merged tiles): both give
/// openvdb::io::File's bytes but the header's random UUID.  Fast: the project's own serialiser
/// (each leaf compressed once, in parallel), compiled only for the OpenVDB it was verified against
/// (10.0) as part of the fast back-end (VOXNOISE_FAST_IO); OpenVdb: io::File itself.  Default:
/// Fast where this build has it, unless VOXNOISE_DEBUG holds openvdb-writer.  Process-wide.
enum class VdbWriter { Fast, OpenVdb };
bool fastVdbWriterAvailable();
VdbWriter vdbWriter();
/// Throws std::invalid_argument (saying why) for Fast where this build has no fast writer.
void setVdbWriter(VdbWriter writer);
/// "fast" or "openvdb"; throws std::invalid_argument saying what is accepted (and why "fast" is not, where it is not).
VdbWriter parseVdbWriter(const std::string& text);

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

    /// Progress inside a frame's fill: @a progress(frame, leaves done, leaves to do, seconds so
    /// far) from one of the fill's threads, one call at a time, once the fill has run for
    /// @a after seconds and then at most every 0.25 s (the leaves are the fill's candidate
    /// leaves; a frame is that many, in any order).
    using Progress = std::function<void(int frame, uint64_t done, uint64_t total, double seconds)>;
    void setProgress(Progress progress, double after = 1.0);
    /// Wait for the write in flight, if any (its done() runs here); submit may follow.
    void finish();
    /// Whether @a file holds @a frame of @a scene (@a tile's part where tiled) complete already,
    /// as a rerun skips it (frameComplete, tileComplete).  Where there is a file to read, the
    /// write in flight ends first: the read forks (grid_io.cpp), which must not happen while this
    /// writer's thread runs TBB (the fork could copy a held scheduler lock, or the read fall back
    /// to this process); and so the frame before reports before a skipped one.
    bool alreadyComplete(const Scene& scene, int frame, const std::string& file, const Tile& tile = Tile{});

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// io::removeStaleTemporaries: leftovers ".NAME.tmp-*" of @a file from a run killed by kill -9.
int removeStaleTemporaries(const std::string& file);

/// io::temporaryPath: the temporary file an atomic write of @a file goes through.
std::string temporaryPath(const std::string& file);

/// io::installInterruptCleanup: on SIGINT, SIGTERM and SIGHUP remove every temporary file being
/// written, then exit 128 + the signal.
void installInterruptCleanup();

/// Limit the fill to @a threads worker threads (0 = all cores) while the handle lives.
std::shared_ptr<void> limitThreads(int threads);

}  // namespace voxnoise::volumes
