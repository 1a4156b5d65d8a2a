/// @file tiles.h  Spatial tiles of one frame, for scale-out: a partition of the fill's work, and the merge.
///
/// Tile I of N (1 <= I <= N) takes a contiguous run of the frame's candidate leaves (the leaves
/// the fill visits, in its order: 64^3 blocks x-major, then their leaves), cut so that each tile
/// gets about 1/N of the frame's estimated work (tileRange); the cut depends on the scene and
/// frame only, so every tile's run makes the same one.  No leaf is in two tiles, so each tile is
/// filled and written on its own, and the merge of all N tiles (which joins internal nodes that
/// two tiles share and prunes) is bit-identical (topology and values) to the untiled frame.
#pragma once

#include <voxnoise/volumes/scene.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace voxnoise::volumes {

struct Tile {
    int index = 1;  ///< 1..count
    int count = 1;  ///< 1 = untiled
    bool tiled() const { return count > 1; }
};

/// "I/N" with 1 <= I <= N <= 4096; throws std::invalid_argument with what is allowed.
Tile parseTile(const std::string& text);

/// Edge in voxels of the blocks tileBlocks counts (OpenVDB's level-1 internal node).
constexpr int64_t kTileBlockVoxels = 128;

/// Number of 128^3 blocks that meet the scene's domain (kept in a tile's metadata).
int64_t tileBlocks(const Scene& scene);

/// The items [first, last) of tile @a tile when items of work @a work[i] are cut in order into
/// tile.count runs: item i (with W_i the work of the items before it and W the total) goes to tile
/// min(N, floor(N W_i / W) + 1), in integers, so each item is in exactly one tile and a tile's work
/// exceeds W / N by less than one item's.  With no work at all, tile 1 takes every item.
std::pair<size_t, size_t> tileRange(const std::vector<uint64_t>& work, const Tile& tile);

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
