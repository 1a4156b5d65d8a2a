/// @file gpu_noise.cpp  Building, feeding and reading back the GLSL twins of modified noise and fBm.
#include <voxnoise/gpu/gl.h>
#include <voxnoise/gpu/gpu_noise.h>

#include <voxnoise/noise/modified.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace voxnoise::gpu {

namespace {

double now()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<ShaderSource> noiseLibrary()
{
    return {shaderFile("hash.glsl"), shaderFile("lattice.glsl"), shaderFile("modified.glsl"), shaderFile("fractal.glsl")};
}

void checkSpec(const noise::NoiseSpec& s, int dims)
{
    noise::validate(s, dims);
    if (s.variant != noise::Variant::Modified)
        throw std::invalid_argument(std::string("the GPU has GLSL twins of 'modified' noise only, not '") +
                                    noise::toString(s.variant) + "'");
    if (s.mode == noise::Mode::Factored)
        throw std::invalid_argument("the GPU evaluates modified noise 'direct' or 'rows' (in the shader) or 'table' (from "
                                    "the texture); 'factored' has no GLSL twin");
}

}  // namespace

std::string noiseDefines(const noise::NoiseSpec& noise, int dims)
{
    const noise::HashInfo& hash = noise::hashInfo(noise.hash);
    return "#define VN_PERM " + std::string(hash.glsl) + "\n#define VN_RING " + std::to_string(hash.ring) +
           ".0lf\n#define VN_MODE " +
           std::to_string(noise.mode == noise::Mode::Table ? 1 : noise.mode == noise::Mode::Rows ? 2 : 0) + "\n#define VN_DIMS " + std::to_string(dims) + "\n";
}

GpuNoise::GpuNoise(GlContext& ctx, const noise::NoiseSpec& noise, const noise::FractalSpec& fractal, int dims,
                   const GpuNoiseOptions& options)
    : mCtx(ctx), mNoise(noise), mFractal(fractal), mDims(dims)
{
    checkSpec(noise, dims);
    // The octave table of noise::Fractal: its weights (normalisation, fractional last octave, band
    // limit) are read from a Fractal built from the same specs; frequencies L^i by the same repeated
    // product and periods llround(K L^i) as in the Fractal constructor.
    const noise::Fractal ref(noise, fractal, dims);
    for (int a = 0; a < 4; ++a) mBasePeriod[size_t(a)] = double(ref.noise().spec().period[size_t(a)]);
    double freq = 1;
    for (int i = 0; i < ref.octavesRequested(); ++i) {
        const double w = ref.octaveWeight(i);
        if (w > 0) {
            mFreq.push_back(fractal.kind == noise::FractalKind::None ? 1.0 : freq);
            mWeight.push_back(w);
            mIndex.push_back(i);
            for (int a = 0; a < 4; ++a) {
                const uint64_t k = ref.noise().spec().period[size_t(a)];
                mPeriod.push_back(k == 0 ? 0.0 : double(uint64_t(std::llround(double(k) * freq))));
            }
        }
        freq *= fractal.lacunarity;
    }
    if (mFreq.size() > 64) throw std::invalid_argument("the GPU fractal takes at most 64 octaves");
    mRidgeNorm = fractal.kind == noise::FractalKind::Ridged && fractal.normalize
                     ? 1.0 / (fractal.ridgeOffset * fractal.ridgeOffset)
                     : 1.0;

    std::string defines = noiseDefines(noise, dims) + options.extraDefines;
    if (options.testFlipHashBit >= 0) defines += "#define VN_TEST_FLIP_HASH_BIT " + std::to_string(options.testFlipHashBit) + "\n";
    mDefines = defines;
    std::vector<ShaderSource> pts = noiseLibrary(), disp = noiseLibrary();
    pts.push_back(shaderFile("points.vert"));
    disp.push_back(shaderFile("displace.vert"));
    mPoints = std::make_unique<Program>("points", defines, pts, std::vector<ShaderSource>{},
                                        std::vector<std::string>{"vValue"});
    if (dims >= 3)
        mDisplace = std::make_unique<Program>("displace", defines, disp, std::vector<ShaderSource>{},
                                              std::vector<std::string>{"vValue", "vDisplaced", "gl_SkipComponents1"});

    if (noise.mode == noise::Mode::Table) {
        mTable = noise::sharedTable(noise.hash, noise.tableRes);
        GLint maxSize = 0;
        glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
        if (mTable->width > maxSize)
            throw std::invalid_argument("the noise table is " + std::to_string(mTable->width) + " texels wide, more than "
                                        "this GL's GL_MAX_TEXTURE_SIZE " + std::to_string(maxSize) +
                                        "; use a smaller --table-res");
        glGenTextures(1, &mTexture);
        glBindTexture(GL_TEXTURE_2D, mTexture);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        // Texel (i, j) at index 4 (j W + i): row j of the texture is row j of the table.
        glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, mTable->width, mTable->width, 0, GL_RGBA, GL_FLOAT,
                     mTable->rgba.data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
        checkGl("uploading the noise table");
    }
}

GpuNoise::~GpuNoise()
{
    if (mTexture) glDeleteTextures(1, &mTexture);
}

void GpuNoise::setUniforms(const Program& prog) const
{
    prog.use();
    const GLsizei n = GLsizei(mFreq.size());
    glUniform1i(prog.uniform("vn_octaveCount", true), n);
    glUniform1dv(prog.uniform("vn_octaveFreq", true), n, mFreq.data());
    glUniform1dv(prog.uniform("vn_octaveWeight", true), n, mWeight.data());
    glUniform1iv(prog.uniform("vn_octaveIndex", true), n, mIndex.data());
    glUniform4dv(prog.uniform("vn_octavePeriod", true), n, mPeriod.data());
    glUniform4dv(prog.uniform("vn_kOctaveOffset", true), 1, noise::kOctaveOffset);
    glUniform4dv(prog.uniform("vn_basePeriod"), 1, mBasePeriod.data());
    glUniform1i(prog.uniform("vn_fractalKind"),
                mFractal.kind == noise::FractalKind::Turbulence ? 1 : mFractal.kind == noise::FractalKind::Ridged ? 2 : 0);
    glUniform1d(prog.uniform("vn_ridgeOffset"), mFractal.ridgeOffset);
    glUniform1d(prog.uniform("vn_ridgeGain"), mFractal.ridgeGain);
    glUniform1d(prog.uniform("vn_ridgeNorm"), mRidgeNorm);
    if (mTexture) {
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, mTexture);
        glUniform1i(prog.uniform("vn_table", true), 0);
        glUniform1i(prog.uniform("vn_tableRes", true), mTable->res);
    }
    checkGl("setting the noise uniforms");
}

/// One transform-feedback pass over @a n points with rasterisation off; GPU seconds between two
/// glFinish calls (upload and read-back excluded).
static double feedbackPass(size_t n)
{
    glFinish();
    const double t0 = now();
    glEnable(GL_RASTERIZER_DISCARD);
    glBeginTransformFeedback(GL_POINTS);
    glDrawArrays(GL_POINTS, 0, GLsizei(n));
    glEndTransformFeedback();
    glDisable(GL_RASTERIZER_DISCARD);
    glFinish();
    return now() - t0;
}

namespace {

/// The n points padded to dvec4 attributes, uploaded as attribute 0 of a new VAO.
struct PointBuffers {
    GLuint vao = 0, vbo = 0, tfb = 0;
    PointBuffers(const double* pts, size_t n, int dims, size_t capturedBytes)
    {
        std::vector<double> padded(n * 4, 0.0);
        for (size_t i = 0; i < n; ++i)
            for (int a = 0; a < dims; ++a) padded[i * 4 + size_t(a)] = pts[i * size_t(dims) + size_t(a)];
        glGenVertexArrays(1, &vao);
        glBindVertexArray(vao);
        glGenBuffers(1, &vbo);
        glBindBuffer(GL_ARRAY_BUFFER, vbo);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(padded.size() * sizeof(double)), padded.data(), GL_STATIC_DRAW);
        glVertexAttribLPointer(0, 4, GL_DOUBLE, 0, nullptr);
        glEnableVertexAttribArray(0);
        glGenBuffers(1, &tfb);
        glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, tfb);
        glBufferData(GL_TRANSFORM_FEEDBACK_BUFFER, GLsizeiptr(capturedBytes), nullptr, GL_STREAM_READ);
        glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, tfb);
    }
    ~PointBuffers()
    {
        glDeleteBuffers(1, &tfb);
        glDeleteBuffers(1, &vbo);
        glDeleteVertexArrays(1, &vao);
    }
    PointBuffers(const PointBuffers&) = delete;
    PointBuffers& operator=(const PointBuffers&) = delete;
};

}  // namespace

std::vector<double> GpuNoise::evalPoints(const double* pts, size_t n)
{
    mCtx.makeCurrent();
    std::vector<double> out(n);
    {
        PointBuffers buf(pts, n, mDims, n * sizeof(double));
        setUniforms(*mPoints);
        mLastSeconds = feedbackPass(n);
        glGetBufferSubData(GL_TRANSFORM_FEEDBACK_BUFFER, 0, GLsizeiptr(n * sizeof(double)), out.data());
        checkGl("evaluating noise at points (transform feedback)");
    }
    return out;
}

GradResult GpuNoise::evalPointsGrad(const double* pts, size_t n)
{
    if (tabulated())
        throw std::invalid_argument("the GPU gradient needs mode 'direct': the table's GL_LINEAR interpolant is bilinear "
                                    "per texel, so its derivative is a staircase (gpu/README.md)");
    if (mNoise.mode != noise::Mode::Direct)
        throw std::invalid_argument(std::string("the GPU gradient needs mode 'direct'; '") + noise::toString(mNoise.mode) +
                                    "' has no analytic gradient yet");
    mCtx.makeCurrent();
    if (!mPointsGrad) {
        std::vector<ShaderSource> src = noiseLibrary();
        src.push_back(shaderFile("points_grad.vert"));
        mPointsGrad = std::make_unique<Program>("points_grad", mDefines, src, std::vector<ShaderSource>{},
                                                std::vector<std::string>{"vValue", "vGrad"});
    }
    // Interleaved capture: double vValue, dvec4 vGrad (stride 40, every double 8-aligned).
    const size_t stride = 5 * sizeof(double);
    GradResult r;
    {
        PointBuffers buf(pts, n, mDims, n * stride);
        setUniforms(*mPointsGrad);
        r.seconds = mLastSeconds = feedbackPass(n);
        std::vector<double> raw(n * 5);
        glGetBufferSubData(GL_TRANSFORM_FEEDBACK_BUFFER, 0, GLsizeiptr(n * stride), raw.data());
        checkGl("evaluating noise gradients at points (transform feedback)");
        r.values.resize(n);
        r.grad.resize(n * size_t(mDims));
        for (size_t i = 0; i < n; ++i) {
            r.values[i] = raw[i * 5];
            for (int a = 0; a < mDims; ++a) r.grad[i * size_t(mDims) + size_t(a)] = raw[i * 5 + 1 + size_t(a)];
        }
    }
    return r;
}

DisplaceResult GpuNoise::displace(const Mesh& mesh, double scale, double time, float amplitude,
                                  const std::array<double, 4>& offset)
{
    if (!mDisplace) throw std::invalid_argument("displacement needs 3D or 4D noise (4D: w = time)");
    mCtx.makeCurrent();
    const size_t n = mesh.vertexCount();
    GLuint vao = 0, vbo[2] = {0, 0}, tfb = 0;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(2, vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.positions.size() * sizeof(float)), mesh.positions.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(mesh.normals.size() * sizeof(float)), mesh.normals.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(1);
    // Interleaved capture: double vValue, vec3 vDisplaced, one skipped float (stride 24, double aligned).
    const size_t stride = 24;
    glGenBuffers(1, &tfb);
    glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, tfb);
    glBufferData(GL_TRANSFORM_FEEDBACK_BUFFER, GLsizeiptr(n * stride), nullptr, GL_STREAM_READ);
    glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, tfb);
    setUniforms(*mDisplace);
    glUniform1d(mDisplace->uniform("uScale", true), scale);
    glUniform1d(mDisplace->uniform("uTime"), time);
    glUniform4dv(mDisplace->uniform("uOffset"), 1, offset.data());
    glUniform1f(mDisplace->uniform("uAmplitude", true), amplitude);
    DisplaceResult r;
    r.seconds = mLastSeconds = feedbackPass(n);
    std::vector<unsigned char> raw(n * stride);
    glGetBufferSubData(GL_TRANSFORM_FEEDBACK_BUFFER, 0, GLsizeiptr(raw.size()), raw.data());
    checkGl("displacing the mesh (transform feedback)");
    r.values.resize(n);
    r.displaced.resize(n * 3);
    for (size_t i = 0; i < n; ++i) {
        std::memcpy(&r.values[i], &raw[i * stride], sizeof(double));
        std::memcpy(&r.displaced[i * 3], &raw[i * stride + 8], 3 * sizeof(float));
    }
    glDeleteBuffers(1, &tfb);
    glDeleteBuffers(2, vbo);
    glDeleteVertexArrays(1, &vao);
    return r;
}

void GpuNoise::perturbTexel(int i, int j, int channel, float delta)
{
    if (!mTexture) throw std::logic_error("perturbTexel needs table mode");
    const int W = mTable->width;
    if (i < 0 || j < 0 || i >= W || j >= W || channel < 0 || channel > 3) throw std::out_of_range("texel out of range");
    float texel[4];
    for (int c = 0; c < 4; ++c) texel[c] = mTable->rgba[4 * (size_t(j) * size_t(W) + size_t(i)) + size_t(c)];
    texel[channel] += delta;
    mCtx.makeCurrent();
    glBindTexture(GL_TEXTURE_2D, mTexture);
    glTexSubImage2D(GL_TEXTURE_2D, 0, i, j, 1, 1, GL_RGBA, GL_FLOAT, texel);
    checkGl("perturbing a texel");
}

}  // namespace voxnoise::gpu
