/// @file plot.h  `voxnoise-render plot`: the log-log chart of error against run time for `voxnoise report accuracy`.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace voxnoise::render {

/// Add the options of `plot` to @a sub; the returned function draws the chart (exit code).
/// @a argc, @a argv are the process's own, for the Xvfb re-run when there is no display.
std::function<int()> setupPlot(CLI::App& sub, int argc, char** argv);

}  // namespace voxnoise::render
