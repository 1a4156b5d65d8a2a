/// @file batch.h  Batch evaluation: many points per call, and regular 3D/4D grids such as a VDB leaf.
///
/// Contract (tests check it bit for bit): every value written equals what the point evaluator
/// (Noise::eval or Fractal::eval) returns for the same point, converted to the output type.
#pragma once

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <cstddef>

namespace voxnoise::noise {

/// A regular grid of points.  Point (i, j, k), 0 <= i < count[0] etc., has coordinates
///     p[a] = origin[a] + double(idx_a) * step[a]   for a = 0, 1, 2 (idx = i, j, k),
///     p[3] = origin[3]                             when dims == 4 (one time slice),
/// computed in double exactly as written.  Output index (i * count[1] + j) * count[2] + k:
/// z fastest, the memory order of an OpenVDB leaf buffer (offset = (x << 6) | (y << 3) | z).
struct GridSpec {
    double origin[4] = {0, 0, 0, 0};
    double step[3] = {1, 1, 1};
    int count[3] = {8, 8, 8};
    int dims = 3;  ///< 3 or 4
    size_t size() const { return size_t(count[0]) * size_t(count[1]) * size_t(count[2]); }
};

/// Fill @a out (grid.size() floats) with the fractal on the grid.
void evalGrid(const Fractal& fractal, const GridSpec& grid, float* out);
/// Fill @a out with one noise (no fractal) on the grid.
void evalGrid(const Noise& noise, const GridSpec& grid, float* out);

/// n points of noise.dims() interleaved coordinates; out[i] = float(noise.eval(point i)).
void evalPoints(const Noise& noise, const double* pts, size_t n, float* out);
void evalPoints(const Fractal& fractal, const double* pts, size_t n, float* out);

/// The instruction set the batch kernels dispatched to on this CPU ("AVX-512", "AVX2", "scalar", ...).
const char* batchTarget();

}  // namespace voxnoise::noise
