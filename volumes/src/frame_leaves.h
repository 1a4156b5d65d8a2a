/// @file frame_leaves.h  The fill's output, the leaves of a frame (FilledLeaves), and the fill's call (volumes-internal).
#pragma once

#include "grid_read.h"  // initOpenVdb
#include "grids.h"
#include "leaf_sink.h"

#include <voxnoise/volumes/fill.h>

#include <openvdb/openvdb.h>

#include <chrono>
#include <limits>
#include <memory>
#include <type_traits>
#include <vector>

namespace voxnoise::volumes::detail {

inline double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// One channel's leaves (grids.h), by candidate, null where the leaf is empty or a tile.  Where
/// the sink takes leaf bytes (LeafSink::takesBytes), each leaf's bytes go to the sink as it is
/// made and the leaf has no value buffer, and a leaf of one value, all active, which tools::prune
/// would make a tile, is that tile from the start (channels that tile): a frame then holds about
/// its file's size, not its tree's.
struct ChannelLeaves {
    const GridChannel* channel = nullptr;
    std::vector<std::unique_ptr<FloatLeaf>> floats;   ///< a Float channel's leaves
    std::vector<std::unique_ptr<Vec3Leaf>> vectors;   ///< a Vec3s channel's leaves
    std::vector<LeafBytes> bytes;                     ///< where the sink took them (valuesDropped)
    std::vector<float> tile;                          ///< where valuesDropped and the channel tiles: a tile's value, NaN where none

    template <class LeafT>
    std::vector<std::unique_ptr<LeafT>>& leaves()
    {
        if constexpr (std::is_same_v<LeafT, FloatLeaf>) return floats;
        else return vectors;
    }
    /// Whether candidate @a i has a leaf, and its origin.
    bool hasLeaf(size_t i) const { return channel->type == ValueType::Float ? bool(floats[i]) : bool(vectors[i]); }
    openvdb::Coord origin(size_t i) const { return channel->type == ValueType::Float ? floats[i]->origin() : vectors[i]->origin(); }
};

/// The leaves of a frame before they go into trees (fillLeaves), owned until then: the fill's
/// whole output, one entry per channel of the scene in file order (the density first).
struct FilledLeaves {
    std::vector<ChannelLeaves> grids;
    FrameStats stats;
    float minValue = std::numeric_limits<float>::infinity(), maxValue = -std::numeric_limits<float>::infinity();
    bool valuesDropped = false;                    ///< the sink took the leaves' bytes
    bool streamed = false;                         ///< ... batch by batch in tree order (LeafSink::streams)
    std::vector<openvdb::Coord> candidateOrigins;  ///< where valuesDropped (the tiles' places)

    size_t candidateCount() const { return grids[0].bytes.size(); }  ///< where valuesDropped
};

/// What a fill reports its progress to (FrameSequenceWriter::setProgress).
struct FillProgress {
    FrameSequenceWriter::Progress report;
    double after = 1.0;
};

/// The fill: a scene and a frame (and optionally a tile) into leaves and statistics, the leaves
/// handed to @a sink as they are finished (leaf_sink.h): each leaf's bytes, where the sink
/// takes them; where it streams, the candidates are filled in batches of whole 128^3 nodes in
/// tree order, each batch passed to the sink before the next is filled.
FilledLeaves fillLeaves(const Scene& s, int frame, const Tile& tile, LeafSink& sink, const FillProgress* progress = nullptr);

}  // namespace voxnoise::volumes::detail
