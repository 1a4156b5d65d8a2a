/// @file render.h  Renders a lit triangle mesh into an offscreen framebuffer and reads it back.
#pragma once

#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/png.h>

#include <cstdint>
#include <vector>

namespace voxnoise::gpu {

/// Renders the triangles (@a positions, @a normals: 3 floats per vertex; @a values tint the
/// colour) into a width x height RGBA8 + depth FBO, camera looking at the bounding box from a
/// fixed direction, one directional light; returns the image, rows top to bottom.
Image renderMesh(GlContext& ctx, const std::vector<float>& positions, const std::vector<float>& normals,
                 const std::vector<float>& values, const std::vector<uint32_t>& indices, int width, int height);

/// Variance of the luminance of @a img (0 for a blank image).
double lumaVariance(const Image& img);

}  // namespace voxnoise::gpu
