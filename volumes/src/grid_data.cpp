/// @file grid_data.cpp  describeVdbJson and readSparseGrid: the file's facts and a grid's voxels, read in grid_io's bounded child.
#include <voxnoise/io/error.h>
#include <voxnoise/volumes/grid_data.h>
#include <voxnoise/volumes/grid_io.h>

#include "grid_read.h"
#include "vdb_serialize.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>

namespace voxnoise::volumes {

using io::fileMessage;
using io::InputError;
using detail::damaged;
using detail::initOpenVdb;
using detail::Pack;
using detail::Unpack;

namespace {

/// Every grid and the file metadata of @a path (every leaf read now, so that every error is thrown here).
void openAll(const std::string& path, openvdb::MetaMap::Ptr& meta, openvdb::GridPtrVecPtr& grids, uint32_t* version)
{
    initOpenVdb();
    try {
        openvdb::io::File f(path);
        f.open(/*delayLoad=*/false);
        meta = f.getMetadata();
        grids = f.getGrids();
        if (version) *version = f.fileVersion();
        f.close();
    } catch (const std::bad_alloc&) {
        throw damaged(path, "a size in it asks for more memory than a grid can need");
    } catch (const std::exception& e) {
        throw damaged(path, detail::oneLine(e.what()));
    }
}

nlohmann::json metaValue(const openvdb::Metadata& m)
{
    const std::string type = m.typeName(), text = m.str();
    try {
        if (type == "int32" || type == "int64") return std::stoll(text);
        if (type == "float" || type == "double") return std::stod(text);
        if (type == "bool") return text == "true" || text == "1";
    } catch (const std::exception&) {
    }
    return text;
}

/// The head padding entry (kHeadPaddingName): spaces from the fast writer, empty
/// from io::File, which writes it as it is given.
bool isPadding(const std::string& key, const std::string& v)
{
    return key == kHeadPaddingName && v.find_first_not_of(' ') == std::string::npos;
}

nlohmann::json metaObject(const openvdb::MetaMap& map, bool skipGridKeys)
{
    nlohmann::json out = nlohmann::json::object();
    for (auto it = map.beginMeta(); it != map.endMeta(); ++it) {
        const std::string& key = it->first;
        if (skipGridKeys && (key == openvdb::GridBase::META_GRID_NAME || key == openvdb::GridBase::META_GRID_CLASS ||
                             key == openvdb::GridBase::META_SAVE_HALF_FLOAT))
            continue;
        if (it->second->typeName() == "string" && isPadding(key, it->second->str())) continue;
        out[key] = metaValue(*it->second);
    }
    return out;
}

nlohmann::json triple(const openvdb::Vec3d& v) { return nlohmann::json::array({v[0], v[1], v[2]}); }
nlohmann::json triple(const openvdb::Coord& c) { return nlohmann::json::array({c.x(), c.y(), c.z()}); }

nlohmann::json gridJson(const openvdb::GridBase& base)
{
    nlohmann::json g;
    g["name"] = base.getName();
    g["type"] = base.valueType();
    g["class"] = openvdb::GridBase::gridClassToString(base.getGridClass());
    g["half"] = base.saveFloatAsHalf();
    const openvdb::math::Transform& xf = base.transform();
    g["voxel_size"] = triple(xf.voxelSize());
    g["active_voxels"] = base.activeVoxelCount();
    g["memory_bytes"] = base.memUsage();
    g["index_bbox"] = nullptr;
    g["world_bbox"] = nullptr;
    g["value_range"] = nullptr;
    if (base.activeVoxelCount() > 0) {
        const openvdb::CoordBBox bbox = base.evalActiveVoxelBoundingBox();
        g["index_bbox"] = nlohmann::json::array({triple(bbox.min()), triple(bbox.max())});
        g["world_bbox"] = nlohmann::json::array({triple(xf.indexToWorld(bbox.min().asVec3d() - openvdb::Vec3d(0.5))),
                                                 triple(xf.indexToWorld(bbox.max().asVec3d() + openvdb::Vec3d(0.5)))});
    }
    if (const auto* fg = dynamic_cast<const openvdb::FloatGrid*>(&base)) {
        g["background"] = fg->background();
        if (fg->activeVoxelCount() > 0) {
            const auto mm = openvdb::tools::minMax(fg->tree());
            g["value_range"] = nlohmann::json::array({mm.min(), mm.max()});
        }
    }
    g["metadata"] = metaObject(base, true);
    return g;
}

template <typename GridT, int C>
void gather(const GridT& grid, SparseGrid& out)
{
    out.coords.reserve(size_t(grid.activeVoxelCount()) * 3);
    out.values.reserve(size_t(grid.activeVoxelCount()) * C);
    for (auto it = grid.cbeginValueOn(); it; ++it) {
        if (!it.isVoxelValue()) {  // an active tile: every voxel of it
            openvdb::CoordBBox box;
            it.getBoundingBox(box);
            for (auto c = box.begin(); c; ++c) {
                for (int a = 0; a < 3; ++a) out.coords.push_back((*c)[a]);
                if constexpr (C == 1) out.values.push_back(*it);
                else
                    for (int k = 0; k < 3; ++k) out.values.push_back((*it)[k]);
            }
            continue;
        }
        const openvdb::Coord c = it.getCoord();
        for (int a = 0; a < 3; ++a) out.coords.push_back(c[a]);
        if constexpr (C == 1) out.values.push_back(*it);
        else
            for (int k = 0; k < 3; ++k) out.values.push_back((*it)[k]);
    }
}

std::string sparseInChild(const std::string& path, const std::string& name)
{
    openvdb::MetaMap::Ptr meta;
    openvdb::GridPtrVecPtr grids;
    openAll(path, meta, grids, nullptr);
    openvdb::GridBase::Ptr base;
    for (const auto& g : *grids)
        if (g->getName() == name) base = g;
    if (!base) throw InputError(fileMessage(path, "grid '" + name + "' not found"));
    SparseGrid out;
    if (auto fg = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) {
        out.components = 1;
        gather<openvdb::FloatGrid, 1>(*fg, out);
    } else if (auto vg = openvdb::gridPtrCast<openvdb::Vec3SGrid>(base)) {
        out.components = 3;
        gather<openvdb::Vec3SGrid, 3>(*vg, out);
    } else {
        throw InputError(fileMessage(path, "grid '" + name + "' holds " + base->valueType() + " values; this reader takes float and vec3s grids"));
    }
    const openvdb::CoordBBox bbox = base->evalActiveVoxelBoundingBox();
    Pack p;
    p.put(out.components);
    p.put(base->voxelSize()[0]);
    p.put(uint64_t(base->activeVoxelCount()));
    for (int a = 0; a < 3; ++a) p.put(int32_t(bbox.empty() ? 0 : bbox.min()[a]));
    for (int a = 0; a < 3; ++a) p.put(int32_t(bbox.empty() ? 0 : bbox.max()[a]));
    p.put(out.coords);
    p.put(out.values);
    return p.bytes;
}

}  // namespace

std::string describeVdbJson(const std::string& file)
{
    const VdbLayout layout = checkVdbFile(file);
    return detail::runIsolated(file, layout.fileBytes, [&] {
        openvdb::MetaMap::Ptr meta;
        openvdb::GridPtrVecPtr grids;
        uint32_t version = 0;
        openAll(file, meta, grids, &version);
        nlohmann::json j;
        j["file"] = file;
        j["file_bytes"] = layout.fileBytes;
        j["file_version"] = version;
        j["grids"] = nlohmann::json::array();
        for (const auto& g : *grids) j["grids"].push_back(gridJson(*g));
        j["metadata"] = metaObject(*meta, false);
        return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    });
}

SparseGrid readSparseGrid(const std::string& path, const std::string& grid)
{
    const VdbLayout layout = checkVdbFile(path);
    const GridEntry* entry = nullptr;
    for (const auto& g : layout.grids)
        if (g.name == grid) entry = &g;
    if (!entry)
        throw InputError(fileMessage(path, "grid '" + grid + "' not found; the file has: " +
                                               (layout.grids.empty() ? std::string("no grids") : gridNames(layout))));
    const std::string bytes = detail::runIsolated(path, layout.fileBytes, [&] { return sparseInChild(path, grid); });
    SparseGrid s;
    s.name = grid;
    Unpack u{bytes};
    u.get(s.components);
    s.type = s.components == 3 ? "vec3s" : "float";
    u.get(s.voxelSize);
    u.get(s.activeVoxels);
    for (int a = 0; a < 3; ++a) u.get(s.indexMin[size_t(a)]);
    for (int a = 0; a < 3; ++a) u.get(s.indexMax[size_t(a)]);
    u.get(s.coords);
    u.get(s.values);
    return s;
}

}  // namespace voxnoise::volumes
