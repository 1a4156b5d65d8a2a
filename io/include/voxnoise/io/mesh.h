/// @file mesh.h  The project's one triangle mesh type, and its one reader and writer (Assimp).
///
/// Every executable reads and writes meshes through these: `voxnoise displace` (volumes/),
/// `voxnoise render --mesh` (VTK draws what readMesh gave) and `voxnoise crosscheck --mesh` (gpu/
/// uploads what readMesh gave).  The reader takes OBJ, PLY and STL (and what else Assimp reads:
/// glTF, FBX, ...), triangulates polygons, and then checks what it got: indices in range, finite
/// coordinates (within +-1e15), normals and UVs, at least one triangle, counts that fit the file's size; a binary
/// STL must have exactly 84 + 50 N bytes and an ASCII one must be text; a PLY's elements must all
/// be in the file.  A file that fails any of these is an InputError naming it and the fault.
#pragma once

#include <voxnoise/io/error.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::io {

/// Indexed triangles with optional per-vertex normals and UVs.
///
/// Vertices keep the input's structure: a vertex that a file gives twice with different UVs or
/// normals (a UV seam, a hard edge) stays two vertices, so that writeMesh gives back the same
/// vertices, faces, UVs and normals.
struct Mesh {
    using Vec3 = std::array<double, 3>;
    using Vec2 = std::array<double, 2>;
    using Triangle = std::array<uint32_t, 3>;

    std::vector<Vec3> points;         ///< vertex positions
    std::vector<Vec3> normals;        ///< empty, or one per vertex (unit length from computeNormals)
    std::vector<Vec2> uvs;            ///< empty, or one per vertex: the first texture coordinate set
    std::vector<Triangle> triangles;  ///< counter-clockwise seen from outside, indices into points
    /// The file's faces as it gave them, when some had more than three corners (quads, n-gons):
    /// face k has faceSizes[k] corners, the next ones of faceCorners (indices into points).
    /// Empty when every face is a triangle (the faces are then `triangles`).  `triangles` always
    /// holds the triangulation, which normals, rendering and the checks use; writeMesh writes
    /// these faces instead to OBJ and PLY, so that quads come back as quads.  Anything that
    /// changes the topology (subdivision, the volume path) clears them.
    std::vector<uint32_t> faceSizes;
    std::vector<uint32_t> faceCorners;
    /// Empty, or one RGBA colour per vertex (a PLY's red/green/blue/alpha, an OBJ's `v x y z r g b`),
    /// in [0, 1]; kept through displacement and written back to PLY.
    std::vector<std::array<float, 4>> colors;
    /// Points and line segments of the file, which a triangle mesh does not keep (readMesh only),
    /// so that a caller can say so rather than lose them silently.
    uint64_t skippedPrimitives = 0;

    size_t vertexCount() const { return points.size(); }
};

/// Reads, triangulates and checks a mesh file (format by its content and extension).
/// Throws InputError naming @a path and what is wrong: missing, unreadable, empty, damaged,
/// truncated, an index out of range, a non-finite coordinate, no triangle.
/// Assimp keeps positions in 32-bit floats: points are within a float rounding of the file's.
Mesh readMesh(const std::string& path);

/// Writes @a mesh by the extension of @a path: .obj (with vt / vn when the mesh has UVs /
/// normals; its faces as polygons when it has them), .ply (binary, with normals, UVs and
/// colours; polygons too), .stl (binary; positions and triangles only).  Written whole
/// or not at all (AtomicFile).  Throws InputError for another extension, IoError when the mesh
/// has a non-finite coordinate or an index out of range, or when writing fails.
void writeMesh(const Mesh& mesh, const std::string& path);

/// True when writeMesh can write @a path (.obj, .ply, .stl; case-insensitive).
bool isWritableMeshPath(const std::string& path);

/// Throws InputError "'@a what': ..." unless @a mesh has at least one triangle, every index in
/// range, finite coordinates within +-1e15, normals, UVs and colours that are empty or one per
/// vertex and finite, and faces (when given) of at least three corners in range that add up.
void validateMesh(const Mesh& mesh, const std::string& what);

}  // namespace voxnoise::io
