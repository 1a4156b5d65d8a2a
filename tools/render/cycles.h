/// @file cycles.h  `voxnoise render --engine cycles`: a frame or a sequence through Blender's Cycles (headless), with a sun, a sky and a Principled Volume reading `density`.
#pragma once

#include "scene_render.h"

#include <string>
#include <utility>
#include <vector>

namespace voxnoise::render {

struct CyclesOptions {
    View view;
    volumes::SunLight sun;  ///< the sun lamp's direction; extinction is the Principled Volume's density (1/m at density 1)
    int samples = 32;
    std::string grid = "density";
    /// Frames per second of the sequence (the scene's animation/fps): Blender's scene rate, which
    /// turns the velocity grid's world units per second into motion blur.  0: Blender's default.
    double fps = 0;
    /// Motion blur from the file's `velocity` grid, when it has one (shutter: half a frame).
    bool motionBlur = true;
};

/// The Blender to run: $VOXNOISE_BLENDER, else `blender` on PATH; "" when there is none.
std::string findBlender();

/// Renders each (vdb, png) pair in one headless Blender (`blender -b --factory-startup`), each PNG
/// through an io::AtomicFile (complete or absent).  Throws io::IoError (exit 1) when Blender is
/// missing (the message says how to install it and that --engine vtk needs none) or fails (its
/// last lines of output in the message).
void renderCycles(const std::vector<std::pair<std::string, std::string>>& frames, const CyclesOptions& options);

}  // namespace voxnoise::render
