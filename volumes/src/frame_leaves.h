/// @file frame_leaves.h  A frame between its stages: the leaves the fill makes (FilledLeaves), the grids built of them (Filled), and the calls that pass them on (volumes-internal).
#pragma once

#include "leaf_arena.h"
#include "vdb_serialize.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/volumes/fill.h>

#include <openvdb/openvdb.h>

#include <chrono>
#include <future>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace voxnoise::volumes::detail {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3STree::LeafNodeType;  ///< the velocity grid's (velocity.h)

inline double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

struct Filled {
    openvdb::FloatGrid::Ptr density, temperature;
    openvdb::Vec3SGrid::Ptr velocity;
    FrameStats stats;
    /// Where the leaves were serialised in the fill (their value buffers dropped): their bytes,
    /// for the writer, and the arenas that hold them.  Null otherwise.
    std::unique_ptr<PrecomputedLeaves> pre;
    std::unique_ptr<LeafArenas> arenas;
    /// A streamed frame (fillLeaves with a file): the file, its leaves' bytes written already in
    /// tree order (their origins in streamedOrder, their sizes in streamedSizes); the writer puts
    /// the rest in front of them.
    std::unique_ptr<io::AtomicFile> stream;
    std::vector<openvdb::Coord> streamedOrder;
    std::vector<size_t> streamedSizes;
    std::future<void> syncing;  ///< to be waited for before the head goes in front
};

/// The leaves of a frame before they go into a tree (fillLeaves), owned until then: the fill's
/// whole output.  Where the writer in use takes leaf bytes made ahead (leafBytesAhead), each leaf
/// is serialised as it is made and only its bytes are kept (the leaf has no value buffer), and a
/// leaf of one value, all active, which tools::prune would make a tile, is that tile from the
/// start: a frame then holds about its file's size, not its tree's.
struct FilledLeaves {
    std::vector<std::unique_ptr<FloatLeaf>> density, temperature;  ///< in candidate order, null where empty
    std::vector<std::unique_ptr<Vec3Leaf>> velocity;                ///< full leaves on the density's active voxels
    FrameStats stats;
    float minValue = std::numeric_limits<float>::infinity(), maxValue = -std::numeric_limits<float>::infinity();
    bool valuesDropped = false;
    uint32_t compression = 0;                             ///< the file's flags the bytes were made with
    std::vector<LeafBytes> densityBytes, temperatureBytes;  ///< by candidate, where valuesDropped
    std::vector<float> densityTile, temperatureTile;        ///< by candidate: a tile's value, NaN where none
    std::vector<openvdb::Coord> candidateOrigins;           ///< where valuesDropped (the tiles' places)
    std::unique_ptr<LeafArenas> arenas;
    std::unique_ptr<io::AtomicFile> stream;                 ///< a streamed frame's file (Filled::stream)
    std::vector<openvdb::Coord> streamedOrder;
    std::vector<size_t> streamedSizes;
    std::future<void> syncing;                              ///< the streamed leaf data's fdatasync
};

/// The .vdb compression flags of a scene.
inline uint32_t fileCompression(const Scene& s)
{
    return s.codec == Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK : openvdb::io::COMPRESS_NONE;
}

/// Whether the fill serialises the frame's leaves and drops their values (FilledLeaves::
/// valuesDropped): full floats, and a writer that takes leaf bytes made ahead.
bool leavesSerialisedInFill(const Scene& s);

/// Whether the frame's leaves go to the file as they are made (fillLeaves with a file): one
/// float grid whose leaves the fill serialises (no temperature, no velocity), unless
/// VOXNOISE_STREAM=0; and then only where the file system can put the file's head in front
/// (AtomicFile::enablePrepend).
bool streamable(const Scene& s);

/// Whether a frame's file goes to the disk with O_DIRECT (AtomicFile::preferDirectWrites): yes,
/// unless VOXNOISE_DIRECT_IO=0.
bool directWrites();

/// What a fill reports its progress to (FrameSequenceWriter::setProgress).
struct FillProgress {
    FrameSequenceWriter::Progress report;
    double after = 1.0;
};

/// The fill: a scene and a frame (and optionally a tile) into leaves and statistics.
/// @a streamTo: the frame's file, where its leaves may go there as they are made (streamable):
/// the candidates are then filled in batches in tree order, and each batch's leaf bytes are
/// written (on a thread of their own) while the next batch is filled; the arenas of a batch go
/// back to the pool once it is written, so a frame holds a few batches of bytes, not its file
/// (perf at 0.005: the first touch of the arenas' fresh pages was 14% of the frame's CPU).
FilledLeaves fillLeaves(const Scene& s, int frame, const Tile& tile, const FillProgress* progress = nullptr,
                        const std::string* streamTo = nullptr);

/// The grids of a frame from its leaves: a tree each, pruned, and the frame's summary completed.
/// `voxnoise cloud` runs this on the writer thread, beside the next frame's fillLeaves.
Filled buildGrids(const Scene& s, FilledLeaves&& in);

}  // namespace voxnoise::volumes::detail
