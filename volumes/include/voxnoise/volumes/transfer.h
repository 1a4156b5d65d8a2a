/// @file transfer.h  The density transfer: envelope and noise to density, non-decreasing in the noise, exactly 0 below a noise threshold.
///
/// docs/SCENES.md, "How density is made", steps 2 to 5.  The steps saturate smoothly instead of
/// clamping at 1: a clamp maps every voxel past it to one value, and the default cumulus had
/// 39-46% of its active voxels on that plateau (a white slab inside).  No OpenVDB, no state: the
/// fill's leaf loops inline densityTransfer, the tests restate it, and the fill's early exits read
/// NoiseLimit (noiseAtMost per voxel).
#pragma once

#include <cmath>
#include <limits>

namespace voxnoise::volumes {

/// The smooth saturation: 0 for x <= 0, x / sqrt(1 + x^2) above.  Slope 1 at 0 (the thin edges
/// keep the linear ramp of the clamp it replaces), increasing, below 1 for every x: the slope at x
/// is (1 + x^2)^-1.5, so no value range collapses to one value.  -0 and NaN give +0.
inline double saturate(double x)
{
    const double t = x > 0.0 ? x : 0.0;
    return t / std::sqrt(1.0 + t * t);
}

/// The inverse of saturate on [0, 1): y / sqrt(1 - y^2); +inf for y >= 1, 0 for y <= 0.
inline double saturateInverse(double y)
{
    if (!(y < 1.0)) return std::numeric_limits<double>::infinity();
    const double t = y < 0.0 ? 0.0 : y;
    return t / std::sqrt(1.0 - t * t);
}

/// The scene keys the transfer reads (density/*, and whether the fractal is signed).
struct TransferParams {
    bool signedSum = false;  ///< fbm / none: noise in [-B, B]; turbulence / ridged: [0, B]
    double amplitude = 1, coverage = 1, erosion = 0, remap0 = 0, remap1 = 1, scale = 1, contrast = 1;
};

/// The density before contrast and scale, r in [0, 1): for envelope @a e, base noise @a n, and
/// erosion noise @a m (@a erode false: no erosion term, an upper bound: erosion only removes):
///   nb = saturate(y), y = 0.5 + 0.5 amplitude n (signed) or amplitude n
///   d1 = max(nb - (1 - coverage e), 0)                    (0 where e = 0: nb < 1)
///   d2 = max(d1 - erosion clamp(0.5 (m + 1)) (1 - min(d1, 1)), 0)
///   r  = saturate((d2 - remap0) / (remap1 - remap0))
/// Every step is non-decreasing in n and e.
/// transferUnit's first stage, d1 (of e and n only).
inline double transferCoverage(const TransferParams& c, double e, double n)
{
    const double nb = saturate(c.signedSum ? 0.5 + 0.5 * (c.amplitude * n) : c.amplitude * n);
    const double d0 = nb - (1.0 - c.coverage * e);
    return d0 < 0.0 ? 0.0 : d0;
}

/// transferUnit's rest, from d1 = transferCoverage(c, e, n): transferUnit(c, e, n, m, erode) ==
/// transferFromCoverage(c, transferCoverage(c, e, n), m, erode) bit for bit (the same operations;
/// the fill keeps d1 from the composition without erosion for the one with it).
inline double transferFromCoverage(const TransferParams& c, double d1, double m, bool erode)
{
    double d2 = d1;
    if (erode) {
        const double mu0 = 0.5 * (m + 1.0), mu1 = mu0 < 0.0 ? 0.0 : mu0, mu = 1.0 < mu1 ? 1.0 : mu1;
        const double rest = 1.0 < d1 ? 0.0 : 1.0 - d1;
        const double x = d1 - c.erosion * mu * rest;
        d2 = x < 0.0 ? 0.0 : x;
    }
    return saturate((d2 - c.remap0) / (c.remap1 - c.remap0));
}

inline double transferUnit(const TransferParams& c, double e, double n, double m, bool erode)
{
    return transferFromCoverage(c, transferCoverage(c, e, n), m, erode);
}

/// density = scale r^contrast (exactly scale r when contrast is 1).
inline double densityTransfer(const TransferParams& c, double e, double n, double m, bool erode)
{
    const double r = transferUnit(c, e, n, m, erode);
    return c.contrast == 1.0 ? c.scale * r : c.scale * std::pow(r, c.contrast);
}

/// The base-noise value at or below which the density at envelope @a e is at most @a level, with or
/// without erosion (erosion only removes): n <= noiseAtMost(c, e, level) gives
/// densityTransfer(c, e, n, m, any) <= level, up to rounding (compare with a margin of 1e-9).
/// level 0: the threshold below which the density is exactly 0.  -inf: no noise value gets there
/// (the density exceeds @a level everywhere); +inf: every noise value does.
inline double noiseAtMost(const TransferParams& c, double e, double level)
{
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (level < 0) return -kInf;
    if (c.scale <= level) return kInf;  // r < 1
    const double rMax = level <= 0 ? 0.0 : std::pow(level / c.scale, 1.0 / c.contrast);
    const double d1Max = c.remap0 + (c.remap1 - c.remap0) * saturateInverse(rMax);  // d1 <= this
    const double nbMax = d1Max + (1.0 - c.coverage * e);                              // nb <= this
    if (nbMax >= 1.0) return kInf;  // nb < 1 always
    if (nbMax < 0.0) return -kInf;  // nb >= 0 always: density above level for every noise value
    const double y = saturateInverse(nbMax);
    return c.signedSum ? (2.0 * y - 1.0) / c.amplitude : y / c.amplitude;
}

/// noiseAtMost(c, e, level) as a function of @a e alone: the steps that depend on c and level only
/// (the level's inverse through contrast, remap and saturation) are done once, so that the fill can
/// take the limit of every voxel (its per-octave early exit).  at(e) == noiseAtMost(c, e, level)
/// bit for bit (the same operations in the same order; tests/volumes/test_transfer.cpp).
struct NoiseLimit {
    NoiseLimit(const TransferParams& c, double level) : signedSum(c.signedSum), amplitude(c.amplitude), coverage(c.coverage)
    {
        constexpr double kInf = std::numeric_limits<double>::infinity();
        if (level < 0) {
            constant = true;
            value = -kInf;
        } else if (c.scale <= level) {
            constant = true;
            value = kInf;
        } else {
            const double rMax = level <= 0 ? 0.0 : std::pow(level / c.scale, 1.0 / c.contrast);
            d1Max = c.remap0 + (c.remap1 - c.remap0) * saturateInverse(rMax);
        }
    }
    double at(double e) const
    {
        constexpr double kInf = std::numeric_limits<double>::infinity();
        if (constant) return value;
        const double nbMax = d1Max + (1.0 - coverage * e);
        if (nbMax >= 1.0) return kInf;
        if (nbMax < 0.0) return -kInf;
        const double y = saturateInverse(nbMax);
        return signedSum ? (2.0 * y - 1.0) / amplitude : y / amplitude;
    }

    bool constant = false;  ///< the limit does not depend on e (then it is value)
    double value = 0;
    bool signedSum;
    double amplitude, coverage, d1Max = 0;
};

}  // namespace voxnoise::volumes
