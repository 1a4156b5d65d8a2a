/// @file scene.cpp  The scene schema (one table: validation, defaults and the reference come from it) and parsing.
#include <voxnoise/volumes/scene.h>

#include "json_lines.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>
#include <fstream>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

namespace voxnoise::volumes {

using nlohmann::json;

SceneError::SceneError(const std::string& p, int l, const std::string& msg)
    : std::runtime_error(msg), path(p), line(l), message(msg)
{
}

namespace {

enum class Type { Number, Integer, Bool, Enum, String, Vec3, Vec4, Pair, Frames, Blobs };

struct Field {
    std::string path;  ///< JSON pointer without the leading '/', e.g. "density/threshold"
    Type type;
    json def;
    double lo = -HUGE_VAL, hi = HUGE_VAL;
    bool loOpen = false, hiOpen = false;
    std::vector<std::string> names;  ///< Enum: allowed values
    std::string meaning;
};

std::string num(double v)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

std::vector<std::string> variantList()
{
    std::vector<std::string> v;
    for (const auto& info : noise::variantRegistry()) v.push_back(info.name);
    return v;
}

std::vector<std::string> hashList()
{
    std::vector<std::string> v;
    for (const noise::HashInfo& info : noise::kHashRegistry) v.push_back(info.name);
    return v;
}

json defaultBlobs()
{
    // A cumulus: a big central tower, two shoulders and two smaller turrets on top.
    return json::array({
        {{"center", {0.0, 0.0, 1.7}}, {"radius", 1.7}},
        {{"center", {1.7, 0.3, 1.35}}, {"radius", 1.25}},
        {{"center", {-1.6, -0.2, 1.3}}, {"radius", 1.2}},
        {{"center", {0.5, 0.5, 2.8}}, {"radius", 1.0}},
        {{"center", {-0.6, -0.4, 2.6}}, {"radius", 0.95}},
    });
}

const std::vector<Field>& fields()
{
    const double inf = HUGE_VAL;
    static const std::vector<Field> kFields = {
        {"domain/min", Type::Vec3, {-4.0, -3.0, 0.0}, -1e7, 1e7, false, false, {}, "world-space minimum corner of the box that holds the volume (Z up, metres)"},
        {"domain/max", Type::Vec3, {4.0, 3.0, 4.0}, -1e7, 1e7, false, false, {}, "world-space maximum corner; must exceed domain/min on every axis"},
        {"domain/voxelSize", Type::Number, 0.04, 0, 1e6, true, false, {}, "edge of one voxel in world units; voxel (i,j,k) has its centre at (i,j,k) * voxelSize"},

        {"noise/variant", Type::Enum, "modified", 0, 0, false, false, variantList(), "noise function; an animated scene needs one with 4D, a loop one with axis periods (modified, value-*)"},
        {"noise/hash", Type::Enum, noise::toString(noise::NoiseSpec{}.hash), 0, 0, false, false, hashList(), "lattice hash of modified and value-* noise (docs/NOISE-SPEC.md)"},
        {"noise/mode", Type::Enum, "rows", 0, 0, false, false, {"direct", "factored", "table", "rows"}, "evaluation of modified noise: rows (x rows of a lattice cell factored: the fastest grids; the default for modified, direct for the other variants), direct (the reference order, the voxels of scenes before rows became the default: other last bits), factored (2D lookups), table (GPU-style texture)"},
        {"noise/tableRes", Type::Integer, 16, 1, 256, false, false, {}, "texels per lattice unit of mode table"},
        {"noise/precision", Type::Enum, "float", 0, 0, false, false, {"float", "double"}, "arithmetic of the noise kernels"},
        {"noise/seed", Type::Integer, 0, 0, 4294967295.0, false, false, {}, "moves the noise: adds 61 * frac(seed * alpha_a) to axis a (alpha: the R4 sequence)"},
        {"noise/offset", Type::Vec4, {0.0, 0.0, 0.0, 0.0}, -1e6, 1e6, false, false, {}, "added to the noise coordinates (x, y, z, w) in lattice units"},

        {"fractal/kind", Type::Enum, "turbulence", 0, 0, false, false, {"none", "fbm", "turbulence", "ridged"}, "fractal sum of the noise (fbm in [-1,1] maps to [0,1]; turbulence and ridged are already >= 0)"},
        {"fractal/octaves", Type::Number, 6.0, 0, 16, true, false, {}, "number of octaves; a fraction weights the last one"},
        {"fractal/lacunarity", Type::Number, 2.0, 1, 8, false, false, {}, "frequency ratio between octaves (an integer when the scene loops)"},
        {"fractal/gain", Type::Number, 0.5, 0, 1, true, false, {}, "amplitude ratio between octaves"},
        {"fractal/frequency", Type::Number, 1.0, 0, 1e6, true, false, {}, "lattice units per world unit of the first octave"},
        {"fractal/bandLimit", Type::Bool, true, 0, 0, false, false, {}, "drop octaves above the voxel Nyquist limit (footprint = voxelSize * frequency)"},
        {"fractal/ridgeOffset", Type::Number, 1.0, 1, 4, false, false, {}, "Musgrave's ridged offset"},
        {"fractal/ridgeGain", Type::Number, 2.0, 0, 16, false, false, {}, "Musgrave's ridged gain"},

        {"shape/type", Type::Enum, "blobs", 0, 0, false, false, {"sphere", "ellipsoid", "box", "blobs"}, "the envelope the noise carves: sphere (center, radius), ellipsoid (center, radii), box (center, size), blobs (blobs, blend)"},
        {"shape/center", Type::Vec3, {0.0, 0.0, 1.6}, -1e7, 1e7, false, false, {}, "centre of sphere, ellipsoid and box"},
        {"shape/radius", Type::Number, 2.0, 0, inf, true, false, {}, "sphere radius"},
        {"shape/radii", Type::Vec3, {3.0, 2.0, 1.5}, 0, 1e7, true, false, {}, "ellipsoid semi-axes"},
        {"shape/size", Type::Vec3, {6.0, 4.0, 2.0}, 0, 1e7, true, false, {}, "box edge lengths"},
        {"shape/blobs", Type::Blobs, defaultBlobs(), 0, 0, false, false, {}, "1 to 64 spheres {\"center\": [x,y,z], \"radius\": r > 0}, joined by a smooth union"},
        {"shape/blend", Type::Number, 0.8, 0, 1e6, false, false, {}, "smooth-union width of the blobs in world units (0 = hard union)"},
        {"shape/falloff", Type::Number, 1.0, 0, 1e6, true, false, {}, "depth below the shape's surface over which the envelope rises from 0 to 1 (world units)"},
        {"shape/height/enabled", Type::Bool, true, 0, 0, false, false, {}, "multiply the envelope by a height gradient (a flat cloud base)"},
        {"shape/height/base", Type::Number, 0.45, -1e7, 1e7, false, false, {}, "world z of the flat base: the envelope is 0 below it"},
        {"shape/height/width", Type::Number, 0.35, 0, 1e6, true, false, {}, "height over which the gradient rises from 0 at the base to 1"},

        {"density/amplitude", Type::Number, 3.0, 0, 100, true, false, {}, "gain on the fractal before it maps to [0, 1): n = sat(0.5 + 0.5 * amplitude * fbm) (turbulence, ridged: sat(amplitude * value)), sat(x) = x / sqrt(1 + x^2) for x > 0, else 0; larger = billowier"},
        {"density/coverage", Type::Number, 1.5, 0, 4, false, false, {}, "how much of the envelope the noise fills: d1 = max(n - (1 - coverage * e), 0); larger values fill more"},
        {"density/erosion", Type::Number, 0.35, 0, 1, false, false, {}, "strength of the erosion noise on thin parts: d2 = max(d1 - erosion * m * (1 - min(d1, 1)), 0); 0 = not computed"},
        {"density/erosionFrequency", Type::Number, 4.0, 0, 1e3, true, false, {}, "frequency of the erosion noise, as a multiple of fractal/frequency"},
        {"density/erosionOctaves", Type::Number, 3.0, 0, 16, true, false, {}, "octaves of the erosion fBm (same variant, lacunarity and gain)"},
        {"density/remap", Type::Pair, {0.0, 0.6}, -1, 2, false, false, {}, "[low, high]: r = sat((d2 - low) / (high - low)), a smooth saturation below 1 (no plateau); high > low"},
        {"density/contrast", Type::Number, 1.0, 0.05, 20, false, false, {}, "exponent on r (1 = linear, > 1 = harder edges)"},
        {"density/scale", Type::Number, 1.0, 0, 1e3, true, false, {}, "final multiplier: density = scale * r^contrast"},
        {"density/threshold", Type::Number, 0.02, 0, 1e3, false, false, {}, "voxels with density <= threshold stay inactive (background 0)"},

        {"animation/frames", Type::Frames, {1, 48}, 0, 1e6, false, false, {}, "[first, last] frame numbers (inclusive), 0 <= first <= last"},
        {"animation/fps", Type::Number, 24.0, 0, 1000, true, false, {}, "frames per second; frame f is at time t = f / fps"},
        {"animation/wind", Type::Vec3, {0.15, 0.05, 0.0}, -1e4, 1e4, false, false, {}, "drift of the noise through the shape, world units per second (must be 0 with a loop)"},
        {"animation/evolution", Type::Number, 0.25, -1e4, 1e4, false, false, {}, "speed along the 4th noise axis w, lattice units per second; 0 = 3D noise"},
        {"animation/loop", Type::Integer, 0, 0, 1e6, false, false, {}, "loop length L in frames (0 = none): frame f equals frame f + L"},

        {"velocity/enabled", Type::Bool, false, 0, 0, false, false, {}, "also write a 'velocity' vec3 grid on the density's active voxels: wind + scale * curl of a noise potential, world units per second (Blender's motion blur; --velocity sets it)"},
        {"velocity/scale", Type::Number, 1.0, 0, 1e4, false, false, {}, "speed of the curl part in world units per second: v = wind + scale * curl_q psi, psi three fBm fields in noise units q"},
        {"velocity/frequency", Type::Number, 0.5, 0, 1e6, true, false, {}, "lattice units per world unit of the potential's first octave (the size of the swirls)"},
        {"velocity/octaves", Type::Number, 2.0, 0, 16, true, false, {}, "octaves of the potential's fBm (fractal/lacunarity and gain; band-limited with fractal/bandLimit)"},
        {"velocity/wind", Type::Bool, true, 0, 0, false, false, {}, "add animation/wind (the drift of the noise through the shape, the density's own motion) to the velocity"},

        {"outputs/path", Type::String, "cloud_####.vdb", 0, 0, false, false, {}, "file name pattern in the output folder; one run of '#' becomes the zero-padded frame number"},
        {"outputs/grid", Type::String, "density", 0, 0, false, false, {}, "name of the density grid (Blender's Principled Volume reads 'density')"},
        {"outputs/temperature", Type::Bool, false, 0, 0, false, false, {}, "also write a 'temperature' grid: the shape envelope e at the active voxels"},
        {"outputs/codec", Type::Enum, "blosc", 0, 0, false, false, {"blosc", "none"}, "compression of the .vdb file"},
        {"outputs/half", Type::Bool, false, 0, 0, false, false, {}, "store 16-bit floats (smaller files; --half sets it too)"},
    };
    return kFields;
}

std::string typeName(Type t)
{
    switch (t) {
        case Type::Number: return "number";
        case Type::Integer: return "integer";
        case Type::Bool: return "boolean";
        case Type::Enum: return "string";
        case Type::String: return "string";
        case Type::Vec3: return "[x, y, z] numbers";
        case Type::Vec4: return "[x, y, z, w] numbers";
        case Type::Pair: return "[low, high] numbers";
        case Type::Frames: return "[first, last] integers";
        case Type::Blobs: return "array of {center, radius}";
    }
    return "?";
}

std::string rangeText(const Field& f)
{
    if (f.type == Type::Enum) {
        std::string s;
        for (const auto& n : f.names) s += (s.empty() ? "" : ", ") + n;
        return "one of: " + s;
    }
    if (f.type == Type::Bool) return "true or false";
    if (f.type == Type::String || f.type == Type::Blobs) return "see meaning";
    std::string lo = std::isinf(f.lo) ? "-inf" : num(f.lo), hi = std::isinf(f.hi) ? "inf" : num(f.hi);
    return std::string(f.loOpen ? "(" : "[") + lo + ", " + hi + (f.hiOpen || std::isinf(f.hi) ? ")" : "]");
}

/// Everything the validator needs to say where a problem is.
struct Context {
    std::string source;
    std::map<std::string, int> lines;

    int lineOf(const std::string& ptr) const
    {
        // The nearest enclosing pointer that the scanner saw (a default-filled key has no line).
        std::string p = ptr;
        for (;;) {
            auto it = lines.find(p);
            if (it != lines.end()) return it->second;
            const size_t slash = p.rfind('/');
            if (slash == std::string::npos || p.empty()) return 0;
            p = p.substr(0, slash);
        }
    }
    [[noreturn]] void fail(const std::string& ptr, const std::string& msg) const
    {
        const int line = lineOf(ptr);
        std::string where = source;
        if (line > 0) where += ":" + std::to_string(line);
        throw SceneError(ptr, line, where + ": " + (ptr.empty() ? "/" : ptr) + ": " + msg);
    }
};

void checkNumber(const Context& cx, const Field& f, const std::string& ptr, const json& v, bool integer)
{
    if (!v.is_number() || (integer && !v.is_number_integer() &&
                           !(v.is_number_float() && std::floor(v.get<double>()) == v.get<double>())))
        cx.fail(ptr, std::string("must be ") + (integer ? "an integer" : "a number") + " in " + rangeText(f) +
                         ", got " + v.dump());
    const double x = v.get<double>();
    if (!std::isfinite(x)) cx.fail(ptr, "must be finite, got " + v.dump());
    const bool okLo = f.loOpen ? x > f.lo : x >= f.lo;
    const bool okHi = f.hiOpen ? x < f.hi : x <= f.hi;
    if (!okLo || !okHi) cx.fail(ptr, "must be in " + rangeText(f) + ", got " + num(x));
}

void checkArray(const Context& cx, const Field& f, const std::string& ptr, const json& v, size_t n, bool integer)
{
    if (!v.is_array() || v.size() != n)
        cx.fail(ptr, "must be " + typeName(f.type) + " (an array of " + std::to_string(n) + "), got " + v.dump());
    for (size_t i = 0; i < n; ++i) checkNumber(cx, f, ptr + "/" + std::to_string(i), v[i], integer);
}

void checkField(const Context& cx, const Field& f, const std::string& ptr, const json& v)
{
    switch (f.type) {
        case Type::Number: checkNumber(cx, f, ptr, v, false); break;
        case Type::Integer: checkNumber(cx, f, ptr, v, true); break;
        case Type::Bool:
            if (!v.is_boolean()) cx.fail(ptr, "must be true or false, got " + v.dump());
            break;
        case Type::Enum: {
            if (!v.is_string()) cx.fail(ptr, "must be a string, " + rangeText(f) + "; got " + v.dump());
            const auto s = v.get<std::string>();
            if (std::find(f.names.begin(), f.names.end(), s) == f.names.end())
                cx.fail(ptr, "unknown value \"" + s + "\"; allowed: " + rangeText(f).substr(8));
            break;
        }
        case Type::String:
            if (!v.is_string()) cx.fail(ptr, "must be a string, got " + v.dump());
            break;
        case Type::Vec3: checkArray(cx, f, ptr, v, 3, false); break;
        case Type::Vec4: checkArray(cx, f, ptr, v, 4, false); break;
        case Type::Pair: checkArray(cx, f, ptr, v, 2, false); break;
        case Type::Frames: checkArray(cx, f, ptr, v, 2, true); break;
        case Type::Blobs: {
            if (!v.is_array() || v.empty() || v.size() > 64)
                cx.fail(ptr, "must be an array of 1 to 64 blobs {\"center\": [x, y, z], \"radius\": r}, got " +
                                 (v.is_array() ? std::to_string(v.size()) + " blobs" : v.dump()));
            const Field center{"", Type::Vec3, nullptr, -1e7, 1e7, false, false, {}, ""};
            const Field radius{"", Type::Number, nullptr, 0, HUGE_VAL, true, false, {}, ""};
            for (size_t i = 0; i < v.size(); ++i) {
                const std::string bp = ptr + "/" + std::to_string(i);
                const json& b = v[i];
                if (!b.is_object()) cx.fail(bp, "a blob must be an object {\"center\": [x, y, z], \"radius\": r}");
                for (auto it = b.begin(); it != b.end(); ++it)
                    if (it.key() != "center" && it.key() != "radius")
                        cx.fail(bp + "/" + it.key(), "unknown key \"" + it.key() + "\"; allowed: center, radius");
                if (!b.contains("center") || !b.contains("radius"))
                    cx.fail(bp, "a blob needs both \"center\" and \"radius\"");
                checkArray(cx, center, bp + "/center", b["center"], 3, false);
                checkNumber(cx, radius, bp + "/radius", b["radius"], false);
            }
            break;
        }
    }
}

/// The value in the type of its field (4 -> 4.0 for numbers), so that equal scenes print equal JSON
/// (the rerun check compares the stored scene text).
json canonical(const Field& f, const json& v)
{
    auto dbl = [](const json& x) { return json(x.get<double>()); };
    auto vec = [&](const json& a) {
        json r = json::array();
        for (const json& x : a) r.push_back(dbl(x));
        return r;
    };
    switch (f.type) {
        case Type::Number: return dbl(v);
        case Type::Integer: return json(int64_t(v.get<double>()));
        case Type::Vec3:
        case Type::Vec4:
        case Type::Pair: return vec(v);
        case Type::Frames: return json::array({int64_t(v[0].get<double>()), int64_t(v[1].get<double>())});
        case Type::Blobs: {
            json r = json::array();
            for (const json& b : v) r.push_back({{"center", vec(b["center"])}, {"radius", dbl(b["radius"])}});
            return r;
        }
        default: return v;
    }
}

/// Check the user's object at @a ptr ("" = root, "/shape", ...) against the field table and copy
/// each value into @a filled (which holds every default).
void walk(const Context& cx, const json& user, const std::string& ptr, json& filled)
{
    const std::string prefix = ptr.empty() ? "" : ptr.substr(1) + "/";
    if (!user.is_object()) cx.fail(ptr, "must be an object {...}, got " + user.dump());
    for (auto it = user.begin(); it != user.end(); ++it) {
        const std::string key = it.key();
        const std::string childPath = prefix + key;
        const std::string childPtr = ptr + "/" + key;
        const Field* leaf = nullptr;
        bool isSection = false;
        for (const Field& f : fields()) {
            if (f.path == childPath) leaf = &f;
            else if (f.path.compare(0, childPath.size() + 1, childPath + "/") == 0) isSection = true;
        }
        if (leaf) {
            checkField(cx, *leaf, childPtr, it.value());
            filled[json::json_pointer(childPtr)] = canonical(*leaf, it.value());
        } else if (isSection) {
            walk(cx, it.value(), childPtr, filled);
        } else {
            std::vector<std::string> allowed;
            for (const Field& f : fields()) {
                if (f.path.compare(0, prefix.size(), prefix) != 0) continue;
                const std::string rest = f.path.substr(prefix.size());
                const std::string first = rest.substr(0, rest.find('/'));
                if (std::find(allowed.begin(), allowed.end(), first) == allowed.end()) allowed.push_back(first);
            }
            std::string list;
            for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
            cx.fail(childPtr, "unknown key \"" + key + "\"; allowed here: " + list);
        }
    }
}

json defaultsJson()
{
    json j = json::object();
    for (const Field& f : fields()) j[json::json_pointer("/" + f.path)] = canonical(f, f.def);
    return j;
}

Vec3 vec3(const json& v) { return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}; }

/// Seed offset 61 * frac(seed * alpha_a): alpha is the R4 low-discrepancy sequence 1/g^(a+1),
/// g the root of x^5 = x + 1 (Roberts, "The unreasonable effectiveness of quasirandom sequences", 2018).
constexpr double kSeedAlpha[4] = {0.8566748838545029, 0.7338918566271551, 0.6287067210378087, 0.5385972572236101};

/// The scene's keys from a document that the schema has validated and completed (every key present).
Scene readKeys(const json& j)
{
    Scene s{Scene::Blank{}};
    auto at = [&](const char* p) -> const json& { return j.at(json::json_pointer(p)); };
    s.domainMin = vec3(at("/domain/min"));
    s.domainMax = vec3(at("/domain/max"));
    s.voxelSize = at("/domain/voxelSize").get<double>();

    s.noise.variant = *noise::parseVariant(at("/noise/variant").get<std::string>());
    s.noise.hash = *noise::parseHash(at("/noise/hash").get<std::string>());
    s.noise.mode = *noise::parseMode(at("/noise/mode").get<std::string>());
    s.noise.precision = *noise::parsePrecision(at("/noise/precision").get<std::string>());
    s.noise.tableRes = at("/noise/tableRes").get<int>();
    s.seed = uint64_t(at("/noise/seed").get<double>());
    for (int a = 0; a < 4; ++a) s.offset[size_t(a)] = at("/noise/offset")[size_t(a)].get<double>();

    s.fractal.kind = *noise::parseFractal(at("/fractal/kind").get<std::string>());
    s.fractal.octaves = at("/fractal/octaves").get<double>();
    s.fractal.lacunarity = at("/fractal/lacunarity").get<double>();
    s.fractal.gain = at("/fractal/gain").get<double>();
    s.fractal.ridgeOffset = at("/fractal/ridgeOffset").get<double>();
    s.fractal.ridgeGain = at("/fractal/ridgeGain").get<double>();
    s.frequency = at("/fractal/frequency").get<double>();
    s.bandLimit = at("/fractal/bandLimit").get<bool>();

    const std::string type = at("/shape/type").get<std::string>();
    s.shape = type == "sphere" ? ShapeType::Sphere : type == "ellipsoid" ? ShapeType::Ellipsoid
            : type == "box"    ? ShapeType::Box    : ShapeType::Blobs;
    s.center = vec3(at("/shape/center"));
    s.radius = at("/shape/radius").get<double>();
    s.radii = vec3(at("/shape/radii"));
    s.size = vec3(at("/shape/size"));
    s.blobs.clear();
    for (const json& b : at("/shape/blobs")) s.blobs.push_back({vec3(b["center"]), b["radius"].get<double>()});
    s.blend = at("/shape/blend").get<double>();
    s.falloff = at("/shape/falloff").get<double>();
    s.heightEnabled = at("/shape/height/enabled").get<bool>();
    s.heightBase = at("/shape/height/base").get<double>();
    s.heightWidth = at("/shape/height/width").get<double>();

    s.amplitude = at("/density/amplitude").get<double>();
    s.coverage = at("/density/coverage").get<double>();
    s.erosion = at("/density/erosion").get<double>();
    s.erosionFrequency = at("/density/erosionFrequency").get<double>();
    s.erosionOctaves = at("/density/erosionOctaves").get<double>();
    s.remap = {at("/density/remap")[0].get<double>(), at("/density/remap")[1].get<double>()};
    s.contrast = at("/density/contrast").get<double>();
    s.scale = at("/density/scale").get<double>();
    s.threshold = at("/density/threshold").get<double>();

    s.frameStart = at("/animation/frames")[0].get<int>();
    s.frameEnd = at("/animation/frames")[1].get<int>();
    s.fps = at("/animation/fps").get<double>();
    s.wind = vec3(at("/animation/wind"));
    s.evolution = at("/animation/evolution").get<double>();
    s.loop = at("/animation/loop").get<int>();

    s.velocity = at("/velocity/enabled").get<bool>();
    s.velocityScale = at("/velocity/scale").get<double>();
    s.velocityFrequency = at("/velocity/frequency").get<double>();
    s.velocityOctaves = at("/velocity/octaves").get<double>();
    s.velocityWind = at("/velocity/wind").get<bool>();

    s.path = at("/outputs/path").get<std::string>();
    s.grid = at("/outputs/grid").get<std::string>();
    s.temperature = at("/outputs/temperature").get<bool>();
    s.codec = at("/outputs/codec").get<std::string>() == "none" ? Codec::None : Codec::Blosc;
    s.half = at("/outputs/half").get<bool>();
    return s;
}

/// The checks between keys, and what follows from them (the loop's period and evolution).
void checkKeys(const Context& cx, Scene& s)
{
    static const char* kAxis[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a)
        if (!(s.domainMax[size_t(a)] > s.domainMin[size_t(a)]))
            cx.fail("/domain/max", std::string("must exceed /domain/min on every axis, but on ") + kAxis[a] + " max " +
                                       num(s.domainMax[size_t(a)]) + " <= min " + num(s.domainMin[size_t(a)]) +
                                       " (an empty domain)");
    // Voxel indices are OpenVDB's int32 coordinates (kept within 2^30, leaving room for the tree's
    // nodes): a tiny voxel size overflows them, and is refused before the index box is computed.
    for (int a = 0; a < 3; ++a) {
        const double extent = std::max(std::fabs(s.domainMin[size_t(a)]), std::fabs(s.domainMax[size_t(a)]));
        if (!(extent / s.voxelSize <= 1073741824.0)) {
            cx.fail("/domain/voxelSize", "voxel size " + num(s.voxelSize) + " puts voxel indices on " + kAxis[a] +
                                             " beyond 2^30, the index range of OpenVDB grids; use a voxel size of at least " +
                                             num(extent / 1073741824.0) + " (or a smaller domain)");
        }
    }
    const IndexBox box = domainIndexBox(s);
    for (int a = 0; a < 3; ++a)
        if (box.hi[size_t(a)] < box.lo[size_t(a)])
            cx.fail("/domain/voxelSize", "no voxel centre lies inside the domain on " + std::string(kAxis[a]) +
                                             " (voxel size " + num(s.voxelSize) + " is larger than the extent); use a smaller voxel size");
    if (double(box.voxels()) > 1e13)
        cx.fail("/domain/voxelSize", "the domain has " + num(double(box.voxels())) +
                                         " voxels (more than 1e13); use a larger voxel size or a smaller domain");
    if (s.remap[1] <= s.remap[0])
        cx.fail("/density/remap", "high (" + num(s.remap[1]) + ") must be greater than low (" + num(s.remap[0]) + ")");
    if (s.frameEnd < s.frameStart)
        cx.fail("/animation/frames", "first frame " + std::to_string(s.frameStart) + " is after last frame " +
                                         std::to_string(s.frameEnd) + "; use [first, last] with first <= last");

    // Output names: one run of '#', a plain file name ending in .vdb.
    const size_t h0 = s.path.find('#');
    const size_t h1 = h0 == std::string::npos ? h0 : s.path.find_first_not_of('#', h0);
    if (h0 == std::string::npos || (h1 != std::string::npos && s.path.find('#', h1) != std::string::npos))
        cx.fail("/outputs/path", "must contain exactly one run of '#' for the frame number (e.g. \"cloud_####.vdb\"), got \"" + s.path + "\"");
    if (s.path.find('/') != std::string::npos || s.path.find('\\') != std::string::npos)
        cx.fail("/outputs/path", "must be a file name without folders (use -o DIR for the folder), got \"" + s.path + "\"");
    if (s.path.size() < 4 || s.path.compare(s.path.size() - 4, 4, ".vdb") != 0)
        cx.fail("/outputs/path", "must end in .vdb, got \"" + s.path + "\"");
    if (s.grid.empty() || s.grid.size() > 64 || s.grid.find_first_of(" \t\n/\\\"") != std::string::npos)
        cx.fail("/outputs/grid", "must be a name of 1 to 64 characters without spaces, slashes or quotes, got \"" + s.grid + "\"");
    if (s.temperature && s.grid == "temperature")
        cx.fail("/outputs/grid", "cannot be \"temperature\" while /outputs/temperature is true (two grids of one name)");

    if (s.velocity && s.grid == "velocity")
        cx.fail("/outputs/grid", "cannot be \"velocity\" while /velocity/enabled is true (two grids of one name)");

    // Loop: the w axis gets period K, and evolution is snapped so that L frames span exactly K.
    s.evolutionUsed = s.evolution;
    if (s.loop > 0) {
        if (s.evolution == 0)
            cx.fail("/animation/loop", "a loop needs /animation/evolution != 0 (without it the scene is static)");
        if (s.wind[0] != 0 || s.wind[1] != 0 || s.wind[2] != 0)
            cx.fail("/animation/wind", "must be [0, 0, 0] when /animation/loop is set: a drift never comes back to its "
                                       "start; a loop animates along the periodic w axis only");
        if (!noise::variantInfo(s.noise.variant).periodic)
            cx.fail("/noise/variant", std::string("\"") + noise::toString(s.noise.variant) +
                                          "\" has no axis periods, which a loop needs; use modified, value-linear or value-cubic");
        const double k = std::round(std::fabs(s.evolution) * double(s.loop) / s.fps);
        s.loopPeriod = uint64_t(std::max(1.0, k));
        s.evolutionUsed = std::copysign(double(s.loopPeriod) * s.fps / double(s.loop), s.evolution);
        s.noise.period[3] = s.loopPeriod;
    }
    try {
        noise::validate(s.noise, s.noiseDims());
    } catch (const std::invalid_argument& e) {
        const auto& info = noise::variantInfo(s.noise.variant);
        if (s.animated() && info.maxDims < 4)
            cx.fail("/noise/variant", std::string("\"") + info.name + "\" has no 4D, but the scene is animated (/animation/evolution != 0); use a 4D noise (modified, improved, value-*) or evolution 0");
        cx.fail("/noise", e.what());
    }
    noise::FractalSpec fs = s.fractal;
    try {
        noise::validate(fs, s.noise);
    } catch (const std::invalid_argument& e) {
        cx.fail("/fractal", e.what());
    }

    // The velocity's curl takes the noise's analytic gradients (velocity.h), which not every noise has.
    if (s.velocity && !noise::hasGradient(s.noise, s.noiseDims())) {
        if (s.noise.mode == noise::Mode::Table && s.noise.variant == noise::Variant::Modified)
            cx.fail("/noise/mode", "\"table\" has no analytic gradient (its bilinear texels have no continuous slope), which "
                                   "/velocity/enabled needs; use direct, factored or rows, or turn the velocity off");
        cx.fail("/noise/variant", std::string("\"") + noise::toString(s.noise.variant) +
                                      "\" has no analytic gradient, which /velocity/enabled needs (the curl of the potential); "
                                      "use modified (direct, factored or rows) or improved, or turn the velocity off");
    }
}

Scene build(const Context& cx, const json& j)
{
    Scene s = readKeys(j);
    checkKeys(cx, s);
    s.json = j.dump(2);
    return s;
}

}  // namespace

uint64_t IndexBox::voxels() const
{
    uint64_t n = 1;
    for (int a = 0; a < 3; ++a) n *= hi[size_t(a)] >= lo[size_t(a)] ? uint64_t(hi[size_t(a)] - lo[size_t(a)] + 1) : 0;
    return n;
}

IndexBox domainIndexBox(const Scene& s)
{
    IndexBox b{};
    for (int a = 0; a < 3; ++a) {
        // Voxel centres i * voxelSize inside [min, max].
        b.lo[size_t(a)] = int64_t(std::ceil(s.domainMin[size_t(a)] / s.voxelSize));
        b.hi[size_t(a)] = int64_t(std::floor(s.domainMax[size_t(a)] / s.voxelSize));
    }
    return b;
}

double frameTime(const Scene& s, int frame)
{
    if (s.loop > 0) {
        const int phase = ((frame % s.loop) + s.loop) % s.loop;
        return double(phase) / s.fps;
    }
    return double(frame) / s.fps;
}

std::string framePath(const std::string& pattern, int frame)
{
    const size_t h0 = pattern.find('#');
    if (h0 == std::string::npos) return pattern;
    size_t h1 = pattern.find_first_not_of('#', h0);
    if (h1 == std::string::npos) h1 = pattern.size();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%0*d", int(h1 - h0), frame);
    return pattern.substr(0, h0) + buf + pattern.substr(h1);
}

Scene parseScene(const std::string& text, const std::string& source)
{
    // A scene nests 4 levels; far deeper input would only make the recursive scanners and dump() overflow the stack.
    constexpr int kMaxDepth = 32;
    if (const int deep = detail::lineTooDeep(text, kMaxDepth))
        throw SceneError("", deep, source + ":" + std::to_string(deep) + ": not a scene: arrays or objects nested deeper than " +
                                       std::to_string(kMaxDepth) + " levels (a scene has at most 4)");
    // nlohmann's lexer takes a NUL byte for the end of the input and would drop what follows it.
    if (const size_t nul = text.find('\0'); nul != std::string::npos) {
        const int line = detail::lineOfOffset(text, nul);
        throw SceneError("", line, source + ":" + std::to_string(line) + ": not valid JSON: a NUL byte (offset " +
                                       std::to_string(nul) + "); a scene is JSON text");
    }
    Context cx{source, detail::jsonLines(text)};
    json user;
    try {
        user = json::parse(text, nullptr, true, /*ignore_comments=*/true);
    } catch (const json::parse_error& e) {
        const int line = detail::lineOfOffset(text, e.byte > 0 ? e.byte - 1 : 0);
        std::string msg = e.what();
        const size_t p = msg.find("syntax error");
        if (p != std::string::npos) msg = msg.substr(p);
        throw SceneError("", line, source + ":" + std::to_string(line) + ": not valid JSON: " + msg);
    } catch (const json::exception& e) {
        // nlohmann rejects numbers beyond a double ("number overflow parsing '1e999'") without a position.
        std::string msg = e.what();
        const size_t q0 = msg.find('\''), q1 = q0 == std::string::npos ? q0 : msg.find('\'', q0 + 1);
        const std::string token = q1 == std::string::npos ? "" : msg.substr(q0 + 1, q1 - q0 - 1);
        const std::string ptr = token.empty() ? "" : detail::pointerOfLiteral(text, token);
        if (!ptr.empty()) cx.fail(ptr, "must be a finite number, got " + token + " (beyond the range of a double)");
        throw SceneError("", 0, source + ": not valid JSON: " + msg);
    }
    json filled = defaultsJson();
    walk(cx, user, "", filled);
    // /noise/mode's default, rows, is modified noise's: the other variants have one form, direct.
    const json::json_pointer modeKey("/noise/mode");
    if (!user.contains(modeKey) && filled.at(json::json_pointer("/noise/variant")) != "modified") filled[modeKey] = "direct";
    Scene s = build(cx, filled);
    for (int a = 0; a < 4; ++a) {
        const double f = double(s.seed) * kSeedAlpha[a];
        s.offset[size_t(a)] += 61.0 * (f - std::floor(f));
    }
    return s;
}

Scene defaultScene()
{
    static const Scene kDefault = parseScene("{}", "(default scene)");
    return kDefault;
}

Scene::Scene() : Scene(defaultScene()) {}

Scene loadSceneFile(const std::string& path)
{
    if (path.empty()) return defaultScene();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw std::invalid_argument("scene file not found: " + path);
    if (std::filesystem::is_directory(path, ec)) throw std::invalid_argument("scene file is a folder: " + path);
    // A scene is a few KiB; refuse to read a disk image or a device named by mistake.
    constexpr std::uintmax_t kMaxSceneBytes = 16u << 20;
    if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) > kMaxSceneBytes)
        throw std::invalid_argument("scene file " + path + " is larger than 16 MiB; a scene is a small JSON file");
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    if (!in || in.bad()) throw std::invalid_argument("cannot read scene file " + path);
    return parseScene(ss.str(), path);
}

void setHalf(Scene& s, bool half)
{
    json j = json::parse(s.json);
    j["outputs"]["half"] = half;
    s.half = half;
    s.json = j.dump(2);
}

void setVelocity(Scene& s, bool on)
{
    json j = json::parse(s.json);
    j["velocity"]["enabled"] = on;
    s.velocity = on;
    s.json = j.dump(2);
}

std::vector<KeyDoc> sceneReference()
{
    std::vector<KeyDoc> out;
    for (const Field& f : fields())
        out.push_back({"/" + f.path, typeName(f.type), f.def.dump(), rangeText(f), f.meaning});
    return out;
}

}  // namespace voxnoise::volumes
