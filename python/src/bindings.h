/// @file bindings.h  What the parts of the voxnoise Python module share: their bind functions and the noise-option parser.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include <voxnoise/noise/options.h>

namespace voxnoise::python {

namespace py = pybind11;

/// The options of `voxnoise sample` as keywords ({"noise": "modified", "hash": "pcg", "table_res": 8,
/// "period": [0, 0, 0, 48], ...}, only those the caller gave) through noise::resolveNoiseArgs, the
/// command line's checks and defaults; messages name the keywords (pythonName).  Throws
/// std::invalid_argument (ValueError).
noise::NoiseSetup parseNoiseArgs(const py::dict& args);

/// A command-line option's name as the Python keyword: "table-res" -> "table_res".
std::string pythonName(const std::string& option);

void bindPoints(py::module_& m);  ///< sample, grid (points.cpp)
void bindClouds(py::module_& m);  ///< Scene, cloud, read_grid, info (clouds.cpp)

}  // namespace voxnoise::python
