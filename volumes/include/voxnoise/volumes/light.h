/// @file light.h  The sun's transmittance through a cloud (Beer-Lambert along the sun direction), baked on the cloud's voxels for a lit preview and a `light` grid.
///
/// T(x) = exp(-extinction * integral of density from x towards the sun), with the integral taken by
/// the midpoint rule in steps of one sample along the sun direction, density trilinear between the
/// samples and 0 outside the active box (where a fog grid is 0).  Each voxel's march is its own, so
/// the bake is the same for any thread count.  Like Houdini's Cloud Light, the result is a grid that
/// a shader multiplies the sun's colour by (`voxnoise render --sun`).  No OpenVDB type here.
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
    uint64_t litVoxels = 0;  ///< samples with density > 0: those baked
    uint64_t steps = 0;      ///< density lookups (trilinear) of all marches
    double seconds = 0;      ///< wall clock of the bake
};

/// T per sample of @a volume (the same order as volume.values), baked where the density is above 0;
/// 1 elsewhere (no density to shade there).  A march stops when T falls below 1e-6 (exp(-13.8)).
std::vector<float> bakeTransmittance(const DenseVolume& volume, const SunLight& sun, LightBakeStats* stats = nullptr);

/// Writes a .vdb holding one fog grid `light` (T on the samples with density > 0, active there) on
/// @a volume's lattice (voxel size = volume.spacing), through an io::AtomicFile.  Throws io::IoError
/// naming @a path when the write fails.
void writeLightGrid(const std::string& path, const DenseVolume& volume, const std::vector<float>& light);

}  // namespace voxnoise::volumes
