/// @file frame_grids.h  The grids of a frame built from the fill's leaves, as the frame writer takes them (volumes-internal).
#pragma once

#include "frame_leaves.h"
#include "vdb_serialize.h"

#include <openvdb/openvdb.h>

#include <memory>

namespace voxnoise::volumes::detail {

struct Filled {
    openvdb::GridCPtrVec grids;  ///< one per channel of the scene, in file order (the density first)
    FrameStats stats;
    /// Where the sink took the leaves' bytes in the fill (their value buffers dropped): the
    /// leaves' bytes by leaf (not for a streamed frame: those are in its file) and the grids'
    /// statistics, for the writer (which sets the compression they were made with).  Null otherwise.
    std::unique_ptr<PrecomputedLeaves> pre;
};

/// The grids of a frame from its leaves: a tree per channel, pruned where the channel tiles, and the
/// frame's summary completed.
/// `voxnoise cloud` runs this on the writer thread, beside the next frame's fillLeaves.
Filled buildGrids(const Scene& s, FilledLeaves&& in);

}  // namespace voxnoise::volumes::detail
