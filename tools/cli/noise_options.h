/// @file noise_options.h  The noise and fractal options shared by the commands that evaluate noise.
#pragma once

#include "command.h"

#include <voxnoise/noise/options.h>

#include <string>

namespace voxnoise::tools {

struct NoiseOptions {
    std::string noise, hash = "bbs61", mode = "direct", precision = "float", period, fractal = "none";
    int tableRes = 16;
    double frequency = 1.0, octaves = 6.0, lacunarity = 2.0, gain = 0.5, footprint = 0.0;
};

using NoiseSetup = noise::NoiseSetup;

void addNoiseOptions(CLI::App& sub, NoiseOptions& o, bool requireNoise);

/// The options given, through noise::resolveNoiseArgs (the checks Python's sample() shares);
/// throws UsageError naming the option.
NoiseSetup resolveNoiseOptions(const CLI::App& sub, const NoiseOptions& o);

}  // namespace voxnoise::tools
