/// @file vdb_serialize.h  A .vdb in memory, as openvdb::io::Archive writes it, with the leaf data
/// compressed once per leaf and in parallel (volumes-internal).
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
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

private:
    std::unique_ptr<char[]> mData;
    size_t mSize = 0, mCapacity = 0;
};

/// Scratch kept from one frame to the next (no fresh pages per frame).
struct VdbScratch {
    Bytes file;                 ///< the serialised file
    std::vector<Bytes> blocks;  ///< the leaf data of one block of leaves each
};

/// Leaf bytes made ahead of serializeVdb (by the fill, in its parallel loop), by leaf address.
struct PrecomputedLeaves {
    uint32_t compression = 0;                               ///< the flags they were made with
    std::unordered_map<const void*, const Bytes*> leaves;  ///< leaf -> its serializeLeaf bytes
};

/// The bytes Tree::writeBuffers writes for @a leaf (its value mask, then its values as
/// io::writeCompressedValues writes them) in a float grid of background @a background written
/// with @a compression and without half floats, appended to @a out; false, and nothing appended,
/// for a leaf whose bytes need OpenVDB's general path (inactive values other than the background,
/// no active value, no mask compression, ZIP).
bool serializeLeaf(const openvdb::FloatTree::LeafNodeType& leaf, float background, uint32_t compression, Bytes& out);

/// Serialise @a grids with file metadata @a meta into @a scratch.file: the same bytes as
/// openvdb::io::Archive::write(os, grids, seekable = true, meta) with @a compression and grid
/// statistics on (what io::File::write does), except the header's random UUID.
///
/// Archive::writeGrid compresses every leaf twice, one after the other: once for the sizes of the
/// delayed-load metadata (io::writeCompressedValuesSize), once for the data. Here each float grid's
/// leaves are written once, in blocks on TBB, and the delayed-load sizes are read off those
/// bytes. Grids of other types, and grids that share a tree, go through Archive's own code.
/// Leaves found in @a pre (made with the grid's flags) are copied from there.
void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                  uint32_t compression, const PrecomputedLeaves* pre = nullptr);

/// @a bytes into a new or truncated file @a path with write(2) calls (a file of the caller's:
/// write it to a temporary name and rename); throws with errno's text.
void writeFileBytes(const std::string& path, const Bytes& bytes);

}  // namespace voxnoise::volumes
