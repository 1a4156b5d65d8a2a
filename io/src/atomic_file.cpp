/// @file atomic_file.cpp  Temporary file, checked writes, fsync, rename; cleanup on failure and on signals.
#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include <fcntl.h>
#ifdef __linux__
#include <linux/falloc.h>
#endif
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

namespace voxnoise::io {

namespace {

// The temporary files being written, for the signal handler: fixed storage, claimed with an atomic
// flag, so that the handler only reads plain memory and calls unlink (async-signal-safe).
constexpr int kSlots = 256;
constexpr size_t kPathMax = 4096;
char gPaths[kSlots][kPathMax];
std::atomic<int> gState[kSlots];  // 0 free, 1 being set, 2 active

int claimSlot(const std::string& path)
{
    if (path.size() >= kPathMax) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (gState[i].compare_exchange_strong(expected, 1)) {
            std::memcpy(gPaths[i], path.c_str(), path.size() + 1);
            gState[i].store(2);
            return i;
        }
    }
    return -1;  // more than kSlots files at once: still removed on failure, not on a signal
}

void releaseSlot(int slot)
{
    if (slot >= 0) gState[slot].store(0);
}

extern "C" void onInterruptSignal(int sig)
{
    for (int i = 0; i < kSlots; ++i)
        if (gState[i].load() == 2) ::unlink(gPaths[i]);
    ::_exit(128 + sig);
}

/// Direct writes: whole blocks of kStage bytes at offsets that are multiples of kStage, from a
/// buffer aligned to kStageAlign (O_DIRECT wants the logical block size, 512 or 4096, for all three).
constexpr size_t kStage = size_t(4) << 20, kStageAlign = 4096;
constexpr size_t kScratchBuffer = size_t(1) << 20;  ///< ScratchFile's writes

std::string folderOf(const std::string& path)
{
    const std::filesystem::path p(path);
    return p.parent_path().empty() ? std::string(".") : p.parent_path().string();
}

std::string extensionOf(const std::string& path)
{
    const std::filesystem::path p(path);
    return p.extension().string();
}

}  // namespace

std::string errnoText(int err)
{
    std::string t = std::strerror(err);
    switch (err) {
    case ENOSPC: t += " (the disk is full: free space or write elsewhere)"; break;
    case EDQUOT: t += " (disk quota exceeded)"; break;
    case EFBIG: t += " (the file size limit was reached: see 'ulimit -f')"; break;
    case EROFS: t += " (the file system is read-only: write elsewhere)"; break;
    case EACCES:
    case EPERM: t += " (no permission: check the folder's owner and mode, or write elsewhere)"; break;
    case ENOENT: t += " (the folder does not exist: create it first)"; break;
    case ENOTDIR: t += " (a part of the path is not a folder)"; break;
    default: break;
    }
    return t;
}

std::string fileMessage(const std::string& path, const std::string& what, int err)
{
    std::string m = "'" + path + "': " + what;
    if (err) m += ": " + errnoText(err);
    return m;
}

std::string temporaryPath(const std::string& path, bool keepExtension)
{
    const std::filesystem::path p(path);
    std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid());
    if (keepExtension) name += extensionOf(path);
    return (p.parent_path() / name).string();
}

AtomicFile::AtomicFile(std::string path, bool keepExtension) : mPath(std::move(path))
{
    if (mPath.empty()) throw InputError("an output file name is empty");
    std::error_code ec;
    if (std::filesystem::is_directory(mPath, ec)) throw InputError(fileMessage(mPath, "is a folder, not a file name"));
    mTemp = temporaryPath(mPath, keepExtension);
    installInterruptCleanup();  // every program that writes a file removes its temporary on a signal
    mSlot = claimSlot(mTemp);
    mFd = ::open(mTemp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (mFd < 0) {
        const int err = errno;
        releaseSlot(mSlot);
        mSlot = -1;
        mDone = true;
        throw IoError(fileMessage(mPath, "cannot create the file in '" + folderOf(mPath) + "'", err));
    }
}

AtomicFile::~AtomicFile()
{
    if (!mDone) discard();
}

void AtomicFile::discard()
{
    std::free(mStage);
    mStage = nullptr;
    mStaged = 0;
    if (mFd >= 0) ::close(mFd);
    mFd = -1;
    if (!mDone) ::unlink(mTemp.c_str());
    releaseSlot(mSlot);
    mSlot = -1;
    mDone = true;
}

void AtomicFile::fail(const std::string& what, int err)
{
    discard();
    throw IoError(fileMessage(mPath, what, err));
}

bool AtomicFile::preferDirectWrites()
{
    if (mDone || mFd < 0 || mSize > 0 || mStage) return mDirect;
    mStage = static_cast<char*>(std::aligned_alloc(kStageAlign, kStage));
    if (!mStage) return false;  // unstaged writes, as before
#ifdef O_DIRECT
    const int flags = ::fcntl(mFd, F_GETFL);
    if (flags >= 0 && ::fcntl(mFd, F_SETFL, flags | O_DIRECT) == 0) mDirect = true;  // else EINVAL: not on this file system
#endif
    return mDirect;
}

bool AtomicFile::enablePrepend()
{
    if (mDone || mFd < 0 || mSize > 0) return mPrepend;
#if defined(__linux__) && defined(FALLOC_FL_INSERT_RANGE)
    // Two blocks written, one inserted before them, then the file emptied again.
    alignas(64) static const char zeros[2 * kPrependBlock] = {};
    bool ok = ::pwrite(mFd, zeros, sizeof zeros, 0) == ssize_t(sizeof zeros) &&
              ::fallocate(mFd, FALLOC_FL_INSERT_RANGE, 0, off_t(kPrependBlock)) == 0;
    if (::ftruncate(mFd, 0) != 0) fail("cannot empty the file", errno);
    if (::lseek(mFd, 0, SEEK_SET) != 0) fail("cannot seek in the file", errno);
    mPrepend = ok;
#endif
    return mPrepend;
}

void AtomicFile::prepend(const void* data, size_t n)
{
    if (mDone) throw IoError(fileMessage(mPath, "write after the file was finished"));
    if (!mPrepend || n % kPrependBlock != 0) throw std::logic_error("AtomicFile::prepend: not enabled, or not whole blocks");
    if (n == 0) return;
    if (mStage) {  // everything written so far into the file first (the tail through the page cache)
        if (mDirect) endDirect();
        if (mStaged > 0) flushStage();
    }
    if (mSize > 0) {
        // The file size limit holds as for a write (EFBIG): fallocate does not check RLIMIT_FSIZE,
        // and the pwrite below ends inside the grown file.
        struct rlimit rl;
        if (::getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && mSize + n > rl.rlim_cur) fail("cannot write", EFBIG);
#if defined(__linux__) && defined(FALLOC_FL_INSERT_RANGE)
        if (::fallocate(mFd, FALLOC_FL_INSERT_RANGE, 0, off_t(n)) != 0) fail("cannot make room at the start of the file", errno);
#endif
    }
    const char* p = static_cast<const char*>(data);
    size_t done = 0;
    while (done < n) {
        const ssize_t w = ::pwrite(mFd, p + done, n - done, off_t(done));
        if (w < 0) {
            if (errno == EINTR) continue;
            fail("cannot write", errno);
        }
        if (w == 0) fail("cannot write", ENOSPC);
        done += size_t(w);
    }
    mSize += n;
    if (::lseek(mFd, 0, SEEK_END) < 0) fail("cannot seek in the file", errno);
}

void AtomicFile::syncSoFar()
{
    if (mDone || mFd < 0) return;
    if (::fdatasync(mFd) != 0) fail("cannot sync the file to disk", errno);
}

/// Back to writes through the page cache (at the tail, or where a direct write is refused).
void AtomicFile::endDirect()
{
#ifdef O_DIRECT
    const int flags = ::fcntl(mFd, F_GETFL);
    if (flags >= 0 && (flags & O_DIRECT)) ::fcntl(mFd, F_SETFL, flags & ~O_DIRECT);
#endif
    mDirect = false;
}

void AtomicFile::writeAll(const char* p, size_t n)
{
    while (n > 0) {
        const ssize_t w = ::write(mFd, p, n > (size_t(1) << 30) ? (size_t(1) << 30) : n);
        if (w < 0) {
            if (errno == EINTR) continue;
            if (errno == EINVAL && mDirect) {
                // A direct write the file system refuses (a block size above the staging's
                // alignment, or an unaligned offset after a short write): the rest buffered.
                endDirect();
                continue;
            }
            fail("cannot write", errno);
        }
        if (w == 0) fail("cannot write", ENOSPC);
        p += w;
        n -= size_t(w);
    }
}

/// The staged bytes to the file.
void AtomicFile::flushStage()
{
    writeAll(mStage, mStaged);
    mStaged = 0;
}

void AtomicFile::write(const void* data, size_t n)
{
    if (mDone) throw IoError(fileMessage(mPath, "write after the file was finished"));
    const char* p = static_cast<const char*>(data);
    if (!mStage) {
        writeAll(p, n);
        mSize += n;
        return;
    }
    while (n > 0) {
        const size_t k = std::min(n, kStage - mStaged);
        std::memcpy(mStage + mStaged, p, k);
        mStaged += k;
        mSize += k;
        p += k;
        n -= k;
        if (mStaged == kStage) flushStage();
    }
}

void AtomicFile::append(ScratchFile& from)
{
    if (mDone) throw IoError(fileMessage(mPath, "write after the file was finished"));
    from.flush();
    if (mStage) {  // what is staged first, and the page cache from here (the offset is unaligned after)
        if (mDirect) endDirect();
        if (mStaged > 0) flushStage();
    }
    off_t at = 0;
    const off_t n = off_t(from.size());
    while (at < n) {
        ssize_t w = -1;
#if defined(__linux__)
        w = ::copy_file_range(from.mFd, &at, mFd, nullptr, size_t(n - at), 0);
        if (w < 0 && errno == EINTR) continue;
        if (w > 0) continue;
        if (w == 0) fail("cannot copy the scratch file's bytes (it ended early)", 0);
        if (errno != EXDEV && errno != ENOSYS && errno != EINVAL && errno != EOPNOTSUPP) fail("cannot write", errno);
#endif
        // No copy_file_range here: read and write.
        char buf[1 << 16];
        const ssize_t r = ::pread(from.mFd, buf, std::min(sizeof buf, size_t(n - at)), at);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) fail("cannot read back the scratch file", r < 0 ? errno : EIO);
        writeAll(buf, size_t(r));
        at += r;
    }
    mSize += size_t(n);
}

ScratchFile::ScratchFile(const std::string& target) : mTarget(target), mBuffer(new char[kScratchBuffer])
{
    const std::string folder = folderOf(target);
#if defined(__linux__) && defined(O_TMPFILE)
    mFd = ::open(folder.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
#endif
    if (mFd < 0) {  // no O_TMPFILE on this file system: a name, removed at once
        std::string name = (std::filesystem::path(folder) / ".voxnoise-scratch-XXXXXX").string();
        mFd = ::mkstemp(name.data());
        if (mFd >= 0) ::unlink(name.c_str());
    }
    if (mFd < 0) throw IoError(fileMessage(target, "cannot make a scratch file in '" + folder + "'", errno));
}

ScratchFile::~ScratchFile()
{
    if (mFd >= 0) ::close(mFd);
}

void ScratchFile::write(const void* data, size_t n)
{
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
        const size_t k = std::min(n, kScratchBuffer - mBuffered);
        std::memcpy(mBuffer.get() + mBuffered, p, k);
        mBuffered += k;
        mSize += k;
        p += k;
        n -= k;
        if (mBuffered == kScratchBuffer) flush();
    }
}

void ScratchFile::flush()
{
    size_t done = 0;
    while (done < mBuffered) {
        const ssize_t w = ::write(mFd, mBuffer.get() + done, mBuffered - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) throw IoError(fileMessage(mTarget, "cannot write its scratch file", w < 0 ? errno : ENOSPC));
        done += size_t(w);
    }
    mBuffered = 0;
}

void AtomicFile::commit(bool allowEmpty)
{
    if (mDone) throw IoError(fileMessage(mPath, "commit after the file was finished"));
    if (mStage) {  // the tail, shorter than a block, through the page cache
        if (mDirect) endDirect();
        if (mStaged > 0) flushStage();
        std::free(mStage);
        mStage = nullptr;
    }
    struct stat st;
    if (::fstat(mFd, &st) != 0) fail("cannot check the written file", errno);
    if (st.st_size == 0 && !allowEmpty) fail("nothing was written (an empty file is not kept)", 0);
    if (::fsync(mFd) != 0) fail("cannot sync the file to disk", errno);
    const int fd = mFd;
    mFd = -1;
    if (::close(fd) != 0) fail("cannot close the file", errno);
    if (std::rename(mTemp.c_str(), mPath.c_str()) != 0) fail("cannot rename '" + mTemp + "' to it", errno);
    mDone = true;
    releaseSlot(mSlot);
    mSlot = -1;
    // The rename is durable once the folder is synced; a failure here loses nothing already written.
    const int dfd = ::open(folderOf(mPath).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);
        ::close(dfd);
    }
}

void writeFileAtomically(const std::string& path, const void* data, size_t n)
{
    AtomicFile f(path);
    f.write(data, n);
    f.commit();
}

int removeStaleTemporaries(const std::string& path)
{
    const std::filesystem::path p(path);
    const std::string prefix = "." + p.filename().string() + ".tmp-";
    std::error_code ec;
    const auto dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
    int removed = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.compare(0, prefix.size(), prefix) == 0 && std::filesystem::remove(entry.path(), ec)) ++removed;
    }
    return removed;
}

void installInterruptCleanup()
{
    static std::once_flag once;
    std::call_once(once, [] {
        struct sigaction sa;
        std::memset(&sa, 0, sizeof sa);
        sa.sa_handler = onInterruptSignal;
        sigemptyset(&sa.sa_mask);
        for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
            // A signal the parent ignores stays ignored (nohup's SIGHUP, a background job's SIGINT):
            // taking it over would end a run its user asked to survive the terminal.
            struct sigaction old;
            if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
            sigaction(sig, &sa, nullptr);
        }
    });
}

std::string readFile(const std::string& path, size_t maxBytes)
{
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw InputError(fileMessage(path, "no such file"));
    if (std::filesystem::is_directory(path, ec)) throw InputError(fileMessage(path, "is a folder, not a file"));
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw InputError(fileMessage(path, "cannot open", errno));
    struct stat st;
    if (::fstat(fd, &st) != 0) {
        const int err = errno;
        ::close(fd);
        throw InputError(fileMessage(path, "cannot read", err));
    }
    if (uint64_t(st.st_size) > maxBytes) {
        ::close(fd);
        throw InputError(fileMessage(path, "is " + std::to_string(st.st_size) + " bytes, more than the " +
                                               std::to_string(maxBytes) + " this reader accepts"));
    }
    std::string out;
    char buf[1 << 16];
    for (;;) {
        const ssize_t r = ::read(fd, buf, sizeof buf);
        if (r < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            ::close(fd);
            throw InputError(fileMessage(path, "cannot read", err));
        }
        if (r == 0) break;
        out.append(buf, size_t(r));
        if (out.size() > maxBytes) {
            ::close(fd);
            throw InputError(fileMessage(path, "is larger than the " + std::to_string(maxBytes) + " bytes this reader accepts"));
        }
    }
    ::close(fd);
    return out;
}

}  // namespace voxnoise::io
