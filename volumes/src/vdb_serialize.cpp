/// @file vdb_serialize.cpp  io::File::write's bytes: by io::File, or with each leaf compressed once, in parallel.
///
/// The layout follows OpenVDB 10's io/Archive.cc (Archive::write, Archive::writeGrid and
/// populateDelayedLoadMetadata): header, file metadata, grid count, then per grid its descriptor,
/// stream offsets, compression flags, metadata (with the delayed-load sizes and the grid statistics),
/// transform, topology and leaf buffers. Everything but the leaf buffers and the delayed-load
/// metadata is written by OpenVDB's own functions; the leaf buffers by serializeLeaf where a leaf
/// stores only its active values (every cloud leaf), by OpenVDB's io::writeCompressedValues
/// otherwise, leaf by leaf as LeafNode::writeBuffers does, only in parallel.
/// tests/volumes/test_writer.cpp and test_serialize.cpp check the bytes against io::Archive's.
/// All of that is compiled only for the OpenVDB it was verified against (VOXNOISE_FAST_IO,
/// vdb_serialize.h); otherwise, and with VOXNOISE_DEBUG=openvdb-writer, io::File writes the bytes.
#include "vdb_serialize.h"

#include "leaf_blosc.h"

#include <voxnoise/noise/debug.h>

#include <openvdb/io/File.h>
#include <openvdb/io/Stream.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/DelayedLoadMetadata.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <blosc.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ostream>
#include <set>
#include <stdexcept>
#include <streambuf>
#include <string>

#include <immintrin.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

namespace voxnoise::volumes {

namespace {

namespace io = openvdb::io;
using FloatLeaf = openvdb::FloatTree::LeafNodeType;
using LeafMask = FloatLeaf::NodeMaskType;
constexpr size_t kLeavesPerBlock = 64;
constexpr size_t kMaskBytes = sizeof(LeafMask::Word) * LeafMask::WORD_COUNT;  ///< NodeMask::save of a leaf


/// A seekable std::streambuf over a byte buffer that outlives it (its capacity is kept).
class VectorBuf : public std::streambuf {
public:
    VectorBuf() = default;
    explicit VectorBuf(Bytes& bytes) : mBytes(&bytes) { mBytes->clear(); }
    /// Writes go to the end of @a bytes from now on (nothing is cleared).
    void appendTo(Bytes& bytes)
    {
        mBytes = &bytes;
        mPos = bytes.size();
    }
    size_t size() const { return mBytes->size(); }
    /// Pass the bytes so far to @a sink and empty the buffer; stream positions go on counting
    /// from the bytes passed (a later seek must not go back into them).
    void flushTo(const ByteSink& sink)
    {
        if (mBytes->size() > 0) sink(mBytes->data(), mBytes->size());
        mBase += mBytes->size();
        mBytes->clear();
        mPos = 0;
    }
    /// Bytes passed to a sink before the buffer's first byte.
    size_t base() const { return mBase; }
    /// @a n bytes @a fill put in at stream position @a at (nothing passed to a sink yet, and the
    /// put position at the end): what follows moves up by @a n.
    void insertAt(size_t at, size_t n, char fill)
    {
        if (mBase != 0 || at > mBytes->size() || mPos != mBytes->size()) throw std::logic_error("VectorBuf::insertAt: not the whole buffer");
        const size_t old = mBytes->size();
        mBytes->resize(old + n);
        std::memmove(mBytes->data() + at + n, mBytes->data() + at, old - at);
        std::memset(mBytes->data() + at, fill, n);
        mPos = old + n;
    }
    /// Overwrite @a n bytes at stream position @a at (nothing passed to a sink yet).
    void overwrite(size_t at, const void* data, size_t n)
    {
        if (mBase != 0 || at + n > mBytes->size()) throw std::logic_error("VectorBuf::overwrite: outside the buffer");
        std::memcpy(mBytes->data() + at, data, n);
    }
    /// Count @a n bytes passed to the sink by the caller (the buffer is empty).
    void skip(size_t n) { mBase += n; }

protected:
    std::streamsize xsputn(const char* data, std::streamsize n) override
    {
        const size_t end = mPos + size_t(n);
        if (end > mBytes->size()) mBytes->resize(end);
        std::memcpy(mBytes->data() + mPos, data, size_t(n));
        mPos = end;
        return n;
    }
    int_type overflow(int_type c) override
    {
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            const char ch = traits_type::to_char_type(c);
            xsputn(&ch, 1);
        }
        return traits_type::not_eof(c);
    }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override
    {
        const off_type base = dir == std::ios_base::beg ? -off_type(mBase) : dir == std::ios_base::cur ? off_type(mPos) : off_type(mBytes->size());
        if (base + off < 0) return pos_type(off_type(-1));
        mPos = size_t(base + off);
        return pos_type(off_type(mBase + mPos));
    }
    pos_type seekpos(pos_type p, std::ios_base::openmode mode) override { return seekoff(off_type(p), std::ios_base::beg, mode); }

private:
    Bytes* mBytes = nullptr;
    size_t mPos = 0, mBase = 0;
};

#if VOXNOISE_FAST_IO
// ---- the fast writer: OpenVDB 10.0's layout, through Archive's protected API ----

/// Bytes io::writeCompressedValues writes before the value data for a leaf whose mask-compression
/// metadata is @a meta (Compression.h: the metadata byte, up to two inactive values, and the
/// selection mask of the MASK_AND_* cases).
/// @a valueSize: the bytes of one value.
size_t valueHeaderBytes(int8_t meta, bool maskCompressed, size_t valueSize)
{
    if (!maskCompressed) return 1;
    switch (meta) {
    case io::NO_MASK_AND_ONE_INACTIVE_VAL: return 1 + valueSize;
    case io::MASK_AND_NO_INACTIVE_VALS: return 1 + kMaskBytes;
    case io::MASK_AND_ONE_INACTIVE_VAL: return 1 + valueSize + kMaskBytes;
    case io::MASK_AND_TWO_INACTIVE_VALS: return 1 + 2 * valueSize + kMaskBytes;
    default: return 1;
    }
}

/// True when every inactive value of @a leaf equals @a background (MaskCompress::eq), the case
/// MaskCompress encodes as NO_MASK_OR_INACTIVE_VALS: only the active values are written.
template <class LeafT>
bool inactiveValuesAreBackground(const LeafT& leaf, const typename LeafT::ValueType& background)
{
    const auto* v = leaf.buffer().data();
    alignas(64) uint8_t eq[LeafT::SIZE];
    for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) eq[i] = v[i] == background ? 1 : 0;  // vectorises for floats
    for (openvdb::Index w = 0; w < LeafMask::WORD_COUNT; ++w) {
        // Bit b of the word set where value b is active or equals the background.
        if ((leaf.valueMask().template getWord<uint64_t>(w) | packFlags(eq + w * 64)) != ~uint64_t(0)) return false;
    }
    return true;
}

/// The short path's conditions on the flags: mask compression, and no ZIP (which a fog volume or
/// level set drops, so that Archive's delayed-load sizes would be those of data not written).
bool shortPathFlags(uint32_t compression)
{
    return (compression & io::COMPRESS_ACTIVE_MASK) != 0 && (compression & io::COMPRESS_ZIP) == 0;
}

/// GridBase::addStatsMetadata's entries (OpenVDB 10, Grid.cc: the active voxels' bounding box,
/// memUsage and activeVoxelCount, removed and inserted in that order) from @a st.
void insertStatsMetadata(openvdb::GridBase& grid, const PrecomputedLeaves::GridStatistics& st)
{
    grid.removeMeta(openvdb::GridBase::META_FILE_BBOX_MIN);
    grid.removeMeta(openvdb::GridBase::META_FILE_BBOX_MAX);
    grid.removeMeta(openvdb::GridBase::META_FILE_MEM_BYTES);
    grid.removeMeta(openvdb::GridBase::META_FILE_VOXEL_COUNT);
    grid.insertMeta(openvdb::GridBase::META_FILE_BBOX_MIN, openvdb::Vec3IMetadata(st.activeBox.min().asVec3i()));
    grid.insertMeta(openvdb::GridBase::META_FILE_BBOX_MAX, openvdb::Vec3IMetadata(st.activeBox.max().asVec3i()));
    grid.insertMeta(openvdb::GridBase::META_FILE_MEM_BYTES, openvdb::Int64Metadata(openvdb::Int64(st.memUsage)));
    grid.insertMeta(openvdb::GridBase::META_FILE_VOXEL_COUNT, openvdb::Int64Metadata(openvdb::Int64(st.activeVoxels)));
}

class ParallelArchive : public io::Archive {
public:
    ParallelArchive(uint32_t compression, const PrecomputedLeaves* pre) : mPre(pre) { setCompression(compression); }

    /// @a sb: the buffer under @a os; with a @a sink, each grid's leaf blocks go to it directly,
    /// after the bytes before them.
    void writeAll(VdbScratch& scratch, std::ostream& os, VectorBuf& sb, const ByteSink* sink, const openvdb::GridCPtrVec& grids,
                  const openvdb::MetaMap& meta) const
    {
        io::StreamMetadata::Ptr fileMeta(new io::StreamMetadata);
        io::setStreamMetadataPtr(os, fileMeta, /*transfer=*/false);
        io::setDataCompression(os, compression());
        io::setWriteGridStatsMetadata(os, isGridStatsMetadataEnabled());
        writeHeader(os, /*seekable=*/true);
        meta.writeMeta(os);
        // The head padding (kHeadPaddingName, vdb_serialize.h): the entry is the map's last, so its
        // value (empty here) ends where the metadata ends, just after its int32 size.
        mPadAt = 0;
        if (!grids.empty() && meta.metaCount() > 0) {
            auto last = meta.endMeta();
            --last;
            if (last->first == kHeadPaddingName && last->second->typeName() == openvdb::StringMetadata::staticTypeName() &&
                last->second->size() == 0)
                mPadAt = size_t(os.tellp());
        }
        const int32_t count = int32_t(grids.size());
        os.write(reinterpret_cast<const char*>(&count), sizeof count);
        for (size_t g = 0; g < grids.size(); ++g) {
            const auto& grid = grids[g];
            io::GridDescriptor gd(grid->getName(), grid->type(), grid->saveFloatAsHalf());
            if (auto floatGrid = openvdb::GridBase::constGrid<openvdb::FloatGrid>(grid)) {
                writeLeafGrid(scratch, gd, *floatGrid, g, os, sb, sink, fileMeta);
            } else if (auto vectorGrid = openvdb::GridBase::constGrid<openvdb::Vec3SGrid>(grid)) {
                writeLeafGrid(scratch, gd, *vectorGrid, g, os, sb, sink, fileMeta);
            } else {
                if (mPre && mPre->streamed) throw std::logic_error("a streamed grid of a type without a leaf serialiser");
                writeGrid(gd, grid, os, /*seekable=*/true);
            }
            io::setDataCompression(os, compression());  // as Archive::write: per-grid flags reset
        }
        io::clearStreamMetadataPtr(os);
    }

private:
    /// What the steps of one float or Vec3s grid's write share (Archive::writeGrid's state, and the leaves).
    template <class GridT>
    struct GridWrite {
        using TreeT = typename GridT::TreeType;
        using LeafT = typename TreeT::LeafNodeType;
        using ValueT = typename TreeT::ValueType;
        GridWrite(VdbScratch& scratchIn, io::GridDescriptor& gdIn, const GridT& gridIn, size_t indexIn, std::ostream& osIn,
                  VectorBuf& sbIn, const ByteSink* sinkIn)
            : scratch(scratchIn), gd(gdIn), grid(gridIn), index(indexIn), os(osIn), sb(sbIn), sink(sinkIn), leaves(gridIn.tree())
        {
        }
        VdbScratch& scratch;
        io::GridDescriptor& gd;
        const GridT& grid;
        size_t index;  ///< the grid's place in the file
        std::ostream& os;
        VectorBuf& sb;
        const ByteSink* sink;
        openvdb::tree::LeafManager<const TreeT> leaves;
        size_t leafCount = 0, blockCount = 0;
        int64_t offsetPos = 0;  ///< where the grid's stream positions go, rewritten at the end
        uint32_t gridCompression = 0;
        io::DelayedLoadMetadata delayed;
        bool sizes = false, toHalf = false, maskCompressed = false, fast = false;
        ValueT background = openvdb::zeroVal<ValueT>();
        const PrecomputedLeaves* pre = nullptr;
        /// Leaves that are only bytes (the cloud fill's): their bytes go to the file from where they
        /// are, after the topology (no block copy).
        std::vector<LeafBytes> direct;
    };

    template <class GridT>
    void writeLeafGrid(VdbScratch& scratch, io::GridDescriptor& gd, const GridT& grid, size_t index, std::ostream& os,
                       VectorBuf& sb, const ByteSink* sink, io::StreamMetadata::Ptr& fileMeta) const
    {
        // Archive::writeGrid: a grid-level copy of the stream metadata while this grid is written.
        io::StreamMetadata::Ptr gridMeta(new io::StreamMetadata(*fileMeta));
        gridMeta->setHalfFloat(grid.saveFloatAsHalf());
        gridMeta->gridMetadata() = static_cast<const openvdb::MetaMap&>(grid);
        io::setStreamMetadataPtr(os, gridMeta, /*transfer=*/false);

        gd.writeHeader(os);
        GridWrite<GridT> w(scratch, gd, grid, index, os, sb, sink);
        w.offsetPos = int64_t(os.tellp());
        gd.writeStreamPos(os);  // placeholder, rewritten below
        gd.setGridPos(os.tellp());
        setGridCompression(os, grid);
        w.gridCompression = io::getDataCompression(os);

        planLeaves(w);
        if (w.pre && w.pre->valuesDropped) directEntries(w);
        if (w.direct.empty()) serializeBlocks(w);
        writeHead(w);
        writeLeafData(w);
        io::setStreamMetadataPtr(os, fileMeta, /*transfer=*/false);
    }

    /// The leaf buffers' plan: a block of leaves per task, in LeafManager order (the order of
    /// Tree::writeBuffers and of the delayed-load metadata), and the flags of the short path.
    template <class W>
    void planLeaves(W& w) const
    {
        w.leafCount = w.leaves.leafCount();
        w.blockCount = (w.leafCount + kLeavesPerBlock - 1) / kLeavesPerBlock;
        if (w.scratch.blocks.size() < w.blockCount) w.scratch.blocks.resize(w.blockCount);
        w.sizes = (compression() & (io::COMPRESS_BLOSC | io::COMPRESS_ZIP)) != 0;
        if (w.leafCount > 0) {
            w.delayed.resizeMask(w.leafCount);
            if (w.sizes) w.delayed.resizeCompressedSize(w.leafCount);
        }
        w.background = w.grid.tree().background();
        w.toHalf = w.grid.saveFloatAsHalf();
        w.maskCompressed = (w.gridCompression & io::COMPRESS_ACTIVE_MASK) != 0;
        // The short path (serializeLeaf, which checks the rest) needs the delayed-load sizes of the
        // archive's flags to be those of the grid's (they differ only by ZIP, dropped for fog
        // volumes and level sets).
        w.fast = !w.toHalf && w.gridCompression == compression();
        w.pre = w.fast && mPre && mPre->compression == w.gridCompression ? mPre : nullptr;
    }

    /// The delayed-load entries of leaves that are only bytes (the cloud fill's, or streamed).
    template <class W>
    void directEntries(W& w) const
    {
        {
            w.direct.resize(w.leafCount);
            const PrecomputedLeaves::StreamedGrid* streamed = nullptr;
            if (w.pre->streamed) {  // the bytes streamed must be the tree's leaves in the tree's order
                if (!w.sink || w.index >= w.pre->streamedGrids.size()) throw std::logic_error("streamed leaves need a sink and their order");
                streamed = &w.pre->streamedGrids[w.index];
                if (streamed->order.size() != w.leafCount || streamed->sizes.size() != w.leafCount)
                    throw std::logic_error("the streamed leaves are not the tree's");
            }
            // In parallel (each index its own entries): 10-12 ms of the 0.005 frame's write, serial.
            tbb::parallel_for(tbb::blocked_range<size_t>(0, w.leafCount, 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t i = r.begin(); i != r.end(); ++i) {
                    const auto& leaf = w.leaves.leaf(i);
                    if (streamed) {  // written already: only the size is needed
                        if (leaf.origin() != streamed->order[i]) throw std::logic_error("the streamed leaves are not in the tree's order");
                        w.direct[i] = LeafBytes{nullptr, streamed->sizes[i]};
                    } else {
                        const auto it = w.pre->leaves.find(&leaf);
                        if (it == w.pre->leaves.end()) throw std::logic_error("a leaf without values has no bytes");
                        w.direct[i] = it->second;
                    }
                    w.delayed.setMask(i, io::NO_MASK_OR_INACTIVE_VALS);
                    if (w.sizes) w.delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(w.direct[i].size - kMaskBytes - 1));
                }
            });
        }
    }

    /// Every leaf's bytes into its block's buffer, the blocks in parallel.
    template <class W>
    void serializeBlocks(W& w) const
    {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, w.blockCount, 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t b = r.begin(); b != r.end(); ++b) {
                // Room for the block's leaves at their largest on the short path, so that the
                // buffer is not regrown (each regrowth would leave the smaller copy to the
                // allocator's cache, resident); kept for the next frame.
                w.scratch.blocks[b].reserve(kLeavesPerBlock * maxLeafBytes(int(sizeof(typename W::ValueT) / sizeof(float))));
                VectorBuf bsb(w.scratch.blocks[b]);
                std::ostream bos(&bsb);
                io::setDataCompression(bos, w.gridCompression);
                io::setGridBackgroundValuePtr(bos, &w.background);
                const size_t end = std::min(w.leafCount, (b + 1) * kLeavesPerBlock);
                for (size_t i = b * kLeavesPerBlock; i < end; ++i) {
                    const auto& leaf = w.leaves.leaf(i);
                    // The short path: serializeLeaf's bytes (mask, metadata byte, values), made ahead
                    // in the fill or here, without writeCompressedValues' per-leaf MaskCompress pass
                    // and heap buffers.
                    LeafBytes made;
                    if (w.pre) {
                        const auto it = w.pre->leaves.find(&leaf);
                        if (it != w.pre->leaves.end()) made = it->second;
                        else if (mPre && mPre->valuesDropped) throw std::logic_error("a leaf without values has no bytes");
                    }
                    thread_local Bytes here;
                    here.clear();
                    if (!made.data && w.fast && serializeLeaf(leaf, w.background, w.gridCompression, here)) made = {here.data(), here.size()};
                    if (made.data) {
                        bos.write(made.data, std::streamsize(made.size));
                        w.delayed.setMask(i, io::NO_MASK_OR_INACTIVE_VALS);
                        if (w.sizes) w.delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(made.size - kMaskBytes - 1));
                        continue;
                    }
                    if (mPre && mPre->valuesDropped) throw std::logic_error("leaves without values need the fast writer's flags");
                    leaf.valueMask().save(bos);  // LeafNode::writeBuffers
                    const size_t valuesAt = bsb.size();
                    using LeafT = typename W::LeafT;
                    using ValueT = typename W::ValueT;
                    io::writeCompressedValues(bos, const_cast<ValueT*>(leaf.buffer().data()), LeafT::SIZE, leaf.valueMask(),
                                              LeafMask(), w.toHalf);
                    // populateDelayedLoadMetadata: the leaf's mask-compression metadata, and the bytes
                    // its compressed values take (the size word and the data).
                    int8_t maskMeta = int8_t(w.scratch.blocks[b].data()[valuesAt]);
                    if (!w.maskCompressed)
                        maskMeta = io::MaskCompress<ValueT, LeafMask>(leaf.valueMask(), LeafMask(), leaf.buffer().data(), w.background).metadata;
                    w.delayed.setMask(i, maskMeta);
                    if (w.sizes) {
                        size_t bytes = bsb.size() - valuesAt - valueHeaderBytes(maskMeta, w.maskCompressed, sizeof(ValueT));
                        if (w.gridCompression != compression() || (leaf.valueMask().isOff() && maskMeta != io::NO_MASK_AND_ALL_VALS)) {
                            // Archive sizes the leaf with the archive's flags, not the grid's (a fog
                            // volume or level set drops ZIP: the sizes are then those of ZIP data that
                            // is not written), and records a size also where no values are written.
                            bytes = 8 + io::writeCompressedValuesSize(leaf.buffer().data(), LeafT::SIZE, leaf.valueMask(),
                                                                      uint8_t(maskMeta), w.toHalf, compression());
                        }
                        w.delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(bytes));
                    }
                }
                if (!bos) throw std::runtime_error("serialising the leaf buffers failed");
            }
        });

    }

    /// Metadata (with the delayed-load sizes and the statistics), transform and topology, and the
    /// head padding.
    template <class W>
    void writeHead(W& w) const
    {
        const auto copy = openvdb::ConstPtrCast<openvdb::GridBase>(w.grid.copyGrid());  // shallow
        copy->insertMeta(openvdb::GridBase::META_FILE_DELAYED_LOAD, w.delayed);
        if (io::getWriteGridStatsMetadata(w.os)) {
            const PrecomputedLeaves::GridStatistics* known = nullptr;
            if (mPre)
                for (const auto& st : mPre->gridStatistics)
                    if (st.grid == &w.grid) known = &st;
            insertStatsMetadata(*copy, known ? *known : evalGridStatistics(w.grid));
            if (mPre && mPre->valuesDropped && w.leafCount > 0) {
                // Grid::memUsage of the tree with its leaves' value buffers, as the file of the
                // full tree says (LeafBuffer::memUsage adds SIZE values where they are allocated).
                const auto mem = copy->template metaValue<int64_t>(openvdb::GridBase::META_FILE_MEM_BYTES);
                copy->insertMeta(openvdb::GridBase::META_FILE_MEM_BYTES,
                                 openvdb::Int64Metadata(mem + int64_t(w.leafCount) * int64_t(W::LeafT::SIZE * sizeof(typename W::ValueT))));
            }
            copy->insertMeta(openvdb::GridBase::META_FILE_COMPRESSION,
                             openvdb::StringMetadata(io::compressionToString(io::getDataCompression(w.os))));
        }
        copy->writeMeta(w.os);
        w.grid.writeTransform(w.os);
        w.grid.writeTopology(w.os);
        w.gd.setBlockPos(w.os.tellp());
        if (mPadAt > 0) {
            // The padding value's length so that the first grid's leaf data starts on a kHeadBlock boundary: the
            // bytes after the metadata move up by as much, and the grid's offsets with them.
            const size_t pad = (kHeadBlock - size_t(w.gd.getBlockPos()) % kHeadBlock) % kHeadBlock;
            if (pad > 0) {
                w.os.flush();
                const int32_t size = int32_t(pad);
                w.sb.overwrite(mPadAt - sizeof size, &size, sizeof size);
                w.sb.insertAt(mPadAt, pad, ' ');
                w.gd.setGridPos(w.gd.getGridPos() + int64_t(pad));
                w.gd.setBlockPos(w.gd.getBlockPos() + int64_t(pad));
                w.offsetPos += int64_t(pad);  // insertAt left the put position at the end
            }
            mPadAt = 0;  // the first grid's leaf data only
        }
    }

    /// The leaf data after the head (from where the bytes are, or the blocks), and the grid's end
    /// position patched in.
    template <class W>
    void writeLeafData(W& w) const
    {
        if (!w.direct.empty()) {
            size_t leafBytes = 0;
            for (const LeafBytes& b : w.direct) leafBytes += b.size;
            w.gd.setEndPos(w.gd.getBlockPos() + int64_t(leafBytes));
            w.os.seekp(w.offsetPos, std::ios_base::beg);
            w.gd.writeStreamPos(w.os);
            w.os.seekp(0, std::ios_base::end);
            if (w.sink) {
                // Gathered into writes of about 4 MiB: by the sink where it gathers (an AtomicFile
                // with a stage), else here (scratch.file is the staging buffer).
                constexpr size_t kStage = size_t(4) << 20;
                w.os.flush();
                if (!w.os) throw std::runtime_error("serialising the grid's header failed");
                w.sb.flushTo(*w.sink);
                if (mPre && mPre->streamed) {
                    (*w.sink)(nullptr, leafBytes);  // streamed: the caller has them
                } else if (mPre && mPre->sinkGathers) {
                    for (const LeafBytes& b : w.direct) (*w.sink)(b.data, b.size);
                } else {
                    Bytes& stage = w.scratch.file;
                    stage.reserve(kStage + maxLeafBytes(3));
                    for (const LeafBytes& b : w.direct) {
                        const size_t at = stage.size();
                        stage.resize(at + b.size);
                        std::memcpy(stage.data() + at, b.data, b.size);
                        if (stage.size() >= kStage) {
                            (*w.sink)(stage.data(), stage.size());
                            stage.clear();
                        }
                    }
                    if (stage.size() > 0) (*w.sink)(stage.data(), stage.size());
                    stage.clear();
                }
                w.sb.skip(leafBytes);
            } else {
                for (const LeafBytes& b : w.direct) w.os.write(b.data, std::streamsize(b.size));
            }
        } else if (w.sink) {
            // The blocks' sizes are known, so the end position is patched in before any block is
            // passed on: the bytes of the in-memory path below, in the same order.
            size_t blockBytes = 0;
            for (size_t b = 0; b < w.blockCount; ++b) blockBytes += w.scratch.blocks[b].size();
            w.gd.setEndPos(w.gd.getBlockPos() + int64_t(blockBytes));
            w.os.seekp(w.offsetPos, std::ios_base::beg);
            w.gd.writeStreamPos(w.os);
            w.os.seekp(0, std::ios_base::end);
            w.os.flush();
            if (!w.os) throw std::runtime_error("serialising the grid's header failed");
            w.sb.flushTo(*w.sink);
            for (size_t b = 0; b < w.blockCount; ++b)
                if (w.scratch.blocks[b].size() > 0) (*w.sink)(w.scratch.blocks[b].data(), w.scratch.blocks[b].size());
            w.sb.skip(blockBytes);
        } else {
            for (size_t b = 0; b < w.blockCount; ++b) w.os.write(w.scratch.blocks[b].data(), std::streamsize(w.scratch.blocks[b].size()));
            w.gd.setEndPos(w.os.tellp());
            w.os.seekp(w.offsetPos, std::ios_base::beg);
            w.gd.writeStreamPos(w.os);
            w.gd.seekToEnd(w.os);
        }
    }

    const PrecomputedLeaves* mPre;
    mutable size_t mPadAt = 0;  ///< where the head padding's value goes (0: no padding)
};
#endif  // VOXNOISE_FAST_IO

/// The file format the fast writer was checked against (OpenVDB 10.0: 224).
constexpr bool kFastWriterVerified = VOXNOISE_FAST_IO && openvdb::OPENVDB_FILE_VERSION == 224;

constexpr int kUnset = -1;
std::atomic<int> gWriter{kUnset};  ///< a VdbWriter, or kUnset until chosen

/// io::File::write's bytes in @a out. io::File writes by name only, so it gets the name of a file
/// in memory (memfd_create, /proc/self/fd/N); where there is none, io::Stream writes them (the
/// same grids, without the grid offsets of a seekable file, which io::File reads as well).
void writeThroughOpenVdb(Bytes& out, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression)
{
    const int fd = ::memfd_create("voxnoise-vdb", MFD_CLOEXEC);
    if (fd < 0 || ::access(("/proc/self/fd/" + std::to_string(fd)).c_str(), W_OK) != 0) {
        if (fd >= 0) ::close(fd);
        VectorBuf sb(out);
        std::ostream os(&sb);
        io::Stream stream(os);
        stream.setCompression(compression);
        stream.write(grids, meta);
        if (!os) throw std::runtime_error("serialising the grids failed");
        return;
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    io::File file("/proc/self/fd/" + std::to_string(fd));
    file.setCompression(compression);
    file.write(grids, meta);
    const off_t size = ::lseek(fd, 0, SEEK_END);
    if (size < 0) throw std::runtime_error(std::string("reading back OpenVDB's bytes: ") + std::strerror(errno));
    // The memory file counts against the file size limit, and io::File does not check its stream:
    // bytes cut at the limit (SIGXFSZ ignored, EFBIG) would pass for the file.
    struct rlimit rl;
    if (::getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && uint64_t(size) >= uint64_t(rl.rlim_cur))
        throw std::runtime_error(std::string("the file reaches the file size limit (ulimit -f): ") + std::strerror(EFBIG));
    out.resize(size_t(size));
    size_t done = 0;
    while (done < out.size()) {
        const ssize_t r = ::pread(fd, out.data() + done, out.size() - done, off_t(done));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) throw std::runtime_error(std::string("reading back OpenVDB's bytes: ") + std::strerror(errno));
        done += size_t(r);
    }
}

void serializeInto(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression,
                   const ByteSink* sink, const PrecomputedLeaves* pre);

}  // namespace

void Bytes::resize(size_t n)
{
    if (n > mCapacity) {
        const size_t cap = std::max(n, 2 * mCapacity);
        std::unique_ptr<char[]> grown(new char[cap]);
        if (mSize > 0) std::memcpy(grown.get(), mData.get(), mSize);
        mData = std::move(grown);
        mCapacity = cap;
    }
    mSize = n;
}

void Bytes::reserve(size_t n)
{
    if (n <= mCapacity) return;
    const size_t size = mSize;
    resize(n);
    mSize = size;
}

bool leafBytesAhead(uint32_t compression)
{
#if VOXNOISE_FAST_IO
    return kFastWriterVerified && vdbWriter() == VdbWriter::Fast && shortPathFlags(compression);
#else
    (void)compression;
    return false;
#endif
}

#if VOXNOISE_FAST_IO
namespace {

/// The values of @a v at the mask's on bits, in index order, into @a out; returns their count.
/// (Scalar, a bit at a time, it was 1.7% of the 0.005 frame's samples: perf.)
size_t gatherScalar(const uint64_t* mask, const float* v, float* out)
{
    size_t n = 0;
    for (size_t w = 0; w < LeafMask::WORD_COUNT; ++w) {
        if (mask[w] == ~uint64_t(0)) {  // a whole word on: the interior of a cloud
            std::memcpy(out + n, v + w * 64, 64 * sizeof(float));
            n += 64;
            continue;
        }
        for (uint64_t on = mask[w]; on != 0; on &= on - 1) out[n++] = v[w * 64 + size_t(__builtin_ctzll(on))];
    }
    return n;
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define VOXNOISE_GATHER_AVX512 1
/// The same with AVX-512's compress, 16 values a step (each step stores 16 floats at out + n, so
/// @a out has room for 16 more than the leaf's values).
__attribute__((target("avx512f"))) size_t gatherAvx512(const uint64_t* mask, const float* v, float* out)
{
    size_t n = 0;
    for (size_t w = 0; w < LeafMask::WORD_COUNT; ++w) {
        const uint64_t word = mask[w];
        for (size_t q = 0; q < 4; ++q) {
            const __mmask16 m = __mmask16(word >> (16 * q));
            if (!m) continue;
            _mm512_storeu_ps(out + n, _mm512_maskz_compress_ps(m, _mm512_loadu_ps(v + w * 64 + q * 16)));
            n += size_t(__builtin_popcount(unsigned(m)));
        }
    }
    return n;
}
#endif

}  // namespace

size_t gatherActive(const uint64_t* mask, const float* v, float* out, bool portable)
{
    if (portable) return gatherScalar(mask, v, out);
#ifdef VOXNOISE_GATHER_AVX512
    static const bool avx512 = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512f") != 0;
    }();
    if (avx512) return gatherAvx512(mask, v, out);
#endif
    return gatherScalar(mask, v, out);
}

size_t gatherActiveVectors(const uint64_t* mask, const float* v, float* out)
{
    size_t n = 0;
    for (size_t w = 0; w < LeafMask::WORD_COUNT; ++w) {
        if (mask[w] == ~uint64_t(0)) {
            std::memcpy(out + n, v + w * 64 * 3, 64 * 3 * sizeof(float));
            n += 64 * 3;
            continue;
        }
        for (uint64_t on = mask[w]; on != 0; on &= on - 1) {
            std::memcpy(out + n, v + (w * 64 + size_t(__builtin_ctzll(on))) * 3, 3 * sizeof(float));
            n += 3;
        }
    }
    return n;
}
#endif

size_t serializeActiveValues(const uint64_t* mask, const float* v, uint32_t compression, char* buf, int components)
{
#if !VOXNOISE_FAST_IO
    (void)mask, (void)v, (void)compression, (void)buf, (void)components;
    throw std::logic_error("serializeActiveValues: no fast writer in this build");
#else
    static_assert(kMaxLeafBytes == kMaskBytes + 1 + 8 + FloatLeaf::SIZE * sizeof(float) + BLOSC_MAX_OVERHEAD);
    // The bytes of LeafNode::writeBuffers -> io::writeCompressedValues -> io::writeData for this
    // case, built without a stream: the value mask (NodeMask::save: its words), the metadata byte,
    // then the active values, through io::bloscToStream's Blosc call (OpenVDB 10
    // io/Compression.cc: clevel 9, byte shuffle, typesize 4 also for a Vec3s's three floats, LZ4,
    // one block, one thread; int64 size first, negative with the raw bytes where Blosc cannot
    // compress) or raw.
    std::memcpy(buf, mask, kMaskBytes);
    buf[kMaskBytes] = char(io::NO_MASK_OR_INACTIVE_VALS);
    alignas(64) float active[3 * FloatLeaf::SIZE + 16];  // gatherActive may write 16 past the values
    const size_t n = components == 1 ? gatherActive(mask, v, active) : gatherActiveVectors(mask, v, active);
    const size_t inBytes = n * sizeof(float);
    char* p = buf + kMaskBytes + 1;
    size_t size = 0;
    if (compression & io::COMPRESS_BLOSC) {
        const int outBytes = bloscLeaf(active, n, p + 8);  // that call's bytes (leaf_blosc.h)
        int64_t word;
        if (outBytes <= 0) {
            word = -int64_t(inBytes);
            std::memcpy(p + 8, active, inBytes);
            size = 8 + inBytes;
        } else {
            word = int64_t(outBytes);
            size = 8 + size_t(outBytes);
        }
        std::memcpy(p, &word, 8);
    } else {
        std::memcpy(p, active, inBytes);
        size = inBytes;
    }
    return kMaskBytes + 1 + size;
#endif
}

namespace {

template <class LeafT>
bool serializeLeafOf(const LeafT& leaf, const typename LeafT::ValueType& background, uint32_t compression, Bytes& out)
{
#if !VOXNOISE_FAST_IO
    (void)leaf, (void)background, (void)compression, (void)out;
    return false;
#else
    constexpr int kComponents = int(sizeof(typename LeafT::ValueType) / sizeof(float));
    if (!kFastWriterVerified) return false;
    if (!shortPathFlags(compression) || leaf.valueMask().isOff() || !inactiveValuesAreBackground(leaf, background)) return false;
    alignas(64) static thread_local char buf[maxLeafBytes(kComponents)];
    uint64_t mask[LeafMask::WORD_COUNT];
    for (openvdb::Index w = 0; w < LeafMask::WORD_COUNT; ++w) mask[w] = leaf.valueMask().template getWord<uint64_t>(w);
    const float* values = reinterpret_cast<const float*>(leaf.buffer().data());
    const size_t total = serializeActiveValues(mask, values, compression, buf, kComponents), at = out.size();
    out.resize(at + total);  // one allocation of the exact size for an empty buffer
    std::memcpy(out.data() + at, buf, total);
    return true;
#endif
}

}  // namespace

bool serializeLeaf(const FloatLeaf& leaf, float background, uint32_t compression, Bytes& out)
{
    return serializeLeafOf(leaf, background, compression, out);
}

bool serializeLeaf(const openvdb::Vec3STree::LeafNodeType& leaf, const openvdb::Vec3s& background, uint32_t compression, Bytes& out)
{
    return serializeLeafOf(leaf, background, compression, out);
}

void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression,
                  const PrecomputedLeaves* pre)
{
    serializeInto(scratch, grids, meta, compression, nullptr, pre);
}

void serializeVdb(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression,
                  const ByteSink& sink, const PrecomputedLeaves* pre)
{
    serializeInto(scratch, grids, meta, compression, &sink, pre);
}

namespace {

void serializeInto(VdbScratch& scratch, const openvdb::GridCPtrVec& grids, const openvdb::MetaMap& meta, uint32_t compression,
                   const ByteSink* sink, const PrecomputedLeaves* pre)
{
    if (vdbWriter() == VdbWriter::OpenVdb) {
        writeThroughOpenVdb(scratch.file, grids, meta, compression);
        if (sink && scratch.file.size() > 0) (*sink)(scratch.file.data(), scratch.file.size());
        return;
    }
#if VOXNOISE_FAST_IO
    // Archive::write renames duplicate or empty grid names and writes a grid that shares another's
    // tree as an instance; those cases (never a cloud's) keep Archive's own code.
    std::set<std::string> names;
    std::set<const openvdb::TreeBase*> trees;
    bool plain = true;
    for (const auto& g : grids) {
        plain = plain && g && !g->getName().empty() && names.insert(g->getName()).second && trees.insert(&g->baseTree()).second;
    }
    VectorBuf sb(scratch.file);
    std::ostream os(&sb);
    if (plain) {
        ParallelArchive(compression, pre).writeAll(scratch, os, sb, sink, grids, meta);
    } else {
        struct Plain : io::Archive {
            void writeTo(std::ostream& o, const openvdb::GridCPtrVec& g, const openvdb::MetaMap& m) const { write(o, g, true, m); }
        } archive;
        archive.setCompression(compression);
        archive.writeTo(os, grids, meta);
    }
    os.flush();
    if (!os) throw std::runtime_error("serialising the grids failed");
    if (sink) sb.flushTo(*sink);
#else
    (void)pre;
    if (sink && scratch.file.size() > 0) (*sink)(scratch.file.data(), scratch.file.size());
#endif
}

}  // namespace

PrecomputedLeaves::GridStatistics evalGridStatistics(const openvdb::GridBase& grid)
{
    // The bounding box and the memory are serial walks of the tree, the count a parallel one.
    PrecomputedLeaves::GridStatistics st;
    st.grid = &grid;
    tbb::parallel_invoke([&] { st.activeBox = grid.evalActiveVoxelBoundingBox(); }, [&] { st.memUsage = grid.memUsage(); },
                         [&] { st.activeVoxels = grid.activeVoxelCount(); });
    return st;
}

bool fastVdbWriterAvailable() { return kFastWriterVerified; }

VdbWriter parseVdbWriter(const std::string& text)
{
    if (text == "openvdb") return VdbWriter::OpenVdb;
    if (text == "fast") {
        if (!fastVdbWriterAvailable())
            throw std::invalid_argument("the fast .vdb writer is verified against OpenVDB 10.0 only and this build has OpenVDB " +
                                        std::string(openvdb::getLibraryVersionString()) + "; use 'openvdb'");
        return VdbWriter::Fast;
    }
    throw std::invalid_argument("'" + text + "' is not a .vdb writer; use 'fast' or 'openvdb'");
}

VdbWriter vdbWriter()
{
    int w = gWriter.load();
    if (w == kUnset) {
        // VOXNOISE_DEBUG=openvdb-writer, else the fast writer where this build has it.
        const VdbWriter chosen = fastVdbWriterAvailable() && !noise::debugSwitch("openvdb-writer") ? VdbWriter::Fast : VdbWriter::OpenVdb;
        w = int(chosen);
        int expected = kUnset;
        if (!gWriter.compare_exchange_strong(expected, w)) w = expected;
    }
    return VdbWriter(w);
}

void setVdbWriter(VdbWriter writer)
{
    if (writer == VdbWriter::Fast && !fastVdbWriterAvailable()) (void)parseVdbWriter("fast");  // throws why
    gWriter = int(writer);
}

}  // namespace voxnoise::volumes
