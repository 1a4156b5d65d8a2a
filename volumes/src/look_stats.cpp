/// @file look_stats.cpp  The three look figures of a frame (look_stats.h), from the fill's leaves as they are made.
#include "look_stats.h"

#include <algorithm>
#include <limits>

namespace voxnoise::volumes {

namespace {
constexpr float kBoundaryDensity = 1e-3f, kTopBand = 1e-3f;
constexpr size_t kPruneAt = size_t(1) << 20;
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
    float leafMax = -std::numeric_limits<float>::infinity();
    for (int v = 0; v < 512; ++v) leafMax = on[v] && leafMax < values[v] ? values[v] : leafMax;
    if (!(leafMax > -std::numeric_limits<float>::infinity())) return;  // nothing active
    Local& local = mLocal.local();
    local.max = std::max(local.max, leafMax);
    const float near = leafMax - kTopBand;
    for (int v = 0; v < 512; ++v) {
        if (!on[v]) continue;
        const float value = values[v];
        const int64_t c[3] = {int64_t(origin.x()) + (v >> 6), int64_t(origin.y()) + ((v >> 3) & 7), int64_t(origin.z()) + (v & 7)};
        bool face = false;
        for (int a = 0; a < 3; ++a) face = face || c[a] == mDomain.lo[size_t(a)] || c[a] == mDomain.hi[size_t(a)];
        local.boundary += face && value > kBoundaryDensity ? 1 : 0;
        if (value >= near) local.nearTop.push_back(value);
        const int64_t x = c[0] - mDomain.lo[0], y = c[1] - mDomain.lo[1];
        if (mMapOutline && x >= 0 && x < mNx && y >= 0 && y < mNy)  // the fill keeps to the domain
            mColumn[size_t(x * mNy + y)].store(1, std::memory_order_relaxed);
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
