/// @file fill.cpp  The sparse fill: candidate leaves in runs along x, TBB over the runs, the passes of a run (envelope, base noise, erosion, leaves).
#include "fill_kernels.h"
#include "frame_leaves.h"
#include "leaf_mask.h"
#include "leaf_candidates.h"
#include "look_stats.h"
#include "octave_plan.h"

#include <voxnoise/volumes/density.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <type_traits>
#include <vector>

namespace voxnoise::volumes::detail {

namespace {

constexpr int kMaxBlobs = 64;    ///< scene.cpp allows 1 to 64 blobs

/// fn(l0, l1) for each maximal stretch [l0, l1) of the @a count leaves whose flag is set.
template <class Fn>
void forEachStretch(const bool* flags, int count, Fn&& fn)
{
    for (int l = 0; l < count;) {
        if (!flags[l]) {
            ++l;
            continue;
        }
        int l1 = l;
        while (l1 < count && flags[l1]) ++l1;
        fn(l, l1);
        l = l1;
    }
}

/// The frame's statistics known before any voxel is filled.
FrameStats frameHeader(const Scene& s, const DensityModel& model, int frame)
{
    FrameStats st;
    st.frame = frame;
    st.time = model.time();
    st.noiseDims = s.noiseDims();
    st.domainVoxels = domainIndexBox(s).voxels();
    st.octaves = model.base().octavesEvaluated();
    st.octavesRequested = model.base().octavesRequested();
    if (model.erosion()) {
        st.erosionOctaves = model.erosion()->octavesEvaluated();
        st.erosionOctavesRequested = model.erosion()->octavesRequested();
    }
    return st;
}

/// What every run of a frame shares: inputs, and the outputs the threads add to.
struct FrameFill {
    const Scene& scene;
    const DensityModel& model;
    const IndexBox domain;
    const std::vector<openvdb::Coord>& candidates;
    FilledLeaves& out;
    LeafSink& sink;                                ///< takes the finished leaves (leaf_sink.h)
    std::atomic<uint64_t> erosionVoxels{0}, baseLeaves{0}, baseVoxels{0};
    std::atomic<uint64_t> undecidedVoxels{0}, voxelOctaves{0}, voxelOctavesSaved{0};
    std::atomic<int64_t> noiseNanos{0}, allocNanos{0};
    const FrameProducers& producers;               ///< the channels' producers (grids.h)
    std::vector<std::atomic<int64_t>> producerNanos;  ///< by channel, where its row counts the CPU time
    struct Range {
        float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    };
    tbb::enumerable_thread_specific<Range> range;  ///< the value range, per thread (min/max: any order)
    LookAccumulator look;                          ///< the look figures, leaf by leaf (look_stats.h)
    OctavePlan plan;                               ///< the base noise octave by octave, where enabled

    /// DensityModel::supportEnvelope(threshold), once per frame: the envelope pass tests e >= supportE
    /// instead of evaluating densityBound per slice (1.5% of the 0.005 frame's samples).
    double supportE;

    FrameFill(const Scene& s, const DensityModel& m, const std::vector<openvdb::Coord>& c, FilledLeaves& o, LeafSink& k,
              const FrameProducers& p)
        : scene(s), model(m), domain(domainIndexBox(s)), candidates(c), out(o), sink(k), producers(p),
          producerNanos(o.grids.size()), look(domain), plan(m, s.threshold)
    {
        plan.buildTables(m, domain);
        supportE = m.supportEnvelope(s.threshold);
    }
};

/// A thread's buffers for one run (kept from run to run: no allocation in the loop).
struct RunBuffers {
    static constexpr size_t kMax = size_t(kRunLeaves) * 512;
    std::vector<float> n = std::vector<float>(kMax), m = std::vector<float>(kMax);  ///< base / erosion noise
    std::vector<double> e = std::vector<double>(kMax), d = std::vector<double>(kMax), tmp = std::vector<double>(512);
    std::vector<uint8_t> in = std::vector<uint8_t>(kMax);  ///< inside the domain, for border leaves
    // The octave-wise base noise (OctavePlan), indexed from the stretch's first leaf.
    std::vector<double> limit = std::vector<double>(kMax), sum = std::vector<double>(kMax);
    std::vector<uint8_t> alive = std::vector<uint8_t>(kMax);  ///< undecided and not stopped
    std::vector<float> values = std::vector<float>(kMax);
    std::vector<double> d1 = std::vector<double>(kMax);  ///< the base composition's coverage stage (transfer.h)
    std::vector<double> pts = std::vector<double>(kMax * 4);
};

int64_t nanosSince(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
}

/// One run through the passes, in order: envelope, base noise, erosion, leaves. Leaf l of the run
/// has its 512 values at l * 512 in each buffer (v = 64 x + 8 y + z).
class RunFill {
public:
    RunFill(FrameFill& f, const Run& run, RunBuffers& b) : mF(f), mS(f.scene), mRun(run), mB(b) {}

    void fill()
    {
        envelopePass();
        baseNoisePass();
        if (mF.model.erosion()) erosionPass();
        for (int l = 0; l < mRun.leaves; ++l)
            if (mHoldsDensity[l]) keepLeaf(l);
    }

private:
    const openvdb::Coord& origin(int l) const { return mF.candidates[mRun.first + size_t(l)]; }

    /// Pass "envelope", per leaf: the envelope, and which x slices of the leaf hold a voxel that can
    /// pass the threshold with the noise at its bound (exact per voxel: densityBound is
    /// non-decreasing, so a slice passes iff the bound of its largest envelope does, iff that
    /// envelope is at least FrameFill::supportE; the candidate test bounded the whole leaf by its
    /// bounding box).
    void envelopePass()
    {
        const double vs = mS.voxelSize;
        const bool blobs = mS.shape == ShapeType::Blobs;
        for (int l = 0; l < mRun.leaves; ++l) {
            const openvdb::Coord& c = origin(l);
            const int64_t o[3] = {c.x(), c.y(), c.z()};
            double* e = mB.e.data() + size_t(l) * 512;
            int64_t v0[3], v1[3];
            mWhole[l] = true;
            for (int a = 0; a < 3; ++a) {
                v0[a] = std::max<int64_t>(o[a], mF.domain.lo[size_t(a)]);
                v1[a] = std::min<int64_t>(o[a] + 7, mF.domain.hi[size_t(a)]);
                mWhole[l] = mWhole[l] && v0[a] == o[a] && v1[a] == o[a] + 7;
            }
            uint16_t blobList[kMaxBlobs];
            int blobCount = 0;
            if (blobs) {
                const double wlo[3] = {double(v0[0]) * vs, double(v0[1]) * vs, double(v0[2]) * vs};
                const double whi[3] = {double(v1[0]) * vs, double(v1[1]) * vs, double(v1[2]) * vs};
                blobCount = relevantBlobs(mS, wlo, whi, blobList);
            }
            leafEnvelope(mS, o, blobs ? blobList : nullptr, blobCount, e);
            const uint8_t* inside = nullptr;
            if (!mWhole[l]) {  // a leaf on the domain's border: its voxels outside stay inactive
                uint8_t* in = mB.in.data() + size_t(l) * 512;
                for (int v = 0; v < 512; ++v) {
                    const int64_t idx[3] = {o[0] + (v >> 6), o[1] + ((v >> 3) & 7), o[2] + (v & 7)};
                    bool ok = true;
                    for (int a = 0; a < 3; ++a) ok = ok && idx[a] >= v0[a] && idx[a] <= v1[a];
                    in[v] = ok;
                }
                inside = in;
            }
            double sliceMax[8];
            sliceMaxima(e, inside, sliceMax);
            mSupportSlices[l] = 0;
            for (int x = 0; x < 8; ++x) mSupportSlices[l] |= unsigned(!(sliceMax[x] < mF.supportE)) << x;  // NaN passes, as before
            mSupport[l] = mSupportSlices[l] != 0;
        }
    }

    /// The grid of the stretch of leaves [l, l1), from the first wanted x slice of leaf l to the
    /// last of leaf l1 - 1 (a voxel's value depends on its index only, so trimming the grid changes
    /// no value); sets mSliceLo / mSliceHi, each leaf's evaluated slices.
    noise::GridSpec trimmedGrid(int l, int l1, const unsigned* slices, bool erosion)
    {
        const openvdb::Coord& c = origin(l);
        const int64_t o[3] = {c.x(), c.y(), c.z()};
        const int x0 = lowestSlice(slices[l]), x1 = (l1 - 1 - l) * 8 + highestSlice(slices[l1 - 1]);
        for (int k = l; k < l1; ++k) {
            mSliceLo[k] = k == l ? x0 : 0;
            mSliceHi[k] = k == l1 - 1 ? highestSlice(slices[l1 - 1]) : 7;
        }
        noise::GridSpec g = mF.model.runGrid(o, l1 - l, erosion);
        g.first[0] += x0;
        g.count[0] = x1 - x0 + 1;
        return g;
    }

    /// Pass "base noise": one evalGrid per stretch of leaves with support, then the density without
    /// erosion (an upper bound: erosion only removes density) on the evaluated slices; 0 (inactive)
    /// on the other slices and outside the domain.
    void baseNoisePass()
    {
        const float threshold = float(mS.threshold);
        float* const n = mB.n.data();
        forEachStretch(mSupport, mRun.leaves, [&](int l, int l1) {
            if (mF.plan.enabled) {
                octaveStretch(l, l1);
                return;
            }
            countUndecided(l, l1);
            const noise::GridSpec g = trimmedGrid(l, l1, mSupportSlices, false);
            const auto tn = std::chrono::steady_clock::now();
            noise::evalGrid(mF.model.base(), g, n + size_t(l) * 512 + size_t(mSliceLo[l]) * 64);
            mF.noiseNanos += nanosSince(tn);
            mF.baseLeaves += uint64_t(l1 - l);
            mF.baseVoxels += uint64_t(g.count[0]) * 64u;
            for (int k = l; k < l1; ++k) {
                const size_t off = size_t(k) * 512, v0k = size_t(mSliceLo[k]) * 64, v1k = size_t(mSliceHi[k] + 1) * 64;
                double* d = mB.d.data() + off;
                std::fill(d, d + v0k, 0.0);
                std::fill(d + v1k, d + 512, 0.0);
                mF.model.composeMany(mB.e.data() + off + v0k, n + off + v0k, nullptr, v1k - v0k, d + v0k);
                if (!mWhole[k]) {
                    const uint8_t* in = mB.in.data() + off;
                    for (int v = 0; v < 512; ++v)
                        if (!in[v]) d[v] = 0.0;
                }
                mAboveSlices[k] = slicesAbove(d, threshold);
                mHoldsDensity[k] = mAboveSlices[k] != 0;
            }
        });
    }

    /// alive[u] for the voxels u of the stretch [l, l1) (from leaf l's first voxel): inside the
    /// domain, in a slice with support, and not decided by the envelope (its limit below @a bound,
    /// the noise's largest value plus the margin); returns their count.
    uint64_t undecided(int l, int l1, double bound, const double* limits, uint8_t* alive) const
    {
        uint64_t count = 0;
        for (int k = l; k < l1; ++k)
            count += markUndecided(limits + size_t(k - l) * 512, bound, mWhole[k] ? nullptr : mB.in.data() + size_t(k) * 512,
                                   mSupportSlices[k], alive + size_t(k - l) * 512);
        return count;
    }

    /// The limits of the stretch [l, l1)'s voxels, on each leaf's slices with support (the only
    /// ones read: markUndecided masks the others, and the boxes hold undecided voxels only).
    void limitsOf(int l, int l1, double* limits) const
    {
        const NoiseLimit& lim = mF.plan.limit;
        for (int k = l; k < l1; ++k) {
            if (!mSupportSlices[k]) continue;
            const size_t v0 = size_t(lowestSlice(mSupportSlices[k])) * 64, v1 = size_t(highestSlice(mSupportSlices[k]) + 1) * 64;
            double* out = limits + size_t(k - l) * 512;
            if (lim.constant) std::fill(out + v0, out + v1, lim.value);
            else noiseLimits(lim, mB.e.data() + size_t(k) * 512 + v0, v1 - v0, out + v0);
        }
    }

    /// The undecided voxels' count where the fractal is evaluated whole (no OctavePlan).
    void countUndecided(int l, int l1)
    {
        limitsOf(l, l1, mB.limit.data());
        const double bound = mF.model.base().amplitudeBound() + mF.plan.margin;
        mF.undecidedVoxels += undecided(l, l1, bound, mB.limit.data(), mB.alive.data());
    }

    /// Pass "base noise", octave by octave (OctavePlan) over the stretch [l, l1): per octave, boxes
    /// around the voxels still alive (runs of x slices holding one, each to its y and z extent),
    /// evaluated at the octave's coordinates through their splits (the point path where a split
    /// failed), summed; then the voxels that cannot reach their limit stop.
    void octaveStretch(int l, int l1)
    {
        const OctavePlan& plan = mF.plan;
        double* const lim = mB.limit.data();
        uint8_t* const alive = mB.alive.data();
        limitsOf(l, l1, lim);
        const uint64_t undecidedCount = undecided(l, l1, plan.rest[0] + plan.margin, lim, alive);
        mF.undecidedVoxels += undecidedCount;
        const int K = int(plan.octaves.size());
        const int nx = (l1 - l) * 8;
        const int64_t o[3] = {origin(l).x(), origin(l).y(), origin(l).z()};
        uint64_t saved = 0, evaluated = 0;
        const auto tn = std::chrono::steady_clock::now();
        if (undecidedCount > 0) {
            mF.baseLeaves += uint64_t(l1 - l);
            uint8_t ym[64], zm[64];
            // The y and z extents of the alive voxels per x slice: scanned for the first octave,
            // then each octave's adds give them for the next (addPiece: a slice in no box has none
            // alive, and each box zeroes its slices' before it adds).
            aliveExtents(nx, ym, zm);
            for (int oi = 0; oi < K; ++oi) saved += octaveBoxes(oi, o, nx, ym, zm, evaluated) * uint64_t(K - 1 - oi);
        }
        mF.noiseNanos += nanosSince(tn);
        mF.voxelOctaves += evaluated;
        mF.voxelOctavesSaved += saved;
        composeAlive(l, l1);
    }

    /// Per x slice lx of the stretch (@a nx slices), the rows (bit y) and columns (bit z) holding
    /// an alive voxel (the flags are bytes 0 or 1).
    void aliveExtents(int nx, uint8_t* ym, uint8_t* zm) const
    {
        const uint8_t* const alive = mB.alive.data();
        for (int lx = 0; lx < nx; ++lx) {
            const uint8_t* row = alive + size_t(lx >> 3) * 512 + size_t(lx & 7) * 64;
            uint64_t any = 0;
            unsigned ybits = 0;
            for (int y = 0; y < 8; ++y) {
                uint64_t w;
                std::memcpy(&w, row + y * 8, 8);
                any |= w;
                ybits |= unsigned(w != 0) << y;
            }
            // Byte z's bit 0 to bit z: the product's terms x_z 2^(8z + 56 - 7z) land on
            // bit 56 + z, the others on distinct bits below 56 (no carry) or above 63.
            ym[lx] = uint8_t(ybits);
            zm[lx] = uint8_t((any * 0x0102040810204080ull) >> 56);
        }
    }

    /// Octave @a oi of the stretch whose first voxel is @a o: its boxes evaluated and added, and
    /// the early exit; @a ym, @a zm (the extents per x slice) become the next octave's; the boxes'
    /// voxels are added to @a evaluated.  Returns how many voxels stopped.
    ///
    /// Boxes: runs of x slices holding an alive voxel, each slice to its y and z extent,
    /// consecutive slices in one box while the box has at most kBoxSlack more voxels than the
    /// slices' own extents (the deep inside: one box of whole slices; the rim: a box per few
    /// slices).  The early exit (in addPiece, box by box): partial sum + the rest's bound + margin
    /// <= limit: below the threshold.
    uint64_t octaveBoxes(int oi, const int64_t o[3], int nx, uint8_t* ym, uint8_t* zm, uint64_t& evaluated)
    {
        const OctavePlan& plan = mF.plan;
        const OctavePlan::Octave& octave = plan.octaves[size_t(oi)];
        const double rest = plan.rest[size_t(oi) + 1] + plan.margin;
        uint64_t stopped = 0;
        constexpr double kBoxSlack = 1.04;
        int bx0 = -1, by0 = 0, by1 = 0, bz0 = 0, bz1 = 0;
        uint64_t own = 0;
        auto flush = [&](int bx1) {
            if (bx0 < 0) return;
            std::fill(ym + bx0, ym + bx1, uint8_t(0));  // the slices already read: addPiece ORs the next octave's
            std::fill(zm + bx0, zm + bx1, uint8_t(0));
            stopped += octaveBox(ym, zm, size_t(oi), o, *plan.noises[size_t(oi)], octave, plan.absValue, oi == 0, rest, bx0, bx1, by0, by1,
                                 bz0, bz1);
            const uint64_t box = uint64_t(bx1 - bx0) * uint64_t(by1 - by0) * uint64_t(bz1 - bz0);
            evaluated += box;
            if (oi == 0) mF.baseVoxels += box;
            bx0 = -1;
        };
        for (int lx = 0; lx < nx; ++lx) {
            if (!ym[lx]) {
                flush(lx);
                continue;
            }
            const int y0 = lowestSlice(ym[lx]), y1 = highestSlice(ym[lx]) + 1;
            const int z0 = lowestSlice(zm[lx]), z1 = highestSlice(zm[lx]) + 1;
            const uint64_t area = uint64_t(y1 - y0) * uint64_t(z1 - z0);
            if (bx0 >= 0) {
                const int uy0 = std::min(by0, y0), uy1 = std::max(by1, y1), uz0 = std::min(bz0, z0), uz1 = std::max(bz1, z1);
                const uint64_t merged = uint64_t(lx + 1 - bx0) * uint64_t(uy1 - uy0) * uint64_t(uz1 - uz0);
                if (double(merged) <= kBoxSlack * double(own + area)) {
                    by0 = uy0, by1 = uy1, bz0 = uz0, bz1 = uz1;
                    own += area;
                    continue;
                }
                flush(lx);
            }
            bx0 = lx, by0 = y0, by1 = y1, bz0 = z0, bz1 = z1;
            own = area;
        }
        flush(nx);
        return stopped;
    }

    /// After the octaves of the stretch [l, l1): per leaf, the density without erosion on the
    /// slices with support; 0 (inactive) wherever the voxel is not alive: outside the domain,
    /// decided by the envelope, or stopped early.  Composed only from the first x slice holding an
    /// alive voxel to the last (a dead voxel's density is 0 whatever the composition gives).
    void composeAlive(int l, int l1)
    {
        const size_t off0 = size_t(l) * 512;
        const double* const sum = mB.sum.data();
        const uint8_t* const alive = mB.alive.data();
        float* const n = mB.n.data() + off0;
        for (int k = l; k < l1; ++k) {
            const size_t off = size_t(k) * 512;
            const uint8_t* a = alive + (off - off0);
            double* d = mB.d.data() + off;
            const unsigned aliveSlices = slicesHolding(a);
            if (!aliveSlices) {
                std::fill(d, d + 512, 0.0);
                mAboveSlices[k] = 0;
                mHoldsDensity[k] = false;
                continue;
            }
            const size_t v0k = size_t(lowestSlice(aliveSlices)) * 64, v1k = size_t(highestSlice(aliveSlices) + 1) * 64;
            // The base noise where alive, 0 where dead, on these slices only: the composition here
            // and the erosion's select (float(d) > threshold: alive) use no other value of n.
            aliveNoise(sum + (off - off0) + v0k, a + v0k, v1k - v0k, n + (off - off0) + v0k);
            std::fill(d, d + v0k, 0.0);
            std::fill(d + v1k, d + 512, 0.0);
            if (mF.model.erosion()) {  // the coverage stage kept for the erosion's composition
                mF.model.composeManyKeep(mB.e.data() + off + v0k, mB.n.data() + off + v0k, v1k - v0k, d + v0k, mB.d1.data() + off + v0k);
                mKeptLo[k] = int(v0k);
                mKeptHi[k] = int(v1k);
            } else {
                mF.model.composeMany(mB.e.data() + off + v0k, mB.n.data() + off + v0k, nullptr, v1k - v0k, d + v0k);
            }
            zeroDead(a + v0k, v1k - v0k, d + v0k);
            mAboveSlices[k] = slicesAbove(d, float(mS.threshold));
            mHoldsDensity[k] = mAboveSlices[k] != 0;
        }
    }

    /// One octave (index @a ok of the plan) of the base noise over the box [x0, x1) x [y0, y1) x
    /// [z0, z1) of the stretch whose first voxel is @a o, added to the sums (@a init: the first
    /// octave, sum = 0 + w v), and the early exit of its voxels (@a rest); returns how many stopped.
    unsigned octaveBox(uint8_t* ym, uint8_t* zm, size_t ok, const int64_t o[3], const noise::Noise& noiseFn, const OctavePlan::Octave& oc, bool absValue,
                       bool init, double rest, int x0, int x1, int y0, int y1, int z0, int z1)
    {
        const OctavePlan& plan = mF.plan;
        const std::array<OctavePlan::AxisTable, 3>& ax = plan.axes[ok];
        const int dims = plan.dims;
        const int cx = x1 - x0, cy = y1 - y0, cz = z1 - z0;
        float* const vals = mB.values.data();
        unsigned stopped = 0;
        auto add = [&](const float* v) {
            const PieceAdd p{mB.sum.data(), mB.limit.data(), mB.alive.data(), ym, zm, x0, y0, z0, cx, cy, cz, oc.weight, rest, absValue, init};
            stopped += plan.add512 ? addPiece512(p, v) : addPiece(p, v);
        };
        if (plan.split[ok]) {  // the frame's splits of these coordinates: the box in one call
            const std::array<noise::AxisSplits, 4>& sp = plan.splits[ok];
            const noise::AxisSplits* axp[4] = {&sp[0], &sp[1], &sp[2], &sp[3]};
            const int begin[4] = {int(o[0] + x0 - ax[0].lo), int(o[1] + y0 - ax[1].lo), int(o[2] + z0 - ax[2].lo), 0};
            const int count[3] = {cx, cy, cz};
            if (noise::evalGridSplit(noiseFn, axp, begin, count, vals)) {
                add(vals);
                return stopped;
            }
        }
        // The point path, at the same coordinates (a coordinate some split did not take).
        const double* qx = ax[0].q.data() + (o[0] + x0 - ax[0].lo);
        const double* qy = ax[1].q.data() + (o[1] + y0 - ax[1].lo);
        const double* qz = ax[2].q.data() + (o[2] + z0 - ax[2].lo);
        size_t m = 0;
        for (int i = 0; i < cx; ++i)
            for (int j = 0; j < cy; ++j)
                for (int kz = 0; kz < cz; ++kz, ++m) {
                    double* p = mB.pts.data() + m * size_t(dims);
                    p[0] = qx[i];
                    p[1] = qy[j];
                    p[2] = qz[kz];
                    if (dims == 4) p[3] = plan.qw[ok];
                }
        noise::evalPoints(noiseFn, mB.pts.data(), m, vals);
        add(vals);
        return stopped;
    }

    /// Pass "erosion": the erosion noise, one evalGrid per stretch of leaves that still hold
    /// density, from the first slice above the threshold to the last (no voxel outside needs it),
    /// applied where the voxel is above the threshold without it.
    void erosionPass()
    {
        const float threshold = float(mS.threshold);
        float* const n = mB.n.data();
        float* const m = mB.m.data();
        forEachStretch(mHoldsDensity, mRun.leaves, [&](int l, int l1) {
            const noise::GridSpec g = trimmedGrid(l, l1, mAboveSlices, true);
            const auto tn = std::chrono::steady_clock::now();
            noise::evalGrid(*mF.model.erosion(), g, m + size_t(l) * 512 + size_t(mSliceLo[l]) * 64);
            mF.noiseNanos += nanosSince(tn);
            mF.erosionVoxels += uint64_t(g.count[0]) * 64u;
            for (int k = l; k < l1; ++k) {
                // Composed from the leaf's first slice above the threshold to its last (the grid
                // spans whole leaves between the stretch's ends): no other voxel takes the erosion.
                const size_t off = size_t(k) * 512, v0k = size_t(lowestSlice(mAboveSlices[k])) * 64,
                             v1k = size_t(highestSlice(mAboveSlices[k]) + 1) * 64;
                // Where the base composition kept the coverage stage of these voxels (the same e
                // and n: the base noise pass wrote both), only the erosion's rest is left.
                if (int(v0k) >= mKeptLo[k] && int(v1k) <= mKeptHi[k])
                    mF.model.composeEroded(mB.d1.data() + off + v0k, m + off + v0k, v1k - v0k, mB.tmp.data());
                else
                    mF.model.composeMany(mB.e.data() + off + v0k, n + off + v0k, m + off + v0k, v1k - v0k, mB.tmp.data());
                applyErosion(mB.d.data() + off + v0k, mB.tmp.data(), float(threshold), v1k - v0k);
            }
        });
    }

    /// Pass "leaves": leaf l's values (0, the background, where inactive) and active mask, and
    /// when a voxel is active, a leaf of each channel on them (keepChannel); the frame's value range.
    void keepLeaf(int l)
    {
        const size_t li = mRun.first + size_t(l);
        const double* d = mB.d.data() + size_t(l) * 512;
        alignas(64) float values[512];
        alignas(64) uint8_t on[512];
        leafValues(d, float(mS.threshold), values, on);
        uint64_t words[8];
        uint64_t any = 0, all = ~uint64_t(0);
        for (int w = 0; w < 8; ++w) {
            words[w] = packFlags(on + w * 64);
            any |= words[w];
            all &= words[w];
        }
        if (!any) return;
        const float leafMax = addToRange(values, on);
        mF.look.addLeaf(origin(l), values, on, leafMax);  // activeMax(values, on) is activeRange's hi
        const LeafInput in{origin(l), words, values, mB.e.data() + size_t(l) * 512};
        for (size_t c = 0; c < mF.out.grids.size(); ++c) keepChannel(c, li, in, all == ~uint64_t(0));
    }

    /// Channel @a c's leaf of candidate @a li from its producer: where the sink takes leaf bytes,
    /// the bytes to the sink (made on this thread) and a leaf without values, or the tile
    /// tools::prune would make of a @a full leaf of one value; else the leaf with its values.
    void keepChannel(size_t c, size_t li, const LeafInput& in, bool full)
    {
        ChannelLeaves& g = mF.out.grids[c];
        const GridChannel& ch = *g.channel;
        const auto tp = std::chrono::steady_clock::now();
        alignas(64) float buffer[3 * 512];
        const float* v = ch.produce(mF.producers, in, buffer);
        if (ch.cpuSeconds) mF.producerNanos[c] += nanosSince(tp);
        withLeafType(ch.type, [&](auto* type) {
            using LeafT = std::remove_pointer_t<decltype(type)>;
            using ValueT = typename LeafT::ValueType;
            typename LeafT::NodeMaskType mask;
            for (int w = 0; w < 8; ++w) mask.template getWord<uint64_t>(openvdb::Index(w)) = in.mask[w];
            std::unique_ptr<LeafT>& leaf = g.template leaves<LeafT>()[li];
            if (mF.out.valuesDropped) {
                if (ch.tiles && full && constantLeaf(v)) {
                    g.tile[li] = v[0];
                    return;
                }
                g.bytes[li] = mF.sink.leafBytes(in.mask, v, components(ch.type));
                leaf = std::make_unique<LeafT>(openvdb::PartialCreate(), in.origin, openvdb::zeroVal<ValueT>(), false);
            } else {
                const auto ta = std::chrono::steady_clock::now();
                leaf = std::make_unique<LeafT>(in.origin, openvdb::zeroVal<ValueT>(), false);  // allocation and first touch of the buffer
                mF.allocNanos += nanosSince(ta);
                static_assert(sizeof(ValueT) % sizeof(float) == 0);
                std::memcpy(reinterpret_cast<float*>(leaf->buffer().data()), v, LeafT::SIZE * sizeof(ValueT));
            }
            leaf->setValueMask(mask);
        });
    }

    /// The leaf's value range into the thread's; returns the leaf's largest active value.
    float addToRange(const float* values, const uint8_t* on)
    {
        float vlo, vhi;
        activeRange(values, on, vlo, vhi);
        FrameFill::Range& acc = mF.range.local();
        acc.lo = std::min(acc.lo, vlo);
        acc.hi = std::max(acc.hi, vhi);
        return vhi;
    }

    FrameFill& mF;
    const Scene& mS;
    const Run& mRun;
    RunBuffers& mB;
    bool mSupport[kRunLeaves] = {}, mWhole[kRunLeaves] = {}, mHoldsDensity[kRunLeaves] = {};
    unsigned mSupportSlices[kRunLeaves] = {}, mAboveSlices[kRunLeaves] = {};
    int mSliceLo[kRunLeaves] = {}, mSliceHi[kRunLeaves] = {};
    int mKeptLo[kRunLeaves] = {}, mKeptHi[kRunLeaves] = {};  ///< the voxels [lo, hi) of a leaf whose d1 is kept (none: lo = hi)
};

/// Pass "statistics": the threads' counters and value ranges into the frame's summary.
void collectStatistics(FrameFill& f, FilledLeaves& out)
{
    FrameStats& st = out.stats;
    st.erosionVoxels = f.erosionVoxels.load();
    st.undecidedVoxels = f.undecidedVoxels.load();
    st.voxelOctaves = f.voxelOctaves.load();
    st.voxelOctavesSaved = f.voxelOctavesSaved.load();
    st.leavesEvaluated = f.baseLeaves.load();
    st.voxelsEvaluated = f.baseVoxels.load();
    st.noiseCpuSeconds = double(f.noiseNanos.load()) * 1e-9;
    st.allocCpuSeconds = double(f.allocNanos.load()) * 1e-9;
    for (size_t c = 0; c < out.grids.size(); ++c)
        if (out.grids[c].channel->cpuSeconds) st.*(out.grids[c].channel->cpuSeconds) = double(f.producerNanos[c].load()) * 1e-9;
    for (const FrameFill::Range& acc : f.range) {  // what tools::minMax of the tree gives, from the leaf loop
        out.minValue = std::min(out.minValue, acc.lo);
        out.maxValue = std::max(out.maxValue, acc.hi);
    }
    f.look.finish(out.maxValue, st);
}


/// Calls a FillProgress from the fill's threads: one at a time (a thread that finds another
/// reporting goes on filling) and at most every 0.25 s.
class ProgressTicker {
public:
    ProgressTicker(const FillProgress* p, int frame, uint64_t total) : mP(p && p->report ? p : nullptr), mFrame(frame), mTotal(total) {}
    void add(uint64_t leaves)
    {
        if (!mP) return;
        const uint64_t done = mDone.fetch_add(leaves) + leaves;
        const double t = seconds(mStart);
        if (t < mP->after || t < mNext.load(std::memory_order_relaxed)) return;
        std::unique_lock<std::mutex> lock(mMutex, std::try_to_lock);
        if (!lock.owns_lock() || t < mNext.load()) return;
        mNext = t + 0.25;
        mP->report(mFrame, done, mTotal, t);
    }

private:
    const FillProgress* mP;
    int mFrame;
    uint64_t mTotal;
    std::atomic<uint64_t> mDone{0};
    std::atomic<double> mNext{0.0};
    std::mutex mMutex;
    std::chrono::steady_clock::time_point mStart = std::chrono::steady_clock::now();
};

}  // namespace

FilledLeaves fillLeaves(const Scene& s, int frame, const Tile& tile, LeafSink& sink, const FillProgress* progress)
{
    initOpenVdb();
    const auto t0 = std::chrono::steady_clock::now();
    const DensityModel model(s, frame);
    FilledLeaves out;
    out.stats = frameHeader(s, model, frame);
    std::vector<openvdb::Coord> candidates = candidateLeaves(s, model, tile, out.stats.leavesTested);
    out.valuesDropped = sink.takesBytes();
    out.streamed = out.valuesDropped && sink.streams();
    std::vector<Run> runs;
    std::vector<Batch> batches;
    if (out.streamed) batches = treeBatches(candidates, runs);
    else runs = leafRuns(candidates);
    for (const GridChannel* c : channelsOf(s)) {
        ChannelLeaves& g = out.grids.emplace_back();
        g.channel = c;
        withLeafType(c->type, [&](auto* type) { g.leaves<std::remove_pointer_t<decltype(type)>>().resize(candidates.size()); });
        if (!out.valuesDropped) continue;
        g.bytes.resize(candidates.size());
        if (c->tiles) g.tile.assign(candidates.size(), std::numeric_limits<float>::quiet_NaN());
    }
    const FrameProducers producers(s, frame, out.stats);
    FrameFill f(s, model, candidates, out, sink, producers);
    ProgressTicker ticker(progress, frame, candidates.size());
    auto fillRuns = [&](size_t r0, size_t r1) {
        tbb::parallel_for(tbb::blocked_range<size_t>(r0, r1, 1), [&](const tbb::blocked_range<size_t>& r) {
            thread_local RunBuffers buffers;
            for (size_t ri = r.begin(); ri != r.end(); ++ri) {
                RunFill(f, runs[ri], buffers).fill();
                ticker.add(uint64_t(runs[ri].leaves));
            }
        });
    };
    try {
        if (!out.streamed) {
            fillRuns(0, runs.size());
        } else {
            // Batch by batch in tree order: the sink may pass a batch's leaves on (to the file)
            // while the next batch is filled.
            for (const Batch& b : batches) {
                fillRuns(b.runFirst, b.runLast);
                sink.batchFilled(out, b.treeOrder);
            }
        }
        sink.leavesFilled(out);
    } catch (...) {
        sink.fillFailed();  // nothing of the sink's may still work on out or batches
        throw;
    }
    collectStatistics(f, out);
    if (out.valuesDropped) out.candidateOrigins = std::move(candidates);
    out.stats.fillSeconds = seconds(t0);
    return out;
}

}  // namespace voxnoise::volumes::detail
