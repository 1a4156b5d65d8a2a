/// @file grid_read.h  grid_io's OpenVDB side, for the code of volumes/ that needs OpenVDB grids (the merge).
#pragma once

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_io.h>

#include <openvdb/openvdb.h>

#include <cstring>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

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

/// openvdb::initialize, once per process.
inline void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// "damaged or truncated .vdb file (WHAT); regenerate it", naming the file.
inline io::InputError damaged(const std::string& path, const std::string& what)
{
    return io::InputError(io::fileMessage(path, "damaged or truncated .vdb file (" + what + "); regenerate it"));
}

/// A child's reply through the pipe (runIsolated): fixed-size fields and arrays of them, in this
/// machine's byte order.
struct Pack {
    std::string bytes;
    template <typename T>
    void put(const T& v)
    {
        bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    template <typename T>
    void put(const std::vector<T>& v)
    {
        put(uint64_t(v.size()));
        bytes.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    }
};

struct Unpack {
    const std::string& bytes;
    size_t pos = 0;
    template <typename T>
    void get(T& v)
    {
        if (pos + sizeof v > bytes.size()) throw std::runtime_error("short reply from the reader process");
        std::memcpy(&v, bytes.data() + pos, sizeof v);
        pos += sizeof v;
    }
    template <typename T>
    void get(std::vector<T>& v)
    {
        uint64_t n = 0;
        get(n);
        if (n > (bytes.size() - pos) / sizeof(T)) throw std::runtime_error("short reply from the reader process");
        v.resize(size_t(n));
        std::memcpy(v.data(), bytes.data() + pos, size_t(n) * sizeof(T));
        pos += size_t(n) * sizeof(T);
    }
};

}  // namespace voxnoise::volumes::detail
