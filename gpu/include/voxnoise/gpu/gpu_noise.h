/// @file gpu_noise.h  The GLSL twins of modified noise and its fractals, evaluated on the GPU (analytic or tabulated).
///
/// The GLSL lives in gpu/shaders (hash.glsl, lattice.glsl, modified.glsl, fractal.glsl), function for
/// function beside the C++ it mirrors (vn_perm = HashT::perm, vn_splitAxis = splitAxis,
/// vn_modifiedRawDirect = modifiedRawDirect, vn_modifiedRawTable = modifiedRawTable, vn_fractal =
/// Fractal::eval).  Mode::Direct runs the analytic kernel in the shader; Mode::Table samples the
/// CPU's own ModifiedTable (noise::sharedTable) uploaded as an RGBA32F texture with GL_REPEAT and
/// GL_LINEAR.
#pragma once

#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/mesh.h>
#include <voxnoise/gpu/shader.h>

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::gpu {

/// Options for tests and measurements.
struct GpuNoiseOptions {
    int testFlipHashBit = -1;  ///< >= 0: the analytic shader reads corner hashes with this bit flipped (a planted bug)
    std::string extraDefines;  ///< appended to the GLSL preamble
};

/// Per-vertex results of one displacement pass, read back from transform feedback.
struct DisplaceResult {
    std::vector<double> values;     ///< fBm at each vertex
    std::vector<float> displaced;   ///< 3 floats per vertex: p + n * amplitude * value
    double seconds = 0;             ///< GPU time of the pass (glFinish to glFinish, without the read-back)
};

/// Values and gradients at points, read back from transform feedback (GpuNoise::evalPointsGrad).
struct GradResult {
    std::vector<double> values;  ///< the fractal at each point: the bits of GpuNoise::evalPoints
    std::vector<double> grad;    ///< dims() partials per point, d/dp_0 first
    double seconds = 0;          ///< GPU time of the pass (glFinish to glFinish, without the read-back)
};

/// One noise + fractal on the GPU.  Throws std::invalid_argument for a spec with no GLSL twin
/// (only `modified`, modes direct and table, 1D-4D; table 2D-4D with a periodic hash).
class GpuNoise {
public:
    GpuNoise(GlContext& ctx, const noise::NoiseSpec& noise, const noise::FractalSpec& fractal, int dims,
             const GpuNoiseOptions& options = {});
    ~GpuNoise();

    int dims() const { return mDims; }
    bool tabulated() const { return mNoise.mode == noise::Mode::Table; }

    /// The fractal at @a n points given as n * dims() doubles; returns one value per point.
    std::vector<double> evalPoints(const double* pts, size_t n);

    /// Value and gradient of the fractal at @a n points (n * dims() doubles) in one pass
    /// (vn_fractalGrad in fractal.glsl, the chain rule through fbm, turbulence and ridged).  Direct
    /// mode only: throws std::invalid_argument in table mode, whose bilinear texture has no smooth
    /// derivative (gpu/README.md).  The program is built on the first call.
    GradResult evalPointsGrad(const double* pts, size_t n);

    /// Displace @a mesh along its normals by amplitude * fractal(p * scale + offset [, time + offset_w])
    /// in the vertex shader (dims() must be 3, or 4 with time as w).
    DisplaceResult displace(const Mesh& mesh, double scale, double time, float amplitude,
                            const std::array<double, 4>& offset = {});

    /// Adds @a delta to channel @a channel of texel (i, j) of the uploaded table only (tests: a
    /// perturbed texel that the cross-check must catch).  Table mode only.
    void perturbTexel(int i, int j, int channel, float delta);

    double lastSeconds() const { return mLastSeconds; }

private:
    void setUniforms(const Program& prog) const;

    GlContext& mCtx;
    noise::NoiseSpec mNoise;
    noise::FractalSpec mFractal;
    int mDims;
    std::unique_ptr<Program> mPoints, mDisplace, mPointsGrad;
    std::string mDefines;  // the preamble, kept for the gradient program built on demand
    unsigned mTexture = 0;
    std::shared_ptr<const noise::ModifiedTable> mTable;
    // The octave table of noise::Fractal, rebuilt here in the same order (gpu_noise.cpp).
    std::vector<double> mFreq, mWeight;
    std::vector<int> mIndex;
    std::vector<double> mPeriod;  // 4 per octave
    std::array<double, 4> mBasePeriod{};
    double mRidgeNorm = 1;
    double mLastSeconds = 0;
};

/// The GLSL preamble (#defines) for a spec: VN_PERM (the hash's GLSL twin, HashInfo::glsl),
/// VN_RING (its ring, HashInfo::ring), VN_MODE, VN_DIMS.
std::string noiseDefines(const noise::NoiseSpec& noise, int dims);

}  // namespace voxnoise::gpu
