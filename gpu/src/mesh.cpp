/// @file mesh.cpp  Generated meshes, and io::Mesh as float buffers.
#include <voxnoise/gpu/mesh.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace voxnoise::gpu {

Mesh makePlane(int n, float size)
{
    if (n < 1 || n > 4096) throw std::invalid_argument("plane subdivision must be 1..4096, got " + std::to_string(n));
    Mesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            m.positions.insert(m.positions.end(), {size * (float(i) / float(n) - 0.5f), size * (float(j) / float(n) - 0.5f), 0.0f});
            m.normals.insert(m.normals.end(), {0.0f, 0.0f, 1.0f});
        }
    const uint32_t row = uint32_t(n + 1);
    for (uint32_t j = 0; j < uint32_t(n); ++j)
        for (uint32_t i = 0; i < uint32_t(n); ++i) {
            const uint32_t a = j * row + i, b = a + 1, c = a + row, d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    return m;
}

Mesh makeSphere(int rings, int segments, float radius)
{
    if (rings < 2 || segments < 3 || rings > 4096 || segments > 4096)
        throw std::invalid_argument("sphere needs 2..4096 rings and 3..4096 segments");
    Mesh m;
    const double pi = 3.14159265358979323846;
    for (int j = 0; j <= rings; ++j) {
        const double theta = pi * double(j) / double(rings);
        for (int i = 0; i <= segments; ++i) {
            const double phi = 2.0 * pi * double(i) / double(segments);
            const float nx = float(std::sin(theta) * std::cos(phi)), ny = float(std::sin(theta) * std::sin(phi)),
                        nz = float(std::cos(theta));
            m.normals.insert(m.normals.end(), {nx, ny, nz});
            m.positions.insert(m.positions.end(), {radius * nx, radius * ny, radius * nz});
        }
    }
    const uint32_t row = uint32_t(segments + 1);
    for (uint32_t j = 0; j < uint32_t(rings); ++j)
        for (uint32_t i = 0; i < uint32_t(segments); ++i) {
            const uint32_t a = j * row + i, b = a + 1, c = a + row, d = c + 1;
            if (j != 0) m.indices.insert(m.indices.end(), {a, c, b});
            if (j + 1 != uint32_t(rings)) m.indices.insert(m.indices.end(), {b, c, d});
        }
    return m;
}

std::vector<float> vertexNormals(const std::vector<float>& p, const std::vector<uint32_t>& idx)
{
    std::vector<double> acc(p.size(), 0.0);
    for (size_t t = 0; t + 2 < idx.size(); t += 3) {
        const float* a = &p[3 * size_t(idx[t])];
        const float* b = &p[3 * size_t(idx[t + 1])];
        const float* c = &p[3 * size_t(idx[t + 2])];
        const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
        const double v[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
        const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        for (int k = 0; k < 3; ++k)
            for (int a2 = 0; a2 < 3; ++a2) acc[3 * size_t(idx[t + size_t(k)]) + size_t(a2)] += n[a2];
    }
    std::vector<float> out(p.size());
    for (size_t i = 0; i + 2 < p.size(); i += 3) {
        const double len = std::sqrt(acc[i] * acc[i] + acc[i + 1] * acc[i + 1] + acc[i + 2] * acc[i + 2]);
        if (len > 0) {
            for (int a = 0; a < 3; ++a) out[i + size_t(a)] = float(acc[i + size_t(a)] / len);
        } else {
            out[i] = 0, out[i + 1] = 0, out[i + 2] = 1;
        }
    }
    return out;
}

Mesh fromIoMesh(const io::Mesh& in)
{
    Mesh m;
    m.positions.reserve(3 * in.points.size());
    for (const auto& p : in.points) m.positions.insert(m.positions.end(), {float(p[0]), float(p[1]), float(p[2])});
    m.indices.reserve(3 * in.triangles.size());
    for (const auto& t : in.triangles) m.indices.insert(m.indices.end(), {t[0], t[1], t[2]});
    bool fileNormals = in.normals.size() == in.points.size() && !in.normals.empty();
    if (fileNormals) {
        m.normals.reserve(3 * in.normals.size());
        for (const auto& n : in.normals) {
            const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (!(len > 0) || !std::isfinite(len)) {
                fileNormals = false;
                break;
            }
            m.normals.insert(m.normals.end(), {float(n[0] / len), float(n[1] / len), float(n[2] / len)});
        }
    }
    if (!fileNormals) m.normals = vertexNormals(m.positions, m.indices);
    return m;
}

}  // namespace voxnoise::gpu
