/// @file mesh_io.h  Triangle meshes in and out through VTK's readers and writers (.obj, .ply, .stl).
#pragma once

#include <voxnoise/volumes/displace.h>

#include <string>

namespace voxnoise::render {

/// Read and triangulate a mesh; throws std::runtime_error naming the file when it cannot.
volumes::TriMesh readMesh(const std::string& path);
/// Write atomically (temporary file in the same folder, then rename), by the extension of @a path.
void writeMesh(const volumes::TriMesh& mesh, const std::string& path);
/// True when @a path ends in .obj, .ply or .stl (case-insensitive).
bool isMeshPath(const std::string& path);

}  // namespace voxnoise::render
