/// @file options.h  The noise and fractal options of `voxnoise sample` and `voxnoise.sample()`, checked in one place.
///
/// The command line (tools/cli/noise_options.cpp) and the Python module (python/src/points.cpp)
/// fill a NoiseArgs with what their caller gave and call resolveNoiseArgs, so every default,
/// check and message is the same; only the names of the options in the messages differ
/// (`--table-res` against `table_res`), given by the caller.
#pragma once

#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace voxnoise::noise {

/// What the caller gave; an empty optional is an option not given (its default applies).
struct NoiseArgs {
    std::optional<std::string> noise, hash, mode, precision, fractal;
    std::optional<int> tableRes;
    std::optional<std::vector<double>> period;  ///< X,Y,Z,W in lattice units (0 = none)
    std::optional<double> frequency, octaves, lacunarity, gain, footprint;
};

/// The resolved noise, fractal and point scale.
struct NoiseSetup {
    NoiseSpec noise;
    FractalSpec fractal;
    double frequency = 1.0;
};

/// How an option is named in messages: called with its command-line name without the dashes
/// ("table-res"); the command line gives "--table-res", Python "table_res".
using OptionName = std::function<std::string(const std::string& option)>;

/// The command line's names ("--table-res").
std::string commandLineName(const std::string& option);

/// Check names and numbers and build the specs (defaults: hash bbs61, mode direct, precision
/// float, fractal none, frequency 1, octaves 6, lacunarity 2, gain 0.5, footprint 0, table
/// resolution 16).  Throws std::invalid_argument naming the option by @a name.  A missing noise
/// is refused.
NoiseSetup resolveNoiseArgs(const NoiseArgs& args, const OptionName& name = commandLineName);

}  // namespace voxnoise::noise
