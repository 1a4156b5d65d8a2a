/// @file vdb_serialize.h  A .vdb in memory, as openvdb::io::File writes it: by the project's own
/// serialiser (leaf data compressed once per leaf and in parallel) or by OpenVDB (volumes-internal).
#pragma once

#include "leaf_mask.h"
#include "leaf_sink.h"

#include <voxnoise/volumes/fill.h>

#include <openvdb/openvdb.h>
#include <openvdb/version.h>

/// The project's own serialiser reproduces io::Archive's bytes through Archive's protected API and
/// the layout of OpenVDB 10.0's io/Archive.cc and io/Compression.cc: it is part of the fast writing
/// back-end (VOXNOISE_FAST_IO, volumes/CMakeLists.txt), compiled only for the OpenVDB it was verified
/// against (Debian 12's 10.0.1, ABI 10, file format 224; the format is checked again in the .cpp).
/// Without it openvdb::io::File writes every file.
#ifndef VOXNOISE_FAST_IO
#error "VOXNOISE_FAST_IO (0 or 1) comes from volumes/CMakeLists.txt"
#endif
#if VOXNOISE_FAST_IO && !(OPENVDB_LIBRARY_MAJOR_VERSION_NUMBER == 10 && OPENVDB_LIBRARY_MINOR_VERSION_NUMBER == 0 && OPENVDB_ABI_VERSION_NUMBER == 10)
#error "the fast writing back-end is verified on OpenVDB 10.0 (ABI 10) only: configure with -DVOXNOISE_FAST_IO=OFF"
#endif

#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace voxnoise::volumes {

/// A growable byte buffer that keeps its memory when emptied and, unlike std::vector<char>, does
/// not zero what it is about to overwrite.
class Bytes {
public:
    const char* data() const { return mData.get(); }
    char* data() { return mData.get(); }
    size_t size() const { return mSize; }
    void clear() { mSize = 0; }
    /// Makes the size @a n, keeping the first min(size, n) bytes; new bytes are indeterminate.
    void resize(size_t n);
    /// Room for @a n bytes without a reallocation (only the pages written become resident).
    void reserve(size_t n);

private:
    std::unique_ptr<char[]> mData;
    size_t mSize = 0, mCapacity = 0;
};

/// Scratch kept from one frame to the next (no fresh pages per frame).
struct VdbScratch {
    Bytes file;                 ///< the serialised file
    std::vector<Bytes> blocks;  ///< the leaf data of one block of leaves each
};

/// Leaf bytes made ahead of serializeVdb by a caller that has them, by leaf address: the frame writer's
/// leaf sink (frame_writer.h) compresses each leaf on the fill's thread as it is made, and the fill
/// keeps only its bytes (the tree's leaves then have no
/// value buffer: @a valuesDropped).
struct PrecomputedLeaves {
    uint32_t compression = 0;                           ///< the flags they were made with
    std::unordered_map<const void*, LeafBytes> leaves;  ///< leaf -> its serializeLeaf bytes
    /// The grids' leaves were made with LeafNode's PartialCreate (no value buffer): each must be
    /// found in @a leaves (else serializeVdb throws), and the statistics' file_mem_bytes count the
    /// value buffer of each, as Grid::memUsage of the full tree does.
    bool valuesDropped = false;
    /// The sink gathers small writes itself (io::AtomicFile::gathers): each leaf's bytes go to it
    /// as they are, not first into the scratch's staging buffer.
    bool sinkGathers = false;
    /// The leaves' bytes were written as the fill made them, in this order of their origins (a
    /// streamed frame, frame_writer.cpp): the sink gets every byte of the file but theirs, and
    /// serializeVdb checks that the order is each tree's.  Their sizes are in the same order
    /// (@a leaves need not hold them).
    /// Each grid's in the file's order of grids; the sink is told where each grid's leaf data
    /// goes (ByteSink) and the caller puts it there.
    struct StreamedGrid {
        std::vector<openvdb::Coord> order;
        std::vector<size_t> sizes;
    };
    bool streamed = false;
    std::vector<StreamedGrid> streamedGrids;
    /// GridBase::addStatsMetadata's values of grids that the caller has evaluated already (the
    /// cloud fill's buildGrids, side by side), their trees unchanged since: the writer takes them
    /// instead of walking each tree three times more (15 ms of the 0.005 frame's write).
    struct GridStatistics {
        const void* grid = nullptr;  ///< the openvdb::GridBase they are of
        openvdb::CoordBBox activeBox;
        openvdb::Index64 memUsage = 0, activeVoxels = 0;
    };
    std::vector<GridStatistics> gridStatistics;
};

/// @a grid's statistics as GridBase::addStatsMetadata evaluates them (OpenVDB 10, Grid.cc), the
/// bounding box, the memory and the count side by side.
PrecomputedLeaves::GridStatistics evalGridStatistics(const openvdb::GridBase& grid);

/// File metadata that pads the head of a file (everything before its first grid's leaf data:
/// header, metadata, descriptor, grid metadata, transform, topology) to whole kHeadBlock blocks: a
/// caller that puts the entry in @a meta with an empty string, as the map's last entry, gets it
/// back in the file as that many spaces (fast writer; io::File writes it as it is).  The cloud
/// frames have it so that a streamed frame's head can go in front of its first grid's leaf data
/// (io::AtomicFile::prepend), and every frame the same bytes whether streamed or not.
constexpr const char* kHeadPaddingName = "zz_block_padding";
constexpr size_t kHeadBlock = 4096;

/// The head padding entry (empty: the writer sizes it) in @a meta, as its last entry (a padding
/// from another file, such as a tile's, is dropped).  The cloud frames and the merge of their
/// tiles ask alike, so that both give the same bytes.
inline void requestHeadPadding(openvdb::MetaMap& meta)
{
    meta.removeMeta(kHeadPaddingName);
    meta.insertMeta(kHeadPaddingName, openvdb::StringMetadata(""));
}

/// serializeLeaf's largest output for a leaf of @a components floats per voxel (1: float, 3:
/// Vec3s): mask, metadata byte, size word, the values with Blosc's overhead.
constexpr size_t maxLeafBytes(int components) { return 64 + 1 + 8 + 512 * sizeof(float) * size_t(components) + 16; }
constexpr size_t kMaxLeafBytes = maxLeafBytes(1);

/// True when serializeActiveValues makes the leaf bytes of grids written with @a compression
/// (half floats off) by the writer in use now: the fast writer, Blosc or no codec with mask
/// compression, no ZIP.
bool leafBytesAhead(uint32_t compression);

/// serializeLeaf's bytes for a leaf of value mask @a mask (8 words) whose inactive values are all
/// the background, with values @a values (512 voxels of @a components floats: a float or a Vec3s
/// leaf), written to @a out (room for maxLeafBytes(components)); returns their count.  Only where
/// leafBytesAhead(compression).
size_t serializeActiveValues(const uint64_t* mask, const float* values, uint32_t compression, char* out, int components = 1);

/// A leaf's values at @a mask's on bits (NodeMask's 8 words), in index order, into @a out, which has
/// room for 512 + 16 floats; returns their count. AVX-512's compress where the CPU has it, unless
/// @a portable (the scalar loop every CPU runs). Fast-writer builds only.
size_t gatherActive(const uint64_t* mask, const float* values, float* out, bool portable = false);

/// The same for a Vec3s leaf's values (@a values: 512 x 3 floats): the three floats of each on
/// voxel, in index order, into @a out (room for 3 x 512); returns the floats' count.
size_t gatherActiveVectors(const uint64_t* mask, const float* values, float* out);

/// The bytes Tree::writeBuffers writes for @a leaf (fast writer only: false without it) (its value mask, then its values as
/// io::writeCompressedValues writes them) in a float grid of background @a background written
/// with @a compression and without half floats, appended to @a out; false, and nothing appended,
/// for a leaf whose bytes need OpenVDB's general path (inactive values other than the background,
/// no active value, no mask compression, ZIP).
bool serializeLeaf(const openvdb::FloatTree::LeafNodeType& leaf, float background, uint32_t compression, Bytes& out);
/// The same for a Vec3s leaf (LeafNode::writeBuffers' bytes for its value type).
bool serializeLeaf(const openvdb::Vec3STree::LeafNodeType& leaf, const openvdb::Vec3s& background, uint32_t compression, Bytes& out);

/// Serialise @a grids with file metadata @a meta into @a scratch.file: the bytes of
/// openvdb::io::File::write with @a compression (grid statistics on), except the header's random
/// UUID. vdbWriter() (fill.h) picks who makes them: VdbWriter::OpenVdb, io::File itself (into a
/// memory file; @a pre is not used); VdbWriter::Fast, the serialiser below.
///
/// Archive::writeGrid compresses every leaf twice, one after the other: once for the sizes of the
/// delayed-load metadata (io::writeCompressedValuesSize), once for the data. Here each float or
/// Vec3s grid's leaves are written once, in blocks on TBB, and the delayed-load sizes are read off
/// those bytes; leaves found in @a pre (made with the grid's flags) are copied from there. Grids
/// of other types, and grids that share a tree, go through Archive's own code.
void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                  uint32_t compression, const PrecomputedLeaves* pre = nullptr);

/// Receives the bytes of a file in order (an io::AtomicFile's write).  @a data null: the @a n
/// bytes here are a streamed grid's leaf data (PrecomputedLeaves::streamed), which the caller has.
using ByteSink = std::function<void(const char* data, size_t n)>;

/// serializeVdb's bytes, handed to @a sink as they are made instead of gathered in scratch.file:
/// the fast writer passes each grid's compressed leaf blocks straight from scratch.blocks
/// (the file is never held whole, so a frame's write needs its tree and its compressed leaves
/// only); the other paths build the file in scratch.file and then pass it on.
void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                  uint32_t compression, const ByteSink& sink, const PrecomputedLeaves* pre = nullptr);


}  // namespace voxnoise::volumes
