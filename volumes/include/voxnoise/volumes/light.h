/// @file light.h  The sun's transmittance through a cloud (Beer-Lambert along the sun direction), baked through the sparse grid on the cloud's voxels and their shadowed neighbours, for a lit preview and a `light` grid.
///
/// T(x) = exp(-extinction * integral of density from x towards the sun), with the integral taken by
/// the midpoint rule in steps of one voxel along the sun direction, density trilinear between the
/// voxels and 0 where the grid has no active voxel.  T is baked on the active voxels and on the
/// one-voxel shell around them (the neighbours a trilinear lookup of T at the cloud's edge touches;
/// those in the cloud's shadow get their shadow, not 1).  Each voxel's march is its own, through an
/// OpenVDB tree: a leaf-level DDA over the active topology dilated by one voxel
/// (openvdb::tools::dilateActiveValues) skips the empty space between the pieces of a cloud, so the cost
/// is proportional to the active voxels times their optical path through the cloud, never to the
/// bounding box.  The bake is the same for any thread count.  Like Houdini's Cloud Light, the result
/// is a grid that a shader multiplies the sun's colour by (`voxnoise render --sun`).  No OpenVDB type
/// here.
#pragma once

#include <voxnoise/volumes/grid_io.h>

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::volumes {

struct SunLight {
    double azimuth = 300;    ///< degrees around z from -y, as the render camera's azimuth
    double elevation = 35;   ///< degrees above the xy plane
    double extinction = 2;   ///< per metre at density 1 (optical depth = extinction * density * distance)
};

/// Unit vector from the cloud towards the sun (Z up): (cos el sin az, -cos el cos az, sin el).
void sunDirection(const SunLight& sun, double dir[3]);

struct LightBakeStats {
    uint64_t litVoxels = 0;    ///< active voxels with density > 0
    uint64_t shellVoxels = 0;  ///< baked voxels without density: the one-voxel shell around the cloud
    uint64_t steps = 0;        ///< density lookups (trilinear) of all marches
    double seconds = 0;        ///< wall clock of the bake (grids built, marches; not the file read or write)
    uint64_t memoryBytes = 0;  ///< the bake's own trees (light values + the marching mask), Tree::memUsage
};

/// T per sample of @a volume (the same order as volume.values), baked through a sparse grid whose
/// active voxels are the samples with density > 0: T on those and on their one-sample shell inside
/// the array, 1 elsewhere.  A march stops when T falls below 1e-6 (exp(-13.8)).  On the samples
/// with density it gives the bits of a march over the dense array (tests/volumes/test_light.cpp).
std::vector<float> bakeTransmittance(const DenseVolume& volume, const SunLight& sun, LightBakeStats* stats = nullptr);

/// Writes a .vdb holding one fog grid `light` (T on the samples with density > 0, active there) on
/// @a volume's lattice (voxel size = volume.spacing), through an io::AtomicFile.  Throws io::IoError
/// naming @a path when the write fails.
void writeLightGrid(const std::string& path, const DenseVolume& volume, const std::vector<float>& light);

/// The full-resolution bake, file to file: reads float grid @a grid of @a densityPath (through
/// grid_io's checked reader), bakes T on its active voxels and their shell at the grid's own voxels
/// (extinction x voxel size per step), and writes the fog grid `light` (same transform, active on
/// the baked voxels) to @a lightPath through an io::AtomicFile.  io::InputError for a bad file, a
/// missing or non-float grid, or a non-uniform or non-axis-aligned transform; io::IoError when the
/// write fails.
LightBakeStats bakeLightGrid(const std::string& densityPath, const std::string& grid, const SunLight& sun,
                             const std::string& lightPath);

}  // namespace voxnoise::volumes
