/// @file density.h  The density of a scene at one frame: noise coordinates, shape envelope, composition, bounds.
///
/// No OpenVDB here: this is the math of docs/SCENES.md ("How density is made"), which the fill
/// applies per 8^3 leaf and the tests recompute point by point.
#pragma once

#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/transfer.h>

#include <cstdint>
#include <memory>

namespace voxnoise::volumes {

/// Fixed offset of the erosion noise from the base noise (lattice units), so that the two are unrelated.
constexpr double kErosionOffset[4] = {19.19, 7.31, 13.71, 3.37};

/// Signed distance to the scene's shape in world units (negative inside; 1-Lipschitz, so a box of
/// half-diagonal r around p holds no point deeper than sd(p) - r).
double shapeDistance(const Scene& s, const double p[3]);

/// The blobs that can change the smooth union anywhere in the world box [lo, hi], in order; the
/// others are exact no-ops there (their distance exceeds an earlier blob's by more than blend,
/// where smin returns min).  Returns the count written to @a out (room for scene.blobs.size()).
int relevantBlobs(const Scene& s, const double lo[3], const double hi[3], uint16_t* out);

/// Width of the domain fade, in voxels: the envelope falls to 0 on the domain's boundary voxels
/// over this distance, so that no scene is cut flat by the domain box (the noise carves the fade).
constexpr double kDomainFadeVoxels = 8;

/// Envelope e(p) in [0, 1]: smoothstep(-sd / falloff) times the height gradient smoothstep((z - base) / width)
/// times the domain fade smoothstep(distance to the domain's boundary voxels / (kDomainFadeVoxels voxels)).
double shapeEnvelope(const Scene& s, const double p[3]);

/// x clamped to [0, 1] (NaN stays NaN, -0 stays -0).  Written as max then min, the form that
/// compilers turn into vector min / max instructions, so the leaf loops vectorise.
inline double clamp01(double x)
{
    const double lo = x < 0.0 ? 0.0 : x;
    return 1.0 < lo ? 1.0 : lo;
}
/// smoothstep on [0, 1]: 0 below, 1 above, x^2 (3 - 2x) between (t = clamp01(x): the same bits).
inline double smooth01(double x)
{
    const double t = clamp01(x);
    return t * t * (3.0 - 2.0 * t);
}

/// The envelope of the 512 voxels of the 8^3 leaf whose first voxel is @a origin, in leaf buffer
/// order (offset = (x << 6) | (y << 3) | z): e[v] == shapeEnvelope(s, p_v) bit for bit, with
/// p_v = double(index) * voxelSize.  @a blobs / @a count: the leaf's list from relevantBlobs (the
/// same bits, fewer blobs), or nullptr for all; ignored for other shapes.  Vectorised (one loop
/// over the leaf per blob).
void leafEnvelope(const Scene& s, const int64_t origin[3], const uint16_t* blobs, int count, double* e);

/// out[i] = limit.at(e[i]) for i < count, bit for bit (the fill's per-voxel noise limits);
/// vectorised (no branch per value; density.cpp is built with -fno-math-errno).
void noiseLimits(const NoiseLimit& limit, const double* e, size_t count, double* out);

/// World-space box outside of which the envelope is 0 (shape bounds, height base), clipped to nothing else.
void shapeBounds(const Scene& s, double lo[3], double hi[3]);

class DensityModel {
public:
    DensityModel(const Scene& scene, int frame);

    const Scene& scene() const { return mScene; }
    int frame() const { return mFrame; }
    double time() const { return mTime; }

    const noise::Fractal& base() const { return *mBase; }
    /// Null when density/erosion is 0 (the erosion noise is not computed at all).
    const noise::Fractal* erosion() const { return mErosion.get(); }

    /// The noise grid of a run of @a leaves 8^3 leaves along x whose first voxel is index @a origin
    /// (output: the leaves' buffers one after the other).  Voxel X gets
    ///   step = voxelSize * F,  q_a = (offset_a - (wind_a * t) * F) + double(X_a) * step,
    ///   w = offset_w + evolution * t  (4D only when animated); F = frequency (x erosionFrequency for erosion),
    /// whatever run it belongs to.
    noise::GridSpec runGrid(const int64_t origin[3], int leaves, bool erosion) const;

    /// density = compose(e, n, m) with n the base and m the erosion fBm (ignored when erosion is off):
    /// docs/SCENES.md, "How density is made" (one value of composeMany).
    double compose(double e, float n, float m) const;
    /// out[i] = compose(e[i], n[i], m ? m[i] : -1) for i < count, bit for bit (m = -1: no erosion
    /// at all, an upper bound); vectorised.
    void composeMany(const double* e, const float* n, const float* m, size_t count, double* out) const;
    /// composeMany without erosion (m null), also keeping each voxel's coverage stage,
    /// d1[i] = transferCoverage(transferParams(), e[i], n[i]) (transfer.h).
    void composeManyKeep(const double* e, const float* n, size_t count, double* out, double* d1) const;
    /// out[i] = compose(e[i], n[i], m[i]) from d1[i] as composeManyKeep left it for the same e and n,
    /// bit for bit (the erosion's composition without its first stage again).
    void composeEroded(const double* d1, const float* m, size_t count, double* out) const;
    /// The scene's density transfer (transfer.h): noiseAtMost(transferParams(), e, 0) is the base
    /// noise value below which the density at envelope e is exactly 0.
    TransferParams transferParams() const;
    /// An upper bound of compose() for any noise value, given an upper bound of the envelope.
    double densityBound(double envelopeMax) const;
    /// The least envelope e in [0, 1] with densityBound(e) > @a threshold, by bisection over the
    /// doubles' order (-inf: every e passes, +inf: none does).  densityBound is non-decreasing, so
    /// e passes iff e >= this (the fill's slice test); where rounding could make the two differ, e
    /// within ulps of it, the bound's margins keep every voxel's density below the threshold.
    double supportEnvelope(double threshold) const;
    /// Upper bound of the envelope over the world box [lo, hi].
    double envelopeBound(const double lo[3], const double hi[3]) const;

private:
    const Scene& mScene;
    int mFrame;
    double mTime;
    std::unique_ptr<noise::Fractal> mBase, mErosion;
    double mBaseMax = 1;  ///< the base fractal's amplitude bound
};

}  // namespace voxnoise::volumes
