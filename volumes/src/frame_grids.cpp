/// @file frame_grids.cpp  The grids of a frame built from its leaves (trees, pruning, statistics) and the memory a frame needs.
#include "frame_grids.h"
#include "frame_writer.h"
#include "leaf_arena.h"
#include "leaf_candidates.h"

#include <voxnoise/volumes/velocity.h>

#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/NodeManager.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

namespace voxnoise::volumes {

using namespace detail;

namespace detail {

namespace {

/// tools::prune (tolerance 0) above the leaf level: an internal node whose values are all one
/// tile value and state becomes that tile, bottom up (TolerancePruneOp's operators for the root and
/// the internal nodes whose children are internal nodes; its leaf-level test, which reads values,
/// is not run: the fill made those tiles).
using PruneOp = openvdb::tools::TolerancePruneOp<openvdb::FloatTree>;
struct PruneAboveLeavesOp {
    const PruneOp* op;
    void operator()(openvdb::FloatTree::RootNodeType& root) const { (*op)(root); }
    template <typename NodeT>
    void operator()(NodeT& node) const
    {
        if constexpr (NodeT::LEVEL >= 2) (*op)(node);
    }
};

void pruneAboveLeaves(openvdb::FloatTree& tree)
{
    using Upper = PruneAboveLeavesOp;
    const PruneOp op(tree, 0.0f);
    openvdb::tree::NodeManager<openvdb::FloatTree, openvdb::FloatTree::DEPTH - 2> nodes(tree);
    nodes.foreachBottomUp(Upper{&op}, /*threaded=*/true, /*grainSize=*/1);
}

}  // namespace

/// The grids of a frame from its leaves: a tree each, pruned, and the frame's summary completed.
/// `voxnoise cloud` runs this on the writer thread, beside the next frame's fillLeaves.
Filled buildGrids(const Scene& s, FilledLeaves&& in)
{
    const auto t0 = std::chrono::steady_clock::now();
    Filled out;
    out.stats = in.stats;
    FrameStats& st = out.stats;
    const double vs = s.voxelSize;
    auto makeGrid = [&](const std::string& name) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        g->setGridClass(openvdb::GRID_FOG_VOLUME);
        g->setTransform(openvdb::math::Transform::createLinearTransform(vs));
        g->setSaveFloatAsHalf(s.half);
        return g;
    };
    if (in.valuesDropped) {
        out.pre = std::make_unique<PrecomputedLeaves>();
        out.pre->valuesDropped = true;
    }
    // The leaves without values (valuesDropped) and the tiles their constant twins became: the
    // tree tools::prune makes of the full leaves, whose leaf level the fill has pruned already.
    auto assemble = [&](openvdb::FloatGrid& grid, std::vector<std::unique_ptr<FloatLeaf>>& leaves,
                        const std::vector<LeafBytes>& bytes, const std::vector<float>& tiles) {
        auto& tree = grid.tree();
        if (!in.valuesDropped) {
            for (auto& l : leaves)
                if (l) tree.addLeaf(l.release());
            openvdb::tools::prune(tree);
            return;
        }
        // A streamed frame's leaves are in the file; the writer has their sizes in tree order
        // (streamedSizes), not by leaf: no map of them to build here and to search there.
        const bool byLeaf = !in.streamed;
        if (byLeaf) out.pre->leaves.reserve(out.pre->leaves.size() + leaves.size() / 2);
        for (size_t i = 0; i < leaves.size(); ++i) {
            if (leaves[i]) {
                if (byLeaf) out.pre->leaves.emplace(leaves[i].get(), bytes[i]);
                tree.addLeaf(leaves[i].release());
            } else if (!std::isnan(tiles[i])) {
                tree.addTile(1, in.candidateOrigins[i], tiles[i], true);
            }
        }
        pruneAboveLeaves(tree);
    };
    out.density = makeGrid(s.grid);
    assemble(*out.density, in.density, in.densityBytes, in.densityTile);
    if (s.temperature) {
        out.temperature = makeGrid("temperature");
        assemble(*out.temperature, in.temperature, in.temperatureBytes, in.temperatureTile);
    }
    if (s.velocity) {
        out.velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        out.velocity->setName(kVelocityGridName);
        out.velocity->setTransform(openvdb::math::Transform::createLinearTransform(vs));
        out.velocity->setSaveFloatAsHalf(s.half);
        // World units per second, world axes (velocity.h); Blender's Volume.velocity_unit "SECOND".
        out.velocity->insertMeta("voxnoise_velocity_unit", openvdb::StringMetadata("world units per second"));
        for (auto& l : in.velocity)
            if (l) out.velocity->tree().addLeaf(l.release());
    }
    // The file's statistics of the float grids (evalGridStatistics: the walks side by side), kept
    // for the writer where it takes leaf bytes made here; the frame's count and memory from them.
    auto statistics = [&](const openvdb::FloatGrid& g) {
        PrecomputedLeaves::GridStatistics gs;
        if (out.pre) {
            gs = evalGridStatistics(g);
            out.pre->gridStatistics.push_back(gs);
        } else {
            gs.memUsage = g.memUsage();
            gs.activeVoxels = g.activeVoxelCount();
        }
        return gs;
    };
    const PrecomputedLeaves::GridStatistics densityStats = statistics(*out.density);
    const uint64_t temperatureMemory = out.temperature ? uint64_t(statistics(*out.temperature).memUsage) : 0;
    st.activeVoxels = densityStats.activeVoxels;
    st.activeLeaves = out.density->tree().leafCount();
    if (st.activeVoxels > 0) {
        st.minValue = in.minValue;
        st.maxValue = in.maxValue;
    }
    // Grid::memUsage of the full tree: leaves without values lack SIZE floats each.
    auto memory = [&](const openvdb::FloatGrid& g, uint64_t memUsage) {
        return memUsage + (in.valuesDropped ? uint64_t(g.tree().leafCount()) * FloatLeaf::SIZE * sizeof(float) : 0);
    };
    st.memoryBytes = memory(*out.density, densityStats.memUsage) + (out.temperature ? memory(*out.temperature, temperatureMemory) : 0) +
                     (out.velocity ? uint64_t(out.velocity->memUsage()) : 0);
    st.fillSeconds += seconds(t0);
    return out;
}

}  // namespace detail

MemoryEstimate estimateMemory(const Scene& s, bool streamed, int threads)
{
    MemoryEstimate est;
    int64_t lo[3], hi[3];
    if (!activeRegion(s, lo, hi)) return est;
    double leaves = 1, nodes1 = 1, nodes2 = 1;  // of the bounding box: leaves, 128^3 and 4096^3 nodes
    for (int a = 0; a < 3; ++a) {
        leaves *= double(floorDiv(hi[a], kLeafDim) - floorDiv(lo[a], kLeafDim) + 1);
        nodes1 *= double(floorDiv(hi[a], 128) - floorDiv(lo[a], 128) + 1);
        nodes2 *= double(floorDiv(hi[a], 4096) - floorDiv(lo[a], 4096) + 1);
    }
    est.leaves = uint64_t(leaves);
    // Every leaf of the bounding box counts, so this is an upper bound (the default cloud at voxel
    // 0.005 estimates 4.5 GiB unstreamed and peaks at 0.42 GB RSS).  Where the fill serialises the leaves
    // (leafBytesAhead: Blosc or no codec, no half floats, the fast writer) a frame holds per leaf
    // a leaf node without values, its bytes (at most kMaxLeafBytes) and 48 bytes of bookkeeping
    // (candidate origin, pointer, byte span, tile value); the writer streams those bytes to the
    // file.  Otherwise the leaf with its 512 values, 128 bytes for the internal nodes' share and
    // allocator overhead, and the writer's compressed copy (kMaxLeafBytes).  Per frame: a run of
    // frames also holds the previous frame while it is written.
    if (streamed && streamable(s)) {
        // A streamed frame (FrameFileSink with a file) holds, per leaf: the leaf node without values
        // and its heap header, the 48 bytes of bookkeeping, its origin in the file's order (12),
        // the batches' sort entry (32) and tree order (4), and its share of the head (72: origin and
        // masks); the tree's internal nodes of the box; the bytes of two batches (the one being
        // filled, the one being written), each at most kBatchLeaves + 4095 leaves (whole 128^3
        // nodes), in arenas whose chunks are touched a huge page (2 MiB) at a time, one arena per
        // thread and batch; and the head's 8 MiB spare.  The default cloud (0.02): 77 MiB streamed,
        // 79 MiB not, 57 MB peak RSS; at 0.01: 143 / 589 MiB, 82 / 101 MB; at 0.005: 646 / 4539 MiB,
        // 158 / 419 MB (2 threads; docs/PERFORMANCE.md, "The cloud frame").
        using Node1 = openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
        using Node2 = openvdb::FloatTree::RootNodeType::ChildNodeType;
        const double t = double(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency()));
        const double perLeaf = double(sizeof(FloatLeaf) + 16 + 48 + 12 + 32 + 4 + 72);
        const double batchBytes = std::min(leaves, 2.0 * double(kBatchLeaves + 4095)) * double(kMaxLeafBytes) +
                                  2 * t * double(ChunkPool::kAlign);
        est.bytes = uint64_t(std::min(leaves * perLeaf + nodes1 * double(sizeof(Node1)) + nodes2 * double(sizeof(Node2)) +
                                          batchBytes + double(size_t(8) << 20),
                                      1.8e19));
        est.streamed = true;
        return est;
    }
    const bool ahead = leavesSerialisedInFill(s);
    const double perGrid = ahead ? double(sizeof(FloatLeaf) + kMaxLeafBytes + 48)
                                 : double(sizeof(FloatLeaf) + 512 * sizeof(float) + 128 + kMaxLeafBytes);
    const double perLeaf = perGrid * (s.temperature ? 2.0 : 1.0) + (s.velocity ? double(sizeof(Vec3Leaf) + 512 * 12 + 128 + 3 * kMaxLeafBytes) : 0.0);
    est.bytes = uint64_t(std::min(leaves * perLeaf, 1.8e19));
    return est;
}

std::string streamingHint(const Scene& s, const MemoryEstimate& est, uint64_t budget, const std::string& folder, int threads)
{
    if (est.streamed) return "";
    const MemoryEstimate streamed = estimateMemory(s, true, threads);
    if (!streamed.streamed || streamed.bytes > budget) return "";
    char need[48];
    std::snprintf(need, sizeof need, "%.1f MiB", double(streamed.bytes) / 1048576.0);
    return ", or write to a folder on ext4 or XFS (there the frames are streamed to their files and need up to " +
           std::string(need) + "; the file system of " + folder + " cannot put a file's head in front of its leaves)";
}

}  // namespace voxnoise::volumes
