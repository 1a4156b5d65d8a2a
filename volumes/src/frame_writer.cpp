/// @file frame_writer.cpp  The frame files: the atomic write of a frame's grids (serialised here or by io::File), streaming, direct writes, FrameSequenceWriter.
#include "frame_writer.h"
#include "frame_grids.h"
#include "vdb_serialize.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/noise/debug.h>
#include <voxnoise/version.h>

#include <openvdb/io/Archive.h>
#include <openvdb/io/File.h>

#include <tbb/global_control.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <optional>
#include <stdexcept>
#include <string>

namespace voxnoise::volumes {

using namespace detail;

namespace detail {

uint32_t fileCompression(const Scene& s)
{
    return s.codec == Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK : openvdb::io::COMPRESS_NONE;
}

bool leavesSerialisedInFill(const Scene& s) { return !s.half && leafBytesAhead(fileCompression(s)); }

namespace {

/// Why the frames of @a s cannot stream on any file system, or "".
std::string whyNotStreamable(const Scene& s)
{
    if (noise::debugSwitch("no-stream")) return "VOXNOISE_DEBUG=no-stream";
    if (vdbWriter() != VdbWriter::Fast)
        return fastVdbWriterAvailable() ? "the OpenVDB writer (--vdb-writer openvdb, VOXNOISE_DEBUG=openvdb-writer) writes whole grids"
                                        : "this build has no fast writer (VOXNOISE_FAST_IO off), and OpenVDB's writes whole grids";
    if (s.half) return "half floats (--half) are written by OpenVDB's leaf code";
    if (!leavesSerialisedInFill(s)) return "the codec '" + std::string(s.codec == Codec::Blosc ? "blosc" : "none") + "' is written by OpenVDB's leaf code";
    return "";
}

}  // namespace

bool streamable(const Scene& s) { return whyNotStreamable(s).empty(); }

/// Part of the fast back-end (VOXNOISE_FAST_IO): without them the 0.005 frame takes 24% more CPU
/// (docs/PERFORMANCE.md, "Speed paths").
bool directWrites()
{
    static const bool on = VOXNOISE_FAST_IO && !noise::debugSwitch("no-direct-io");
    return on;
}

FrameFileSink::FrameFileSink(const Scene& s, const std::string* file) : mCompression(fileCompression(s)), mTakesBytes(leavesSerialisedInFill(s))
{
    if (mTakesBytes) mArenas = std::make_shared<LeafArenas>();
    if (!file || !streamable(s)) return;
    std::unique_ptr<io::AtomicFile> f;
    std::vector<std::unique_ptr<io::ScratchFile>> scratch(1);
    try {
        f = std::make_unique<io::AtomicFile>(*file);
        if (!f->enablePrepend()) return;
        for (size_t g = 1; g < channelsOf(s).size(); ++g) scratch.push_back(std::make_unique<io::ScratchFile>(*file));
    } catch (const io::IoError&) {
        return;  // not streamed: the write after the fill meets the same error and reports it
    }
    if (directWrites()) f->preferDirectWrites();
    mStream = std::move(f);
    mScratch = std::move(scratch);
}

FrameFileSink::~FrameFileSink()
{
    // Nothing may still use the file when it goes (an uncommitted file removes its temporary).
    if (mWriting.valid()) mWriting.wait();
    if (syncing.valid()) syncing.wait();
}

LeafBytes FrameFileSink::leafBytes(const uint64_t* mask, const float* values, int components)
{
    ByteArena& arena = mArenas->local();
    return arena.commit(serializeActiveValues(mask, values, mCompression, arena.room(maxLeafBytes(components)), components));
}

void FrameFileSink::batchFilled(FilledLeaves& leaves, const std::vector<uint32_t>& treeOrder)
{
    // This batch's leaves to the file (tree order) while the next batch is filled; one write in
    // flight, so a batch's arenas are freed (to the pool) before the next batch but one starts.
    if (streamedGrids.empty()) {
        streamedGrids.resize(leaves.grids.size());
        for (auto& g : streamedGrids) {
            g.order.reserve(leaves.candidateCount());
            g.sizes.reserve(leaves.candidateCount());
        }
    }
    if (mWriting.valid()) mWriting.get();
    mWriting = std::async(std::launch::async, [this, &leaves, &treeOrder, arenas = std::move(mArenas)]() mutable {
        for (size_t g = 0; g < leaves.grids.size(); ++g) {
            ChannelLeaves& c = leaves.grids[g];
            PrecomputedLeaves::StreamedGrid& out = streamedGrids[g];
            for (uint32_t i : treeOrder) {
                if (!c.hasLeaf(i)) continue;  // empty, or a tile
                if (g == 0) mStream->write(c.bytes[i].data, c.bytes[i].size);
                else mScratch[g]->write(c.bytes[i].data, c.bytes[i].size);
                out.order.push_back(c.origin(i));
                out.sizes.push_back(c.bytes[i].size);
                c.bytes[i].data = nullptr;  // the arena goes: only the size stays
            }
        }
        arenas.reset();
    });
    mArenas = std::make_shared<LeafArenas>();  // the next batch's
}

void FrameFileSink::leavesFilled(FilledLeaves&)
{
    if (!mStream) return;
    if (mWriting.valid()) mWriting.get();
    // The leaf data to the disk while the trees and the head are made (writeFilled waits for
    // it before the head goes in front): commit's fsync then has the head and the metadata
    // left (0.005: the write after the fill 0.40 -> 0.25 s when this sync was part of the fill).
    io::AtomicFile& file = *mStream;
    syncing = std::async(std::launch::async, [&file]() { file.syncSoFar(); });
    mArenas.reset();
}

void FrameFileSink::fillFailed() noexcept
{
    if (mWriting.valid()) mWriting.wait();
}

}  // namespace detail

namespace {

/// Write a filled frame to @a file through its temporary file; @a scratch is the caller's.
FrameStats writeFilled(const Scene& s, int frame, const std::string& file, const Tile& tile, Filled& f, FrameFileSink& leaves,
                       VdbScratch& scratch, const PrecomputedLeaves* pre)
{
    const auto t0 = std::chrono::steady_clock::now();
    const openvdb::GridCPtrVec& grids = f.grids;

    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("voxnoise " VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_version", openvdb::StringMetadata(VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_scene", openvdb::StringMetadata(s.json));
    meta.insertMeta("voxnoise_variant", openvdb::StringMetadata(noise::toString(s.noise.variant)));
    meta.insertMeta("voxnoise_hash", openvdb::StringMetadata(noise::toString(s.noise.hash)));
    meta.insertMeta("voxnoise_mode", openvdb::StringMetadata(noise::toString(s.noise.mode)));
    meta.insertMeta("voxnoise_frame", openvdb::Int32Metadata(frame));
    meta.insertMeta("voxnoise_time", openvdb::DoubleMetadata(f.stats.time));
    meta.insertMeta("voxnoise_voxel_size", openvdb::DoubleMetadata(s.voxelSize));
    meta.insertMeta("voxnoise_noise_dims", openvdb::Int32Metadata(s.noiseDims()));
    meta.insertMeta("voxnoise_octaves", openvdb::Int32Metadata(f.stats.octaves));
    meta.insertMeta("voxnoise_octaves_requested", openvdb::Int32Metadata(f.stats.octavesRequested));
    meta.insertMeta("voxnoise_active_voxels", openvdb::Int64Metadata(int64_t(f.stats.activeVoxels)));
    requestHeadPadding(meta);  // streamed or not: the same bytes
    if (tile.tiled()) {  // voxnoise merge checks and then drops these (tiles.cpp)
        meta.insertMeta("voxnoise_tile", openvdb::StringMetadata(std::to_string(tile.index) + "/" + std::to_string(tile.count)));
        meta.insertMeta("voxnoise_tile_blocks", openvdb::Int64Metadata(tileBlocks(s)));
    }

    // io::File::write's bytes (Archive::write, seekable), with each leaf compressed once and in
    // parallel (vdb_serialize.cpp), passed to an AtomicFile as they are made: the header, then
    // each grid's compressed leaves straight from the compression buffers, so the whole file is
    // never in memory beside the tree.  The frame is complete or absent, also on a full disk or a
    // signal (an io::IoError from a write leaves the temporary removed).
    if (pre && pre->valuesDropped && vdbWriter() != VdbWriter::Fast)  // the leaves have only bytes now
        throw std::logic_error("the .vdb writer changed between the fill and the write of " + file);
    // Streamed (leaves.stream()): the first grid's leaf bytes are in the file, the other grids' in
    // their scratch files; serializeVdb makes every other byte, the streamed leaves skipped (the
    // sink is told where each grid's go): the file's bytes are those of a frame not streamed.  The
    // head (everything before the first grid's leaf data) comes to the sink in one piece, from the
    // serialiser's buffer, in whole blocks (the head padding): it goes in front of the file
    // (AtomicFile::prepend) from there, once the leaf data's sync (fillLeaves) is done; each later
    // grid's head is appended, then its scratch file.  That buffer is sized for the head at once
    // (fresh pages cost: a doubling buffer touches twice the head's size).
    std::optional<io::AtomicFile> own;
    io::AtomicFile* out = leaves.stream();
    bool placed = false;
    ByteSink sink;
    if (out) {
        if (out->path() != file || !f.pre) throw std::logic_error("a streamed frame written to another file");
        f.pre->streamed = true;
        f.pre->streamedGrids = std::move(leaves.streamedGrids);
        f.pre->streamedGrids.resize(grids.size());  // a frame without leaves had no batch
        pre = f.pre.get();
        scratch.file.reserve(f.pre->streamedGrids[0].order.size() * 72 + (size_t(8) << 20));
        static_assert(io::AtomicFile::kPrependBlock == kHeadBlock);
        size_t grid = 0;  // the grid whose leaf data comes next
        sink = [&, grid](const char* data, size_t n) mutable {
            if (!data) {  // a grid's streamed leaf data: the first's is in the file
                if (grid > 0) {
                    if (leaves.scratch(grid).size() != n) throw std::logic_error("a streamed grid's scratch file is not its leaf data");
                    out->append(leaves.scratch(grid));
                }
                ++grid;
                return;
            }
            if (n == 0) return;
            if (placed) {
                if (grid == 0) throw std::logic_error("a streamed .vdb's head came in two pieces");
                out->write(data, n);
                return;
            }
            placed = true;
            if (n % kHeadBlock != 0) throw std::logic_error("the head of a streamed .vdb is not in whole blocks");
            if (leaves.syncing.valid()) leaves.syncing.get();  // rethrows its IoError (the temporary is gone then)
            out->prepend(data, n);
        };
    } else {
        out = &own.emplace(file);
        if (directWrites()) out->preferDirectWrites();
        if (f.pre) f.pre->sinkGathers = out->gathers();  // the leaves' bytes straight into the file's stage
        sink = [out](const char* data, size_t n) { out->write(data, n); };
    }
    try {
        serializeVdb(scratch, grids, meta, fileCompression(s), sink, pre);
    } catch (const io::IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(file, std::string("cannot serialise the grids: ") + e.what()));
    }
    if (leaves.stream() && !placed) throw std::logic_error("a streamed .vdb without its head");
    f.stats.fileBytes = uint64_t(out->size());
    out->commit();
    f.stats.writeSeconds = seconds(t0);
    return f.stats;
}

/// The trees of @a leaves (filled into @a sink), written to @a file.
FrameStats buildAndWrite(const Scene& s, int frame, const std::string& file, const Tile& tile, FilledLeaves& leaves,
                         FrameFileSink& sink, VdbScratch& scratch)
{
    Filled filled = buildGrids(s, std::move(leaves));  // the leaves move into the trees
    if (filled.pre) filled.pre->compression = fileCompression(s);  // the flags the sink made the bytes with
    // The leaves' bytes made in the fill, or (pre null) serializeVdb compresses the leaves.
    return writeFilled(s, frame, file, tile, filled, sink, scratch, filled.pre.get());
}

}  // namespace

std::string whyNotStreamed(const Scene& s, const std::string& folder)
{
    const std::string why = whyNotStreamable(s);
    if (!why.empty()) return why;
    try {
        const std::string probeName = (std::filesystem::path(folder) / ".voxnoise_stream_probe").string();
        io::AtomicFile probe(probeName);
        if (!probe.enablePrepend())  // the temporary goes with probe (never committed)
            return "the file system of " + folder + " cannot put a file's head in front of its leaves (ext4 and XFS can)";
        if (channelsOf(s).size() > 1) io::ScratchFile scratch(probeName);
    } catch (const io::IoError& e) {
        return e.what();
    }
    return "";
}

bool framesStream(const Scene& s, const std::string& folder) { return whyNotStreamed(s, folder).empty(); }

FrameStats writeFrame(const Scene& s, int frame, const std::string& file, const Tile& tile)
{
    FrameFileSink sink(s, &file);
    FilledLeaves leaves = fillLeaves(s, frame, tile, sink);
    VdbScratch scratch;
    return buildAndWrite(s, frame, file, tile, leaves, sink, scratch);
}

FrameStats fillFrame(const Scene& s, int frame, const Tile& tile)
{
    FrameFileSink sink(s, nullptr);  // the leaves as a frame's file would take them, then dropped
    return buildGrids(s, fillLeaves(s, frame, tile, sink)).stats;
}

struct FrameSequenceWriter::Impl {
    Done done;
    std::future<FrameStats> pending;
    std::string pendingFile;
    VdbScratch scratch;  ///< used by one write at a time, kept across the frames
    FillProgress progress;

    void collect()
    {
        if (!pending.valid()) return;
        const FrameStats st = pending.get();  // rethrows the write's error
        done(st, pendingFile);
    }
};

FrameSequenceWriter::FrameSequenceWriter(Done done) : mImpl(std::make_unique<Impl>())
{
    mImpl->done = std::move(done);
}

FrameSequenceWriter::~FrameSequenceWriter()
{
    if (mImpl->pending.valid()) mImpl->pending.wait();  // the write removes its own temporary on failure
}

void FrameSequenceWriter::submit(const Scene& scene, int frame, const std::string& file, const Tile& tile)
{
    // The leaves here; the tree, the file, and freeing the frame on the writer thread, beside the
    // next frame's leaves.
    auto sink = std::make_shared<FrameFileSink>(scene, &file);
    auto leaves = std::make_shared<FilledLeaves>(fillLeaves(scene, frame, tile, *sink, &mImpl->progress));
    mImpl->collect();
    Impl* impl = mImpl.get();
    const Scene* s = &scene;
    mImpl->pendingFile = file;
    mImpl->pending = std::async(std::launch::async, [impl, s, frame, file, tile, leaves, sink]() mutable {
        const FrameStats st = buildAndWrite(*s, frame, file, tile, *leaves, *sink, impl->scratch);  // the trees are freed in there
        leaves.reset();
        sink.reset();  // the leaves' bytes
        return st;
    });
}

void FrameSequenceWriter::finish() { mImpl->collect(); }

bool FrameSequenceWriter::alreadyComplete(const Scene& scene, int frame, const std::string& file, const Tile& tile)
{
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return false;
    finish();
    return tile.tiled() ? tileComplete(file, scene, frame, tile) : frameComplete(file, scene, frame);
}

void FrameSequenceWriter::setProgress(Progress progress, double after)
{
    mImpl->progress.report = std::move(progress);
    mImpl->progress.after = after;
}

std::string temporaryPath(const std::string& file) { return io::temporaryPath(file); }
int removeStaleTemporaries(const std::string& file) { return io::removeStaleTemporaries(file); }

std::shared_ptr<void> limitThreads(int threads)
{
    if (threads <= 0) return nullptr;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

void installInterruptCleanup() { io::installInterruptCleanup(); }

}  // namespace voxnoise::volumes
