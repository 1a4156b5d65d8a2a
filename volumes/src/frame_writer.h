/// @file frame_writer.h  The frame writer's side of the fill: the leaf sink that serialises and streams a frame's leaves to its file (volumes-internal).
#pragma once

#include "leaf_arena.h"
#include "leaf_sink.h"
#include "vdb_serialize.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/openvdb.h>

#include <future>
#include <memory>
#include <string>
#include <vector>

namespace voxnoise::volumes::detail {

/// The .vdb compression flags of a scene.
uint32_t fileCompression(const Scene& s);

/// Whether the fill serialises the frame's leaves and drops their values (FilledLeaves::
/// valuesDropped): full floats, and a writer that takes leaf bytes made ahead.
bool leavesSerialisedInFill(const Scene& s);

/// Whether the frame's leaves go to the file as they are made (FrameFileSink with a file): where
/// the fill serialises them (every grid channel's type has a leaf serialiser), unless
/// VOXNOISE_DEBUG=no-stream; and then only where the file system can put the file's head in front
/// (AtomicFile::enablePrepend).
bool streamable(const Scene& s);

/// Whether a frame's file goes to the disk with O_DIRECT (AtomicFile::preferDirectWrites): yes
/// where the fast back-end is built (VOXNOISE_FAST_IO), unless VOXNOISE_DEBUG=no-direct-io.
bool directWrites();

/// The sink of a frame's leaves for its file: where the writer takes leaf bytes made ahead
/// (leavesSerialisedInFill), each leaf is serialised on the fill's thread into that thread's
/// arena; where the frame streams (a file given, streamable, and a file system that can put the
/// head in front), each batch's leaf bytes are written in tree order (on a thread of their own)
/// while the next batch is filled, the first grid's to the file and each other grid's to a
/// scratch file of its own (io::ScratchFile, appended after that grid's head when the frame is
/// written), and a batch's arenas go back to the pool once it is written, so that a frame holds a
/// few batches of bytes, not its file (perf at 0.005: the first touch of the arenas' fresh pages
/// was 14% of the frame's CPU).  The bytes not streamed stay here until the frame is written
/// (writeFilled).
class FrameFileSink final : public LeafSink {
public:
    /// @a file: the frame's file, where it may stream; null: the frame stays in memory.
    FrameFileSink(const Scene& s, const std::string* file);
    ~FrameFileSink() override;

    bool takesBytes() const override { return mTakesBytes; }
    bool streams() const override { return mStream != nullptr; }
    LeafBytes leafBytes(const uint64_t* mask, const float* values, int components) override;
    void batchFilled(FilledLeaves& leaves, const std::vector<uint32_t>& treeOrder) override;
    void leavesFilled(FilledLeaves& leaves) override;
    void fillFailed() noexcept override;

    /// A streamed frame's file (its first grid's leaf bytes written already, in tree order), or null.
    io::AtomicFile* stream() { return mStream.get(); }
    /// The leaf bytes of a streamed frame's grid @a g > 0, in tree order.
    io::ScratchFile& scratch(size_t g) { return *mScratch[g]; }
    /// A streamed frame's leaves, by grid: their origins and sizes, in the file's order.
    std::vector<PrecomputedLeaves::StreamedGrid> streamedGrids;
    /// The streamed leaf data's fdatasync, to be waited for before the head goes in front.
    std::future<void> syncing;

private:
    uint32_t mCompression = 0;
    bool mTakesBytes = false;
    std::unique_ptr<io::AtomicFile> mStream;
    std::vector<std::unique_ptr<io::ScratchFile>> mScratch;  ///< by grid (none for the first: the file)
    std::shared_ptr<LeafArenas> mArenas;  ///< where the leaves being filled put their bytes
    std::future<void> mWriting;           ///< a streamed batch's write in flight
};

}  // namespace voxnoise::volumes::detail
