/// @file gl.h  The GL 4.5 core functions, from the glad 2 loader generated at build time (never libGL).
#pragma once

#include <glad/gl.h>
