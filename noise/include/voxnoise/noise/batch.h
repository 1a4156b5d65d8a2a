/// @file batch.h  Batch evaluation: many points per call, and regular 3D/4D grids such as a VDB leaf.
///
/// Contract (tests check it bit for bit): every value written equals what the point evaluator
/// (Noise::eval or Fractal::eval) returns for the same point, converted to the output type.
///
/// Vectorised (SIMD kernels chosen at run time, see batchTarget()): `modified` noise, mode
/// `direct`, precision `float`, 3D and 4D, every hash, any axis periods, alone or under any
/// fractal.  Every other configuration runs the scalar point evaluator in a loop (same values).
#pragma once

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::noise {

/// A regular grid of points.  Point (i, j, k), 0 <= i < count[0] etc., has coordinates
///     p[a] = origin[a] + double(first[a] + idx_a) * step[a]   for a = 0, 1, 2 (idx = i, j, k),
///     p[3] = origin[3]                             when dims == 4 (one time slice),
/// computed in double exactly as written.  Output index (i * count[1] + j) * count[2] + k:
/// z fastest, the memory order of an OpenVDB leaf buffer (offset = (x << 6) | (y << 3) | z).
struct GridSpec {
    double origin[4] = {0, 0, 0, 0};
    double step[3] = {1, 1, 1};
    int count[3] = {8, 8, 8};
    /// Index of the first point on each axis: a grid that is a window of a larger lattice (a VDB
    /// leaf, or a run of leaves, of a volume) gives each point the coordinate it has in the whole.
    int64_t first[3] = {0, 0, 0};
    int dims = 3;  ///< 3 or 4
    size_t size() const { return size_t(count[0]) * size_t(count[1]) * size_t(count[2]); }
};

/// Fill @a out (grid.size() floats) with the fractal on the grid.
void evalGrid(const Fractal& fractal, const GridSpec& grid, float* out);
/// Fill @a out with one noise (no fractal) on the grid.
void evalGrid(const Noise& noise, const GridSpec& grid, float* out);

/// The lattice splits of coordinates along one axis of a noise (cell corners' lattice indices and
/// fractions, as the batch kernels take them), made once and read by many evalGridSplit calls:
/// a caller that evaluates many windows of the same coordinates (the fill's boxes, octave by
/// octave) splits each coordinate once, not once per window.
class AxisSplits {
public:
    AxisSplits();
    ~AxisSplits();
    AxisSplits(AxisSplits&&) noexcept;
    AxisSplits& operator=(AxisSplits&&) noexcept;
    /// Splits q[0, n) for axis @a axis (0 .. dims - 1: its period) of @a noise; false, and empty,
    /// where the noise is not vectorised (batchVectorised), the batch target has no grid kernel, or
    /// a coordinate is not finite (evalGrid's scalar cases).
    bool assign(const Noise& noise, int axis, const double* q, size_t n);
    size_t size() const;
    struct Impl;
    const Impl* impl() const { return mImpl.get(); }  ///< for evalGridSplit

private:
    std::unique_ptr<Impl> mImpl;
};

/// One noise on the grid of the coordinates axes[a][begin[a] .. begin[a] + count[a]) (a < 3; with
/// 4 dims, axes[3][begin[3]] for w), z fastest: out[(i count[1] + j) count[2] + k] is what
/// evalGrid gives at those coordinates (the same kernels on the same splits), bit for bit.  The
/// splits must be @a noise's (assign with the same noise, or one of the same spec).  false, out
/// untouched, where the current batch target has no grid kernel (the caller evaluates otherwise).
bool evalGridSplit(const Noise& noise, const AxisSplits* const* axes, const int* begin, const int* count, float* out);

/// n points of noise.dims() interleaved coordinates; out[i] = float(noise.eval(point i)).
void evalPoints(const Noise& noise, const double* pts, size_t n, float* out);
void evalPoints(const Fractal& fractal, const double* pts, size_t n, float* out);
/// As above with the values in double: out[i] = fractal.eval(point i) exactly (the sum of the
/// octaves is formed in double); Fractal::evalPoints and Noise::evalPoints call these.
void evalPoints(const Fractal& fractal, const double* pts, size_t n, double* out);
void evalPoints(const Noise& noise, const double* pts, size_t n, double* out);

/// Values and gradients of n points (noise.dims() interleaved coordinates each): value[i] is
/// evalPoints()' value for point i in the same type, bit for bit, and grad[i * dims + a] the
/// partial derivative d value / d p_a that Noise::evalGrad / Fractal::evalGrad give (converted
/// to the output type), bit for bit: where the SIMD kernels run (the vectorised specs above) they
/// perform the scalar path's float operations in its order.  Throws std::invalid_argument where
/// the noise has no gradient (hasGradient()).
void evalPointsGrad(const Noise& noise, const double* pts, size_t n, float* value, float* grad);
void evalPointsGrad(const Noise& noise, const double* pts, size_t n, double* value, double* grad);
void evalPointsGrad(const Fractal& fractal, const double* pts, size_t n, float* value, float* grad);
void evalPointsGrad(const Fractal& fractal, const double* pts, size_t n, double* value, double* grad);

/// The instruction set the batch kernels dispatched to on this CPU ("AVX-512-VBMI", "AVX-512",
/// "AVX2", "SSE2", or "scalar" where no kernel is built).  Chosen once from the CPU (AVX-512 needs
/// F, BW, DQ and VL; AVX-512-VBMI also VBMI), unless VOXNOISE_DEBUG (debug.h) names a lower one that the CPU runs (simd=LEVEL).
const char* batchTarget();
/// The targets this CPU can run, best first, always ending with "scalar" (the point evaluator).
std::vector<std::string> batchTargets();
/// Switch the batch kernels to @a name (one of batchTargets()); false, and no change, otherwise.
/// For tests and benchmarks; not to be called while another thread evaluates.
bool setBatchTarget(const std::string& name);
/// Whether evalGrid / evalPoints / evalPointsGrad take the SIMD path for this noise (else the
/// scalar loop): modified noise in float, 3D or 4D, modes direct and rows.
bool batchVectorised(const NoiseSpec& spec, int dims);

}  // namespace voxnoise::noise
