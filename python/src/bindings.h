/// @file bindings.h  What the parts of the voxnoise Python module share: their bind functions and the noise-option parser.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "noise_options.h"

namespace voxnoise::python {

namespace py = pybind11;

/// The options of `voxnoise sample` (["--noise", "modified", "--hash", "pcg", ...], only those the
/// caller gave) through the command line's own parser and checks, so that every default, name and
/// message is the command line's.  Throws tools::UsageError or CLI::ParseError as `voxnoise sample` would.
tools::NoiseSetup parseNoiseArgs(const std::vector<std::string>& args);

void bindPoints(py::module_& m);  ///< sample, grid (points.cpp)
void bindClouds(py::module_& m);  ///< Scene, cloud, read_grid, info (clouds.cpp)

}  // namespace voxnoise::python
