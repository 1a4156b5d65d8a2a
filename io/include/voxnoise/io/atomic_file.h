/// @file atomic_file.h  Every output file of the project: written whole, or not at all.
///
/// An AtomicFile writes to a temporary file in the target's folder (".NAME.tmp-PID", so the rename
/// stays on one file system and a later run finds leftovers), checks every write and the close,
/// fsyncs the file, renames it over the target and fsyncs the folder.  On any failure, on
/// destruction without commit() and on SIGINT / SIGTERM / SIGHUP (installInterruptCleanup) the
/// temporary file is removed, so a target is either absent, its previous content, or complete.
///
/// Libraries that write by file name (OpenEXR, Assimp, VTK) write to tempPath() and the caller
/// then calls commit(), which checks that the library left a non-empty file before renaming it.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace voxnoise::io {

class ScratchFile;

class AtomicFile {
public:
    /// Creates the temporary file (throws IoError naming @a path and the cause when it cannot:
    /// missing or read-only folder, permission, full disk).  @a keepExtension: the temporary name
    /// ends in the target's extension, for libraries that choose the format by it.
    explicit AtomicFile(std::string path, bool keepExtension = false);
    ~AtomicFile();  ///< removes the temporary file unless committed
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    /// For large files: from here on, whole 4 MiB blocks go to the disk with O_DIRECT (Linux, where
    /// the file system takes it; the tail at commit() goes through the page cache), staged in an
    /// aligned buffer, so the bytes are not copied into the page cache first.  Call before the first
    /// write(); returns false where direct I/O is not available (the writes are then still gathered
    /// into 4 MiB ones).  Same file, same errors; measured in docs/PERFORMANCE.md ("Writing the file").
    bool preferDirectWrites();
    /// True after preferDirectWrites: write() gathers small pieces itself (a caller may pass each
    /// piece as it comes, without a buffer of its own).
    bool gathers() const { return mStage != nullptr; }

    /// For a file whose head is known only at the end (a .vdb's topology before its leaf data):
    /// true where the file system can insert whole blocks at the front of the file without moving
    /// its data (Linux fallocate FALLOC_FL_INSERT_RANGE: ext4, XFS; not tmpfs, btrfs, NFS), probed
    /// on the temporary file.  Call before the first write(); then prepend() may follow the writes.
    bool enablePrepend();
    /// After enablePrepend() and the writes, before commit(): @a n bytes (a multiple of
    /// kPrependBlock) put before everything written, the data not copied.  Throws IoError (and
    /// removes the temporary) on failure.
    void prepend(const void* data, size_t n);
    static constexpr size_t kPrependBlock = 4096;
    /// fdatasync of what has reached the file so far (not the stage's tail): a caller that has
    /// more to do before commit() starts the disk's part early (commit still syncs the rest).
    void syncSoFar();

    /// Appends @a n bytes; throws IoError (and removes the temporary) on a short or failed write.
    void write(const void* data, size_t n);
    void write(const std::string& text) { write(text.data(), text.size()); }
    /// Appends every byte of @a from (copy_file_range where the kernel has it: no copy through
    /// this process, none at all where the file system shares extents); writes after it go
    /// through the page cache.  Throws IoError as write() does.
    void append(ScratchFile& from);

    /// Flush, fsync, close, rename over the target, fsync the folder.  Throws IoError (and removes
    /// the temporary) when any of them fails, or when the file is empty and @a allowEmpty is false.
    void commit(bool allowEmpty = false);

    /// Remove the temporary file now (also what the destructor does without commit).
    void discard();

    const std::string& path() const { return mPath; }
    const std::string& tempPath() const { return mTemp; }
    /// Bytes written through write() so far.
    size_t size() const { return mSize; }

private:
    void fail(const std::string& what, int err);
    void writeAll(const char* p, size_t n);
    void flushStage();
    void endDirect();
    std::string mPath, mTemp;
    char* mStage = nullptr;   ///< preferDirectWrites: kStage bytes, aligned
    size_t mStaged = 0;       ///< bytes in mStage
    bool mDirect = false;     ///< the descriptor has O_DIRECT
    bool mPrepend = false;    ///< enablePrepend() succeeded
    int mFd = -1;
    int mSlot = -1;  ///< index in the interrupt-cleanup table
    size_t mSize = 0;
    bool mDone = false;
};

/// A file without a name in a folder (O_TMPFILE, or a name removed at once), written in order and
/// then appended to an AtomicFile on the same file system: the bytes of a part of a file that are
/// made before the part in front of them.  It goes with the object, also on a crash or a signal.
class ScratchFile {
public:
    /// In the folder of @a target (named in the errors); throws IoError when it cannot be made.
    explicit ScratchFile(const std::string& target);
    ~ScratchFile();
    ScratchFile(const ScratchFile&) = delete;
    ScratchFile& operator=(const ScratchFile&) = delete;

    /// Appends @a n bytes (gathered into 1 MiB writes); throws IoError on a failed write.
    void write(const void* data, size_t n);
    /// Bytes written so far.
    size_t size() const { return mSize; }

private:
    friend class AtomicFile;
    void flush();
    std::string mTarget;
    std::unique_ptr<char[]> mBuffer;
    size_t mBuffered = 0, mSize = 0;
    int mFd = -1;
};

/// Writes @a n bytes to @a path through an AtomicFile.
void writeFileAtomically(const std::string& path, const void* data, size_t n);
inline void writeFileAtomically(const std::string& path, const std::string& text)
{
    writeFileAtomically(path, text.data(), text.size());
}

/// The temporary name an AtomicFile of @a path uses in this process.
std::string temporaryPath(const std::string& path, bool keepExtension = false);

/// Remove leftovers ".NAME.tmp-*" of @a path from a run killed without its handlers (kill -9);
/// returns how many were removed.
int removeStaleTemporaries(const std::string& path);

/// On SIGINT, SIGTERM and SIGHUP: remove every temporary file being written, then exit 128 + sig.
/// Idempotent, and called by the first AtomicFile, so every writer has it; a signal ignored when
/// it is first called (nohup) stays ignored.
void installInterruptCleanup();

/// Reads a whole file; throws InputError naming it when it is missing, a folder or unreadable.
/// @a maxBytes: refuse larger files (InputError) before reading them.
std::string readFile(const std::string& path, size_t maxBytes = size_t(1) << 34);

}  // namespace voxnoise::io
