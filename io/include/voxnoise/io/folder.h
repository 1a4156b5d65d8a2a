/// @file folder.h  Output folders that a failed command takes back: mkdir -p, undone unless kept.
///
/// A command asked to write into `-o new/dir` makes the folders first; when the work then fails
/// (a full disk, a file size limit), the folders it made would be left empty behind it.  A
/// MadeFolders removes again, on destruction, each folder it created that is still empty, deepest
/// first, unless keep() was called after the work succeeded.  Folders that existed are never
/// touched, and a folder that holds anything (a complete frame of a longer run) stays.
#pragma once

#include <string>
#include <vector>

namespace voxnoise::io {

class MadeFolders {
public:
    /// Makes @a dir and its missing parents.  Throws IoError naming the folder that could not be
    /// made (and why), or saying that @a dir exists but is not a folder.
    explicit MadeFolders(const std::string& dir);
    ~MadeFolders();
    MadeFolders(const MadeFolders&) = delete;
    MadeFolders& operator=(const MadeFolders&) = delete;

    /// The work succeeded: the folders stay.
    void keep() { mMade.clear(); }
    /// The folders this object created, outermost first (empty once kept).
    const std::vector<std::string>& made() const { return mMade; }

private:
    std::vector<std::string> mMade;
};

}  // namespace voxnoise::io
