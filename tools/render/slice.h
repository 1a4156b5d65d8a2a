/// @file slice.h  Axis-aligned slices of a VDB grid: exact float EXR, or a colour-mapped PNG with a scale.
#pragma once

#include <string>

namespace voxnoise::render {

struct SliceRequest {
    std::string input, output, grid = "density";
    char axis = 'z';          ///< 'x', 'y' or 'z'
    bool byIndex = false;     ///< index given (true) or world coordinate (false)
    int index = 0;
    double world = 0.0;
};

/// Writes the slice; returns the index K that was cut.  PNG needs no display (no GL): the colour
/// bar and the world-coordinate labels are composed on the CPU with VTK's FreeType text renderer.
/// EXR: one FLOAT channel "Y"; data window = the slice's index-space window over the grid's active
/// bounding box; pixel (x, y) holds voxel (x, y, K) for z, (K, x, y) for x, (x, K, y) for y.
int writeSlice(const SliceRequest& req);

}  // namespace voxnoise::render
