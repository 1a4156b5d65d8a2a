/// @file vdb_file.cpp  Reading .vdb files back: the rerun check and `voxnoise info`.
#include <voxnoise/volumes/fill.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

namespace voxnoise::volumes {

namespace {

void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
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
    if (v.size() > 200) {
        size_t lines = 1;
        for (char c : v) lines += c == '\n';
        v = "(" + std::to_string(v.size()) + " characters, " + std::to_string(lines) + " lines; shown in full with --scene)";
    }
    return v;
}

/// The file-level metadata of a .vdb, parsed with bounds checks before OpenVDB sees the file:
/// OpenVDB 10 spends tens of seconds on a file cut inside its header (it trusts garbage lengths).
/// Layout (io/Archive.cc, MetaMap::readMeta): int64 magic, uint32 file version, uint32 x2 library
/// version, char has-offsets, 36-char UUID; int32 count; per entry string name, string type,
/// int32 size, data (strings are uint32 length + bytes).  Returns false when the bytes do not fit.
bool readHeaderMeta(const std::string& file, std::map<std::string, std::string>* values)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) return false;
    in.seekg(0, std::ios::end);
    const int64_t size = int64_t(in.tellg());
    in.seekg(0);
    int64_t pos = 0;
    auto readBytes = [&](void* dst, int64_t n) {
        if (n < 0 || pos + n > size) return false;
        in.read(static_cast<char*>(dst), n);
        pos += n;
        return bool(in);
    };
    auto readString = [&](std::string& out) {
        uint32_t n = 0;
        if (!readBytes(&n, 4) || int64_t(n) > size - pos) return false;
        out.resize(n);
        return n == 0 || readBytes(&out[0], n);
    };
    int64_t magic = 0;
    uint32_t version = 0, major = 0, minor = 0;
    char offsets = 0;
    char uuid[36];
    if (!readBytes(&magic, 8) || magic != 0x56444220 || !readBytes(&version, 4) || version < 222 ||
        !readBytes(&major, 4) || !readBytes(&minor, 4) || !readBytes(&offsets, 1) || !readBytes(uuid, 36))
        return false;
    int32_t count = 0;
    if (!readBytes(&count, 4) || count < 0 || count > 100000) return false;
    for (int32_t i = 0; i < count; ++i) {
        std::string name, type, data;
        if (!readString(name) || !readString(type) || !readString(data)) return false;
        if (values) (*values)[name] = data;
    }
    return true;
}

}  // namespace

bool frameComplete(const std::string& file, const Scene& scene, int frame)
{
    initOpenVdb();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) return false;
    std::map<std::string, std::string> header;
    if (!readHeaderMeta(file, &header)) return false;
    int32_t frameValue = 0;
    const auto fr = header.find("voxnoise_frame");
    if (fr == header.end() || fr->second.size() != 4) return false;
    std::memcpy(&frameValue, fr->second.data(), 4);
    if (header["voxnoise_scene"] != scene.json || frameValue != frame) return false;
    try {
        openvdb::io::File f(file);
        f.open(/*delayLoad=*/false);
        const openvdb::MetaMap::Ptr meta = f.getMetadata();
        f.getGrids();  // every grid reads back in full
        f.close();
        if (!meta) return false;
        const auto sceneMeta = meta->getMetadata<openvdb::StringMetadata>("voxnoise_scene");
        const auto frameMeta = meta->getMetadata<openvdb::Int32Metadata>("voxnoise_frame");
        return sceneMeta && frameMeta && sceneMeta->value() == scene.json && frameMeta->value() == frame;
    } catch (const std::exception&) {
        return false;  // unreadable or truncated: redo it
    }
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
    std::map<std::string, std::string> header;
    if (!std::filesystem::is_regular_file(file, ec))
        return file + " is in the way and is not a file; remove it or use another output folder";
    if (!readHeaderMeta(file, &header)) return "";  // cut short or damaged: a frame to redo
    const auto it = header.find("voxnoise_scene");
    std::string theirs;
    if (it != header.end()) theirs = it->second;
    if (it == header.end() || theirs.empty())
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

std::string sceneOfVdb(const std::string& file)
{
    initOpenVdb();
    if (!readHeaderMeta(file, nullptr))
        throw std::runtime_error("cannot read " + file + " as a .vdb file: not an OpenVDB file, or cut short in its header");
    openvdb::io::File f(file);
    try {
        f.open(false);
    } catch (const std::exception& e) {
        throw std::runtime_error("cannot read " + file + " as a .vdb file: " + e.what());
    }
    const auto meta = f.getMetadata()->getMetadata<openvdb::StringMetadata>("voxnoise_scene");
    return meta ? meta->value() : std::string();
}

void describeVdb(const std::string& file, std::ostream& out)
{
    initOpenVdb();
    std::error_code ec;
    if (!std::filesystem::exists(file, ec)) throw std::runtime_error("no such file: " + file);
    if (!readHeaderMeta(file, nullptr))
        throw std::runtime_error("cannot read " + file + " as a .vdb file: not an OpenVDB file, or cut short in its header");
    openvdb::io::File f(file);
    try {
        f.open(/*delayLoad=*/false);
    } catch (const std::exception& e) {
        throw std::runtime_error("cannot read " + file + " as a .vdb file: " + e.what());
    }
    const auto fileMeta = f.getMetadata();
    const auto grids = f.getGrids();
    out << "file: " << file << " (" << bytesText(uint64_t(std::filesystem::file_size(file, ec))) << ", OpenVDB file version "
        << f.fileVersion() << ", " << grids->size() << " grid" << (grids->size() == 1 ? "" : "s") << ")\n";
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
    f.close();
}

}  // namespace voxnoise::volumes
