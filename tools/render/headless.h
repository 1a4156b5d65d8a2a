/// @file headless.h  Give VTK an X display: Debian's VTK 9.1 renders only through X.
#pragma once

namespace voxnoise::render {

/// When there is no DISPLAY, re-run this process under `xvfb-run -a` (once; the child sees
/// VOXNOISE_UNDER_XVFB=1).  Returns only when a display is there; throws std::runtime_error saying
/// how to install Xvfb when it is missing.
void ensureDisplay(int argc, char** argv);

}  // namespace voxnoise::render
