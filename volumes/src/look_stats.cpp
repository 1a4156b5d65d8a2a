/// @file look_stats.cpp  The three look figures of a frame (look_stats.h), from the fill's leaves as they are made.
#include "look_stats.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace voxnoise::volumes {

namespace {
constexpr float kBoundaryDensity = 1e-3f, kTopBand = 1e-3f;
constexpr size_t kPruneAt = size_t(1) << 20;

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VOXNOISE_LOOK_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define VOXNOISE_LOOK_CLONES
#endif

/// The largest active value of a leaf (-inf where none is active), in 16 lanes kept apart so that
/// it vectorises: the active values are densities above the threshold (finite, > 0), whose
/// largest is the same in any order.
VOXNOISE_LOOK_CLONES float activeMax(const float* values, const uint8_t* on)
{
    constexpr float kNone = -std::numeric_limits<float>::infinity();
    float m[16];
    for (float& x : m) x = kNone;
    for (int v = 0; v < 512; v += 16)
        for (int k = 0; k < 16; ++k) {
            const float y = on[v + k] ? values[v + k] : kNone;
            m[k] = m[k] < y ? y : m[k];
        }
    float r = kNone;
    for (float y : m) r = r < y ? y : r;
    return r;
}

/// Bit g set where group g of 16 voxels holds an active value at or above @a near.
VOXNOISE_LOOK_CLONES uint32_t groupsAtOrAbove(const float* values, const uint8_t* on, float near)
{
    uint32_t bits = 0;
    for (int g = 0; g < 32; ++g) {
        int n = 0;
        for (int k = 0; k < 16; ++k) n += on[g * 16 + k] && values[g * 16 + k] >= near ? 1 : 0;
        bits |= uint32_t(n > 0) << g;
    }
    return bits;
}
}  // namespace

LookAccumulator::LookAccumulator(const IndexBox& domain) : mDomain(domain)
{
    mNx = domain.hi[0] - domain.lo[0] + 1;
    mNy = domain.hi[1] - domain.lo[1] + 1;
    // 256 Mi columns at most (a byte each); beyond that the outline is not mapped.
    mMapOutline = mNx > 0 && mNy > 0 && double(mNx) * double(mNy) <= double(1 << 28);
    if (mMapOutline) mColumn.reset(new std::atomic<uint8_t>[size_t(mNx * mNy)]());
}

void LookAccumulator::addLeaf(const openvdb::Coord& origin, const float* values, const uint8_t* on)
{
    addLeaf(origin, values, on, activeMax(values, on));
}

void LookAccumulator::addLeaf(const openvdb::Coord& origin, const float* values, const uint8_t* on, float leafMax)
{
    if (!(leafMax > -std::numeric_limits<float>::infinity())) return;  // nothing active
    Local& local = mLocal.local();
    // The same three sums as voxel by voxel, cheaper: the values near the top by a branch-light
    // scan, and only in a leaf whose largest value can still be near the frame's top; the faces
    // only in a leaf that has a voxel on one; the columns from the leaf's 64 (x, y) rows of 8 flags
    // (a row holds an active voxel iff its 8 bytes are not all 0).
    // finish counts x >= max - kTopBand over the frame's max, which is at least this thread's:
    // float subtraction is monotonic, so a leaf with leafMax < local.max - kTopBand has no value
    // that counts (groupsAtOrAbove was 1.7% of the 0.005 frame's samples; most leaves skip it).
    if (!(leafMax < local.max - kTopBand)) {
        const float near = leafMax - kTopBand;
        for (uint32_t groups = groupsAtOrAbove(values, on, near); groups; groups &= groups - 1)  // in voxel order
            for (int v = __builtin_ctz(groups) * 16, e = v + 16; v < e; ++v)
                if (on[v] && values[v] >= near) local.nearTop.push_back(values[v]);
    }
    local.max = std::max(local.max, leafMax);
    const int64_t o[3] = {int64_t(origin.x()), int64_t(origin.y()), int64_t(origin.z())};
    bool touches = false;
    for (int a = 0; a < 3; ++a) {
        const int64_t lo = mDomain.lo[size_t(a)], hi = mDomain.hi[size_t(a)];
        touches = touches || (lo >= o[a] && lo <= o[a] + 7) || (hi >= o[a] && hi <= o[a] + 7);
    }
    if (touches) {
        for (int v = 0; v < 512; ++v) {
            if (!on[v]) continue;
            const int64_t c[3] = {o[0] + (v >> 6), o[1] + ((v >> 3) & 7), o[2] + (v & 7)};
            bool face = false;
            for (int a = 0; a < 3; ++a) face = face || c[a] == mDomain.lo[size_t(a)] || c[a] == mDomain.hi[size_t(a)];
            local.boundary += face && values[v] > kBoundaryDensity ? 1 : 0;
        }
    }
    if (mMapOutline) {
        for (int r = 0; r < 64; ++r) {  // r = 8 x + y
            uint64_t row;
            std::memcpy(&row, on + r * 8, 8);
            if (!row) continue;
            const int64_t x = o[0] + (r >> 3) - mDomain.lo[0], y = o[1] + (r & 7) - mDomain.lo[1];
            if (x < 0 || x >= mNx || y < 0 || y >= mNy) continue;  // the fill keeps to the domain
            // A column already marked is only read: no store moves its cache line between threads.
            std::atomic<uint8_t>& col = mColumn[size_t(x * mNy + y)];
            if (!col.load(std::memory_order_relaxed)) col.store(1, std::memory_order_relaxed);
        }
    }
    if (local.nearTop.size() > kPruneAt) {
        const float keep = local.max - kTopBand;  // the frame's top is at least this thread's
        local.nearTop.erase(std::remove_if(local.nearTop.begin(), local.nearTop.end(), [&](float x) { return x < keep; }),
                            local.nearTop.end());
    }
}

void LookAccumulator::finish(float maxValue, FrameStats& st)
{
    const float top = maxValue - kTopBand;
    uint64_t atTop = 0, boundary = 0;
    for (const Local& l : mLocal) {
        boundary += l.boundary;
        for (float x : l.nearTop) atTop += x >= top ? 1 : 0;
    }
    st.maxValueVoxels = atTop;
    st.boundaryVoxels = boundary;
    st.outlineCover = -1;
    if (!mMapOutline || !(maxValue > -std::numeric_limits<float>::infinity())) return;
    int64_t x0 = mNx, x1 = -1, y0 = mNy, y1 = -1;
    uint64_t covered = 0;
    for (int64_t x = 0; x < mNx; ++x)
        for (int64_t y = 0; y < mNy; ++y)
            if (mColumn[size_t(x * mNy + y)].load(std::memory_order_relaxed)) {
                ++covered;
                x0 = std::min(x0, x);
                x1 = std::max(x1, x);
                y0 = std::min(y0, y);
                y1 = std::max(y1, y);
            }
    st.outlineCover = double(covered) / (double(x1 - x0 + 1) * double(y1 - y0 + 1));
}

}  // namespace voxnoise::volumes
