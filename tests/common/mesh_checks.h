/// @file mesh_checks.h  Meshes with UV seams and split normals, and the crack checks of the displacement.
#pragma once

#include <voxnoise/io/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>
#include <vector>

namespace vmtest {

using Mesh = voxnoise::io::Mesh;
using P3 = std::array<double, 3>;

/// The cube [-1, 1]^3 as 6 squares of 4 vertices each, every square with its own UV square
/// (0,0)..(1,1) and its own normal: 24 vertices at 8 positions, as a tool exports a UV-mapped
/// box with hard edges.  Counter-clockwise seen from outside.
inline Mesh cubeWithFaceUvs()
{
    Mesh m;
    for (int a = 0; a < 3; ++a)
        for (int s : {1, -1}) {
            // u x v points out of the face: (e_{a+1}, e_{a+2}) for +, swapped for -.
            int u = (a + 1) % 3, v = (a + 2) % 3;
            if (s < 0) std::swap(u, v);
            const uint32_t base = uint32_t(m.points.size());
            const double cu[4] = {-1, 1, 1, -1}, cv[4] = {-1, -1, 1, 1};
            for (int k = 0; k < 4; ++k) {
                P3 p{};
                p[size_t(a)] = s;
                p[size_t(u)] = cu[k];
                p[size_t(v)] = cv[k];
                m.points.push_back(p);
                m.uvs.push_back({0.5 * (cu[k] + 1), 0.5 * (cv[k] + 1)});
                P3 n{};
                n[size_t(a)] = s;
                m.normals.push_back(n);
            }
            m.triangles.push_back({base, base + 1, base + 2});
            m.triangles.push_back({base, base + 2, base + 3});
        }
    return m;
}

/// A unit UV sphere, z up, as Blender's UV Sphere is UV-mapped: @a rings bands from pole to
/// pole, @a segments around; each inner ring has segments + 1 vertices (the seam column twice,
/// u = 0 and u = 1, at bit-identical positions) and each pole a vertex per segment (u at the
/// middle of its segment).  Smooth normals (the position's direction).
inline Mesh uvSphere(int rings, int segments)
{
    Mesh m;
    const double pi = std::acos(-1.0);
    auto add = [&](const P3& p, double u, double v) {
        m.points.push_back(p);
        m.normals.push_back(p);
        m.uvs.push_back({u, v});
        return uint32_t(m.points.size() - 1);
    };
    std::vector<uint32_t> north, south;
    for (int i = 0; i < segments; ++i) north.push_back(add({0, 0, 1}, (i + 0.5) / segments, 1));
    std::vector<std::vector<uint32_t>> ring(size_t(rings - 1));
    for (int j = 1; j < rings; ++j) {
        const double th = pi * j / rings;
        for (int i = 0; i <= segments; ++i) {
            const double ph = 2 * pi * (i % segments) / segments;  // column `segments` is column 0 again
            ring[size_t(j - 1)].push_back(
                add({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)}, double(i) / segments, 1.0 - double(j) / rings));
        }
    }
    for (int i = 0; i < segments; ++i) south.push_back(add({0, 0, -1}, (i + 0.5) / segments, 0));
    for (int i = 0; i < segments; ++i) {
        m.triangles.push_back({north[size_t(i)], ring[0][size_t(i)], ring[0][size_t(i + 1)]});
        for (size_t j = 0; j + 1 < ring.size(); ++j) {
            const uint32_t a = ring[j][size_t(i)], b = ring[j + 1][size_t(i)], c = ring[j + 1][size_t(i + 1)], d = ring[j][size_t(i + 1)];
            m.triangles.push_back({a, b, c});
            m.triangles.push_back({a, c, d});
        }
        const auto& last = ring.back();
        m.triangles.push_back({last[size_t(i)], south[size_t(i)], last[size_t(i + 1)]});
    }
    return m;
}

/// The index of each vertex's position (bit-identical coordinates, -0 = +0).
inline std::vector<uint32_t> positionIds(const Mesh& m)
{
    std::map<P3, uint32_t> ids;
    std::vector<uint32_t> out;
    for (P3 p : m.points) {
        for (double& x : p) x = x == 0 ? 0.0 : x;
        out.push_back(ids.emplace(p, uint32_t(ids.size())).first->second);
    }
    return out;
}

/// Edges, by position, used by other than exactly two triangles: 0 when the surface is closed
/// (watertight) once the vertices at one position are taken as one.
inline size_t openEdgesByPosition(const Mesh& m)
{
    const auto id = positionIds(m);
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            const uint32_t a = id[t[size_t(c)]], b = id[t[size_t((c + 1) % 3)]];
            if (a != b) ++uses[std::minmax(a, b)];
        }
    size_t bad = 0;
    for (const auto& e : uses) bad += e.second != 2;
    return bad;
}

/// The vertex of every face corner, face by face: the file's faces when the mesh has them (quads
/// stay quads; a reader triangulates a moved quad along either diagonal), else its triangles.
inline std::vector<uint32_t> faceCornerVertices(const Mesh& m)
{
    if (!m.faceSizes.empty()) return m.faceCorners;
    std::vector<uint32_t> out;
    for (const auto& t : m.triangles) out.insert(out.end(), t.begin(), t.end());
    return out;
}

/// The largest number of distinct output positions that the vertices of one input position end
/// up at (1: no seam opened; the gap is exactly 0).  Input and output correspond corner by corner
/// of their faces (the same faces in the same order), so that a mesh read back from a file,
/// whose vertices the reader may have welded or reordered, can be compared too; 0 when the faces differ.
inline size_t outputPositionsPerGroup(const Mesh& in, const Mesh& out)
{
    const auto idIn = positionIds(in), idOut = positionIds(out);
    std::vector<std::set<uint32_t>> at(in.points.size());
    const auto ci = faceCornerVertices(in), co = faceCornerVertices(out);
    if (ci.size() != co.size() || in.faceSizes != out.faceSizes) return 0;
    for (size_t k = 0; k < ci.size(); ++k) at[idIn[ci[k]]].insert(idOut[co[k]]);
    size_t worst = 0;
    for (const auto& s : at) worst = std::max(worst, s.size());
    return worst;
}

/// The largest L1 move of a face corner between @a in and @a out (the same faces in the same
/// order): a displacement test's proof that something moved, without which its gap checks say nothing.
inline double largestCornerMove(const Mesh& in, const Mesh& out)
{
    double moved = 0;
    const auto ci = faceCornerVertices(in), co = faceCornerVertices(out);
    for (size_t k = 0; k < ci.size() && k < co.size(); ++k) {
        const auto& a = in.points[ci[k]];
        const auto& b = out.points[co[k]];
        moved = std::max(moved, std::fabs(a[0] - b[0]) + std::fabs(a[1] - b[1]) + std::fabs(a[2] - b[2]));
    }
    return moved;
}

}  // namespace vmtest
