/// @file context.h  An offscreen OpenGL 4.5 core context behind one small class (OSMesa back-end).
///
/// The GL entry points are loaded through glad 2 from OSMesaGetProcAddress, never from libGL:
/// with libGL and libOSMesa in one process every GL call silently goes to glvnd and does nothing
/// (docs/ENVIRONMENT.md, "OSMesa").  Include <voxnoise/gpu/gl.h> for the GL functions.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

namespace voxnoise::gpu {

/// A GL failure: context creation, an unsupported version, a GL error code, an incomplete FBO.
struct GlError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// What the driver says about itself.
struct GlInfo {
    std::string vendor, renderer, version, glsl;
};

/// One offscreen GL 4.5 core context, current on the calling thread after construction.
/// The default framebuffer is a width x height RGBA8 buffer; rendering code uses its own FBOs.
class GlContext {
public:
    /// Creates the context (OSMesaCreateContextAttribs, core profile 4.5), makes it current and
    /// loads the GL functions.  Throws GlError with what failed and what to install.
    explicit GlContext(int width = 64, int height = 64);
    ~GlContext();
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    void makeCurrent();
    const GlInfo& info() const { return mInfo; }
    const char* backend() const { return "osmesa"; }

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
    GlInfo mInfo;
};

/// Throws GlError naming @a where if glGetError() reports an error.
void checkGl(const char* where);

}  // namespace voxnoise::gpu
