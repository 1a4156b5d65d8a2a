/// @file look_stats.cpp  The three look figures of a frame (look_stats.h), from the density grid's active voxels.
#include "look_stats.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace voxnoise::volumes {

void lookStatistics(const openvdb::FloatGrid& density, const IndexBox& domain, FrameStats& st)
{
    constexpr float kBoundaryDensity = 1e-3f, kTopBand = 1e-3f;
    const float top = float(st.maxValue) - kTopBand;
    const int64_t nx = domain.hi[0] - domain.lo[0] + 1, ny = domain.hi[1] - domain.lo[1] + 1;
    // 256 Mi columns at most (a byte each); beyond that the outline is not mapped.
    const bool mapOutline = nx > 0 && ny > 0 && double(nx) * double(ny) <= double(1 << 28);
    std::vector<uint8_t> column(mapOutline ? size_t(nx * ny) : 0);
    uint64_t atTop = 0, boundary = 0;
    for (auto leaf = density.tree().cbeginLeaf(); leaf; ++leaf)
        for (auto it = leaf->cbeginValueOn(); it; ++it) {
            const float v = *it;
            const openvdb::Coord c = it.getCoord();
            atTop += v >= top ? 1 : 0;
            bool face = false;
            for (int a = 0; a < 3; ++a) face = face || c[a] == domain.lo[size_t(a)] || c[a] == domain.hi[size_t(a)];
            boundary += face && v > kBoundaryDensity ? 1 : 0;
            const int64_t x = c.x() - domain.lo[0], y = c.y() - domain.lo[1];
            if (mapOutline && x >= 0 && x < nx && y >= 0 && y < ny) column[size_t(x * ny + y)] = 1;  // the fill keeps to the domain
        }
    st.maxValueVoxels = atTop;
    st.boundaryVoxels = boundary;
    st.outlineCover = -1;
    if (!mapOutline || st.activeVoxels == 0) return;
    int64_t x0 = nx, x1 = -1, y0 = ny, y1 = -1;
    uint64_t covered = 0;
    for (int64_t x = 0; x < nx; ++x)
        for (int64_t y = 0; y < ny; ++y)
            if (column[size_t(x * ny + y)]) {
                ++covered;
                x0 = std::min(x0, x);
                x1 = std::max(x1, x);
                y0 = std::min(y0, y);
                y1 = std::max(y1, y);
            }
    st.outlineCover = double(covered) / (double(x1 - x0 + 1) * double(y1 - y0 + 1));
}

}  // namespace voxnoise::volumes
