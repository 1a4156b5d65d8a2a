/// @file look_stats.h  What a frame looks like, in three numbers: the share of voxels at the top value, density on the domain boundary, the outline seen from above.
#pragma once

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/openvdb.h>
#include <tbb/enumerable_thread_specific.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace voxnoise::volumes {

/// The three figures, gathered leaf by leaf inside the fill's loop while the values are in hand
/// (the fill keeps only the leaves' file bytes where it can, so the grid has no values to read
/// afterwards), for any thread count and any order of the leaves:
/// - active voxels within 1e-3 of the frame's top value (a plateau of clamped density counts them all);
/// - active voxels on the faces of the domain with a value above 1e-3 (the domain box cutting the cloud);
/// - the columns (x, y) holding an active voxel over the area of their bounding rectangle (a slab
///   of straight edges gives 1).  outlineCover is -1 when the domain's xy extent is too large to map.
class LookAccumulator {
public:
    explicit LookAccumulator(const IndexBox& domain);

    /// One leaf at @a origin: values[v] and on[v] (v = 64 x + 8 y + z), on = active. Thread-safe.
    void addLeaf(const openvdb::Coord& origin, const float* values, const uint8_t* on);
    /// The same, with the leaf's largest active value (-inf where none is active) known already
    /// (the fill's value range has it).
    void addLeaf(const openvdb::Coord& origin, const float* values, const uint8_t* on, float leafMax);

    /// Sets st.maxValueVoxels, st.boundaryVoxels and st.outlineCover; @a maxValue the frame's top
    /// active value (-infinity when nothing is active).
    void finish(float maxValue, FrameStats& st);

private:
    struct Local {
        uint64_t boundary = 0;
        float max = -std::numeric_limits<float>::infinity();
        /// Values that may still be within 1e-3 of the frame's top: those within 1e-3 of their
        /// leaf's top (float subtraction is monotonic, so top - 1e-3 >= leafTop - 1e-3), pruned to
        /// this thread's running top when the list grows.
        std::vector<float> nearTop;
    };
    IndexBox mDomain;
    int64_t mNx = 0, mNy = 0;
    bool mMapOutline = false;
    std::unique_ptr<std::atomic<uint8_t>[]> mColumn;
    tbb::enumerable_thread_specific<Local> mLocal;
};

}  // namespace voxnoise::volumes
