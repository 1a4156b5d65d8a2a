/// @file grid_read.h  grid_io's OpenVDB side, for the code of volumes/ that needs OpenVDB grids (the merge).
#pragma once

#include <voxnoise/volumes/grid_io.h>

#include <openvdb/openvdb.h>

#include <functional>
#include <string>

namespace voxnoise::volumes::detail {

/// The file metadata and every grid of a .vdb file.
struct VdbContents {
    openvdb::MetaMap::Ptr meta;
    openvdb::GridPtrVecPtr grids;
};

/// Every grid of @a path, read in this process after the structural check passed and a child
/// process read the same file without crashing.  io::InputError naming the file otherwise.
VdbContents readVdbContents(const std::string& path);

/// Runs @a work in a forked child with its output muted and its memory and time bounded; returns
/// what @a work returned.  An io::InputError thrown by @a work is rethrown here with its message;
/// any other exception, a crash, running out of memory or out of time is an io::InputError that
/// says @a path is damaged.  @a fileBytes sizes the memory and time budget.  The process's TBB
/// workers are ended first (oneTBB is not fork-safe); where another thread is inside TBB then,
/// @a work runs in this process instead (grid_io.cpp's notes).
std::string runIsolated(const std::string& path, uint64_t fileBytes, const std::function<std::string()>& work);

/// One printable line of at most @a max characters of @a text (OpenVDB's messages can hold
/// gigabytes of garbage read from a damaged file).
std::string oneLine(const std::string& text, size_t max = 240);

}  // namespace voxnoise::volumes::detail
