/// @file tiles.h  Spatial tiles of one frame, for scale-out: a partition aligned to VDB internal nodes, and the merge.
///
/// The domain's voxels are grouped into blocks of 128^3 (the level-1 internal nodes of OpenVDB's
/// 5-4-3 tree), numbered x-major over the blocks that meet the domain; tile I of N (1 <= I <= N)
/// takes the contiguous run of blocks [(I-1) B / N, I B / N).  No voxel is in two tiles and no
/// internal node is split, so each tile is filled, pruned and written on its own, and the merge
/// of all N tiles is bit-identical (topology and values) to the untiled frame.
#pragma once

#include <voxnoise/volumes/scene.h>

#include <cstdint>
#include <string>
#include <vector>

namespace voxnoise::volumes {

struct Tile {
    int index = 1;  ///< 1..count
    int count = 1;  ///< 1 = untiled
    bool tiled() const { return count > 1; }
};

/// "I/N" with 1 <= I <= N <= 4096; throws std::invalid_argument with what is allowed.
Tile parseTile(const std::string& text);

/// Edge of a partition block in voxels (OpenVDB's level-1 internal node).
constexpr int64_t kTileBlockVoxels = 128;

/// Number of partition blocks that meet the scene's domain.
int64_t tileBlocks(const Scene& scene);

/// True when the leaf with origin (x, y, z) (index space, multiples of 8) belongs to @a tile.
bool leafInTile(const Scene& scene, const Tile& tile, int64_t x, int64_t y, int64_t z);

/// "out/cloud_0001.vdb" -> "out/cloud_0001.tile0003-of-0008.vdb".
std::string tilePath(const std::string& framePath, const Tile& tile);

/// The tiles of one frame found in the tile files' metadata.
struct TileSet {
    std::string framePath;         ///< the merged file to write
    int frame = 0, count = 0;
    std::vector<std::string> files;  ///< index i-1 = tile i ("" when missing)
};

/// Merge the N tile files of @a set into set.framePath (atomically), checking that all are present
/// and carry the same scene, program version, frame and partition; throws std::runtime_error naming
/// what is missing or mismatched.  Returns the active voxels of the merged grid.
uint64_t mergeTiles(const TileSet& set);

/// Find the tile sets in @a dir (files NAME.tileIIII-of-NNNN.vdb), optionally only frames in [first, last].
std::vector<TileSet> findTileSets(const std::string& dir, int first, int last);

}  // namespace voxnoise::volumes

namespace voxnoise::volumes {
/// True when @a file is a complete tile file of this scene, frame and tile (a rerun skips it).
bool tileComplete(const std::string& file, const Scene& scene, int frame, const Tile& tile);
}  // namespace voxnoise::volumes
