/// @file grid_io.cpp  The one reader of .vdb files: structural check, OpenVDB in a bounded child, one-line errors.
///
/// Why each defence is here (measured on a 265 KiB cloud frame cut at 16 offsets, with 64 single
/// bit flips, 5000 bytes overwritten mid-file, empty and random files, read by OpenVDB 10.0 the way
/// the tools used to):
/// - OpenVDB trusts every length and position in the file.  A file cut after its first grid, or
///   overwritten where a grid descriptor or a transform lies, makes it read a string length from a
///   failed stream and allocate and zero gigabytes (5 of the 16 cuts and the overwrite hung for
///   over 20 s; the "Grid type ... is not registered" message then carries the gigabytes of NULs,
///   which is where `render`'s 1.69 GB of error text came from).  checkVdbFile walks the header,
///   the file metadata, every grid descriptor (positions ordered, inside the file, the last grid
///   ending where the file does) and each grid's metadata and transform name with bounds checks
///   before OpenVDB sees the file: every cut, the overwrite, empty and random files stop there.
/// - Damage inside a grid's tree passes any check short of a second reader: of the 64 bit flips,
///   one segfaulted in the tree's topology and one aborted on an assertion in
///   DelayedLoadMetadata (Debian builds OpenVDB with assertions).  So OpenVDB reads in a forked
///   child (runIsolated) with stdout and stderr on /dev/null, an address-space limit and an alarm;
///   a crash there is "damaged file", exit 2.  The child sends back what the caller needs (a dense
///   array, a slice, the `info` text), so a read costs one fork (about 1 ms) and no second read,
///   except for the merge, which needs the grids themselves and reads them again in process.
/// - oneTBB is not fork-safe.  OpenVDB's counts, bounding boxes and min/max run on TBB in the
///   child, and a TBB worker of the parent that held one of the scheduler's locks at the fork
///   leaves it held in the child for good: the child then waits until its alarm, and a sound file
///   read as "damaged" (seen once in the suite, python.module under ctest -j2: reading a 3-frame
///   cloud's frame "took longer than 120 s"; a fork after a parallel_for, whose child runs a
///   parallel_reduce, hung 1 time in 3400 here).  So the parent ends its TBB workers before the fork
///   (oneapi::tbb::finalize: blocking, they come back at the next parallel call); where it cannot
///   (another thread is inside TBB), the read is done in process, after the structural check.
/// - Every message OpenVDB gives is cut to one printable line of at most 240 characters.
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/noise/debug.h>

#include "grid_read.h"

#include <voxnoise/io/error.h>
#include <voxnoise/volumes/scene.h>

#include <openvdb/io/File.h>
#include <openvdb/math/Maps.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <tbb/global_control.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

namespace voxnoise::volumes {

using io::fileMessage;
using io::InputError;
using detail::damaged;
using detail::initOpenVdb;
using detail::Pack;
using detail::Unpack;

namespace {

/// Bounds-checked reads of an open file at a cursor; any read past the end is a "truncated" error.
class FileReader {
public:
    FileReader(const std::string& path) : mPath(path)
    {
        struct stat st{};
        if (::stat(path.c_str(), &st) != 0) {
            const int err = errno;
            if (err == ENOENT) throw InputError(fileMessage(path, "no such file"));
            throw InputError(fileMessage(path, "cannot read it", err));
        }
        if (S_ISDIR(st.st_mode)) throw InputError(fileMessage(path, "is a folder, not a .vdb file"));
        if (!S_ISREG(st.st_mode)) throw InputError(fileMessage(path, "is not a regular file"));
        mFd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (mFd < 0) throw InputError(fileMessage(path, "cannot open it", errno));
        mSize = uint64_t(st.st_size);
    }
    ~FileReader()
    {
        if (mFd >= 0) ::close(mFd);
    }
    FileReader(const FileReader&) = delete;
    FileReader& operator=(const FileReader&) = delete;

    uint64_t size() const { return mSize; }
    uint64_t pos() const { return mPos; }
    void seek(uint64_t p) { mPos = p; }

    /// @a what names the field for the message when the file ends before it.
    void bytes(void* dst, uint64_t n, const char* what)
    {
        if (n > mSize || mPos > mSize - n)
            throw damaged(mPath, std::string("it ends inside the ") + what + " at byte " + std::to_string(mPos) + " of " +
                                     std::to_string(mSize));
        uint64_t done = 0;
        while (done < n) {
            const ssize_t r = ::pread(mFd, static_cast<char*>(dst) + done, n - done, off_t(mPos + done));
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) throw InputError(fileMessage(mPath, "cannot read it", r < 0 ? errno : EIO));
            done += uint64_t(r);
        }
        mPos += n;
    }
    template <typename T>
    T pod(const char* what)
    {
        T v{};
        bytes(&v, sizeof v, what);
        return v;
    }
    /// OpenVDB's string: uint32 length, bytes.  Longer than @a max is damage, not a name.
    std::string string(uint32_t max, const char* what)
    {
        const uint32_t n = pod<uint32_t>(what);
        if (n > max)
            throw damaged(mPath, std::string("a ") + what + " of " + std::to_string(n) + " bytes at byte " +
                                     std::to_string(mPos - 4) + ", more than the " + std::to_string(max) + " allowed");
        std::string s(n, '\0');
        if (n) bytes(&s[0], n, what);
        return s;
    }
    void skip(uint64_t n, const char* what)
    {
        if (n > mSize || mPos > mSize - n)
            throw damaged(mPath, std::string("the ") + what + " of " + std::to_string(n) + " bytes at byte " +
                                     std::to_string(mPos) + " runs past the end of the file (" + std::to_string(mSize) +
                                     " bytes)");
        mPos += n;
    }

private:
    std::string mPath;
    int mFd = -1;
    uint64_t mSize = 0, mPos = 0;
};

bool printable(const std::string& s)
{
    return std::all_of(s.begin(), s.end(), [](char c) { return (unsigned char)c >= 0x20 && (unsigned char)c < 0x7f; });
}

/// A MetaMap (MetaMap::readMeta): int32 count; per entry name, type name, int32 size, value bytes.
/// Every value must end before @a end.
void readMetaMap(FileReader& in, const std::string& path, uint64_t end, const char* where,
                 std::map<std::string, std::string>* values, std::map<std::string, std::string>* types)
{
    const int32_t count = in.pod<int32_t>("metadata count");
    if (count < 0 || count > 100000)
        throw damaged(path, std::string(where) + " claims " + std::to_string(count) + " metadata entries");
    for (int32_t i = 0; i < count; ++i) {
        const std::string name = in.string(1u << 16, "metadata name");
        const std::string type = in.string(256, "metadata type name");
        if (!printable(type)) throw damaged(path, std::string(where) + ": metadata '" + detail::oneLine(name, 60) + "' has a garbled type name");
        const int32_t size = in.pod<int32_t>("metadata size");
        if (size < 0 || uint64_t(size) > end || in.pos() > end - uint64_t(size))
            throw damaged(path, std::string(where) + ": metadata '" + detail::oneLine(name, 60) + "' of " + std::to_string(size) +
                                    " bytes runs past its end");
        if (values) {
            std::string v(size_t(size), '\0');
            if (size) in.bytes(&v[0], uint64_t(size), "metadata value");
            (*values)[name] = v;
            if (types) (*types)[name] = type;
        } else {
            in.skip(uint64_t(size), "metadata value");
        }
    }
}

/// The header and file metadata (Archive::readHeader, MetaMap::readMeta): int64 magic, uint32 file
/// version, uint32 x2 library version, char has-offsets, 36-char UUID, then the metadata.
void readHeader(FileReader& in, const std::string& path, VdbLayout& out)
{
    out.fileBytes = in.size();
    if (in.size() == 0) throw InputError(fileMessage(path, "is empty (0 bytes), not a .vdb file; regenerate it"));
    if (in.size() < 8) throw InputError(fileMessage(path, "is " + std::to_string(in.size()) + " bytes long, not a .vdb file"));
    const int64_t magic = in.pod<int64_t>("header");
    if (magic != int64_t(openvdb::OPENVDB_MAGIC))
        throw InputError(fileMessage(path, "is not a .vdb file (it does not start with OpenVDB's magic number)"));
    out.fileVersion = in.pod<uint32_t>("header");
    if (out.fileVersion < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION || out.fileVersion > openvdb::OPENVDB_FILE_VERSION)
        throw InputError(fileMessage(path, "has OpenVDB file version " + std::to_string(out.fileVersion) + "; this build reads versions " +
                                               std::to_string(openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION) + " to " +
                                               std::to_string(openvdb::OPENVDB_FILE_VERSION)));
    in.pod<uint32_t>("header");
    in.pod<uint32_t>("header");
    const char offsets = in.pod<char>("header");
    if (offsets != 1)
        throw InputError(fileMessage(path, "is an OpenVDB stream without grid offsets (io::Stream), which this reader does not read; "
                                           "write it with openvdb::io::File"));
    in.skip(36, "header's UUID");
    readMetaMap(in, path, in.size(), "the file metadata", &out.metadata, &out.metadataTypes);
}

/// The map types OpenVDB 10 registers (math::MapRegistry): any other name is damage.
bool knownMap(const std::string& type)
{
    return openvdb::math::MapRegistry::isRegistered(type);
}

/// The grid descriptors (GridDescriptor::read) and the start of each grid (Archive::readGrid:
/// uint32 compression, the grid's MetaMap, the transform's map type name).
void readGrids(FileReader& in, const std::string& path, VdbLayout& out)
{
    const int32_t count = in.pod<int32_t>("grid count");
    if (count < 0 || count > 100000) throw damaged(path, "it claims " + std::to_string(count) + " grids");
    uint64_t next = in.pos();
    for (int32_t i = 0; i < count; ++i) {
        in.seek(next);
        const std::string where = "grid descriptor " + std::to_string(i + 1) + " of " + std::to_string(count);
        const std::string unique = in.string(1u << 12, "grid name");
        std::string type = in.string(256, "grid type name");
        const std::string parent = in.string(1u << 12, "grid instance name");
        GridEntry e;
        e.name = unique.substr(0, unique.find('\x1e'));  // GridDescriptor::stripSuffix
        const std::string label = "grid '" + detail::oneLine(e.name, 60) + "'";
        const std::string half = "_HalfFloat";
        if (type.size() > half.size() && type.compare(type.size() - half.size(), half.size(), half) == 0) {
            e.half = true;
            type.resize(type.size() - half.size());
        }
        if (!printable(type) || !openvdb::GridBase::isRegistered(type))
            throw damaged(path, where + ", " + label + ": unknown grid type '" + detail::oneLine(type, 60) + "'");
        e.type = type;
        const int64_t gridPos = in.pod<int64_t>("grid offsets"), blockPos = in.pod<int64_t>("grid offsets"),
                      endPos = in.pod<int64_t>("grid offsets");
        const int64_t size = int64_t(in.size());
        if (endPos > size || blockPos > size || gridPos > size)
            throw damaged(path, "the file is " + std::to_string(size) + " bytes, " + label + " ends at byte " +
                                    std::to_string(endPos) + ": truncated");
        if (gridPos < int64_t(in.pos()) || blockPos < gridPos || endPos < blockPos)
            throw damaged(path, label + ": its stream positions " + std::to_string(gridPos) + ", " + std::to_string(blockPos) +
                                    ", " + std::to_string(endPos) + " are out of order");
        if (i + 1 == count && endPos != size)
            throw damaged(path, "the file is " + std::to_string(size) + " bytes, its last grid ends at byte " + std::to_string(endPos));
        next = uint64_t(endPos);
        // The grid's head, which OpenVDB also reads with trusted lengths.
        in.seek(uint64_t(gridPos));
        const uint32_t compression = in.pod<uint32_t>("grid compression flags");
        if (compression > 7) throw damaged(path, label + ": compression flags " + std::to_string(compression));
        readMetaMap(in, path, uint64_t(blockPos), (label + "'s metadata").c_str(), nullptr, nullptr);
        const std::string map = in.string(64, "transform type");
        if (!printable(map) || !knownMap(map)) throw damaged(path, label + ": unknown transform '" + detail::oneLine(map, 60) + "'");
        if (in.pos() > uint64_t(blockPos)) throw damaged(path, label + ": its header runs into its data");
        out.grids.push_back(e);
    }
}

VdbLayout scan(const std::string& path, bool headerOnly)
{
    initOpenVdb();
    FileReader in(path);
    VdbLayout out;
    readHeader(in, path, out);
    if (!headerOnly) readGrids(in, path, out);
    return out;
}

// ---- Inside the child: OpenVDB reads.

/// Float grid @a name of @a path (delayLoad off: every leaf is read now, so every error is thrown
/// here and none later while sampling).
/// What a float reader (render, slice, the Python module's dense read) takes of grid NAME: a float
/// grid itself; of a Vec3s grid (velocity) its length, and as NAME.x, NAME.y, NAME.z one component.
/// A grid whose own name ends in ".x" is taken as itself.
struct GridView {
    std::string grid;    ///< the file's grid
    bool vector = false;  ///< a Vec3s grid
    int component = -1;  ///< 0, 1, 2; -1: the length
};

GridView viewOf(const std::string& path, const VdbLayout& layout, const std::string& name)
{
    auto find = [&](const std::string& n) -> const GridEntry* {
        for (const auto& g : layout.grids)
            if (g.name == n) return &g;
        return nullptr;
    };
    const bool dotted = name.size() > 2 && name[name.size() - 2] == '.' && name.back() >= 'x' && name.back() <= 'z';
    const GridEntry* g = find(name);
    GridView v{name};
    if (!g && dotted) {
        g = find(name.substr(0, name.size() - 2));
        if (g && g->type == openvdb::Vec3STree::treeType()) v = GridView{g->name, true, name.back() - 'x'};
        else g = nullptr;
    }
    if (!g)
        throw InputError(fileMessage(path, "grid '" + name + "' not found; the file has: " +
                                               (layout.grids.empty() ? std::string("no grids") : gridNames(layout)) +
                                               " (choose one with --grid; a vector grid as NAME, its length, or NAME.x, .y, .z)"));
    if (g->type == openvdb::Vec3STree::treeType()) v.vector = true;
    else if (g->type != openvdb::FloatTree::treeType())
        throw InputError(fileMessage(path, "grid '" + name + "' is a " + g->type +
                                               " grid, neither float nor Vec3s; choose one with --grid (the file has: " +
                                               gridNames(layout) + ")"));
    return v;
}

/// Grid @a name of @a path as floats (viewOf): a vector grid becomes a float grid of the same
/// transform and active voxels holding the length or the component.
openvdb::FloatGrid::Ptr readFloatGrid(const std::string& path, const VdbLayout& layout, const std::string& name)
{
    const GridView view = viewOf(path, layout, name);
    openvdb::GridBase::Ptr base;
    try {
        openvdb::io::File file(path);
        file.open(/*delayLoad=*/false);
        base = file.readGrid(view.grid);
        file.close();
    } catch (const std::bad_alloc&) {
        throw damaged(path, "grid '" + detail::oneLine(view.grid, 60) + "': a size in it asks for more memory than a grid can need");
    } catch (const std::exception& e) {
        throw damaged(path, "grid '" + detail::oneLine(view.grid, 60) + "': " + detail::oneLine(e.what()));
    }
    openvdb::FloatGrid::Ptr grid;
    if (const auto vec = view.vector ? openvdb::gridPtrCast<openvdb::Vec3SGrid>(base) : nullptr) {
        grid = openvdb::FloatGrid::create(0.f);
        grid->setTransform(vec->transform().copy());
        grid->setName(name);
        grid->tree().topologyUnion(vec->tree());
        auto acc = vec->getConstAccessor();
        for (auto it = grid->beginValueOn(); it; ++it) {
            const openvdb::Vec3s x = acc.getValue(it.getCoord());
            it.setValue(view.component < 0 ? x.length() : x[view.component]);
        }
    } else {
        grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    }
    if (!grid) throw InputError(fileMessage(path, "grid '" + name + "' holds " + base->valueType() + " values, not float"));
    const double vs = grid->voxelSize()[0];
    if (!std::isfinite(vs) || vs <= 0) throw damaged(path, "grid '" + name + "' has voxel size " + std::to_string(vs));
    return grid;
}

/// The grid's active bounding box, refused when empty or too large to resample.
openvdb::CoordBBox activeBox(const std::string& path, const openvdb::FloatGrid& grid, const std::string& name, const char* purpose)
{
    const openvdb::CoordBBox bbox = grid.evalActiveVoxelBoundingBox();
    if (bbox.empty()) throw InputError(fileMessage(path, "grid '" + name + "' has no active voxels; nothing to " + purpose));
    return bbox;
}

void requireGrid(const std::string& path, const VdbLayout& layout, const std::string& name) { (void)viewOf(path, layout, name); }

std::string denseInChild(const std::string& path, const VdbLayout& layout, const std::string& name, uint64_t maxVoxels)
{
    const auto grid = readFloatGrid(path, layout, name);
    const openvdb::CoordBBox bbox = activeBox(path, *grid, name, "render");
    const openvdb::Coord dim = bbox.dim();
    const double total = double(dim.x()) * dim.y() * dim.z();
    // Every voxel of the box is looked up once: beyond this a resample would take hours.
    if (total > double(uint64_t(1) << 36))
        throw InputError(fileMessage(path, "grid '" + name + "' has an active box of " + std::to_string(dim.x()) + " x " +
                                               std::to_string(dim.y()) + " x " + std::to_string(dim.z()) + " voxels, too large to resample"));
    DenseVolume out;
    out.voxelSize = grid->voxelSize()[0];
    out.activeVoxels = grid->activeVoxelCount();
    for (int a = 0; a < 3; ++a) {
        out.indexMin[size_t(a)] = bbox.min()[a];
        out.indexMax[size_t(a)] = bbox.max()[a];
    }
    out.stride = std::max(1, int(std::ceil(std::cbrt(total / double(std::max<uint64_t>(maxVoxels, 1))))));
    const int s = out.stride;
    const int nx = (dim.x() + s - 1) / s, ny = (dim.y() + s - 1) / s, nz = (dim.z() + s - 1) / s;
    out.dims = {nx, ny, nz};
    const openvdb::Vec3d origin = grid->indexToWorld(bbox.min().asVec3d() + openvdb::Vec3d(0.5 * (s - 1)));
    out.origin = {origin.x(), origin.y(), origin.z()};
    out.spacing = out.voxelSize * s;
    float vmin = std::numeric_limits<float>::max(), vmax = -vmin;
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        vmin = std::min(vmin, *it);
        vmax = std::max(vmax, *it);
    }
    out.minValue = vmin;
    out.maxValue = vmax;
    out.values.resize(size_t(nx) * size_t(ny) * size_t(nz));
    auto acc = grid->getConstAccessor();
    const float inv = 1.0f / float(s * s * s);
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                float sum = 0;
                for (int dk = 0; dk < s; ++dk)
                    for (int dj = 0; dj < s; ++dj)
                        for (int di = 0; di < s; ++di)
                            sum += acc.getValue(bbox.min() + openvdb::Coord(i * s + di, j * s + dj, k * s + dk));
                out.values[(size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i)] = sum * inv;
            }
    Pack p;
    p.put(out.dims);
    p.put(out.origin);
    p.put(out.spacing);
    p.put(out.indexMin);
    p.put(out.indexMax);
    p.put(out.voxelSize);
    p.put(out.stride);
    p.put(out.minValue);
    p.put(out.maxValue);
    p.put(out.activeVoxels);
    p.put(out.values);
    return p.bytes;
}

std::string sliceInChild(const std::string& path, const VdbLayout& layout, const std::string& name, int axis,
                         const SlicePosition& at)
{
    const auto grid = readFloatGrid(path, layout, name);
    const openvdb::CoordBBox bbox = activeBox(path, *grid, name, "slice");
    GridSlice s;
    s.axis = axis;
    s.axisU = axis == 0 ? 1 : 0;
    s.axisV = axis == 2 ? 1 : 2;
    const char axisName = char('x' + axis);
    if (at.kind == SlicePosition::Kind::Index) {
        s.k = at.index;
    } else if (at.kind == SlicePosition::Kind::Middle) {
        s.k = int((int64_t(bbox.min()[axis]) + bbox.max()[axis]) / 2);
    } else {
        openvdb::Vec3d w(0, 0, 0);
        w[axis] = at.world;
        const double k = std::round(grid->worldToIndex(w)[axis]);
        s.k = k < double(INT_MIN) ? INT_MIN : k > double(INT_MAX) ? INT_MAX : int(k);
    }
    if (s.k < bbox.min()[axis] || s.k > bbox.max()[axis]) {
        const auto lo = grid->indexToWorld(bbox.min()), hi = grid->indexToWorld(bbox.max());
        throw InputError(fileMessage(path, "slice " + std::string(1, axisName) + " index " + std::to_string(s.k) + " is outside the active voxels of grid '" +
                                               name + "': index " + std::to_string(bbox.min()[axis]) + " to " + std::to_string(bbox.max()[axis]) +
                                               " (world " + std::to_string(lo[axis]) + " to " + std::to_string(hi[axis]) + ")"));
    }
    s.originX = bbox.min()[s.axisU];
    s.originY = bbox.min()[s.axisV];
    s.width = bbox.dim()[s.axisU];
    s.height = bbox.dim()[s.axisV];
    if (double(s.width) * double(s.height) > double(1 << 28))
        throw InputError(fileMessage(path, "grid '" + name + "': the slice would be " + std::to_string(s.width) + " x " +
                                               std::to_string(s.height) + " pixels, too large"));
    s.voxelSize = grid->voxelSize()[0];
    openvdb::Coord c00;
    c00[axis] = s.k;
    c00[s.axisU] = s.originX;
    c00[s.axisV] = s.originY;
    const openvdb::Vec3d w00 = grid->indexToWorld(c00);
    s.worldOf00 = {w00.x(), w00.y(), w00.z()};
    s.values.resize(size_t(s.width) * size_t(s.height));
    auto acc = grid->getConstAccessor();
    s.minValue = std::numeric_limits<float>::max();
    s.maxValue = -s.minValue;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            openvdb::Coord c;
            c[axis] = s.k;
            c[s.axisU] = s.originX + x;
            c[s.axisV] = s.originY + y;
            const float v = acc.getValue(c);
            s.values[size_t(y) * size_t(s.width) + size_t(x)] = v;
            s.minValue = std::min(s.minValue, v);
            s.maxValue = std::max(s.maxValue, v);
        }
    Pack p;
    p.put(s.axis);
    p.put(s.axisU);
    p.put(s.axisV);
    p.put(s.k);
    p.put(s.width);
    p.put(s.height);
    p.put(s.originX);
    p.put(s.originY);
    p.put(s.voxelSize);
    p.put(s.worldOf00);
    p.put(s.minValue);
    p.put(s.maxValue);
    p.put(s.values);
    return p.bytes;
}

std::string bytesText(uint64_t b)
{
    char buf[64];
    if (b >= (uint64_t(1) << 30)) std::snprintf(buf, sizeof buf, "%.2f GiB", double(b) / double(1u << 30));
    else if (b >= (uint64_t(1) << 20)) std::snprintf(buf, sizeof buf, "%.2f MiB", double(b) / double(1u << 20));
    else if (b >= 1024) std::snprintf(buf, sizeof buf, "%.1f KiB", double(b) / 1024.0);
    else std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(b));
    return buf;
}

std::string metaText(const openvdb::Metadata& m)
{
    std::string v = m.str();
    if (v.find_first_not_of(' ') == std::string::npos && v.size() > 20)  // the head padding (vdb_serialize.h)
        return std::to_string(v.size()) + " spaces";
    if (v.size() > 200) {
        size_t lines = 1;
        for (char c : v) lines += c == '\n';
        v = "(" + std::to_string(v.size()) + " characters, " + std::to_string(lines) + " lines; shown in full with --scene)";
    }
    return v;
}

std::string describeInChild(const std::string& file, const VdbLayout& layout)
{
    std::ostringstream out;
    openvdb::MetaMap::Ptr fileMeta;
    openvdb::GridPtrVecPtr grids;
    uint32_t version = 0;
    try {
        openvdb::io::File f(file);
        f.open(/*delayLoad=*/false);
        fileMeta = f.getMetadata();
        grids = f.getGrids();
        version = f.fileVersion();
        f.close();
    } catch (const std::bad_alloc&) {
        throw damaged(file, "a size in it asks for more memory than a grid can need");
    } catch (const std::exception& e) {
        throw damaged(file, detail::oneLine(e.what()));
    }
    out << "file: " << file << " (" << bytesText(layout.fileBytes) << ", OpenVDB file version " << version << ", " << grids->size()
        << " grid" << (grids->size() == 1 ? "" : "s") << ")\n";
    for (const auto& base : *grids) {
        out << "grid '" << base->getName() << "': " << base->valueType() << ", class "
            << openvdb::GridBase::gridClassToString(base->getGridClass()) << (base->saveFloatAsHalf() ? ", saved as half" : "")
            << "\n";
        const openvdb::CoordBBox bbox = base->evalActiveVoxelBoundingBox();
        const openvdb::math::Transform& xf = base->transform();
        const openvdb::Vec3d vs = xf.voxelSize();
        out << "  voxel size:     " << vs[0] << " x " << vs[1] << " x " << vs[2] << " (" << xf.mapType() << ")\n";
        if (base->activeVoxelCount() > 0) {
            const openvdb::Vec3d w0 = xf.indexToWorld(bbox.min().asVec3d() - openvdb::Vec3d(0.5));
            const openvdb::Vec3d w1 = xf.indexToWorld(bbox.max().asVec3d() + openvdb::Vec3d(0.5));
            out << "  index bbox:     " << bbox.min() << " .. " << bbox.max() << " (" << bbox.dim().x() << " x "
                << bbox.dim().y() << " x " << bbox.dim().z() << ")\n";
            out << "  world bbox:     " << w0 << " .. " << w1 << "\n";
        } else {
            out << "  index bbox:     (empty)\n";
        }
        out << "  active voxels:  " << base->activeVoxelCount();
        if (base->activeVoxelCount() > 0) {
            const double dense = double(bbox.volume());
            char buf[64];
            std::snprintf(buf, sizeof buf, " (%.1f%% of the bbox)", 100.0 * double(base->activeVoxelCount()) / dense);
            out << buf;
        }
        out << "\n  memory:         " << bytesText(base->memUsage()) << "\n";
        if (auto fg = openvdb::gridConstPtrCast<openvdb::FloatGrid>(base)) {
            if (fg->activeVoxelCount() > 0) {
                const auto mm = openvdb::tools::minMax(fg->tree());
                out << "  value range:    " << mm.min() << " .. " << mm.max() << " (active voxels), background "
                    << fg->background() << "\n";
            }
        }
        for (auto it = base->beginMeta(); it != base->endMeta(); ++it) {
            const std::string& key = it->first;
            if (key == openvdb::GridBase::META_GRID_NAME || key == openvdb::GridBase::META_GRID_CLASS ||
                key == openvdb::GridBase::META_SAVE_HALF_FLOAT || key == "file_bbox_min" || key == "file_bbox_max" ||
                key == "file_mem_bytes" || key == "file_voxel_count" || key == "file_compression")
                continue;
            out << "  meta " << key << ": " << metaText(*it->second) << "\n";
        }
    }
    out << "file metadata:\n";
    for (auto it = fileMeta->beginMeta(); it != fileMeta->endMeta(); ++it)
        out << "  " << it->first << " (" << it->second->typeName() << "): " << metaText(*it->second) << "\n";
    return out.str();
}

/// The child's reply: one tag byte, then the payload or the message.
constexpr char kOk = 'O', kInput = 'I', kOther = 'X', kMemory = 'M';

bool writeAll(int fd, const std::string& s)
{
    size_t done = 0;
    while (done < s.size()) {
        const ssize_t w = ::write(fd, s.data() + done, s.size() - done);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        done += size_t(w);
    }
    return true;
}

/// Seconds a child may read for: generous for real files (OpenVDB reads hundreds of MB/s), short
/// enough that a loop over garbage counts ends.
unsigned childSeconds(uint64_t fileBytes) { return unsigned(120 + fileBytes / (4u << 20)); }

/// Address space a child may add: a float grid in memory is rarely more than a few times its
/// compressed file; garbage lengths ask for far more.  A small file gets a bound that scales with
/// it (1 GiB + 1024 x the file: a leaf compresses at most about 100:1), since the child touches
/// what it is allowed: the fuzzer found a 6.6 KB damaged file that took 11 s to refuse (37 s under
/// ASan) filling the flat 4 GiB before the limit stopped it.
uint64_t childMemory(uint64_t fileBytes)
{
    return std::min((uint64_t(4) << 30) + 64 * fileBytes, (uint64_t(1) << 30) + 1024 * fileBytes);
}

/// Ends this process's TBB worker threads and waits for them (true), so that no scheduler lock is
/// held when fork() copies the process; false where another thread is using TBB now (it holds
/// the scheduler), or holds a task_scheduler_handle.  The workers are made again at the next
/// parallel call (about 0.1 ms).
bool quiesceTbb()
{
    oneapi::tbb::task_scheduler_handle handle{oneapi::tbb::attach{}};
    return oneapi::tbb::finalize(handle, std::nothrow);
}

uint64_t addressSpaceNow()
{
    std::ifstream statm("/proc/self/statm");
    uint64_t pages = 0;
    statm >> pages;
    return pages * uint64_t(::sysconf(_SC_PAGESIZE));
}

}  // namespace

namespace detail {

std::string oneLine(const std::string& text, size_t max)
{
    std::string out;
    for (char c : text) {
        if (c == '\n' || c == '\r') break;
        if (out.size() >= max) {
            out += "...";
            break;
        }
        const unsigned char u = (unsigned char)c;
        if (u >= 0x20 && u < 0x7f) out += c;
        else if (out.empty() || out.back() != '?') out += '?';
    }
    return out;
}

std::string runIsolated(const std::string& path, uint64_t fileBytes, const std::function<std::string()>& work)
{
    initOpenVdb();
    // For measuring what the child protects against, and for fuzzing OpenVDB itself (a fuzzer
    // sees no coverage or crash of a child): VOXNOISE_DEBUG=read-in-process reads here.
    static const bool inProcess = noise::debugSwitch("read-in-process");
    if (inProcess) return work();
    // A fork while another thread runs TBB could leave its lock held in the child: read here.
    if (!quiesceTbb()) return work();
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return work();  // no isolation possible: read here (checked already)
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
        ::close(fds[0]);
        ::close(fds[1]);
        return work();
    }
    if (pid == 0) {
        ::close(fds[0]);
        // OpenVDB's own printing (assertions, warnings) never reaches the user.
        const int null = ::open("/dev/null", O_WRONLY);
        if (null >= 0) {
            ::dup2(null, 1);
            ::dup2(null, 2);
        }
        // The parent's interrupt cleanup removes the parent's temporaries; not the child's job.
        for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGALRM}) std::signal(sig, SIG_DFL);
        // A crash here is this child's expected end on a damaged file, told to the parent by the
        // signal: a crash handler of the host (Blender's writes a crash report, Python's
        // faulthandler a traceback, a fuzzer's a crash input per file) must not take it for its own.
        for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGSYS}) std::signal(sig, SIG_DFL);
        const rlim_t limit = rlim_t(addressSpaceNow() + childMemory(fileBytes));
        const rlimit as{limit, limit};
        ::setrlimit(RLIMIT_AS, &as);
        ::alarm(childSeconds(fileBytes));
        std::string reply;
        try {
            reply = kOk + work();
        } catch (const InputError& e) {
            reply = std::string(1, kInput) + e.what();
        } catch (const std::bad_alloc&) {
            reply = std::string(1, kMemory);
        } catch (const std::exception& e) {
            reply = kOther + oneLine(e.what());
        } catch (...) {
            reply = std::string(1, kOther) + "unknown exception";
        }
        _exit(writeAll(fds[1], reply) ? 0 : 3);
    }
    ::close(fds[1]);
    std::string reply;
    char buf[1 << 16];
    for (;;) {
        const ssize_t r = ::read(fds[0], buf, sizeof buf);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        reply.append(buf, size_t(r));
    }
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        if (sig == SIGALRM)
            throw damaged(path, "reading it took longer than " + std::to_string(childSeconds(fileBytes)) + " s");
        if (sig == SIGINT || sig == SIGTERM || sig == SIGHUP) {
            // The user's interrupt reached the child first: pass it on to this process's handlers.
            ::raise(sig);
        }
        const char* name = sigabbrev_np(sig);
        throw damaged(path, std::string("OpenVDB crashed reading it: SIG") + (name ? name : std::to_string(sig).c_str()));
    }
    if (reply.empty()) throw damaged(path, "the reader process ended without a result");
    const std::string body = reply.substr(1);
    switch (reply[0]) {
    case kOk: return body;
    case kInput: throw InputError(body);
    case kMemory: throw damaged(path, "reading it would need more than " + bytesText(childMemory(fileBytes)) + " of memory");
    default: throw damaged(path, body);
    }
}

VdbContents readVdbContents(const std::string& path)
{
    const VdbLayout layout = checkVdbFile(path);
    // A read in a child first: a crash there is a message here, and this read then does the same.
    runIsolated(path, layout.fileBytes, [&] {
        openvdb::io::File f(path);
        f.open(false);
        f.getGrids();
        return std::string();
    });
    VdbContents c;
    try {
        openvdb::io::File f(path);
        f.open(false);
        c.meta = f.getMetadata();
        c.grids = f.getGrids();
        f.close();
    } catch (const std::exception& e) {
        throw damaged(path, oneLine(e.what()));
    }
    return c;
}

}  // namespace detail

VdbLayout checkVdbFile(const std::string& path) { return scan(path, false); }

std::string gridNames(const VdbLayout& layout)
{
    std::string names;
    for (const auto& g : layout.grids) names += (names.empty() ? "" : ", ") + g.name;
    return names;
}

DenseVolume readDenseVolume(const std::string& path, const std::string& grid, uint64_t maxVoxels)
{
    const VdbLayout layout = checkVdbFile(path);
    requireGrid(path, layout, grid);
    const std::string bytes =
        detail::runIsolated(path, layout.fileBytes, [&] { return denseInChild(path, layout, grid, maxVoxels); });
    DenseVolume v;
    Unpack u{bytes};
    u.get(v.dims);
    u.get(v.origin);
    u.get(v.spacing);
    u.get(v.indexMin);
    u.get(v.indexMax);
    u.get(v.voxelSize);
    u.get(v.stride);
    u.get(v.minValue);
    u.get(v.maxValue);
    u.get(v.activeVoxels);
    u.get(v.values);
    return v;
}

GridSlice readSlice(const std::string& path, const std::string& grid, int axis, const SlicePosition& at)
{
    if (axis < 0 || axis > 2) throw InputError("slice axis must be x, y or z");
    const VdbLayout layout = checkVdbFile(path);
    requireGrid(path, layout, grid);
    const std::string bytes =
        detail::runIsolated(path, layout.fileBytes, [&] { return sliceInChild(path, layout, grid, axis, at); });
    GridSlice s;
    Unpack u{bytes};
    u.get(s.axis);
    u.get(s.axisU);
    u.get(s.axisV);
    u.get(s.k);
    u.get(s.width);
    u.get(s.height);
    u.get(s.originX);
    u.get(s.originY);
    u.get(s.voxelSize);
    u.get(s.worldOf00);
    u.get(s.minValue);
    u.get(s.maxValue);
    u.get(s.values);
    return s;
}

void describeVdb(const std::string& file, std::ostream& out)
{
    const VdbLayout layout = checkVdbFile(file);
    out << detail::runIsolated(file, layout.fileBytes, [&] { return describeInChild(file, layout); });
}

std::string sceneOfVdb(const std::string& file)
{
    // The header alone: a scene is recoverable from a file whose grids are damaged.
    const VdbLayout layout = scan(file, true);
    const auto it = layout.metadata.find("voxnoise_scene");
    if (it == layout.metadata.end() || layout.metadataTypes.at("voxnoise_scene") != "string") return std::string();
    return it->second;
}

namespace {

std::string shortJson(const nlohmann::json& v)
{
    std::string t = v.dump();
    return t.size() > 60 ? t.substr(0, 57) + "..." : t;
}

/// The first key (JSON pointer) where @a a and @a b differ, with both values; "" when equal.
std::string firstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& at)
{
    if (a.is_object() && b.is_object()) {
        for (const auto& [key, value] : a.items()) {
            if (!b.contains(key)) return at + "/" + key + " (this scene " + shortJson(value) + ", absent from the file's)";
            const std::string d = firstDifference(value, b[key], at + "/" + key);
            if (!d.empty()) return d;
        }
        for (const auto& [key, value] : b.items())
            if (!a.contains(key)) return at + "/" + key + " (absent from this scene, the file's " + shortJson(value) + ")";
        return "";
    }
    if (a == b) return "";
    return (at.empty() ? "/" : at) + " (this scene " + shortJson(a) + ", the file's " + shortJson(b) + ")";
}

}  // namespace

std::string otherSceneInFile(const std::string& file, const Scene& scene)
{
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) return "";
    if (!std::filesystem::is_regular_file(file, ec))
        return file + " is in the way and is not a file; remove it or use another output folder";
    VdbLayout layout;
    try {
        layout = scan(file, true);
    } catch (const InputError&) {
        return "";  // cut short or damaged: a frame to redo
    }
    const auto it = layout.metadata.find("voxnoise_scene");
    std::string theirs;
    if (it != layout.metadata.end()) theirs = it->second;
    if (it == layout.metadata.end() || theirs.empty())
        return file + " is a .vdb file that voxnoise cloud did not write (no voxnoise_scene metadata); "
                      "move it away, or use --force to overwrite it";
    if (theirs == scene.json) return "";
    const nlohmann::json a = nlohmann::json::parse(scene.json, nullptr, false), b = nlohmann::json::parse(theirs, nullptr, false);
    std::string why = a.is_discarded() || b.is_discarded() ? std::string("its scene JSON differs") : firstDifference(a, b, "");
    if (why.empty()) why = "its scene JSON differs in layout";
    else if (why[0] == '/') why = "first differing key " + why;
    return file + " holds a frame of a different scene (" + why +
           "); use another output folder, or --force to overwrite that scene's frames";
}

bool frameComplete(const std::string& file, const Scene& scene, int frame)
{
    VdbLayout layout;
    try {
        layout = checkVdbFile(file);
    } catch (const InputError&) {
        return false;  // missing, unreadable or damaged: redo it
    }
    const auto fr = layout.metadata.find("voxnoise_frame");
    const auto sc = layout.metadata.find("voxnoise_scene");
    if (fr == layout.metadata.end() || fr->second.size() != 4 || sc == layout.metadata.end()) return false;
    int32_t frameValue = 0;
    std::memcpy(&frameValue, fr->second.data(), 4);
    if (sc->second != scene.json || frameValue != frame) return false;
    try {
        // Every grid reads back in full.
        detail::runIsolated(file, layout.fileBytes, [&] {
            openvdb::io::File f(file);
            f.open(/*delayLoad=*/false);
            f.getGrids();
            f.close();
            return std::string();
        });
    } catch (const InputError&) {
        return false;
    }
    return true;
}

}  // namespace voxnoise::volumes
