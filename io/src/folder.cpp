/// @file folder.cpp  MadeFolders: mkdir -p that a failure undoes.
#include <voxnoise/io/error.h>
#include <voxnoise/io/folder.h>

#include <cerrno>
#include <sys/stat.h>
#include <unistd.h>

namespace voxnoise::io {

MadeFolders::MadeFolders(const std::string& dir)
{
    std::string cur;
    size_t pos = 0;
    if (!dir.empty() && dir[0] == '/') cur = "/";
    while (pos <= dir.size()) {
        const size_t next = dir.find('/', pos);
        const std::string part = dir.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
        pos = next == std::string::npos ? dir.size() + 1 : next + 1;
        if (part.empty() || part == ".") {
            if (part == ".") cur += "./";
            continue;
        }
        cur += part;
        if (::mkdir(cur.c_str(), 0777) == 0) {
            mMade.push_back(cur);
        } else if (errno != EEXIST) {
            const int err = errno;
            // No destructor runs for a constructor that throws: undo what was made here.
            for (auto it = mMade.rbegin(); it != mMade.rend(); ++it) ::rmdir(it->c_str());
            throw IoError(fileMessage(cur, "cannot create output folder", err));
        }
        cur += "/";
    }
    struct stat st {};
    if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
        for (auto it = mMade.rbegin(); it != mMade.rend(); ++it) ::rmdir(it->c_str());
        throw IoError(fileMessage(dir, "is not a folder", ENOTDIR));
    }
}

MadeFolders::~MadeFolders()
{
    // rmdir removes only empty folders: what the work wrote stays, and so do their parents.
    for (auto it = mMade.rbegin(); it != mMade.rend(); ++it) ::rmdir(it->c_str());
}

}  // namespace voxnoise::io
