/// @file test_context.cpp  Tests of context.h and shader.h: a GL 4.5 core context on OSMesa, and shader errors with file and line.
#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/gl.h>
#include <voxnoise/gpu/gpu_noise.h>
#include <voxnoise/gpu/shader.h>

#include <gtest/gtest.h>

using namespace voxnoise::gpu;
namespace noise = voxnoise::noise;

TEST(GpuContext, CoreProfile45OnOsmesa)
{
    GlContext ctx;
    EXPECT_NE(ctx.info().version.find("4.5"), std::string::npos) << ctx.info().version;
    EXPECT_NE(ctx.info().version.find("Core Profile"), std::string::npos) << ctx.info().version;
    EXPECT_NE(ctx.info().glsl.find("4.50"), std::string::npos) << ctx.info().glsl;
    GLint units = 0;
    glGetIntegerv(GL_MAX_VERTEX_TEXTURE_IMAGE_UNITS, &units);
    EXPECT_GE(units, 1) << "vertex texture fetch is needed for the displacement";
}

TEST(GpuShader, CompileErrorReportsLogWithFileAndLine)
{
    GlContext ctx;
    // Line 3 of "broken.vert" uses an undeclared name.
    const ShaderSource good{"gpu/shaders/good.glsl", "float one() { return 1.0; }\n"};
    const ShaderSource bad{"tests/gpu/broken.vert", "void main()\n{\n    gl_Position = vec4(undeclaredThing);\n}\n"};
    try {
        Program p("broken", "", {good, bad}, {});
        FAIL() << "a broken shader compiled";
    } catch (const ShaderError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("tests/gpu/broken.vert:3"), std::string::npos) << msg;
        EXPECT_NE(msg.find("undeclaredThing"), std::string::npos) << msg;
        EXPECT_NE(msg.find("vertex"), std::string::npos) << msg;
        EXPECT_NE(msg.find("'broken'"), std::string::npos) << msg;
    }
}

TEST(GpuShader, LinkErrorIsReported)
{
    GlContext ctx;
    // Capturing a varying that does not exist fails at link time.
    const ShaderSource vs{"tests/gpu/tf.vert", "out float vX;\nvoid main() { vX = 1.0; gl_Position = vec4(0.0); }\n"};
    EXPECT_THROW(Program("tf", "", {vs}, {}, {"vMissing"}), ShaderError);
}

TEST(GpuShader, EmbeddedNoiseSourcesCompile)
{
    GlContext ctx;
    for (const char* f : {"hash.glsl", "lattice.glsl", "modified.glsl", "fractal.glsl", "points.vert"})
        EXPECT_NE(shaderFile(f).name.find("gpu/shaders/"), std::string::npos);
    EXPECT_THROW(shaderFile("nonexistent.glsl"), std::out_of_range);
    // With the preamble of every registry hash: a row whose GLSL twin (HashInfo::glsl) is missing
    // from hash.glsl does not compile.
    for (const noise::HashInfo& info : noise::kHashRegistry) {
        noise::NoiseSpec s;
        s.hash = info.hash;
        EXPECT_NE(shaderFile("hash.glsl").text.find(std::string("uint ") + info.glsl + "(uint"), std::string::npos)
            << info.name << ": no " << info.glsl << " in hash.glsl";
        EXPECT_NO_THROW(Program("points", noiseDefines(s, 3),
                                {shaderFile("hash.glsl"), shaderFile("lattice.glsl"), shaderFile("modified.glsl"),
                                 shaderFile("fractal.glsl"), shaderFile("points.vert")},
                                {}, {"vValue"}))
            << info.name;
    }
}

TEST(GpuShader, LogMappingRewritesSourceNumbers)
{
    const std::string log = "0:1(2): error: a\n0:200014(5): error: b\nplain text 3:4\n0(100007) : error c\n";
    const std::string m = mapShaderLog(log, {"one.glsl", "two.glsl"});
    EXPECT_EQ(m, "<preamble>:1(2): error: a\ntwo.glsl:14(5): error: b\nplain text 3:4\none.glsl:7 : error c\n");
}
