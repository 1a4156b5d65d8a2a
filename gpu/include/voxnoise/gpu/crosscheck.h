/// @file crosscheck.h  Per-vertex comparison of the GPU paths (texture, analytic) against the CPU (table emulation, float, double).
///
/// For one mesh and one noise: the GPU displaces the mesh twice (fBm from the noise texture and
/// computed in the shader), the CPU evaluates the same fBm at the same noise points with
/// Mode::Table (float), Mode::Direct float and Mode::Direct double; each pair gets max abs, RMS
/// and max relative error against a tolerance.  gpu/README.md explains every tolerance.
#pragma once

#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/gpu_noise.h>
#include <voxnoise/gpu/mesh.h>

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::gpu {

/// Relative errors are |a - b| / max(|b|, kRelFloor): below 1% of the noise range a relative
/// error says nothing (the values cross zero).
constexpr double kRelFloor = 0.01;

struct PairStats {
    std::string a, b;
    size_t count = 0;
    double maxAbs = 0, rms = 0, maxRel = 0;
    size_t worst = 0;       ///< index of the largest |a - b|
    double tolerance = 0;   ///< on maxAbs
    std::string why;        ///< where the tolerance comes from (one line)
    bool pass = false;
};

/// Statistics of a - b (same length); pass = maxAbs <= tolerance and no NaN.
PairStats comparePair(const std::string& a, const std::string& b, const std::vector<double>& va,
                      const std::vector<double>& vb, double tolerance, const std::string& why);

struct CrosscheckConfig {
    noise::NoiseSpec noise;        ///< hash and tableRes are used; the mode is set per path
    noise::FractalSpec fractal;    ///< fbm by default
    int dims = 3;                  ///< 3, or 4 with w = time
    double scale = 2.0;            ///< noise point = vertex position * scale + offset (w = time + offset_w)
    double time = 0.0;
    std::array<double, 4> offset{};
    std::string scene;             ///< where the noise came from, for the report (empty: built-in)
    float amplitude = 0.15f;       ///< displacement = amplitude * fbm along the normal
    std::string shape = "sphere";  ///< "sphere" or "plane" when meshFile is empty
    std::string meshFile;          ///< any mesh io::readMesh reads (.obj, .ply, .stl, ...)
    /// meshFile as io::readMesh read it, when the caller read it already (the command does, so a
    /// damaged file is refused before a GL context is made); else runCrosscheck reads meshFile.
    std::shared_ptr<const io::Mesh> meshData;
    size_t vertices = 20000;       ///< about this many vertices for the generated shapes
    std::string pngPath;           ///< render the GPU-displaced mesh here when not empty
    int imageSize = 512;
    GpuNoiseOptions analyticOptions, tableOptions;  ///< test hooks (planted bugs)
    std::function<void(GpuNoise&)> patchTable;      ///< test hook, run after the table upload
};

struct CrosscheckReport {
    std::vector<PairStats> pairs;
    std::map<std::string, double> nsPerVertex;  ///< per path
    size_t vertices = 0;
    bool tablePaths = false;  ///< false for a hash with no period (so no table)
    GlInfo gl;
    std::string mesh, scene;
    double imageVariance = -1;  ///< luminance variance of the rendered PNG (-1 = none rendered)
    std::vector<std::string> notes;
    /// Per vertex, for comparisons made above gpu/ (the VDB pair in tools/): the undisplaced
    /// positions (3 per vertex) and the GPU's fBm values (table path when there is one, else analytic).
    std::vector<double> basePositions, gpuValues;
    std::string gpuValuesPath;
    bool pass() const;
};

/// Runs the whole cross-check; throws std::invalid_argument for a configuration it cannot run.
CrosscheckReport runCrosscheck(GlContext& ctx, const CrosscheckConfig& config);

/// The tolerance of gpu-table vs cpu-table (GL_LINEAR filter arithmetic) and of table vs
/// double (bilinear reconstruction of the table), as explained in gpu/README.md.
double toleranceFilter(const noise::NoiseSpec& noise, int dims);
double toleranceTable(const noise::NoiseSpec& noise, int dims);
/// Float against double, and GPU analytic against CPU float.
double toleranceFloat(int dims);
double toleranceAnalytic(int dims);

std::string reportText(const CrosscheckReport& r);
std::string reportJson(const CrosscheckReport& r);

}  // namespace voxnoise::gpu
