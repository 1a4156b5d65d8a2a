/// @file leaf_candidates.cpp  Candidate leaves (the shape's envelope bounded per block and leaf) and their orders (leaf_candidates.h).
#include "leaf_candidates.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>

namespace voxnoise::volumes::detail {

namespace {


/// Upper bound of the density over the voxels [lo, hi] (index space, inclusive).
double boxBound(const DensityModel& m, const int64_t lo[3], const int64_t hi[3])
{
    const double vs = m.scene().voxelSize;
    double wlo[3], whi[3];
    for (int a = 0; a < 3; ++a) {
        wlo[a] = double(lo[a]) * vs;
        whi[a] = double(hi[a]) * vs;
    }
    return m.densityBound(m.envelopeBound(wlo, whi));
}


/// The runs' order of leaves: y, then z, then x (a run is consecutive leaves along x).
bool yzxLess(const openvdb::Coord& a, const openvdb::Coord& b)
{
    if (a.y() != b.y()) return a.y() < b.y();
    if (a.z() != b.z()) return a.z() < b.z();
    return a.x() < b.x();
}

/// The runs of @a sorted (in yzxLess order): up to kRunLeaves side by side along x each.
std::vector<Run> groupRuns(const std::vector<openvdb::Coord>& sorted)
{
    std::vector<Run> runs;
    for (size_t i = 0; i < sorted.size(); ++i) {
        const openvdb::Coord& c = sorted[i];
        if (!runs.empty()) {
            Run& r = runs.back();
            const openvdb::Coord& p = sorted[r.first + size_t(r.leaves) - 1];
            if (r.leaves < kRunLeaves && p.y() == c.y() && p.z() == c.z() && p.x() + kLeafDim == c.x()) {
                ++r.leaves;
                continue;
            }
        }
        runs.push_back(Run{i, 1});
    }
    return runs;
}

/// Sorts leaf origins into tree order (treeKey's).
void sortTreeOrder(std::vector<openvdb::Coord>& candidates)
{
    std::vector<std::pair<std::pair<uint64_t, uint32_t>, openvdb::Coord>> keyed(candidates.size());
    tbb::parallel_for(size_t(0), candidates.size(), [&](size_t i) { keyed[i] = {treeKey(candidates[i]), candidates[i]}; });
    tbb::parallel_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < keyed.size(); ++i) candidates[i] = keyed[i].second;
}

}  // namespace

bool activeRegion(const Scene& s, int64_t lo[3], int64_t hi[3])
{
    const IndexBox box = domainIndexBox(s);
    double wlo[3], whi[3];
    shapeBounds(s, wlo, whi);
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::max<int64_t>(box.lo[size_t(a)], int64_t(std::floor(wlo[a] / s.voxelSize)));
        hi[a] = std::min<int64_t>(box.hi[size_t(a)], int64_t(std::ceil(whi[a] / s.voxelSize)));
        if (hi[a] < lo[a]) return false;
    }
    return true;
}

std::vector<openvdb::Coord> candidateLeaves(const Scene& s, const DensityModel& model, const Tile& tile, uint64_t& leavesTested)
{
    std::vector<openvdb::Coord> candidates;
    int64_t lo[3], hi[3];
    if (!activeRegion(s, lo, hi)) return candidates;
    int64_t llo[3], lhi[3];  // leaf coordinates
    for (int a = 0; a < 3; ++a) {
        llo[a] = floorDiv(lo[a], kLeafDim);
        lhi[a] = floorDiv(hi[a], kLeafDim);
    }
    // Voxel range of a box of leaves, clipped to the region.
    auto voxelRange = [&](const int64_t l0[3], const int64_t l1[3], int64_t v0[3], int64_t v1[3]) {
        for (int a = 0; a < 3; ++a) {
            v0[a] = std::max(lo[a], l0[a] * kLeafDim);
            v1[a] = std::min(hi[a], l1[a] * kLeafDim + kLeafDim - 1);
        }
    };
    // The blocks in their order (x, then y, then z), tested in parallel; each block's leaves go
    // into its own list and the lists are joined in the block order: the candidates of the
    // serial loop, in its order, for any thread count (0.005: this pass was ~45 ms alone on one
    // core before the fill's threads start).
    struct Block {
        int64_t b0[3], b1[3];
    };
    std::vector<Block> blocks;
    for (int64_t bx = llo[0]; bx <= lhi[0]; bx += kBlockLeaves)
        for (int64_t by = llo[1]; by <= lhi[1]; by += kBlockLeaves)
            for (int64_t bz = llo[2]; bz <= lhi[2]; bz += kBlockLeaves) {
                Block b{{bx, by, bz}, {std::min(bx + kBlockLeaves - 1, lhi[0]), std::min(by + kBlockLeaves - 1, lhi[1]), std::min(bz + kBlockLeaves - 1, lhi[2])}};
                leavesTested += uint64_t((b.b1[0] - b.b0[0] + 1) * (b.b1[1] - b.b0[1] + 1) * (b.b1[2] - b.b0[2] + 1));
                blocks.push_back(b);
            }
    std::vector<std::vector<openvdb::Coord>> found(blocks.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks.size()), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t bi = r.begin(); bi != r.end(); ++bi) {
            const Block& b = blocks[bi];
            int64_t v0[3], v1[3];
            voxelRange(b.b0, b.b1, v0, v1);
            if (boxBound(model, v0, v1) <= s.threshold) continue;
            std::vector<openvdb::Coord>& out = found[bi];
            for (int64_t x = b.b0[0]; x <= b.b1[0]; ++x)
                for (int64_t y = b.b0[1]; y <= b.b1[1]; ++y)
                    for (int64_t z = b.b0[2]; z <= b.b1[2]; ++z) {
                        const int64_t l[3] = {x, y, z};
                        voxelRange(l, l, v0, v1);
                        if (boxBound(model, v0, v1) <= s.threshold) continue;
                        out.emplace_back(int(x * kLeafDim), int(y * kLeafDim), int(z * kLeafDim));
                    }
        }
    });
    size_t total = 0;
    for (const auto& f : found) total += f.size();
    candidates.reserve(total);
    for (const auto& f : found) candidates.insert(candidates.end(), f.begin(), f.end());
    if (tile.tiled()) {
        // Tile I of N: the candidates whose share of the frame's estimated work falls in
        // [(I-1)/N, I/N) (tiles.h, tileRange), the same cut in every tile's run.
        // The work of a leaf, estimated: the envelope pass for every candidate (1); where the
        // envelope e at the leaf's centre lets the noise pass (the shape's body; leaves at its rim
        // pass in a few voxels only) the base noise (4 more), and the erosion noise and the
        // compression, which follow the active voxels and so grow with e (up to 6 more).  Fitted
        // on the default scene at voxel 0.01 (docs/PERFORMANCE.md, "Tiles and Slurm").
        std::vector<uint64_t> work(candidates.size());
        const double vs = s.voxelSize;
        for (size_t i = 0; i < candidates.size(); ++i) {
            const openvdb::Coord& c = candidates[i];
            const double p[3] = {(c.x() + 3.5) * vs, (c.y() + 3.5) * vs, (c.z() + 3.5) * vs};
            const double e = shapeEnvelope(s, p);
            work[i] = model.densityBound(e) > s.threshold ? 5 + uint64_t(6.0 * e) : 1;
        }
        const auto [first, last] = tileRange(work, tile);
        candidates.erase(candidates.begin() + std::ptrdiff_t(last), candidates.end());
        candidates.erase(candidates.begin(), candidates.begin() + std::ptrdiff_t(first));
    }
    return candidates;
}

std::vector<Run> leafRuns(std::vector<openvdb::Coord>& candidates)
{
    // Distinct coordinates under a total order: one sorted sequence whatever the sort (parallel here).
    tbb::parallel_sort(candidates.begin(), candidates.end(), yzxLess);
    return groupRuns(candidates);
}

/// A leaf's place in a FloatTree's leaf order (Tree::writeBuffers, LeafManager), as a key pair of
/// the same order: the root's table by the origins of its 4096^3 nodes (std::map of Coord: x, then
/// y, then z; 20 bits a coordinate, the int32 shifted by 12 and moved to unsigned), then each
/// internal node's children by index, x most significant (InternalNode::coordToOffset), for the
/// 128^3 (5 bits an axis) and the 8^3 (4 bits) levels.  Arithmetic shifts: a negative coordinate's
/// node is the one below it.
std::pair<uint64_t, uint32_t> treeKey(const openvdb::Coord& c)
{
    const int32_t v[3] = {c.x(), c.y(), c.z()};
    uint64_t hi = 0;
    uint32_t lo = 0;
    for (int32_t x : v) hi = (hi << 20) | uint32_t((x >> 12) + (1 << 19));
    for (int32_t x : v) lo = (lo << 5) | uint32_t((x >> 7) & 31);
    for (int32_t x : v) lo = (lo << 4) | uint32_t((x >> 3) & 15);
    return {hi, lo};
}

std::vector<Batch> treeBatches(std::vector<openvdb::Coord>& candidates, std::vector<Run>& runs)
{
    sortTreeOrder(candidates);
    std::vector<Batch> batches;
    auto node = [](const openvdb::Coord& c) { return std::array<int32_t, 3>{c.x() >> 7, c.y() >> 7, c.z() >> 7}; };
    for (size_t i = 0; i < candidates.size();) {
        size_t j = std::min(candidates.size(), i + kBatchLeaves);
        while (j < candidates.size() && node(candidates[j]) == node(candidates[j - 1])) ++j;  // whole nodes
        batches.push_back(Batch{i, j, 0, 0, {}});
        i = j;
    }
    // Per batch, in parallel: its runs (its candidates sorted y, z, x) and its tree order.
    std::vector<std::vector<Run>> local(batches.size());
    tbb::parallel_for(size_t(0), batches.size(), [&](size_t bi) {
        Batch& b = batches[bi];
        std::vector<std::pair<openvdb::Coord, uint32_t>> part(b.last - b.first);  // coordinate, place in tree order
        for (size_t k = 0; k < part.size(); ++k) part[k] = {candidates[b.first + k], uint32_t(k)};
        std::sort(part.begin(), part.end(), [](const auto& a, const auto& c) { return yzxLess(a.first, c.first); });
        b.treeOrder.resize(part.size());
        std::vector<openvdb::Coord> sorted(part.size());
        for (size_t k = 0; k < part.size(); ++k) {
            sorted[k] = part[k].first;
            b.treeOrder[part[k].second] = uint32_t(b.first + k);
        }
        local[bi] = groupRuns(sorted);
        std::copy(sorted.begin(), sorted.end(), candidates.begin() + std::ptrdiff_t(b.first));
    });
    runs.clear();
    for (size_t bi = 0; bi < batches.size(); ++bi) {
        batches[bi].runFirst = runs.size();
        for (Run r : local[bi]) runs.push_back(Run{r.first + batches[bi].first, r.leaves});
        batches[bi].runLast = runs.size();
    }
    return batches;
}

}  // namespace voxnoise::volumes::detail
