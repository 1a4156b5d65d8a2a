/// @file properties.h  Shared property checks of the noise tests: continuity across cell faces, periodicity.
#pragma once

#include <voxnoise/noise/noise.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace voxnoise::noise::testref {

/// Largest value and slope mismatches found across lattice faces.
struct FaceJumps {
    double value = 0;  ///< |left extrapolation to the face - value at the face|
    double slope = 0;  ///< |one-sided difference on the left - one-sided difference on the right|
};

/// Step of the finite differences: 2^-20 (about 9.5e-7), so that k +- h, k +- 2h are exact
/// doubles for integer faces |k| < 2^32.
constexpr double kFaceStep = 1.0 / 1048576.0;

/// Probe the faces x_a = k (k in @a faces, every axis a) at @a samples random positions each,
/// the other coordinates uniform in [-50, 50].  With v(x) along the axis:
///   value: |2 v(k - h) - v(k - 2h) - v(k)|: the left cell's linear extrapolation against the
///          right cell's value at the face; for a function continuous across the face this is
///          at most h^2 max|v''| (+ rounding), for a jump it is the jump;
///   slope: |(v(k-h) - v(k-2h))/h - (v(k+2h) - v(k+h))/h|: one-sided differences 3h apart,
///          at most 3h max|v''| + 4 eps/h when v' is continuous, the kink otherwise.
inline FaceJumps faceJumps(const Noise& noise, const std::vector<double>& faces, int samples, uint64_t seed)
{
    const int n = noise.dims();
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-50, 50);
    FaceJumps j;
    const double h = kFaceStep;
    for (int a = 0; a < n; ++a)
        for (double k : faces)
            for (int s = 0; s < samples; ++s) {
                double p[4];
                for (int b = 0; b < n; ++b) p[b] = u(rng);
                auto at = [&](double x) {
                    p[a] = x;
                    return noise.eval(p);
                };
                const double l2 = at(k - 2 * h), l1 = at(k - h), v0 = at(k), r1 = at(k + h), r2 = at(k + 2 * h);
                j.value = std::max(j.value, std::fabs(2 * l1 - l2 - v0));
                j.slope = std::max(j.slope, std::fabs((l1 - l2) / h - (r2 - r1) / h));
            }
    return j;
}

/// Faces worth probing: around 0, negatives, the ring ends of bbs61 (61), perm289 (289),
/// Perlin's 256 and pcg's 2^32.
inline std::vector<double> probeFaces() { return {-61, -1, 0, 1, 7, 61, 256, 289, 4294967296.0}; }

}  // namespace voxnoise::noise::testref
