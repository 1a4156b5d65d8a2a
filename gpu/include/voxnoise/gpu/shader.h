/// @file shader.h  GLSL programs built from named source files; errors carry the GLSL log with file and line.
#pragma once

#include <voxnoise/gpu/context.h>

#include <string>
#include <vector>

namespace voxnoise::gpu {

/// One GLSL source: @a name (e.g. "gpu/shaders/modified.glsl") is what error messages show.
struct ShaderSource {
    std::string name;
    std::string text;
};

/// A compile or link failure.  what() holds the stage, the program and the driver's log with
/// every "string:line" location rewritten as "file:line".
struct ShaderError : GlError {
    using GlError::GlError;
};

/// The GLSL file gpu/shaders/@a file (embedded at build time); throws std::out_of_range if unknown.
const ShaderSource& shaderFile(const std::string& file);

/// Lines of source k (k = 1, 2, ...) are numbered from k * kLineBlock + 1 by a #line directive, so
/// that a line number in the driver's log names its file (sources must be shorter than this).
constexpr unsigned long kLineBlock = 100000;

/// A linked program.  Each stage is "#version 450 core", the @a defines, then its sources in order,
/// numbered by kLineBlock so that the log maps back to file and line.
class Program {
public:
    /// @param label     names the program in errors
    /// @param feedback  varyings captured by transform feedback (interleaved), or none
    /// @param fragment  empty for a vertex-only program (transform feedback with rasterizer discard)
    Program(const std::string& label, const std::string& defines, const std::vector<ShaderSource>& vertex,
            const std::vector<ShaderSource>& fragment, const std::vector<std::string>& feedback = {});
    ~Program();
    Program(const Program&) = delete;
    Program& operator=(const Program&) = delete;

    unsigned id() const { return mId; }
    void use() const;
    /// Uniform location; throws GlError when @a required and the uniform is absent (or optimised out).
    int uniform(const char* name, bool required = false) const;

private:
    unsigned mId = 0;
    std::string mLabel;
};

/// Rewrites the "s:L(col)" (Mesa) or "s(L)" (NVIDIA) locations of a GLSL log as "name:line(col)":
/// name is names[L / kLineBlock - 1] ("<preamble>" below kLineBlock), line is L % kLineBlock.
std::string mapShaderLog(const std::string& log, const std::vector<std::string>& names);

namespace detail {
const std::vector<ShaderSource>& embeddedShaders();
}

}  // namespace voxnoise::gpu
