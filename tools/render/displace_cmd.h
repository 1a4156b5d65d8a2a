/// @file displace_cmd.h  `voxnoise displace`: meshes and maps displaced by a scene's fractal noise.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace voxnoise::render {

/// Add the options of `displace` to @a sub; the returned function runs it (exit code).
std::function<int()> setupDisplace(CLI::App& sub);

}  // namespace voxnoise::render
