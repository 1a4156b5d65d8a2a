/// @file look_stats.h  What a frame looks like, in three numbers: the share of voxels at the top value, density on the domain boundary, the outline seen from above.
#pragma once

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/openvdb.h>

namespace voxnoise::volumes {

/// Fills st.maxValueVoxels, st.boundaryVoxels and st.outlineCover from the density grid:
/// - active voxels within 1e-3 of st.maxValue (a plateau of clamped density counts them all);
/// - active voxels on the faces of @a domain with a value above 1e-3 (the domain box cutting the cloud);
/// - the columns (x, y) holding an active voxel over the area of their bounding rectangle (a slab
///   of straight edges gives 1).  outlineCover is -1 when the domain's xy extent is too large to map.
void lookStatistics(const openvdb::FloatGrid& density, const IndexBox& domain, FrameStats& st);

}  // namespace voxnoise::volumes
