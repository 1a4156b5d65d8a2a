/// @file mesh.h  Triangle meshes for the displacement: a subdivided plane, a UV sphere, and OBJ files.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::gpu {

/// Indexed triangles; positions and normals are 3 floats per vertex, normals of unit length.
struct Mesh {
    std::vector<float> positions;
    std::vector<float> normals;
    std::vector<uint32_t> indices;
    size_t vertexCount() const { return positions.size() / 3; }
};

/// The square [-size/2, size/2]^2 in the z = 0 plane, normal +z, with n x n quads ((n + 1)^2 vertices).
Mesh makePlane(int n, float size);

/// A UV sphere of @a radius centred at the origin: @a rings latitude bands and @a segments
/// longitude bands ((rings + 1) (segments + 1) vertices, seam and poles duplicated), outward normals.
Mesh makeSphere(int rings, int segments, float radius);

/// Reads "v", "vn" and "f" lines of a Wavefront OBJ (polygons as triangle fans, negative indices
/// allowed, v/vt/vn forms); vertex normals are computed from the faces when the file has none.
/// Throws std::runtime_error with the file, line and problem.
Mesh loadObj(const std::string& path);

/// Area-weighted vertex normals of the triangles (unit length; +z for isolated vertices).
std::vector<float> vertexNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices);

}  // namespace voxnoise::gpu
