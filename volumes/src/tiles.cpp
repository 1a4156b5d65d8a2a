/// @file tiles.cpp  The tile partition, and merging tile files into the frame they came from.
#include <voxnoise/volumes/tiles.h>

#include <voxnoise/volumes/fill.h>
#include <voxnoise/io/error.h>

#include <voxnoise/io/atomic_file.h>

#include "grid_read.h"
#include "vdb_serialize.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <cstdio>
#include <dirent.h>
#include <map>
#include <regex>
#include <stdexcept>
#include <unistd.h>

namespace voxnoise::volumes {

namespace {

int64_t floorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

struct BlockGrid {
    int64_t lo[3], n[3];
};

BlockGrid blockGrid(const Scene& s)
{
    const IndexBox box = domainIndexBox(s);
    BlockGrid g;
    for (int a = 0; a < 3; ++a) {
        g.lo[a] = floorDiv(box.lo[size_t(a)], kTileBlockVoxels);
        g.n[a] = std::max<int64_t>(0, floorDiv(box.hi[size_t(a)], kTileBlockVoxels) - g.lo[a] + 1);
    }
    return g;
}

std::string metaString(const openvdb::MetaMap& m, const std::string& key)
{
    const auto v = m.getMetadata<openvdb::StringMetadata>(key);
    return v ? v->value() : std::string();
}

}  // namespace

Tile parseTile(const std::string& text)
{
    Tile t;
    char extra = 0;
    if (std::sscanf(text.c_str(), "%d/%d%c", &t.index, &t.count, &extra) != 2 || t.count < 1 || t.count > 4096 ||
        t.index < 1 || t.index > t.count)
        throw std::invalid_argument("--tile '" + text + "' must be I/N with 1 <= I <= N <= 4096, e.g. 3/8");
    return t;
}

int64_t tileBlocks(const Scene& scene)
{
    const BlockGrid g = blockGrid(scene);
    return g.n[0] * g.n[1] * g.n[2];
}

/// Wide enough that N times any sum of 64-bit works cannot overflow (a GCC / Clang extension).
__extension__ typedef unsigned __int128 Wide;

std::pair<size_t, size_t> tileRange(const std::vector<uint64_t>& work, const Tile& tile)
{
    const Wide n = unsigned(tile.count);
    Wide total = 0;
    for (uint64_t w : work) total += w;
    if (total == 0) return tile.index == 1 ? std::pair<size_t, size_t>{0, work.size()} : std::pair<size_t, size_t>{0, 0};
    auto owner = [&](Wide before) { return std::min<Wide>(n, before * n / total + 1); };
    size_t first = work.size(), last = work.size();
    Wide before = 0;
    for (size_t i = 0; i < work.size(); ++i) {
        const Wide o = owner(before);
        if (o == unsigned(tile.index) && first == work.size()) first = i;
        if (o > unsigned(tile.index)) {
            last = i;
            break;
        }
        before += work[i];
    }
    if (first == work.size()) first = last = std::min(first, last);
    return {first, last};
}

std::string tilePath(const std::string& framePath, const Tile& tile)
{
    if (!tile.tiled()) return framePath;
    char buf[48];
    std::snprintf(buf, sizeof buf, ".tile%04d-of-%04d", tile.index, tile.count);
    const std::string ext = ".vdb";
    if (framePath.size() > ext.size() && framePath.compare(framePath.size() - ext.size(), ext.size(), ext) == 0)
        return framePath.substr(0, framePath.size() - ext.size()) + buf + ext;
    return framePath + buf;
}

bool tileComplete(const std::string& file, const Scene& scene, int frame, const Tile& tile)
{
    if (!frameComplete(file, scene, frame)) return false;
    try {
        const VdbLayout layout = checkVdbFile(file);
        const auto it = layout.metadata.find("voxnoise_tile");
        return it != layout.metadata.end() && it->second == std::to_string(tile.index) + "/" + std::to_string(tile.count);
    } catch (const std::exception&) {
        return false;
    }
}

std::vector<TileSet> findTileSets(const std::string& dir, int first, int last)
{
    static const std::regex re(R"(^(.*)\.tile([0-9]{4})-of-([0-9]{4})\.vdb$)");
    DIR* d = opendir(dir.c_str());
    if (!d) throw std::runtime_error("cannot open folder '" + dir + "'");
    std::map<std::string, TileSet> sets;
    while (dirent* e = readdir(d)) {
        std::smatch m;
        const std::string name = e->d_name;
        if (name.empty() || name[0] == '.' || !std::regex_match(name, m, re)) continue;
        const std::string base = dir + "/" + m[1].str() + ".vdb";
        const int index = std::stoi(m[2].str()), count = std::stoi(m[3].str());
        TileSet& set = sets[base];
        set.framePath = base;
        if (set.count != 0 && set.count != count)
            throw std::runtime_error("'" + base + "' has tiles of two partitions (" + std::to_string(set.count) + " and " +
                                     std::to_string(count) + " tiles); remove the stale ones");
        set.count = count;
        set.files.resize(size_t(count));
        if (index >= 1 && index <= count) set.files[size_t(index - 1)] = dir + "/" + name;
    }
    closedir(d);
    std::vector<TileSet> out;
    for (auto& [base, set] : sets) {
        // The frame number is the digits that end the merged file's name.
        const std::string stem = base.substr(0, base.size() - 4);
        size_t k = stem.size();
        while (k > 0 && std::isdigit(static_cast<unsigned char>(stem[k - 1]))) --k;
        set.frame = k < stem.size() ? std::stoi(stem.substr(k)) : 0;
        if (set.frame < first || set.frame > last) continue;
        out.push_back(set);
    }
    return out;
}

uint64_t mergeTiles(const TileSet& set)
{
    openvdb::initialize();
    std::string missing;
    for (size_t i = 0; i < set.files.size(); ++i)
        if (set.files[i].empty()) missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
    if (!missing.empty())
        throw io::InputError("'" + set.framePath + "': tile(s) " + missing + " of " + std::to_string(set.count) +
                                 " are missing; run them (voxnoise cloud ... --tile I/" + std::to_string(set.count) +
                                 ") before merging");
    openvdb::MetaMap::Ptr fileMeta;
    std::map<std::string, openvdb::FloatGrid::Ptr> merged;  // by grid name
    std::map<std::string, openvdb::Vec3SGrid::Ptr> mergedVec;  // the velocity grid, by name
    std::vector<std::string> order;
    std::string scene, version, frame;
    for (size_t i = 0; i < set.files.size(); ++i) {
        // Through grid_io: a damaged tile is one InputError naming it, never a crash.
        const detail::VdbContents contents = detail::readVdbContents(set.files[i]);
        const auto& meta = contents.meta;
        const std::string tileMeta = metaString(*meta, "voxnoise_tile");
        const std::string expect = std::to_string(i + 1) + "/" + std::to_string(set.count);
        if (tileMeta != expect)
            throw io::InputError("'" + set.files[i] + "' says it is tile '" + tileMeta + "', expected " + expect);
        const std::string s = metaString(*meta, "voxnoise_scene"), v = metaString(*meta, "voxnoise_version");
        const auto fr = meta->getMetadata<openvdb::Int32Metadata>("voxnoise_frame");
        const std::string frs = fr ? std::to_string(fr->value()) : "?";
        if (i == 0) {
            scene = s;
            version = v;
            frame = frs;
            fileMeta = meta->copyMeta();
        } else {
            // Either file may be the odd one (a damaged tile 1 too): both are named.
            const std::string first = " ('" + set.files[0] + "')";
            if (s != scene)
                throw io::InputError("'" + set.files[i] + "' was made from a different scene than tile 1" + first + "; rerun it");
            if (v != version)
                throw io::InputError("'" + set.files[i] + "' was made by voxnoise " + v + ", tile 1" + first + " by " + version +
                                     "; rerun it");
            if (frs != frame)
                throw io::InputError("'" + set.files[i] + "' is frame " + frs + ", tile 1" + first + " frame " + frame);
        }
        for (const auto& base : *contents.grids) {
            auto g = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
            if (!g) {
                // The velocity grid (velocity.h): its leaves are never constant, and the untiled
                // write does not prune it, so its tiles are only joined.
                auto vel = openvdb::gridPtrCast<openvdb::Vec3SGrid>(base);
                if (!vel) continue;
                auto vit = mergedVec.find(vel->getName());
                if (vit == mergedVec.end()) {
                    if (i != 0) throw io::InputError("'" + set.files[i] + "' has a grid '" + vel->getName() + "' that tile 1 lacks");
                    mergedVec[vel->getName()] = vel;
                    order.push_back(vel->getName());
                } else {
                    vit->second->tree().merge(vel->tree(), openvdb::MERGE_ACTIVE_STATES);
                }
                continue;
            }
            auto it = merged.find(g->getName());
            if (it == merged.end()) {
                if (i != 0) throw io::InputError("'" + set.files[i] + "' has a grid '" + g->getName() + "' that tile 1 lacks");
                merged[g->getName()] = g;
                order.push_back(g->getName());
            } else {
                // No leaf is in two tiles: the merge moves leaves and active tiles into inactive
                // places, joining the internal nodes two tiles share; the prune below then makes
                // the tiles of nodes that only the whole frame has constant.
                it->second->tree().merge(g->tree(), openvdb::MERGE_ACTIVE_STATES);
            }
        }
    }
    openvdb::GridPtrVec grids;
    for (const std::string& name : order) {
        if (mergedVec.count(name)) {
            grids.push_back(mergedVec[name]);
            continue;
        }
        openvdb::tools::prune(merged[name]->tree());
        grids.push_back(merged[name]);
    }
    fileMeta->removeMeta("voxnoise_tile");
    fileMeta->removeMeta("voxnoise_tile_blocks");
    requestHeadPadding(*fileMeta);  // the untiled frame's, made again for this file's head
    const uint64_t active = grids.empty() ? 0 : openvdb::gridPtrCast<openvdb::FloatGrid>(grids[0])->activeVoxelCount();
    fileMeta->removeMeta("voxnoise_active_voxels");
    fileMeta->insertMeta("voxnoise_active_voxels", openvdb::Int64Metadata(int64_t(active)));
    // The same codec and writer as the untiled write (frame_writer.cpp), from the scene the tiles carry:
    // the merged file has the untiled file's bytes (tests/farm).
    const Scene sc = parseScene(scene, set.framePath);
    VdbScratch scratch;
    try {
        serializeVdb(scratch, openvdb::GridCPtrVec(grids.begin(), grids.end()), *fileMeta,
                     sc.codec == Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK
                                              : openvdb::io::COMPRESS_NONE);
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(set.framePath, std::string("cannot serialise the merged grids: ") + e.what()));
    }
    io::writeFileAtomically(set.framePath, scratch.file.data(), scratch.file.size());
    return active;
}

}  // namespace voxnoise::volumes
