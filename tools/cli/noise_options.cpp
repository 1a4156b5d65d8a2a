/// @file noise_options.cpp  Parsing and checking of the shared noise options.
#include "noise_options.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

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
    noise::NoiseArgs a;
    a.noise = o.noise;
    auto given = [&sub](const char* option) { return sub.count(option) > 0; };
    if (given("--hash")) a.hash = o.hash;
    if (given("--mode")) a.mode = o.mode;
    if (given("--precision")) a.precision = o.precision;
    if (given("--fractal")) a.fractal = o.fractal;
    if (given("--table-res")) a.tableRes = o.tableRes;
    if (given("--period")) a.period = parseNumberList(o.period, "--period");  // also an explicit empty --period, refused there
    if (given("--frequency")) a.frequency = o.frequency;
    if (given("--octaves")) a.octaves = o.octaves;
    if (given("--lacunarity")) a.lacunarity = o.lacunarity;
    if (given("--gain")) a.gain = o.gain;
    if (given("--footprint")) a.footprint = o.footprint;
    try {
        return noise::resolveNoiseArgs(a);
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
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
