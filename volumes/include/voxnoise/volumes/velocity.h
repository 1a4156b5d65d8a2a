/// @file velocity.h  The `velocity` grid: curl noise (divergence-free by construction) for motion blur.
///
/// Bridson, Hourihan and Nordenstam, "Curl-Noise for Procedural Fluid Flow" (SIGGRAPH 2007): the
/// curl of a vector potential psi has zero divergence identically (div curl = 0), so a velocity
/// taken as curl psi neither sources nor sinks the medium; with psi made of three unrelated noise
/// fields the flow swirls at the scale of the noise.  Here
///
///     psi_c(x) = (scale / Fv) * N(q_c(x)),   q_c(x) = (x - wind * t) * Fv + o + kVelocityOffset[c]   (c = x, y, z)
///     w        = o_w + kVelocityOffset[c][3] + evolutionUsed * t                                      (4D, animated)
///     v(x)     = wind + curl_x psi = wind + scale * curl_q N
///
/// with N the fBm of velocity/octaves octaves (fractal/lacunarity and gain) over the scene's noise,
/// Fv = velocity/frequency, o the scene's noise offset: animated as the density is (the same time,
/// drift and w axis, so also a loop's period).  The curl takes the spatial partials only (the
/// fourth, dN/dw, is the field's change in time, not a direction); they come from the noise's
/// analytic gradients (noise::evalPointsGrad), never from differences.  World units per second
/// (Blender's Volume.velocity_unit "SECOND"); the wind term is left out with velocity/wind false.
///
/// No OpenVDB here (fill.cpp makes the grid's leaves from leafVelocity).
#pragma once

#include <voxnoise/noise/fractal.h>
#include <voxnoise/volumes/scene.h>

#include <array>
#include <cstdint>
#include <memory>

namespace voxnoise::volumes {

/// Offsets of the three potential components, lattice units: far apart (more than 100 lattice
/// cells, so the three fields share no lattice cell of any octave near the domain) and not on the
/// density noise's offsets (0) or the erosion's (density.h), so that psi_x, psi_y, psi_z and the
/// density are unrelated fields ("three decorrelated noise fields", Bridson et al., section 2.2).
constexpr double kVelocityOffset[3][4] = {
    {131.7, -53.3, 211.9, 71.1},
    {-97.3, 173.1, -149.7, -37.9},
    {61.9, 239.3, 101.3, 157.7},
};

/// The potential's band limit is this many times stricter than the density's (its footprint is
/// kVelocityBandFactor * voxelSize * Fv): an octave is whole up to 1/16 lattice unit per voxel and
/// gone from 1/8 (bandWeight, fractal.h), where the density keeps octaves up to 1/4 and 1/2.  The
/// stored grid is read by differences (renderers advect with it, the divergence figure is taken by
/// central differences), whose error grows as (voxel / wavelength)^2: measured on the test sphere,
/// 3 octaves at Fv = 1, voxel 0.04 (a last octave of 0.16 lattice units per voxel) give 2.1% divergence
/// against |J| with the density's band limit, 0.43% with this one; the default (Fv 0.5, 2 octaves,
/// both kept) 0.22% (tests/volumes/test_velocity.cpp prints them).
constexpr double kVelocityBandFactor = 4.0;

/// Name of the grid (Blender's default velocity name: its OpenVDB import picks "velocity").
constexpr const char* kVelocityGridName = "velocity";

class VelocityModel {
public:
    /// The potential of @a scene at @a frame (scene.velocity need not be set: tests use any scene).
    VelocityModel(const Scene& scene, int frame);
    ~VelocityModel();

    const Scene& scene() const { return mScene; }
    double time() const { return mTime; }
    /// The fBm N of the potential's components (each at its own offset).
    const noise::Fractal& potential() const { return *mPotential; }
    /// The constant part of v: animation/wind, or 0 with velocity/wind false.
    const std::array<double, 3>& drift() const { return mDrift; }

    /// Noise coordinates (potential().dims() of them) of component @a c at voxel index @a idx,
    /// in the order runGrid uses for the density (density.h):
    ///   q_a = (o_a + kVelocityOffset[c][a] - (wind_a * t) * Fv) + double(idx_a) * (voxelSize * Fv).
    void coordinates(int c, const int64_t idx[3], double* q) const;
    /// The same at a world point @a p (tests: the potential between voxels), (p - wind t) Fv + o_c.
    void coordinatesAt(int c, const double p[3], double* q) const;

    /// psi_c at world point @a p, in world units^2 per second ((scale / Fv) N(q_c)).
    double psi(int c, const double p[3]) const;

    /// v at voxel @a idx from the scalar gradients (Fractal::evalGrad), each partial rounded to
    /// float as the batch path gives them: leafVelocity's value, bit for bit.
    std::array<float, 3> at(const int64_t idx[3]) const;

    /// The velocity of the active voxels of the 8^3 leaf whose first voxel is @a origin: @a mask
    /// holds 8 words of active flags (bit v of the leaf buffer offset v = 64 x + 8 y + z), @a out
    /// 3 * 512 floats (x, y, z per voxel), 0 at inactive voxels.  One batch call with gradients
    /// per component over the leaf's active voxels.  Returns the count of active voxels.
    int leafVelocity(const int64_t origin[3], const uint64_t* mask, float* out) const;

private:
    const Scene& mScene;
    double mTime;
    std::unique_ptr<noise::Fractal> mPotential;
    std::array<double, 3> mDrift{};
};

}  // namespace voxnoise::volumes
