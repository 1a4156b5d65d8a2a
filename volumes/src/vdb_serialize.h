/// @file vdb_serialize.h  A .vdb in memory, as openvdb::io::Archive writes it, with the leaf data
/// compressed once per leaf and in parallel (volumes-internal).
#pragma once

#include <openvdb/openvdb.h>

#include <cstdint>
#include <memory>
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

/// Serialise @a grids with file metadata @a meta into @a scratch.file: the same bytes as
/// openvdb::io::Archive::write(os, grids, seekable = true, meta) with @a compression and grid
/// statistics on (what io::File::write does), except the header's random UUID.
///
/// Archive::writeGrid compresses every leaf twice, one after the other: once for the sizes of the
/// delayed-load metadata (io::writeCompressedValuesSize), once for the data. Here each float grid's
/// leaves are written once, in blocks on TBB, and the delayed-load sizes are read off those
/// bytes. Grids of other types, and grids that share a tree, go through Archive's own code.
void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta,
                  uint32_t compression);

}  // namespace voxnoise::volumes
