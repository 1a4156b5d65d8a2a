/// @file grids.h  The output grids of a frame as data: one row per channel (name, value type, class, producer), walked by the fill, the memory estimate, streaming and the writer (volumes-internal).
///
/// Adding a grid is a row of gridChannels() (grids.cpp) and its producer: the fill makes every
/// enabled channel's leaf on the density's active voxels, the sink serialises and streams each
/// channel's leaves, buildGrids makes a grid per channel and the writer writes them in row order.
#pragma once

#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>
#include <voxnoise/volumes/velocity.h>

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::volumes::detail {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using Vec3Leaf = openvdb::Vec3STree::LeafNodeType;

/// The value types the writer knows, each with its leaf serialiser (vdb_serialize.h).
enum class ValueType { Float, Vec3s };

/// Floats per voxel of a value type.
constexpr int components(ValueType t) { return t == ValueType::Vec3s ? 3 : 1; }

/// fn(static_cast<LeafT*>(nullptr)) with LeafT the tree leaf of @a t: one body for both leaf types.
template <class Fn>
decltype(auto) withLeafType(ValueType t, Fn&& fn)
{
    if (t == ValueType::Vec3s) return fn(static_cast<Vec3Leaf*>(nullptr));
    return fn(static_cast<FloatLeaf*>(nullptr));
}

/// What a producer reads for one leaf: the density's active voxels are every channel's.
struct LeafInput {
    openvdb::Coord origin;
    const uint64_t* mask;    ///< 8 words: the density's active voxels
    const float* density;    ///< 512 values, 0 where inactive
    const double* envelope;  ///< 512: the shape envelope e (density.h)
};

/// What the producers of a frame share, made once per frame for the channels that are on.
struct FrameProducers {
    /// Their octaves go to @a st.
    FrameProducers(const Scene& s, int frame, FrameStats& st);
    ~FrameProducers();
    std::unique_ptr<VelocityModel> velocity;  ///< where the scene writes a velocity grid
};

/// One output grid.
struct GridChannel {
    const char* name;              ///< the grid's name in the file (the density row: the scene's /outputs/grid)
    ValueType type;
    openvdb::GridClass gridClass;  ///< what Blender 3.4 expects: fog volumes for density and temperature
    bool tiles;                    ///< a full leaf of one value becomes a tile, as tools::prune makes it
    const char* unit;              ///< the grid's "voxnoise_NAME_unit" metadata, or null
    bool (*enabled)(const Scene&);
    /// The leaf's values, components(type) floats per voxel (0 where inactive): written to @a out
    /// (room for 3 x 512), or the input's own (the density) returned.
    const float* (*produce)(const FrameProducers&, const LeafInput&, float* out);
    double FrameStats::*cpuSeconds;  ///< where the producer's CPU time goes, or null
};

/// Every channel, in the order of the grids in a file; the first is the density.
const std::vector<GridChannel>& gridChannels();

/// The channels @a s writes, in file order (the density first).
std::vector<const GridChannel*> channelsOf(const Scene& s);

/// The name of @a c's grid in the files of @a s.
std::string gridName(const GridChannel& c, const Scene& s);

/// Bytes a frame of @a s holds per leaf for its grids where the leaves are serialised in the fill
/// (@a ahead) or kept with their values; and the channels' largest leaf bytes, summed.
double heldBytesPerLeaf(const Scene& s, bool ahead);
double maxLeafBytesOf(const Scene& s);

}  // namespace voxnoise::volumes::detail
