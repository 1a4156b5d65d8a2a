/// @file leaf_sink.h  LeafSink: what the fill hands its finished leaves to (volumes-internal).
///
/// The fill makes leaves and knows no file format: a sink decides whether a leaf is kept
/// with its values or as bytes made at once on the fill's thread (leafBytes), and whether the
/// leaves go on in batches in tree order while the fill continues (streams).  The frame writer's
/// sink (frame_writer.h) serialises and streams to the frame's file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace voxnoise::volumes {

/// The serialised bytes of one leaf, held elsewhere.
struct LeafBytes {
    const char* data = nullptr;
    size_t size = 0;
};

namespace detail {

struct FilledLeaves;

class LeafSink {
public:
    virtual ~LeafSink() = default;

    /// Whether each leaf comes to the sink as its bytes (leafBytes) on the fill's thread: the
    /// fill then keeps the leaf without values, and a leaf of one value, all active (which
    /// tools::prune would make a tile), as that tile where its channel tiles
    /// (FilledLeaves::valuesDropped).
    virtual bool takesBytes() const = 0;

    /// Whether the sink takes the leaves in batches of whole 128^3 nodes in tree order while the
    /// fill goes on (batchFilled); only where takesBytes().
    virtual bool streams() const = 0;

    /// The bytes of a leaf of value mask @a mask (8 words) and values @a values (512 voxels of
    /// @a components floats each; 0, the background, where inactive), made on the calling fill
    /// thread and held by the sink until its batch is passed on (streams) or the frame is written.
    virtual LeafBytes leafBytes(const uint64_t* mask, const float* values, int components) = 0;

    /// Streamed frames: the leaves of one batch are filled, @a treeOrder their candidates' indices
    /// in tree order.  The sink may work on them (and on their entries of @a leaves) while the next
    /// batch is filled, until leavesFilled or fillFailed.
    virtual void batchFilled(FilledLeaves& leaves, const std::vector<uint32_t>& treeOrder) = 0;

    /// Every leaf of the frame is filled (after the last batchFilled of a streamed frame).
    virtual void leavesFilled(FilledLeaves& leaves) = 0;

    /// The fill ends with an exception: the sink waits for any work on the leaves still in flight.
    virtual void fillFailed() noexcept = 0;
};

}  // namespace detail
}  // namespace voxnoise::volumes
