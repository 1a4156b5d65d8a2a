/// @file render.cpp  Offscreen rendering of the displaced, lit mesh (FBO with RGBA8 colour and 24-bit depth).
#include <voxnoise/gpu/gl.h>
#include <voxnoise/gpu/render.h>
#include <voxnoise/gpu/shader.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace voxnoise::gpu {

Image renderMesh(GlContext& ctx, const std::vector<float>& positions, const std::vector<float>& normals,
                 const std::vector<float>& values, const std::vector<uint32_t>& indices, int width, int height)
{
    if (positions.empty() || indices.empty()) throw std::invalid_argument("renderMesh: empty mesh");
    ctx.makeCurrent();
    const size_t n = positions.size() / 3;
    glm::vec3 lo(positions[0], positions[1], positions[2]), hi = lo;
    for (size_t i = 0; i < n; ++i) {
        const glm::vec3 p(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    const glm::vec3 centre = 0.5f * (lo + hi);
    const float radius = std::max(0.5f * glm::length(hi - lo), 1e-6f);
    const glm::vec3 eye = centre + radius * 2.6f * glm::normalize(glm::vec3(0.9f, -1.4f, 1.1f));
    const glm::mat4 view = glm::lookAt(eye, centre, glm::vec3(0, 0, 1));
    const glm::mat4 proj = glm::perspective(glm::radians(40.0f), float(width) / float(height), 0.1f * radius, 6.0f * radius);
    const glm::mat4 viewProj = proj * view;

    GLuint fbo = 0, rb[2] = {0, 0};
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(2, rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[0]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
    glBindRenderbuffer(GL_RENDERBUFFER, rb[1]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) throw GlError("render framebuffer incomplete");

    Program prog("render", "", {shaderFile("render.vert")}, {shaderFile("render.frag")});
    GLuint vao = 0, vbo[3] = {0, 0, 0}, ebo = 0;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(3, vbo);
    const std::vector<float>* attribs[3] = {&positions, &normals, &values};
    const int comps[3] = {3, 3, 1};
    for (int k = 0; k < 3; ++k) {
        glBindBuffer(GL_ARRAY_BUFFER, vbo[k]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(attribs[k]->size() * sizeof(float)), attribs[k]->data(), GL_STATIC_DRAW);
        glVertexAttribPointer(GLuint(k), comps[k], GL_FLOAT, GL_FALSE, 0, nullptr);
        glEnableVertexAttribArray(GLuint(k));
    }
    glGenBuffers(1, &ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(indices.size() * sizeof(uint32_t)), indices.data(), GL_STATIC_DRAW);

    glViewport(0, 0, width, height);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glClearColor(0.08f, 0.08f, 0.1f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    prog.use();
    glUniformMatrix4fv(prog.uniform("uViewProj", true), 1, GL_FALSE, glm::value_ptr(viewProj));
    const glm::vec3 light = glm::normalize(glm::vec3(0.5f, -0.6f, 0.8f));
    glUniform3f(prog.uniform("uLightDir", true), light.x, light.y, light.z);
    glDrawElements(GL_TRIANGLES, GLsizei(indices.size()), GL_UNSIGNED_INT, nullptr);
    glFinish();

    Image img;
    img.width = width;
    img.height = height;
    img.rgba.resize(size_t(width) * size_t(height) * 4);
    std::vector<uint8_t> rows(img.rgba.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
    checkGl("rendering the displaced mesh");
    // GL rows run bottom to top, PNG rows top to bottom.
    const size_t rowBytes = size_t(width) * 4;
    for (int y = 0; y < height; ++y)
        std::copy_n(&rows[size_t(height - 1 - y) * rowBytes], rowBytes, &img.rgba[size_t(y) * rowBytes]);

    glDeleteBuffers(1, &ebo);
    glDeleteBuffers(3, vbo);
    glDeleteVertexArrays(1, &vao);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteRenderbuffers(2, rb);
    glDeleteFramebuffers(1, &fbo);
    return img;
}

double lumaVariance(const Image& img)
{
    const size_t n = size_t(img.width) * size_t(img.height);
    if (n == 0) return 0;
    double sum = 0, sum2 = 0;
    for (size_t i = 0; i < n; ++i) {
        const double l = 0.2126 * img.rgba[4 * i] + 0.7152 * img.rgba[4 * i + 1] + 0.0722 * img.rgba[4 * i + 2];
        sum += l;
        sum2 += l * l;
    }
    const double mean = sum / double(n);
    return std::max(0.0, sum2 / double(n) - mean * mean);
}

}  // namespace voxnoise::gpu
