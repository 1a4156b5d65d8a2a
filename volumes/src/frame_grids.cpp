/// @file frame_grids.cpp  The grids of a frame built from its leaves (trees, pruning, statistics) and the memory a frame needs.
#include "frame_grids.h"
#include "frame_writer.h"
#include "leaf_arena.h"
#include "leaf_candidates.h"

#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/NodeManager.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>
#include <type_traits>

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

/// The grid of one channel from its leaves (moved into the tree): where the leaves have no values,
/// the tiles their constant twins became added, and their bytes by leaf for the writer in @a pre
/// (not for a streamed frame: the writer has those sizes in tree order, streamedGrids).
template <class LeafT>
openvdb::GridBase::Ptr assemble(const Scene& s, ChannelLeaves& g, const FilledLeaves& in, PrecomputedLeaves* pre)
{
    using TreeT = typename openvdb::tree::Tree4<typename LeafT::ValueType, 5, 4, 3>::Type;
    const GridChannel& ch = *g.channel;
    auto grid = openvdb::Grid<TreeT>::create(openvdb::zeroVal<typename LeafT::ValueType>());
    grid->setName(gridName(ch, s));
    if (ch.gridClass != openvdb::GRID_UNKNOWN) grid->setGridClass(ch.gridClass);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(s.voxelSize));
    grid->setSaveFloatAsHalf(s.half);
    if (ch.unit) grid->insertMeta("voxnoise_" + gridName(ch, s) + "_unit", openvdb::StringMetadata(ch.unit));
    TreeT& tree = grid->tree();
    std::vector<std::unique_ptr<LeafT>>& leaves = g.leaves<LeafT>();
    if (!in.valuesDropped) {
        for (auto& l : leaves)
            if (l) tree.addLeaf(l.release());
        if constexpr (std::is_same_v<LeafT, FloatLeaf>)
            if (ch.tiles) openvdb::tools::prune(tree);
        return grid;
    }
    const bool byLeaf = !in.streamed;
    if (byLeaf) pre->leaves.reserve(pre->leaves.size() + leaves.size() / 2);
    for (size_t i = 0; i < leaves.size(); ++i) {
        if (leaves[i]) {
            if (byLeaf) pre->leaves.emplace(leaves[i].get(), g.bytes[i]);
            tree.addLeaf(leaves[i].release());
        } else if (!g.tile.empty() && !std::isnan(g.tile[i])) {
            tree.addTile(1, in.candidateOrigins[i], typename LeafT::ValueType(g.tile[i]), true);
        }
    }
    if constexpr (std::is_same_v<LeafT, FloatLeaf>)
        if (ch.tiles) pruneAboveLeaves(tree);
    return grid;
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
    if (in.valuesDropped) {
        out.pre = std::make_unique<PrecomputedLeaves>();
        out.pre->valuesDropped = true;
    }
    st.memoryBytes = 0;
    for (ChannelLeaves& g : in.grids) {
        const openvdb::GridBase::Ptr grid =
            withLeafType(g.channel->type, [&](auto* type) { return assemble<std::remove_pointer_t<decltype(type)>>(s, g, in, out.pre.get()); });
        // The file's statistics (evalGridStatistics: the walks side by side), kept for the writer
        // where it takes leaf bytes made here; the frame's count and memory from them.
        PrecomputedLeaves::GridStatistics gs;
        if (out.pre) {
            gs = evalGridStatistics(*grid);
            out.pre->gridStatistics.push_back(gs);
        } else {
            gs.memUsage = grid->memUsage();
            gs.activeVoxels = grid->activeVoxelCount();
        }
        // Grid::memUsage of the full tree: leaves without values lack their SIZE values each.
        const size_t valueBytes = sizeof(float) * size_t(components(g.channel->type));
        st.memoryBytes += gs.memUsage + (in.valuesDropped ? uint64_t(grid->baseTree().leafCount()) * FloatLeaf::SIZE * valueBytes : 0);
        if (out.grids.empty()) {  // the density
            st.activeVoxels = gs.activeVoxels;
            st.activeLeaves = grid->baseTree().leafCount();
        }
        out.grids.push_back(grid);
    }
    if (st.activeVoxels > 0) {
        st.minValue = in.minValue;
        st.maxValue = in.maxValue;
    }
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
    // 0.005 estimates 4.5 GiB unstreamed and peaks at 0.42 GB RSS); per leaf, what each channel's
    // grid holds (heldBytesPerLeaf: serialised in the fill, where leafBytesAhead, or with values).
    // Per frame: a run of frames also holds the previous frame while it is written.
    const std::vector<const GridChannel*> channels = channelsOf(s);
    if (streamed && streamable(s)) {
        // A streamed frame (FrameFileSink with a file) holds, per leaf and channel: the leaf node
        // without values and its heap header, the 48 bytes of bookkeeping, its origin in the
        // file's order (12) and its share of the head (72: origin and masks); per leaf the batches'
        // sort entry (32) and tree order (4); the tree's internal nodes of the box; the bytes of
        // two batches (the one being filled, the one being written), each at most kBatchLeaves +
        // 4095 leaves (whole 128^3 nodes) of every channel, in arenas whose chunks are touched a
        // huge page (2 MiB) at a time, one arena per thread and batch; and the head's 8 MiB spare.
        // The default cloud (0.02): 77 MiB streamed, 79 MiB not, 57 MB peak RSS; at 0.01: 143 /
        // 589 MiB, 82 / 101 MB; at 0.005: 646 / 4539 MiB, 158 / 419 MB (2 threads;
        // docs/PERFORMANCE.md, "The cloud frame").
        using Node1 = openvdb::FloatTree::RootNodeType::ChildNodeType::ChildNodeType;
        using Node2 = openvdb::FloatTree::RootNodeType::ChildNodeType;
        const double t = double(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency()));
        double perLeaf = 32 + 4;
        for (const GridChannel* c : channels)
            perLeaf += double((c->type == ValueType::Vec3s ? sizeof(Vec3Leaf) : sizeof(FloatLeaf)) + 16 + 48 + 12 + 72);
        const double batchBytes = std::min(leaves, 2.0 * double(kBatchLeaves + 4095)) * maxLeafBytesOf(s) + 2 * t * double(ChunkPool::kAlign);
        est.bytes = uint64_t(std::min(leaves * perLeaf + double(channels.size()) * (nodes1 * double(sizeof(Node1)) + nodes2 * double(sizeof(Node2))) +
                                          batchBytes + double(size_t(8) << 20),
                                      1.8e19));
        est.streamed = true;
        return est;
    }
    est.bytes = uint64_t(std::min(leaves * heldBytesPerLeaf(s, leavesSerialisedInFill(s)), 1.8e19));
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
