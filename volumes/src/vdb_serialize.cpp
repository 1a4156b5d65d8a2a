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
/// All of that is compiled only for the OpenVDB it was verified against (VOXNOISE_FAST_VDB_WRITER,
/// vdb_serialize.h); otherwise, and with VOXNOISE_VDB_WRITER=openvdb, io::File writes the bytes.
#include "vdb_serialize.h"

#include "leaf_blosc.h"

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

#if VOXNOISE_FAST_VDB_WRITER
// ---- the fast writer: OpenVDB 10.0's layout, through Archive's protected API ----

/// Bytes io::writeCompressedValues writes before the value data for a leaf whose mask-compression
/// metadata is @a meta (Compression.h: the metadata byte, up to two inactive values, and the
/// selection mask of the MASK_AND_* cases).
size_t valueHeaderBytes(int8_t meta, bool maskCompressed)
{
    if (!maskCompressed) return 1;
    switch (meta) {
    case io::NO_MASK_AND_ONE_INACTIVE_VAL: return 1 + sizeof(float);
    case io::MASK_AND_NO_INACTIVE_VALS: return 1 + kMaskBytes;
    case io::MASK_AND_ONE_INACTIVE_VAL: return 1 + sizeof(float) + kMaskBytes;
    case io::MASK_AND_TWO_INACTIVE_VALS: return 1 + 2 * sizeof(float) + kMaskBytes;
    default: return 1;
    }
}

/// True when every inactive value of @a leaf equals @a background (MaskCompress::eq), the case
/// MaskCompress encodes as NO_MASK_OR_INACTIVE_VALS: only the active values are written.
bool inactiveValuesAreBackground(const FloatLeaf& leaf, float background)
{
    const float* v = leaf.buffer().data();
    alignas(64) uint8_t eq[FloatLeaf::SIZE];
    for (openvdb::Index i = 0; i < FloatLeaf::SIZE; ++i) eq[i] = v[i] == background ? 1 : 0;  // vectorises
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

    /// @a sb: the buffer under @a os; with a @a sink, each float grid's leaf blocks go to it
    /// directly, after the bytes before them.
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
        if (grids.size() == 1 && openvdb::GridBase::constGrid<openvdb::FloatGrid>(grids[0]) && meta.metaCount() > 0) {
            auto last = meta.endMeta();
            --last;
            if (last->first == kHeadPaddingName && last->second->typeName() == openvdb::StringMetadata::staticTypeName() &&
                last->second->size() == 0)
                mPadAt = size_t(os.tellp());
        }
        const int32_t count = int32_t(grids.size());
        os.write(reinterpret_cast<const char*>(&count), sizeof count);
        for (const auto& grid : grids) {
            io::GridDescriptor gd(grid->getName(), grid->type(), grid->saveFloatAsHalf());
            if (auto floatGrid = openvdb::GridBase::constGrid<openvdb::FloatGrid>(grid)) {
                writeFloatGrid(scratch, gd, *floatGrid, os, sb, sink, fileMeta);
            } else {
                writeGrid(gd, grid, os, /*seekable=*/true);
            }
            io::setDataCompression(os, compression());  // as Archive::write: per-grid flags reset
        }
        io::clearStreamMetadataPtr(os);
    }

private:
    void writeFloatGrid(VdbScratch& scratch, io::GridDescriptor& gd, const openvdb::FloatGrid& grid, std::ostream& os,
                        VectorBuf& sb, const ByteSink* sink, io::StreamMetadata::Ptr& fileMeta) const
    {
        // Archive::writeGrid: a grid-level copy of the stream metadata while this grid is written.
        io::StreamMetadata::Ptr gridMeta(new io::StreamMetadata(*fileMeta));
        gridMeta->setHalfFloat(grid.saveFloatAsHalf());
        gridMeta->gridMetadata() = static_cast<const openvdb::MetaMap&>(grid);
        io::setStreamMetadataPtr(os, gridMeta, /*transfer=*/false);

        gd.writeHeader(os);
        int64_t offsetPos = int64_t(os.tellp());
        gd.writeStreamPos(os);  // placeholder, rewritten below
        gd.setGridPos(os.tellp());
        setGridCompression(os, grid);
        const uint32_t gridCompression = io::getDataCompression(os);

        // The leaf buffers, a block of leaves per task, in LeafManager order (the order of
        // Tree::writeBuffers and of the delayed-load metadata).
        const openvdb::FloatTree& tree = grid.tree();
        openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(tree);
        const size_t leafCount = leaves.leafCount();
        const size_t blockCount = (leafCount + kLeavesPerBlock - 1) / kLeavesPerBlock;
        if (scratch.blocks.size() < blockCount) scratch.blocks.resize(blockCount);
        io::DelayedLoadMetadata delayed;
        const bool sizes = (compression() & (io::COMPRESS_BLOSC | io::COMPRESS_ZIP)) != 0;
        if (leafCount > 0) {
            delayed.resizeMask(leafCount);
            if (sizes) delayed.resizeCompressedSize(leafCount);
        }
        const float background = tree.background();
        const bool toHalf = grid.saveFloatAsHalf();
        const bool maskCompressed = (gridCompression & io::COMPRESS_ACTIVE_MASK) != 0;
        // The short path (serializeLeaf, which checks the rest) needs the delayed-load sizes of the
        // archive's flags to be those of the grid's (they differ only by ZIP, dropped for fog
        // volumes and level sets).
        const bool fast = !toHalf && gridCompression == compression();
        const PrecomputedLeaves* pre = fast && mPre && mPre->compression == gridCompression ? mPre : nullptr;
        // Leaves that are only bytes (the cloud fill's): their delayed-load entries here, and the
        // bytes themselves go to the file from where they are, after the topology (no block copy).
        std::vector<LeafBytes> direct;
        if (pre && pre->valuesDropped) {
            direct.resize(leafCount);
            if (pre->streamed) {  // the bytes in the file must be the tree's leaves in the tree's order
                if (!sink) throw std::logic_error("streamed leaves need a sink");
                if (pre->streamedOrder.size() != leafCount || pre->streamedSizes.size() != leafCount)
                    throw std::logic_error("the streamed leaves are not the tree's");
            }
            // In parallel (each index its own entries): 10-12 ms of the 0.005 frame's write, serial.
            tbb::parallel_for(tbb::blocked_range<size_t>(0, leafCount, 4096), [&](const tbb::blocked_range<size_t>& r) {
                for (size_t i = r.begin(); i != r.end(); ++i) {
                    const FloatLeaf& leaf = leaves.leaf(i);
                    if (pre->streamed) {  // in the file already: only the size is needed
                        if (leaf.origin() != pre->streamedOrder[i]) throw std::logic_error("the streamed leaves are not in the tree's order");
                        direct[i] = LeafBytes{nullptr, pre->streamedSizes[i]};
                    } else {
                        const auto it = pre->leaves.find(&leaf);
                        if (it == pre->leaves.end()) throw std::logic_error("a leaf without values has no bytes");
                        direct[i] = it->second;
                    }
                    delayed.setMask(i, io::NO_MASK_OR_INACTIVE_VALS);
                    if (sizes) delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(direct[i].size - kMaskBytes - 1));
                }
            });
        }
        if (direct.empty()) tbb::parallel_for(tbb::blocked_range<size_t>(0, blockCount, 1), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t b = r.begin(); b != r.end(); ++b) {
                // Room for the block's leaves at their largest on the short path, so that the
                // buffer is not regrown (each regrowth would leave the smaller copy to the
                // allocator's cache, resident); kept for the next frame.
                scratch.blocks[b].reserve(kLeavesPerBlock * kMaxLeafBytes);
                VectorBuf bsb(scratch.blocks[b]);
                std::ostream bos(&bsb);
                io::setDataCompression(bos, gridCompression);
                io::setGridBackgroundValuePtr(bos, &background);
                const size_t end = std::min(leafCount, (b + 1) * kLeavesPerBlock);
                for (size_t i = b * kLeavesPerBlock; i < end; ++i) {
                    const FloatLeaf& leaf = leaves.leaf(i);
                    // The short path: serializeLeaf's bytes (mask, metadata byte, values), made ahead
                    // in the fill or here, without writeCompressedValues' per-leaf MaskCompress pass
                    // and heap buffers.
                    LeafBytes made;
                    if (pre) {
                        const auto it = pre->leaves.find(&leaf);
                        if (it != pre->leaves.end()) made = it->second;
                        else if (mPre && mPre->valuesDropped) throw std::logic_error("a leaf without values has no bytes");
                    }
                    thread_local Bytes here;
                    here.clear();
                    if (!made.data && fast && serializeLeaf(leaf, background, gridCompression, here)) made = {here.data(), here.size()};
                    if (made.data) {
                        bos.write(made.data, std::streamsize(made.size));
                        delayed.setMask(i, io::NO_MASK_OR_INACTIVE_VALS);
                        if (sizes) delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(made.size - kMaskBytes - 1));
                        continue;
                    }
                    if (mPre && mPre->valuesDropped) throw std::logic_error("leaves without values need the fast writer's flags");
                    leaf.valueMask().save(bos);  // LeafNode::writeBuffers
                    const size_t valuesAt = bsb.size();
                    io::writeCompressedValues(bos, const_cast<float*>(leaf.buffer().data()), FloatLeaf::SIZE, leaf.valueMask(),
                                              LeafMask(), toHalf);
                    // populateDelayedLoadMetadata: the leaf's mask-compression metadata, and the bytes
                    // its compressed values take (the size word and the data).
                    int8_t maskMeta = int8_t(scratch.blocks[b].data()[valuesAt]);
                    if (!maskCompressed)
                        maskMeta = io::MaskCompress<float, LeafMask>(leaf.valueMask(), LeafMask(), leaf.buffer().data(), background).metadata;
                    delayed.setMask(i, maskMeta);
                    if (sizes) {
                        size_t bytes = bsb.size() - valuesAt - valueHeaderBytes(maskMeta, maskCompressed);
                        if (gridCompression != compression() || (leaf.valueMask().isOff() && maskMeta != io::NO_MASK_AND_ALL_VALS)) {
                            // Archive sizes the leaf with the archive's flags, not the grid's (a fog
                            // volume or level set drops ZIP: the sizes are then those of ZIP data that
                            // is not written), and records a size also where no values are written.
                            bytes = 8 + io::writeCompressedValuesSize(leaf.buffer().data(), FloatLeaf::SIZE, leaf.valueMask(),
                                                                      uint8_t(maskMeta), toHalf, compression());
                        }
                        delayed.setCompressedSize(i, io::DelayedLoadMetadata::CompressedSizeType(bytes));
                    }
                }
                if (!bos) throw std::runtime_error("serialising the leaf buffers failed");
            }
        });

        // Metadata (with the delayed-load sizes and the statistics), transform and topology.
        const auto copy = openvdb::ConstPtrCast<openvdb::GridBase>(grid.copyGrid());  // shallow
        copy->insertMeta(openvdb::GridBase::META_FILE_DELAYED_LOAD, delayed);
        if (io::getWriteGridStatsMetadata(os)) {
            const PrecomputedLeaves::GridStatistics* known = nullptr;
            if (mPre)
                for (const auto& st : mPre->gridStatistics)
                    if (st.grid == &grid) known = &st;
            insertStatsMetadata(*copy, known ? *known : evalGridStatistics(grid));
            if (mPre && mPre->valuesDropped && leafCount > 0) {
                // Grid::memUsage of the tree with its leaves' value buffers, as the file of the
                // full tree says (LeafBuffer::memUsage adds SIZE values where they are allocated).
                const auto mem = copy->template metaValue<int64_t>(openvdb::GridBase::META_FILE_MEM_BYTES);
                copy->insertMeta(openvdb::GridBase::META_FILE_MEM_BYTES,
                                 openvdb::Int64Metadata(mem + int64_t(leafCount) * int64_t(FloatLeaf::SIZE * sizeof(float))));
            }
            copy->insertMeta(openvdb::GridBase::META_FILE_COMPRESSION,
                             openvdb::StringMetadata(io::compressionToString(io::getDataCompression(os))));
        }
        copy->writeMeta(os);
        grid.writeTransform(os);
        grid.writeTopology(os);
        gd.setBlockPos(os.tellp());
        if (mPadAt > 0) {
            // The padding value's length so that the leaf data starts on a kHeadBlock boundary: the
            // bytes after the metadata move up by as much, and the grid's offsets with them.
            const size_t pad = (kHeadBlock - size_t(gd.getBlockPos()) % kHeadBlock) % kHeadBlock;
            if (pad > 0) {
                os.flush();
                const int32_t size = int32_t(pad);
                sb.overwrite(mPadAt - sizeof size, &size, sizeof size);
                sb.insertAt(mPadAt, pad, ' ');
                gd.setGridPos(gd.getGridPos() + int64_t(pad));
                gd.setBlockPos(gd.getBlockPos() + int64_t(pad));
                offsetPos += int64_t(pad);  // insertAt left the put position at the end
            }
        }
        if (!direct.empty()) {
            size_t leafBytes = 0;
            for (const LeafBytes& b : direct) leafBytes += b.size;
            gd.setEndPos(gd.getBlockPos() + int64_t(leafBytes));
            os.seekp(offsetPos, std::ios_base::beg);
            gd.writeStreamPos(os);
            os.seekp(0, std::ios_base::end);
            if (sink) {
                // Gathered into writes of about 4 MiB: by the sink where it gathers (an AtomicFile
                // with a stage), else here (scratch.file is the staging buffer).
                constexpr size_t kStage = size_t(4) << 20;
                os.flush();
                if (!os) throw std::runtime_error("serialising the grid's header failed");
                sb.flushTo(*sink);
                if (mPre && mPre->streamed) {
                    // in the file already
                } else if (mPre && mPre->sinkGathers) {
                    for (const LeafBytes& b : direct) (*sink)(b.data, b.size);
                } else {
                    Bytes& stage = scratch.file;
                    stage.reserve(kStage + kMaxLeafBytes);
                    for (const LeafBytes& b : direct) {
                        const size_t at = stage.size();
                        stage.resize(at + b.size);
                        std::memcpy(stage.data() + at, b.data, b.size);
                        if (stage.size() >= kStage) {
                            (*sink)(stage.data(), stage.size());
                            stage.clear();
                        }
                    }
                    if (stage.size() > 0) (*sink)(stage.data(), stage.size());
                    stage.clear();
                }
                sb.skip(leafBytes);
            } else {
                for (const LeafBytes& b : direct) os.write(b.data, std::streamsize(b.size));
            }
        } else if (sink) {
            // The blocks' sizes are known, so the end position is patched in before any block is
            // passed on: the bytes of the in-memory path below, in the same order.
            size_t blockBytes = 0;
            for (size_t b = 0; b < blockCount; ++b) blockBytes += scratch.blocks[b].size();
            gd.setEndPos(gd.getBlockPos() + int64_t(blockBytes));
            os.seekp(offsetPos, std::ios_base::beg);
            gd.writeStreamPos(os);
            os.seekp(0, std::ios_base::end);
            os.flush();
            if (!os) throw std::runtime_error("serialising the grid's header failed");
            sb.flushTo(*sink);
            for (size_t b = 0; b < blockCount; ++b)
                if (scratch.blocks[b].size() > 0) (*sink)(scratch.blocks[b].data(), scratch.blocks[b].size());
            sb.skip(blockBytes);
        } else {
            for (size_t b = 0; b < blockCount; ++b) os.write(scratch.blocks[b].data(), std::streamsize(scratch.blocks[b].size()));
            gd.setEndPos(os.tellp());
            os.seekp(offsetPos, std::ios_base::beg);
            gd.writeStreamPos(os);
            gd.seekToEnd(os);
        }
        io::setStreamMetadataPtr(os, fileMeta, /*transfer=*/false);
    }

    const PrecomputedLeaves* mPre;
    mutable size_t mPadAt = 0;  ///< where the head padding's value goes (0: no padding)
};
#endif  // VOXNOISE_FAST_VDB_WRITER

/// The file format the fast writer was checked against (OpenVDB 10.0: 224).
constexpr bool kFastWriterVerified = VOXNOISE_FAST_VDB_WRITER && openvdb::OPENVDB_FILE_VERSION == 224;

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
#if VOXNOISE_FAST_VDB_WRITER
    return kFastWriterVerified && vdbWriter() == VdbWriter::Fast && shortPathFlags(compression);
#else
    (void)compression;
    return false;
#endif
}

#if VOXNOISE_FAST_VDB_WRITER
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
#endif

size_t serializeActiveValues(const uint64_t* mask, const float* v, uint32_t compression, char* buf)
{
#if !VOXNOISE_FAST_VDB_WRITER
    (void)mask, (void)v, (void)compression, (void)buf;
    throw std::logic_error("serializeActiveValues: no fast writer in this build");
#else
    static_assert(kMaxLeafBytes == kMaskBytes + 1 + 8 + FloatLeaf::SIZE * sizeof(float) + BLOSC_MAX_OVERHEAD);
    // The bytes of LeafNode::writeBuffers -> io::writeCompressedValues -> io::writeData for this
    // case, built without a stream: the value mask (NodeMask::save: its words), the metadata byte,
    // then the active values, through io::bloscToStream's Blosc call (OpenVDB 10
    // io/Compression.cc: clevel 9, byte shuffle, typesize 4, LZ4, one block, one thread; int64
    // size first, negative with the raw bytes where Blosc cannot compress) or raw.
    std::memcpy(buf, mask, kMaskBytes);
    buf[kMaskBytes] = char(io::NO_MASK_OR_INACTIVE_VALS);
    alignas(64) float active[FloatLeaf::SIZE + 16];  // gatherActive may write 16 past the values
    const size_t n = gatherActive(mask, v, active);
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

bool serializeLeaf(const FloatLeaf& leaf, float background, uint32_t compression, Bytes& out)
{
#if !VOXNOISE_FAST_VDB_WRITER
    (void)leaf, (void)background, (void)compression, (void)out;
    return false;
#else
    if (!kFastWriterVerified) return false;
    if (!shortPathFlags(compression) || leaf.valueMask().isOff() || !inactiveValuesAreBackground(leaf, background)) return false;
    alignas(64) static thread_local char buf[kMaxLeafBytes];
    uint64_t mask[LeafMask::WORD_COUNT];
    for (openvdb::Index w = 0; w < LeafMask::WORD_COUNT; ++w) mask[w] = leaf.valueMask().template getWord<uint64_t>(w);
    const size_t total = serializeActiveValues(mask, leaf.buffer().data(), compression, buf), at = out.size();
    out.resize(at + total);  // one allocation of the exact size for an empty buffer
    std::memcpy(out.data() + at, buf, total);
    return true;
#endif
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
#if VOXNOISE_FAST_VDB_WRITER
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
        // VOXNOISE_VDB_WRITER=openvdb (or fast); unset, empty or not valid here: the fast writer
        // where this build has it (the command line checks the variable and says what is wrong).
        VdbWriter chosen = fastVdbWriterAvailable() ? VdbWriter::Fast : VdbWriter::OpenVdb;
        if (const char* env = std::getenv("VOXNOISE_VDB_WRITER"); env && *env) {
            try {
                chosen = parseVdbWriter(env);
            } catch (const std::invalid_argument&) {
            }
        }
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
