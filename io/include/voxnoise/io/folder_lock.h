/// @file folder_lock.h  Locks on the numbered files (frames) a run writes into a folder, shared by the runs beside it.
///
/// One run per frame file at a time: a second run writing the same file would remove the first
/// one's temporary files and write the same frame.  Runs of other files share the folder: other
/// frames, other tiles (the tasks of `voxnoise farm`) and other file names (another scene).  The
/// locks are bytes of DIR/.voxnoise.lock taken with Linux open-file-description locks
/// (fcntl F_OFD_SETLK), which the kernel drops when the process ends, however it ends, so a
/// crash or kill -9 cannot leave one stuck.  Two FolderLock objects conflict even in one process.
#pragma once

#include <cstdint>
#include <string>

namespace voxnoise::io {

class FolderLock {
public:
    /// The numbers a lock covers: 0 to kMaxNumber.
    static constexpr int64_t kMaxNumber = (int64_t(1) << 20) - 1;

    explicit FolderLock(const std::string& dir);
    ~FolderLock();
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;

    /// Locks numbers @a first..@a last (0 <= first <= last <= kMaxNumber) of the series @a series
    /// (any text that names the files, e.g. the file-name pattern and the tile).  False when
    /// another FolderLock holds any of them in the same series.  Series are told apart by a 42-bit
    /// hash of their name.  Throws IoError when the lock file cannot be opened or written (a
    /// read-only folder), std::invalid_argument for numbers outside the range.
    bool tryLock(const std::string& series, int64_t first, int64_t last);

    const std::string& path() const { return mPath; }

private:
    std::string mPath;
    int mFd = -1;
};

}  // namespace voxnoise::io
