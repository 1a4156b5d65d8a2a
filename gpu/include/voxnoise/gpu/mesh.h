/// @file mesh.h  Triangle meshes for the displacement as GL buffers: a subdivided plane, a UV sphere,
/// and any mesh that io::readMesh read.
#pragma once

#include <voxnoise/io/mesh.h>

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

/// The float buffers of @a mesh (io::readMesh's): its normals made unit length, or computed from
/// the faces (vertexNormals) when it has none or one is zero.
Mesh fromIoMesh(const io::Mesh& mesh);

/// Area-weighted vertex normals of the triangles (unit length; +z for isolated vertices).
std::vector<float> vertexNormals(const std::vector<float>& positions, const std::vector<uint32_t>& indices);

}  // namespace voxnoise::gpu
