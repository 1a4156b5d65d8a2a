/// @file folder_lock.cpp  FolderLock: byte-range locks of DIR/.voxnoise.lock, one byte per numbered file.
#include <voxnoise/io/error.h>
#include <voxnoise/io/folder_lock.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace voxnoise::io {

namespace {

/// FNV-1a, 64 bits, folded to 42: the series' place in the lock file's byte range.
uint64_t seriesHash(const std::string& text)
{
    uint64_t h = 14695981039346656037ull;
    for (const unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    return (h ^ (h >> 42)) & ((uint64_t(1) << 42) - 1);
}

}  // namespace

FolderLock::FolderLock(const std::string& dir)
    : mPath((std::filesystem::path(dir.empty() ? "." : dir) / ".voxnoise.lock").string())
{
}

FolderLock::~FolderLock()
{
    if (mFd >= 0) ::close(mFd);  // closing drops the locks; the file stays (removing it would race with a run that just opened it)
}

bool FolderLock::tryLock(const std::string& series, int64_t first, int64_t last)
{
    if (first < 0 || last < first || last > kMaxNumber)
        throw std::invalid_argument("FolderLock: numbers " + std::to_string(first) + ".." + std::to_string(last) +
                                    " outside 0.." + std::to_string(kMaxNumber));
    if (mFd < 0) {
        mFd = ::open(mPath.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (mFd < 0) throw IoError(fileMessage(mPath, "cannot create the lock file", errno));
        // The file says what it is, so no unexplained empty file is left in the output folder.
        // The locks are on bytes past its end.
        struct stat st;
        if (::fstat(mFd, &st) == 0 && st.st_size == 0) {
            static const char kText[] =
                "voxnoise cloud: lock of the frames being written in this folder (safe to delete when no run is active)\n";
            if (::pwrite(mFd, kText, sizeof kText - 1, 0) < 0)
                throw IoError(fileMessage(mPath, "cannot write the lock file", errno));
        }
    }
    // Byte (series << 20) + number + 4096: 62 bits, inside off_t, and past the file's text.
    struct flock fl;
    std::memset(&fl, 0, sizeof fl);
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    fl.l_start = off_t((int64_t(seriesHash(series)) << 20) + first + 4096);
    fl.l_len = off_t(last - first + 1);
    if (::fcntl(mFd, F_OFD_SETLK, &fl) == 0) return true;
    if (errno == EAGAIN || errno == EACCES) return false;
    throw IoError(fileMessage(mPath, "cannot lock", errno));
}

}  // namespace voxnoise::io
