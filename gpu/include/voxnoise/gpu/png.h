/// @file png.h  The GPU renders' images are io's (io/image.h: libpng, written through AtomicFile).
#pragma once

#include <voxnoise/io/image.h>

namespace voxnoise::gpu {

using io::Image;
using io::readPng;
using io::writePng;

}  // namespace voxnoise::gpu
