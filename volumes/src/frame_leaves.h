/// @file frame_leaves.h  The fill's output, the leaves of a frame (FilledLeaves), and the fill's call (volumes-internal).
#pragma once

#include "grid_read.h"  // initOpenVdb
#include "leaf_sink.h"

#include <voxnoise/volumes/fill.h>

#include <openvdb/openvdb.h>

#include <chrono>
#include <limits>
#include <memory>
#include <vector>

namespace voxnoise::volumes::detail {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3STree::LeafNodeType;  ///< the velocity grid's (velocity.h)

inline double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The leaves of a frame before they go into a tree (fillLeaves), owned until then: the fill's
/// whole output.  Where the sink takes leaf bytes (LeafSink::takesBytes), each leaf's bytes go
/// to the sink as it is made and the leaf has no value buffer, and a leaf of one value, all
/// active, which tools::prune would make a tile, is that tile from the start: a frame then holds
/// about its file's size, not its tree's.
struct FilledLeaves {
    std::vector<std::unique_ptr<FloatLeaf>> density, temperature;  ///< in candidate order, null where empty
    std::vector<std::unique_ptr<Vec3Leaf>> velocity;                ///< full leaves on the density's active voxels
    FrameStats stats;
    float minValue = std::numeric_limits<float>::infinity(), maxValue = -std::numeric_limits<float>::infinity();
    bool valuesDropped = false;                             ///< the sink took the float leaves' bytes
    bool streamed = false;                                  ///< ... batch by batch in tree order (LeafSink::streams)
    std::vector<LeafBytes> densityBytes, temperatureBytes;  ///< by candidate, where valuesDropped (the sink's bytes)
    std::vector<float> densityTile, temperatureTile;        ///< by candidate: a tile's value, NaN where none
    std::vector<openvdb::Coord> candidateOrigins;           ///< where valuesDropped (the tiles' places)
};

/// What a fill reports its progress to (FrameSequenceWriter::setProgress).
struct FillProgress {
    FrameSequenceWriter::Progress report;
    double after = 1.0;
};

/// The fill: a scene and a frame (and optionally a tile) into leaves and statistics, the leaves
/// handed to @a sink as they are finished (leaf_sink.h): each float leaf's bytes, where the sink
/// takes them; where it streams, the candidates are filled in batches of whole 128^3 nodes in
/// tree order, each batch passed to the sink before the next is filled.
FilledLeaves fillLeaves(const Scene& s, int frame, const Tile& tile, LeafSink& sink, const FillProgress* progress = nullptr);

}  // namespace voxnoise::volumes::detail
