/// @file leaf_candidates.h  The shape's bound on the leaves: which 8^3 leaves can hold density, and their orders (runs along x, tree order), volumes-internal.
#pragma once

#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/tiles.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace voxnoise::volumes::detail {

constexpr int kLeafDim = 8;
constexpr int kBlockLeaves = 8;  ///< a block of 8^3 leaves (64^3 voxels) is tested before its leaves
constexpr int kRunLeaves = 8;    ///< leaves per evalGrid call (a run along x)

inline int64_t floorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// The index range of voxels that can hold density: the domain clipped to the shape's bounds.
bool activeRegion(const Scene& s, int64_t lo[3], int64_t hi[3]);

/// Pass "candidates": the origins of the leaves that the envelope, with the noise at its bound,
/// can lift above the threshold; first 64^3 blocks are tested, then the leaves of those that pass.
/// @a leavesTested counts the leaves of the region the shape's bounds clip the domain to.
std::vector<openvdb::Coord> candidateLeaves(const Scene& s, const DensityModel& model, const Tile& tile, uint64_t& leavesTested);

/// Up to kRunLeaves candidate leaves side by side along x, candidates[first .. first + leaves).
struct Run {
    size_t first;
    int leaves;
};

/// Pass "runs": sorts @a candidates (y, z, then x) and groups them in runs along x. One evalGrid
/// call per run amortises the per-call set-up of the noise kernels (lattice splits, the first
/// row's hashes) over up to 64 x rows. A voxel's noise coordinate depends on its index only
/// (runGrid), so how the leaves are grouped changes no value: any tile, thread count or grouping
/// gives the same bits.
std::vector<Run> leafRuns(std::vector<openvdb::Coord>& candidates);

/// A leaf's place in a FloatTree's leaf order (Tree::writeBuffers, LeafManager) as a key pair of
/// the same order (the .cpp says how).
std::pair<uint64_t, uint32_t> treeKey(const openvdb::Coord& c);

/// A streamed frame's candidates in batches of whole 128^3 nodes, in tree order: batch b is
/// candidates [first, last) (sorted within for runs, y, z then x) with its runs [runFirst, runLast),
/// and @a treeOrder its candidates' indices in tree order (the order its leaves go to the file).
struct Batch {
    size_t first, last, runFirst, runLast;
    std::vector<uint32_t> treeOrder;
};
constexpr size_t kBatchLeaves = 8192;  ///< leaves per batch, at least (the last: what is left)

/// Sorts @a candidates into batches of whole 128^3 nodes in tree order (their leaves' order in the
/// file), each batch's candidates sorted for runs within (y, z, then x); @a runs: the batches' runs.
std::vector<Batch> treeBatches(std::vector<openvdb::Coord>& candidates, std::vector<Run>& runs);

}  // namespace voxnoise::volumes::detail
