/// @file grid_data.h  A .vdb file as data: what `voxnoise info` prints as JSON, and a grid's active voxels.
///
/// Both read through grid_io's defences (the structural check, OpenVDB in a bounded child) and
/// throw io::InputError naming the file, as grid_io.h's readers do.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::volumes {

/// The file as one JSON object: {"file", "file_bytes", "file_version", "grids": [{"name", "type"
/// ("float", "vec3s", ...), "class" ("fog volume", ...), "half", "voxel_size" [x, y, z],
/// "active_voxels", "memory_bytes", "index_bbox" [[i, j, k], [i, j, k]] or null when empty,
/// "world_bbox" likewise (voxel corners), "value_range" [min, max] of a float grid's active
/// voxels (else null), "background" (float grids), "metadata" {name: value}}], "metadata" {name:
/// value}}.  Metadata values are numbers, booleans or strings as their types are; the run of
/// spaces a fast-written file reserves in its head is left out.
std::string describeVdbJson(const std::string& file);

/// The active voxels of one grid, in the tree's order: coords[3 n + a] is axis a of voxel n,
/// values[c n + k] its component k (c = 1 for a float grid, 3 for a Vec3s grid such as velocity).
struct SparseGrid {
    std::string name;
    std::string type;  ///< "float" or "vec3s"
    int components = 1;
    double voxelSize = 1;
    std::vector<int32_t> coords;
    std::vector<float> values;
    std::array<int32_t, 3> indexMin{}, indexMax{};  ///< active bounding box, inclusive (0s when empty)
    uint64_t activeVoxels = 0;
};

/// Grid @a grid of @a path.  InputError when the file is bad, the grid missing (the message lists
/// the grids the file has) or neither float nor Vec3s.
SparseGrid readSparseGrid(const std::string& path, const std::string& grid);

}  // namespace voxnoise::volumes
