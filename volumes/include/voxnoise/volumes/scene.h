/// @file scene.h  Cloud scenes: the JSON schema (one table that also makes the reference), parsing, validation.
///
/// A scene is a JSON object with the sections domain, noise, fractal, shape, density, animation,
/// velocity and outputs (docs/SCENES.md lists every key).  Parsing fills in every default and checks every
/// value before any work starts; a bad scene throws SceneError with the JSON path, the line in the
/// file and what is allowed.
#pragma once

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxnoise::volumes {

using Vec3 = std::array<double, 3>;

enum class ShapeType { Sphere, Ellipsoid, Box, Blobs };
enum class Codec { Blosc, None };

struct Blob {
    Vec3 center{0, 0, 0};
    double radius = 1;
};

/// A cloud scene.  Its defaults have one source, the schema in scene.cpp (the table that also makes
/// docs/SCENES.md): a default-constructed Scene is defaultScene(), parseScene("{}") filled in.  The
/// zeros below are only what the parser starts from (Scene(Blank)), never a default a user sees.
struct Scene {
    Scene();
    struct Blank {};
    explicit Scene(Blank) {}

    // domain
    Vec3 domainMin{}, domainMax{};
    double voxelSize = 0;
    // noise
    noise::NoiseSpec noise;         ///< period is set by the loop (axis w), not by the user
    uint64_t seed = 0;
    std::array<double, 4> offset{};  ///< noise/offset + 61 frac(seed alpha_a): added to the noise coordinates
    // fractal
    noise::FractalSpec fractal;      ///< footprint is derived from voxelSize * frequency when bandLimit
    double frequency = 0;            ///< lattice units per world unit of the base octave
    bool bandLimit = false;
    // shape
    ShapeType shape = ShapeType::Blobs;
    Vec3 center{};
    double radius = 0;
    Vec3 radii{};
    Vec3 size{};
    std::vector<Blob> blobs;
    double blend = 0;
    double falloff = 0;
    bool heightEnabled = false;
    double heightBase = 0, heightWidth = 0;
    // density
    double amplitude = 0;
    double coverage = 0;
    double erosion = 0, erosionFrequency = 0, erosionOctaves = 0;
    std::array<double, 2> remap{};
    double contrast = 0, scale = 0, threshold = 0;
    // animation
    int frameStart = 0, frameEnd = 0;
    double fps = 0;
    Vec3 wind{};
    double evolution = 0;             ///< lattice units per second along w (as given)
    int loop = 0;                     ///< loop length in frames, 0 = none
    // velocity (velocity.h: the curl of a noise potential, for motion blur)
    bool velocity = false;
    double velocityScale = 0;      ///< world units per second per unit of curl (noise units)
    double velocityFrequency = 0;  ///< lattice units per world unit of the potential's first octave
    double velocityOctaves = 0;
    bool velocityWind = false;     ///< add animation/wind to the curl
    // outputs
    std::string path;
    std::string grid;
    bool temperature = false;
    Codec codec = Codec::Blosc;
    bool half = false;

    // ---- derived (filled by parseScene / finalize) ----
    uint64_t loopPeriod = 0;          ///< K: lattice units along w in one loop (0 = no loop)
    double evolutionUsed = 0;         ///< evolution after snapping to a whole loop period
    std::string json;                 ///< the full scene with every default filled in (canonical, sorted keys)

    bool animated() const { return evolutionUsed != 0.0; }  ///< 4D noise; wind alone is a 3D translation
    int noiseDims() const { return animated() ? 4 : 3; }
};

/// A user error in a scene: JSON path (e.g. "/density/threshold"), the line (0 = unknown), message.
struct SceneError : std::runtime_error {
    std::string path;
    int line = 0;
    SceneError(const std::string& p, int l, const std::string& msg);
    std::string message;  ///< without the location
};

/// Parse and validate a scene.  @a source names the file in messages.  Throws SceneError.
Scene parseScene(const std::string& text, const std::string& source);
/// The default scene (an animated cumulus), as parseScene("{}") gives it; parsed once per process.
Scene defaultScene();
/// Read and parse a scene file (empty path: the default scene).  Throws std::invalid_argument when
/// the file is missing, a folder or unreadable ("scene file not found: PATH", ...), SceneError when
/// its content is bad.  The one loader every command uses.
Scene loadSceneFile(const std::string& path);
/// Set outputs/half (the --half flag), keeping Scene::json in step.
void setHalf(Scene& s, bool half);
/// Set velocity/enabled (the --velocity flag), keeping Scene::json in step.
void setVelocity(Scene& s, bool on);

/// Domain voxel index range, inclusive: voxel (i, j, k) has its centre at world (i, j, k) * voxelSize.
struct IndexBox {
    std::array<int64_t, 3> lo, hi;
    uint64_t voxels() const;
};
IndexBox domainIndexBox(const Scene& s);

/// The time (seconds) the noise sees at @a frame: frame / fps, or with a loop of L frames
/// (frame mod L) / fps, so that frame f and f + L are the same input, bit for bit.
double frameTime(const Scene& s, int frame);

/// Replace the #### run of the pattern with the zero-padded frame number.
std::string framePath(const std::string& pattern, int frame);

/// One row of the reference table (docs/SCENES.md): JSON path, type, default, range, meaning.
struct KeyDoc {
    std::string path, type, defaultValue, range, meaning;
};
std::vector<KeyDoc> sceneReference();

}  // namespace voxnoise::volumes
