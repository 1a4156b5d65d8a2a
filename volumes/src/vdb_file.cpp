/// @file vdb_file.cpp  Reading .vdb files back: the rerun check and `voxnoise info`.
#include <voxnoise/volumes/fill.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>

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

}  // namespace

bool frameComplete(const std::string& file, const Scene& scene, int frame)
{
    initOpenVdb();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) return false;
    try {
        openvdb::io::File f(file);
        f.open(/*delayLoad=*/false);
        const openvdb::MetaMap::Ptr meta = f.getMetadata();
        f.close();
        if (!meta) return false;
        const auto sceneMeta = meta->getMetadata<openvdb::StringMetadata>("voxnoise_scene");
        const auto frameMeta = meta->getMetadata<openvdb::Int32Metadata>("voxnoise_frame");
        return sceneMeta && frameMeta && sceneMeta->value() == scene.json && frameMeta->value() == frame;
    } catch (const std::exception&) {
        return false;  // unreadable or truncated: redo it
    }
}

std::string sceneOfVdb(const std::string& file)
{
    initOpenVdb();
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
