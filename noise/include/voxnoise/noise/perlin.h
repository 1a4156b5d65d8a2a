/// @file perlin.h  Perlin's 1985 gradient noise and his 2002 "improved" noise (3D and 4D).
#pragma once

#include <voxnoise/noise/lattice.h>

#include <cstdint>

namespace voxnoise::noise {

/// Perlin's permutation of 0..255 from the Java reference ImprovedNoise (2002), doubled to 512
/// entries so that p[p[X] + Y] needs no mask, exactly as the reference does.
const int* perlinPermutation();

/// The 256 unit gradients of perlin1985 for dimension n (1..3), as n floats each (double copy in
/// perlinGradientsD).  Generator, documented so that anyone can rebuild the table: a 64-bit
/// SplitMix64 stream seeded with 1985; each gradient takes uniform doubles u in [-1, 1) per
/// component, rejects samples with |g|^2 > 1 or |g|^2 < 1e-4, and is normalised (1D: the sign of
/// u, so gradients are +-1).
const double* perlinGradients(int n);

/// Perlin 1985 gradient noise, cubic fade, hash p[p[p[X] + Y] + Z].  Returns
/// (2 / sqrt(n)) * the raw sum, within [-1, 1] because |raw| <= sqrt(n) / 2 for unit gradients.
template <class RealT, int N>
RealT perlin1985(const AxisSplit* split);

/// Perlin 2002 improved noise exactly as the Java reference (3D), and as ImprovedNoise4D with
/// case 0 of grad4 fixed to use (x, y, z); 1D and 2D are improved(x, 0, 0) and improved(x, y, 0).
template <class RealT, int N>
RealT improvedNoise(const AxisSplit* split);

/// improvedNoise() and its gradient d/dp_a for a < N in @a grad: the value bit for bit (the same
/// grad3/grad4 terms and lerps), the gradient by the product rule over the corners
/// (derivative.h): each corner's term is linear with Perlin's edge vector as its gradient.
template <class RealT, int N>
RealT improvedNoiseGrad(const AxisSplit* split, RealT* grad);

}  // namespace voxnoise::noise
