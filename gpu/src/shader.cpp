/// @file shader.cpp  Compiling and linking GLSL with logs mapped back to file and line.
#include <voxnoise/gpu/gl.h>
#include <voxnoise/gpu/shader.h>

#include <cctype>
#include <cstring>
#include <stdexcept>

namespace voxnoise::gpu {

const ShaderSource& shaderFile(const std::string& file)
{
    for (const ShaderSource& s : detail::embeddedShaders()) {
        const std::string& n = s.name;
        if (n.size() >= file.size() + 1 && n.compare(n.size() - file.size(), file.size(), file) == 0 &&
            n[n.size() - file.size() - 1] == '/')
            return s;
    }
    throw std::out_of_range("no embedded GLSL file '" + file + "' (gpu/CMakeLists.txt lists them)");
}

std::string mapShaderLog(const std::string& log, const std::vector<std::string>& names)
{
    // Mesa writes "0:12(5): error: ...", NVIDIA "0(12) : error ...": a source-string number, then the
    // line.  Mesa reports string 0 whatever "#line L S" says, so compileStage() numbers the lines
    // instead: source k starts at line k * kLineBlock + 1, and the line alone names the file.
    std::string out;
    size_t i = 0;
    const size_t n = log.size();
    auto digits = [&](size_t j) {
        while (j < n && std::isdigit(static_cast<unsigned char>(log[j]))) ++j;
        return j;
    };
    while (i < n) {
        const bool lineStart = i == 0 || log[i - 1] == '\n';
        if (lineStart && std::isdigit(static_cast<unsigned char>(log[i]))) {
            const size_t j = digits(i);
            if (j < n && (log[j] == ':' || log[j] == '(') && j + 1 < n &&
                std::isdigit(static_cast<unsigned char>(log[j + 1]))) {
                const size_t e = digits(j + 1);
                const unsigned long line = std::stoul(log.substr(j + 1, e - j - 1));
                const size_t k = line / kLineBlock;
                const std::string name = k == 0 ? std::string("<preamble>")
                                                : (k <= names.size() ? names[k - 1] : "source " + std::to_string(k));
                out += name + ":" + std::to_string(line % kLineBlock);
                i = e;
                if (log[j] == '(' && i < n && log[i] == ')') ++i;  // NVIDIA's "0(12)"
                continue;
            }
        }
        out += log[i++];
    }
    return out;
}

namespace {

std::string shaderLog(GLuint s)
{
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::string log(size_t(len > 0 ? len : 1), '\0');
    glGetShaderInfoLog(s, GLsizei(log.size()), nullptr, log.data());
    log.resize(std::strlen(log.c_str()));
    return log;
}

GLuint compileStage(GLenum stage, const std::string& label, const std::string& defines,
                    const std::vector<ShaderSource>& sources)
{
    std::vector<std::string> texts;
    std::vector<std::string> names;
    texts.push_back("#version 450 core\n" + defines + "\n");
    for (size_t k = 0; k < sources.size(); ++k) {
        // #line L: the next line is line L (GLSL 4.50, section 3.3); see mapShaderLog().
        texts.push_back("#line " + std::to_string((k + 1) * kLineBlock + 1) + "\n" + sources[k].text + "\n");
        names.push_back(sources[k].name);
    }
    std::vector<const GLchar*> ptrs;
    for (const auto& t : texts) ptrs.push_back(t.c_str());
    const GLuint s = glCreateShader(stage);
    glShaderSource(s, GLsizei(ptrs.size()), ptrs.data(), nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = mapShaderLog(shaderLog(s), names);
        glDeleteShader(s);
        throw ShaderError("GLSL compile error in the " + std::string(stage == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                          " shader of program '" + label + "':\n" + log);
    }
    return s;
}

}  // namespace

Program::Program(const std::string& label, const std::string& defines, const std::vector<ShaderSource>& vertex,
                 const std::vector<ShaderSource>& fragment, const std::vector<std::string>& feedback)
    : mLabel(label)
{
    const GLuint vs = compileStage(GL_VERTEX_SHADER, label, defines, vertex);
    GLuint fs = 0;
    if (!fragment.empty()) {
        try {
            fs = compileStage(GL_FRAGMENT_SHADER, label, defines, fragment);
        } catch (...) {
            glDeleteShader(vs);
            throw;
        }
    }
    mId = glCreateProgram();
    glAttachShader(mId, vs);
    if (fs) glAttachShader(mId, fs);
    if (!feedback.empty()) {
        std::vector<const GLchar*> names;
        for (const auto& v : feedback) names.push_back(v.c_str());
        glTransformFeedbackVaryings(mId, GLsizei(names.size()), names.data(), GL_INTERLEAVED_ATTRIBS);
    }
    glLinkProgram(mId);
    glDeleteShader(vs);
    if (fs) glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(mId, GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetProgramiv(mId, GL_INFO_LOG_LENGTH, &len);
        std::string log(size_t(len > 0 ? len : 1), '\0');
        glGetProgramInfoLog(mId, GLsizei(log.size()), nullptr, log.data());
        log.resize(std::strlen(log.c_str()));
        std::vector<std::string> names;
        for (const auto& s : vertex) names.push_back(s.name);
        glDeleteProgram(mId);
        mId = 0;
        throw ShaderError("GLSL link error in program '" + label + "':\n" + mapShaderLog(log, names));
    }
}

Program::~Program()
{
    if (mId) glDeleteProgram(mId);
}

void Program::use() const { glUseProgram(mId); }

int Program::uniform(const char* name, bool required) const
{
    const GLint loc = glGetUniformLocation(mId, name);
    if (loc < 0 && required)
        throw GlError("program '" + mLabel + "' has no active uniform '" + name + "'");
    return loc;
}

}  // namespace voxnoise::gpu
