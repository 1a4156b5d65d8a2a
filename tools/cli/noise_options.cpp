/// @file noise_options.cpp  Parsing and checking of the shared noise options.
#include "noise_options.h"

#include <cmath>
#include <cstdlib>

namespace voxnoise::tools {

void addNoiseOptions(CLI::App& sub, NoiseOptions& o, bool requireNoise)
{
    auto* n = sub.add_option("--noise", o.noise, "Variant: " + noise::variantNames());
    if (requireNoise) n->required();
    sub.add_option("--hash", o.hash, "Hash of modified and value noise: " + noise::hashNames())->capture_default_str();
    sub.add_option("--mode", o.mode, "Evaluation of modified noise: direct (1D-4D), factored (3D, 4D), table (2D-4D), rows (2D-4D; the direct function by x rows of a cell, other last bits)")
        ->capture_default_str();
    sub.add_option("--table-res", o.tableRes, "Texels per lattice unit of the table mode (1-256)")->capture_default_str();
    sub.add_option("--precision", o.precision, "float or double")->capture_default_str();
    sub.add_option("--period", o.period,
                   "Integer period per axis in lattice units, X,Y,Z,W (0 = none), e.g. 0,0,0,48 for a loop in w");
    sub.add_option("--frequency", o.frequency, "Points are multiplied by this before evaluation")->capture_default_str();
    sub.add_option("--fractal", o.fractal, "none, fbm, turbulence or ridged")->capture_default_str();
    sub.add_option("--octaves", o.octaves, "Octaves, may be fractional (with --fractal)")->capture_default_str();
    sub.add_option("--lacunarity", o.lacunarity, "Frequency ratio between octaves (with --fractal)")->capture_default_str();
    sub.add_option("--gain", o.gain, "Amplitude ratio between octaves (with --fractal)")->capture_default_str();
    sub.add_option("--footprint", o.footprint,
                   "Band limit: the sample spacing in noise units; octaves above Nyquist are dropped (0 = off)")
        ->capture_default_str();
}

NoiseSetup resolveNoiseOptions(const CLI::App& sub, const NoiseOptions& o)
{
    NoiseSetup s;
    auto variant = noise::parseVariant(o.noise);
    if (!variant) throw UsageError("unknown noise '" + o.noise + "'; choose one of: " + noise::variantNames());
    s.noise.variant = *variant;
    const noise::VariantInfo& info = noise::variantInfo(*variant);
    auto hash = noise::parseHash(o.hash);
    if (!hash) throw UsageError("unknown hash '" + o.hash + "'; choose one of: " + noise::hashNames());
    if (sub.count("--hash") && !info.usesHash)
        throw UsageError(std::string("noise '") + info.name + "' has its own permutation table and takes no --hash");
    s.noise.hash = *hash;
    auto mode = noise::parseMode(o.mode);
    if (!mode) throw UsageError("unknown mode '" + o.mode + "'; choose one of: " + noise::modeNames());
    s.noise.mode = *mode;
    s.noise.tableRes = o.tableRes;
    if (sub.count("--table-res") && *mode != noise::Mode::Table)
        throw UsageError("--table-res applies to --mode table only");
    auto prec = noise::parsePrecision(o.precision);
    if (!prec) throw UsageError("unknown precision '" + o.precision + "'; choose float or double");
    s.noise.precision = *prec;
    if (sub.count("--period")) {  // also an explicit empty --period, which is refused below
        const auto k = parseNumberList(o.period, "--period");
        if (k.size() > 4) throw UsageError("--period takes at most 4 values (X,Y,Z,W), got " + std::to_string(k.size()));
        for (size_t a = 0; a < k.size(); ++a) {
            if (k[a] < 0 || k[a] != std::floor(k[a]) || k[a] > 9007199254740992.0)
                throw UsageError("--period: axis " + std::to_string(a + 1) + " has '" + std::to_string(k[a]) +
                                 "'; a period is a whole number >= 1 (0 = none)");
            s.noise.period[a] = uint64_t(k[a]);
        }
    }
    if (!std::isfinite(o.frequency) || o.frequency <= 0)
        throw UsageError("--frequency must be a finite number > 0, got " + std::to_string(o.frequency));
    s.frequency = o.frequency;
    auto fractal = noise::parseFractal(o.fractal);
    if (!fractal) throw UsageError("unknown fractal '" + o.fractal + "'; choose none, fbm, turbulence or ridged");
    s.fractal.kind = *fractal;
    if (*fractal == noise::FractalKind::None) {
        for (const char* opt : {"--octaves", "--lacunarity", "--gain", "--footprint"})
            if (sub.count(opt)) throw UsageError(std::string(opt) + " needs --fractal fbm|turbulence|ridged");
    }
    s.fractal.octaves = o.octaves;
    s.fractal.lacunarity = o.lacunarity;
    s.fractal.gain = o.gain;
    s.fractal.footprint = o.footprint;
    try {
        noise::validate(s.fractal, s.noise);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    return s;
}

std::vector<double> parseNumberList(const std::string& text, const std::string& what)
{
    std::vector<double> out;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t comma = text.find(',', start);
        const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || end == item.c_str() || *end != '\0')
            throw UsageError(what + ": '" + item + "' is not a number (expected a comma-separated list such as 0,0,0,48)");
        if (!std::isfinite(v)) throw UsageError(what + ": '" + item + "' is not finite");
        out.push_back(v);
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    return out;
}

}  // namespace voxnoise::tools
