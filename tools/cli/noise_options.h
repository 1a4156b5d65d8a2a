/// @file noise_options.h  The noise and fractal options shared by the commands that evaluate noise.
#pragma once

#include "command.h"

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <string>

namespace voxnoise::tools {

struct NoiseOptions {
    std::string noise, hash = "bbs61", mode = "direct", precision = "float", period, fractal = "none";
    int tableRes = 16;
    double frequency = 1.0, octaves = 6.0, lacunarity = 2.0, gain = 0.5, footprint = 0.0;
};

struct NoiseSetup {
    noise::NoiseSpec noise;
    noise::FractalSpec fractal;
    double frequency = 1.0;
};

void addNoiseOptions(CLI::App& sub, NoiseOptions& o, bool requireNoise);

/// Check names and numbers and build the specs; throws UsageError naming the option.
NoiseSetup resolveNoiseOptions(const CLI::App& sub, const NoiseOptions& o);

}  // namespace voxnoise::tools
