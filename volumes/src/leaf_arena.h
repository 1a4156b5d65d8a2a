/// @file leaf_arena.h  Where the fill's threads put serialised leaves: 8 MiB chunks that never move, pooled across frames (volumes-internal).
#pragma once

#include "vdb_serialize.h"

#include <tbb/enumerable_thread_specific.h>

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <new>
#include <vector>

namespace voxnoise::volumes::detail {

/// The arenas' 8 MiB chunks, kept for the next frame once a frame's arenas are gone (its file
/// written): a chunk is touched once per run, not once per frame.  A fresh chunk's first touch is
/// a page fault per 2 MiB and the kernel zeroing it (perf, 2 frames at 0.005: clear_page under the
/// arena's faults was 4.8% of all samples, about 0.26 s per frame, most of the run's system time).
/// The pool holds at most what the frames in flight used at once (a frame takes its chunks from
/// it before it allocates), and at most kMaxPooled chunks; it lives as long as the process (never
/// destroyed, so that no arena can outlive it at exit).
class ChunkPool {
public:
    static constexpr size_t kAlign = size_t(2) << 20, kChunk = size_t(8) << 20;
    static constexpr size_t kMaxPooled = 512;  ///< 4 GiB
    static ChunkPool& instance()
    {
        static ChunkPool* const pool = new ChunkPool;
        return *pool;
    }
    char* take()
    {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (!mFree.empty()) {
                char* p = mFree.back();
                mFree.pop_back();
                return p;
            }
        }
        void* p = std::aligned_alloc(kAlign, kChunk);
        if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
        madvise(p, kChunk, MADV_HUGEPAGE);  // advice only: no error matters
#endif
        return static_cast<char*>(p);
    }
    void give(char* p)
    {
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (mFree.size() < kMaxPooled) {
                mFree.push_back(p);
                return;
            }
        }
        std::free(p);
    }

private:
    std::mutex mMutex;
    std::vector<char*> mFree;
};

/// Bytes appended in chunks that never move (a leaf's serialised bytes stay where they were put).
/// A leaf is serialised straight into its chunk (room(), then commit()): no copy.  The chunks are
/// 8 MiB, 2 MiB aligned and madvise(MADV_HUGEPAGE)'d (where the kernel has transparent huge pages
/// on "madvise"), so that the first touch of the frame's ~file-size of bytes takes one page fault
/// per 2 MiB, not per 4 KiB (perf at 0.005: the faults of the 4 KiB pages and the copy were ~9% of
/// the frame's samples); they come from and go back to the ChunkPool.
class ByteArena {
public:
    /// Where the next leaf's bytes go (room for @a need bytes).
    char* room(size_t need = kMaxLeafBytes)
    {
        if (mChunks.empty() || mUsed + need > kChunk) {
            mChunks.emplace_back(ChunkPool::instance().take());
            mUsed = 0;
        }
        return mChunks.back().get() + mUsed;
    }
    /// The @a n bytes written at room() kept.
    LeafBytes commit(size_t n)
    {
        char* at = mChunks.back().get() + mUsed;
        mUsed += n;
        return {at, n};
    }

private:
    struct Give {
        void operator()(char* p) const { ChunkPool::instance().give(p); }
    };
    static constexpr size_t kChunk = ChunkPool::kChunk;
    static_assert(kChunk >= maxLeafBytes(3));
    std::vector<std::unique_ptr<char, Give>> mChunks;
    size_t mUsed = 0;
};

/// The serialised leaves of a frame, one arena per fill thread.
using LeafArenas = tbb::enumerable_thread_specific<ByteArena>;

}  // namespace voxnoise::volumes::detail
