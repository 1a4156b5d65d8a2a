/// @file mesh.cpp  Generated meshes and a small OBJ reader.
#include <voxnoise/gpu/mesh.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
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

Mesh loadObj(const std::string& path)
{
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open OBJ file '" + path + "'");
    std::vector<float> v, vn;
    // Vertices are rebuilt per distinct (position, normal) pair so that every output vertex has one normal.
    std::vector<std::pair<long, long>> keys;
    Mesh m;
    std::string line;
    size_t lineNo = 0;
    bool anyNormal = false;
    auto fail = [&](const std::string& what) {
        throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": " + what);
    };
    auto resolve = [&](long i, size_t count) -> long {
        if (i > 0 && size_t(i) <= count) return i - 1;
        if (i < 0 && size_t(-i) <= count) return long(count) + i;
        fail("index " + std::to_string(i) + " out of range (1.." + std::to_string(count) + ")");
        return 0;
    };
    while (std::getline(in, line)) {
        ++lineNo;
        std::istringstream ss(line);
        std::string tag;
        if (!(ss >> tag) || tag[0] == '#') continue;
        if (tag == "v" || tag == "vn") {
            float x, y, z;
            if (!(ss >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
                fail("'" + tag + "' needs three finite numbers");
            auto& dst = tag == "v" ? v : vn;
            dst.insert(dst.end(), {x, y, z});
        } else if (tag == "f") {
            std::vector<uint32_t> face;
            std::string tok;
            while (ss >> tok) {
                long pi = 0, ni = 0;
                const size_t s1 = tok.find('/');
                try {
                    pi = std::stol(tok.substr(0, s1));
                    if (s1 != std::string::npos) {
                        const size_t s2 = tok.find('/', s1 + 1);
                        if (s2 != std::string::npos && s2 + 1 < tok.size()) ni = std::stol(tok.substr(s2 + 1));
                    }
                } catch (const std::exception&) {
                    fail("bad face corner '" + tok + "'");
                }
                const long p = resolve(pi, v.size() / 3);
                const long n = ni != 0 ? resolve(ni, vn.size() / 3) : -1;
                anyNormal = anyNormal || n >= 0;
                keys.push_back({p, n});
                face.push_back(uint32_t(keys.size() - 1));
            }
            if (face.size() < 3) fail("a face needs at least 3 corners");
            for (size_t k = 1; k + 1 < face.size(); ++k) m.indices.insert(m.indices.end(), {face[0], face[k], face[k + 1]});
        }
    }
    if (m.indices.empty()) throw std::runtime_error("OBJ file '" + path + "' has no faces");
    // Deduplicate the corners.
    std::vector<uint32_t> remap(keys.size());
    {
        std::vector<size_t> order(keys.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return keys[a] < keys[b]; });
        for (size_t k = 0; k < order.size(); ++k) {
            const size_t i = order[k];
            if (k == 0 || keys[i] != keys[order[k - 1]]) {
                const auto [p, n] = keys[i];
                m.positions.insert(m.positions.end(), {v[3 * size_t(p)], v[3 * size_t(p) + 1], v[3 * size_t(p) + 2]});
                if (n >= 0) m.normals.insert(m.normals.end(), {vn[3 * size_t(n)], vn[3 * size_t(n) + 1], vn[3 * size_t(n) + 2]});
                else m.normals.insert(m.normals.end(), {0.0f, 0.0f, 0.0f});
            }
            remap[i] = uint32_t(m.positions.size() / 3 - 1);
        }
    }
    for (auto& i : m.indices) i = remap[i];
    const std::vector<float> computed = vertexNormals(m.positions, m.indices);
    for (size_t i = 0; i + 2 < m.normals.size(); i += 3) {
        const double len = std::sqrt(double(m.normals[i]) * m.normals[i] + double(m.normals[i + 1]) * m.normals[i + 1] +
                                     double(m.normals[i + 2]) * m.normals[i + 2]);
        for (int a = 0; a < 3; ++a)
            m.normals[i + size_t(a)] = (!anyNormal || len == 0) ? computed[i + size_t(a)] : float(m.normals[i + size_t(a)] / len);
    }
    return m;
}

}  // namespace voxnoise::gpu
