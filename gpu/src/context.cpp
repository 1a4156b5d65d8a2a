/// @file context.cpp  The OSMesa back-end of GlContext: core profile 4.5, GL loaded by glad from OSMesaGetProcAddress.
#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/gl.h>  // glad first: it stops GL/gl.h (pulled in by osmesa.h) from declaring GL itself

#include <GL/osmesa.h>

#include <cstdio>
#include <string>
#include <vector>

namespace voxnoise::gpu {

struct GlContext::Impl {
    OSMesaContext ctx = nullptr;
    std::vector<unsigned char> buffer;
    int width = 0, height = 0;
};

namespace {
GLADapiproc loadProc(const char* name)
{
    return reinterpret_cast<GLADapiproc>(OSMesaGetProcAddress(name));
}
}  // namespace

GlContext::GlContext(int width, int height) : mImpl(std::make_unique<Impl>())
{
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
        throw GlError("GL context size must be 1..16384 pixels on each side, got " + std::to_string(width) + "x" +
                      std::to_string(height));
    // docs/ENVIRONMENT.md: core 4.5 is what Mesa 22.3's llvmpipe gives through OSMesa (4.6 fails).
    const int attribs[] = {OSMESA_FORMAT,        OSMESA_RGBA, OSMESA_DEPTH_BITS,          24,
                           OSMESA_STENCIL_BITS,  0,           OSMESA_PROFILE,             OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 4,   OSMESA_CONTEXT_MINOR_VERSION, 5,
                           0};
    mImpl->ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!mImpl->ctx)
        throw GlError("OSMesaCreateContextAttribs could not create a GL 4.5 core context (needs Mesa's OSMesa with "
                      "llvmpipe: install libosmesa6-dev; Mesa >= 25.1 has no OSMesa)");
    mImpl->width = width;
    mImpl->height = height;
    mImpl->buffer.assign(size_t(width) * size_t(height) * 4, 0);
    makeCurrent();
    const int version = gladLoadGL(&loadProc);
    if (version == 0 || GLAD_VERSION_MAJOR(version) < 4 || (GLAD_VERSION_MAJOR(version) == 4 && GLAD_VERSION_MINOR(version) < 5)) {
        OSMesaDestroyContext(mImpl->ctx);
        throw GlError("the GL loader found GL " + std::to_string(GLAD_VERSION_MAJOR(version)) + "." +
                      std::to_string(GLAD_VERSION_MINOR(version)) + " through OSMesaGetProcAddress; 4.5 core is needed");
    }
    auto str = [](GLenum e) {
        const GLubyte* s = glGetString(e);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    mInfo = {str(GL_VENDOR), str(GL_RENDERER), str(GL_VERSION), str(GL_SHADING_LANGUAGE_VERSION)};
    if (mInfo.version.empty()) {
        OSMesaDestroyContext(mImpl->ctx);
        throw GlError("glGetString(GL_VERSION) returned NULL: GL calls are not reaching OSMesa (is libGL linked into "
                      "this process as well? It must not be)");
    }
}

GlContext::~GlContext()
{
    if (mImpl && mImpl->ctx) OSMesaDestroyContext(mImpl->ctx);
}

void GlContext::makeCurrent()
{
    if (!OSMesaMakeCurrent(mImpl->ctx, mImpl->buffer.data(), GL_UNSIGNED_BYTE, mImpl->width, mImpl->height))
        throw GlError("OSMesaMakeCurrent failed");
}

void checkGl(const char* where)
{
    const GLenum e = glGetError();
    if (e == GL_NO_ERROR) return;
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%04X", unsigned(e));
    throw GlError(std::string("GL error ") + hex + " after " + where);
}

}  // namespace voxnoise::gpu
