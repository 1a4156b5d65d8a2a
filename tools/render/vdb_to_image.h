/// @file vdb_to_image.h  Float grids of .vdb files into vtkImageData (Debian's VTK has no VDB reader).
#pragma once

#include <voxnoise/volumes/light.h>

#include <vtkSmartPointer.h>

#include <array>
#include <cstdint>
#include <string>

class vtkImageData;

namespace voxnoise::render {

/// A float grid read from a .vdb file, with what the pictures need to know about it.
struct LoadedGrid {
    vtkSmartPointer<vtkImageData> image;  ///< point data "values", one point per (downsampled) voxel
    std::array<int, 3> indexMin{}, indexMax{};  ///< active index bounding box (inclusive) of the full grid
    double voxelSize = 1.0;                 ///< world size of one full-resolution voxel
    int stride = 1;                         ///< downsampling factor used for image
    float minValue = 0, maxValue = 0;       ///< over the active voxels
    uint64_t activeVoxels = 0;
    bool lit = false;                 ///< two components per point: the sun's transmittance, then the density
    volumes::LightBakeStats bake;     ///< when lit
};

/// How loadGrid lights the grid: the sun, and where to write the baked `light` grid ("" = nowhere).
struct LightRequest {
    volumes::SunLight sun;
    std::string lightGridPath;
};

/// Read grid @a gridName of @a path into an image of at most @a maxVoxels points, box-filtered by an
/// integer stride when the active bounding box is larger.  Reads through volumes::readDenseVolume:
/// io::InputError (exit 2) naming the file when it is missing or damaged, and naming the grids it
/// has when the grid is missing or not a float grid.
/// With @a light, the sun's transmittance is baked on the (downsampled) samples
/// (volumes::bakeTransmittance) and the image holds it as component 0, the density as component 1.
LoadedGrid loadGrid(const std::string& path, const std::string& gridName, uint64_t maxVoxels,
                    const LightRequest* light = nullptr);

}  // namespace voxnoise::render
