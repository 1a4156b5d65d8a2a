/// @file fill.cpp  The sparse fill (TBB over 8^3 leaves, batch noise per leaf) and the atomic .vdb writer.
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/fill.h>

#include <voxnoise/version.h>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Prune.h>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include <unistd.h>

namespace voxnoise::volumes {

namespace {

using FloatLeaf = openvdb::FloatTree::LeafNodeType;
constexpr int kLeafDim = 8;
constexpr int kBlockLeaves = 8;  ///< a block of 8^3 leaves (64^3 voxels) is tested before its leaves

int64_t floorDiv(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

double seconds(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void initOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// The index range of voxels that can hold density: the domain clipped to the shape's bounds.
bool activeRegion(const Scene& s, int64_t lo[3], int64_t hi[3])
{
    const IndexBox box = domainIndexBox(s);
    double wlo[3], whi[3];
    shapeBounds(s, wlo, whi);
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::max<int64_t>(box.lo[size_t(a)], int64_t(std::floor(wlo[a] / s.voxelSize)));
        hi[a] = std::min<int64_t>(box.hi[size_t(a)], int64_t(std::ceil(whi[a] / s.voxelSize)));
        if (hi[a] < lo[a]) return false;
    }
    return true;
}

struct Filled {
    openvdb::FloatGrid::Ptr density, temperature;
    FrameStats stats;
};

/// Upper bound of the density over the voxels [lo, hi] (index space, inclusive).
double boxBound(const DensityModel& m, const int64_t lo[3], const int64_t hi[3])
{
    const double vs = m.scene().voxelSize;
    double wlo[3], whi[3];
    for (int a = 0; a < 3; ++a) {
        wlo[a] = double(lo[a]) * vs;
        whi[a] = double(hi[a]) * vs;
    }
    return m.densityBound(m.envelopeBound(wlo, whi));
}

Filled fill(const Scene& s, int frame, const Tile& tile)
{
    initOpenVdb();
    const auto t0 = std::chrono::steady_clock::now();
    const DensityModel model(s, frame);
    Filled out;
    FrameStats& st = out.stats;
    st.frame = frame;
    st.time = model.time();
    st.noiseDims = s.noiseDims();
    st.domainVoxels = domainIndexBox(s).voxels();
    st.octaves = model.base().octavesEvaluated();
    st.octavesRequested = model.base().octavesRequested();
    if (model.erosion()) {
        st.erosionOctaves = model.erosion()->octavesEvaluated();
        st.erosionOctavesRequested = model.erosion()->octavesRequested();
    }

    const IndexBox domain = domainIndexBox(s);
    int64_t lo[3], hi[3];
    std::vector<openvdb::Coord> candidates;
    if (activeRegion(s, lo, hi)) {
        int64_t llo[3], lhi[3];  // leaf coordinates
        for (int a = 0; a < 3; ++a) {
            llo[a] = floorDiv(lo[a], kLeafDim);
            lhi[a] = floorDiv(hi[a], kLeafDim);
        }
        // Voxel range of a run of leaves, clipped to the region.
        auto voxelRange = [&](const int64_t l0[3], const int64_t l1[3], int64_t v0[3], int64_t v1[3]) {
            for (int a = 0; a < 3; ++a) {
                v0[a] = std::max(lo[a], l0[a] * kLeafDim);
                v1[a] = std::min(hi[a], l1[a] * kLeafDim + kLeafDim - 1);
            }
        };
        for (int64_t bx = llo[0]; bx <= lhi[0]; bx += kBlockLeaves)
            for (int64_t by = llo[1]; by <= lhi[1]; by += kBlockLeaves)
                for (int64_t bz = llo[2]; bz <= lhi[2]; bz += kBlockLeaves) {
                    const int64_t b0[3] = {bx, by, bz};
                    const int64_t b1[3] = {std::min(bx + kBlockLeaves - 1, lhi[0]), std::min(by + kBlockLeaves - 1, lhi[1]),
                                           std::min(bz + kBlockLeaves - 1, lhi[2])};
                    int64_t v0[3], v1[3];
                    voxelRange(b0, b1, v0, v1);
                    st.leavesTested += uint64_t((b1[0] - b0[0] + 1) * (b1[1] - b0[1] + 1) * (b1[2] - b0[2] + 1));
                    if (boxBound(model, v0, v1) <= s.threshold) continue;
                    for (int64_t x = b0[0]; x <= b1[0]; ++x)
                        for (int64_t y = b0[1]; y <= b1[1]; ++y)
                            for (int64_t z = b0[2]; z <= b1[2]; ++z) {
                                if (!leafInTile(s, tile, x * kLeafDim, y * kLeafDim, z * kLeafDim)) continue;
                                const int64_t l[3] = {x, y, z};
                                voxelRange(l, l, v0, v1);
                                if (boxBound(model, v0, v1) <= s.threshold) continue;
                                candidates.emplace_back(int(x * kLeafDim), int(y * kLeafDim), int(z * kLeafDim));
                            }
                }
    }
    st.leavesEvaluated = candidates.size();
    st.voxelsEvaluated = uint64_t(candidates.size()) * 512u;

    std::vector<FloatLeaf*> leaves(candidates.size(), nullptr), temps(candidates.size(), nullptr);
    std::atomic<uint64_t> erosionVoxels{0};
    std::atomic<int64_t> noiseNanos{0}, allocNanos{0};
    const double vs = s.voxelSize;
    const float threshold = float(s.threshold);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, candidates.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
        float n[512], m[512];
        double e[512], d[512];
        for (size_t li = r.begin(); li != r.end(); ++li) {
            const openvdb::Coord& c = candidates[li];
            const int64_t origin[3] = {c.x(), c.y(), c.z()};
            auto tn = std::chrono::steady_clock::now();
            noise::evalGrid(model.base(), model.leafGrid(origin, false), n);
            noiseNanos += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - tn).count();
            // The envelope costs more than the noise (a distance per voxel): compute it only where
            // the leaf's envelope bound with this voxel's noise can pass the threshold.  Exact: a
            // voxel skipped here has density <= its bound <= threshold, so it is inactive anyway.
            int64_t v0[3], v1[3];
            for (int a = 0; a < 3; ++a) {
                v0[a] = std::max<int64_t>(origin[a], domain.lo[size_t(a)]);
                v1[a] = std::min<int64_t>(origin[a] + 7, domain.hi[size_t(a)]);
            }
            const double wlo[3] = {double(v0[0]) * vs, double(v0[1]) * vs, double(v0[2]) * vs};
            const double whi[3] = {double(v1[0]) * vs, double(v1[1]) * vs, double(v1[2]) * vs};
            const double eLeaf = model.envelopeBound(wlo, whi);
            uint16_t blobList[64];
            const int blobCount = s.shape == ShapeType::Blobs ? relevantBlobs(s, wlo, whi, blobList) : 0;
            // Without erosion the density can only be higher: decide what erosion could still change.
            bool any = false;
            for (int v = 0; v < 512; ++v) {
                d[v] = 0.0;
                e[v] = -1.0;
                if (float(model.densityBound(eLeaf, n[v])) <= threshold) continue;
                const int64_t idx[3] = {origin[0] + (v >> 6), origin[1] + ((v >> 3) & 7), origin[2] + (v & 7)};
                bool inside = true;
                for (int a = 0; a < 3; ++a) inside = inside && idx[a] >= v0[a] && idx[a] <= v1[a];
                if (!inside) continue;
                const double p[3] = {double(idx[0]) * vs, double(idx[1]) * vs, double(idx[2]) * vs};
                e[v] = shapeEnvelope(s, p, s.shape == ShapeType::Blobs ? blobList : nullptr, blobCount);
                d[v] = model.compose(e[v], n[v], -1.0f);
                any = any || float(d[v]) > threshold;
            }
            if (!any) continue;
            if (model.erosion()) {
                tn = std::chrono::steady_clock::now();
                noise::evalGrid(*model.erosion(), model.leafGrid(origin, true), m);
                noiseNanos += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - tn).count();
                erosionVoxels += 512;
                for (int v = 0; v < 512; ++v)
                    if (float(d[v]) > threshold) d[v] = model.compose(e[v], n[v], m[v]);
            }
            const auto ta = std::chrono::steady_clock::now();
            auto* leaf = new FloatLeaf(c, 0.0f, false);  // allocation and first touch of the buffer
            allocNanos += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - ta).count();
            bool active = false;
            for (int v = 0; v < 512; ++v) {
                const float value = float(d[v]);
                if (value > threshold) {
                    leaf->setValueOn(openvdb::Index(v), value);
                    active = true;
                }
            }
            if (!active) {
                delete leaf;
                continue;
            }
            leaves[li] = leaf;
            if (s.temperature) {
                auto* t = new FloatLeaf(c, 0.0f, false);
                for (auto it = leaf->cbeginValueOn(); it; ++it) t->setValueOn(it.pos(), float(e[it.pos()]));
                temps[li] = t;
            }
        }
    });
    st.erosionVoxels = erosionVoxels.load();
    st.noiseCpuSeconds = double(noiseNanos.load()) * 1e-9;
    st.allocCpuSeconds = double(allocNanos.load()) * 1e-9;

    auto makeGrid = [&](const std::string& name) {
        auto g = openvdb::FloatGrid::create(0.0f);
        g->setName(name);
        g->setGridClass(openvdb::GRID_FOG_VOLUME);
        g->setTransform(openvdb::math::Transform::createLinearTransform(vs));
        g->setSaveFloatAsHalf(s.half);
        return g;
    };
    out.density = makeGrid(s.grid);
    for (FloatLeaf* l : leaves)
        if (l) out.density->tree().addLeaf(l);
    openvdb::tools::prune(out.density->tree());
    if (s.temperature) {
        out.temperature = makeGrid("temperature");
        for (FloatLeaf* l : temps)
            if (l) out.temperature->tree().addLeaf(l);
        openvdb::tools::prune(out.temperature->tree());
    }
    st.activeVoxels = out.density->activeVoxelCount();
    st.activeLeaves = out.density->tree().leafCount();
    if (st.activeVoxels > 0) {
        const auto mm = openvdb::tools::minMax(out.density->tree());
        st.minValue = mm.min();
        st.maxValue = mm.max();
    }
    st.memoryBytes = out.density->memUsage() + (out.temperature ? out.temperature->memUsage() : 0);
    st.fillSeconds = seconds(t0);
    return out;
}

// ---- interrupt cleanup: the path of the temporary file being written, for the signal handler ----
char gTempPath[4096] = {0};
std::atomic<bool> gTempActive{false};

extern "C" void onInterrupt(int sig)
{
    if (gTempActive.load()) ::unlink(gTempPath);  // async-signal-safe
    ::_exit(128 + sig);
}


}  // namespace

MemoryEstimate estimateMemory(const Scene& s)
{
    MemoryEstimate est;
    int64_t lo[3], hi[3];
    if (!activeRegion(s, lo, hi)) return est;
    double leaves = 1;
    for (int a = 0; a < 3; ++a) leaves *= double(floorDiv(hi[a], kLeafDim) - floorDiv(lo[a], kLeafDim) + 1);
    // A float leaf: sizeof (masks, origin, buffer bookkeeping) + 512 values, plus 128 bytes for the
    // internal nodes' share and allocator overhead; every leaf of the bounding box counts, so this
    // is an upper bound (the default cloud estimates 10.0 MiB, Grid::memUsage gives 2.4 MiB).
    const double perLeaf = double(sizeof(FloatLeaf) + 512 * sizeof(float) + 128) * (s.temperature ? 2.0 : 1.0);
    est.leaves = uint64_t(leaves);
    est.bytes = uint64_t(std::min(leaves * perLeaf, 1.8e19));
    return est;
}

FrameStats fillFrame(const Scene& scene, int frame, const Tile& tile) { return fill(scene, frame, tile).stats; }

FrameStats writeFrame(const Scene& s, int frame, const std::string& file, const Tile& tile)
{
    Filled f = fill(s, frame, tile);
    const auto t0 = std::chrono::steady_clock::now();
    openvdb::GridCPtrVec grids{f.density};
    if (f.temperature) grids.push_back(f.temperature);

    openvdb::MetaMap meta;
    meta.insertMeta("creator", openvdb::StringMetadata("voxnoise " VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_version", openvdb::StringMetadata(VOXNOISE_VERSION_STRING));
    meta.insertMeta("voxnoise_scene", openvdb::StringMetadata(s.json));
    meta.insertMeta("voxnoise_variant", openvdb::StringMetadata(noise::toString(s.noise.variant)));
    meta.insertMeta("voxnoise_hash", openvdb::StringMetadata(noise::toString(s.noise.hash)));
    meta.insertMeta("voxnoise_mode", openvdb::StringMetadata(noise::toString(s.noise.mode)));
    meta.insertMeta("voxnoise_frame", openvdb::Int32Metadata(frame));
    meta.insertMeta("voxnoise_time", openvdb::DoubleMetadata(f.stats.time));
    meta.insertMeta("voxnoise_voxel_size", openvdb::DoubleMetadata(s.voxelSize));
    meta.insertMeta("voxnoise_noise_dims", openvdb::Int32Metadata(s.noiseDims()));
    meta.insertMeta("voxnoise_octaves", openvdb::Int32Metadata(f.stats.octaves));
    meta.insertMeta("voxnoise_octaves_requested", openvdb::Int32Metadata(f.stats.octavesRequested));
    meta.insertMeta("voxnoise_active_voxels", openvdb::Int64Metadata(int64_t(f.stats.activeVoxels)));
    if (tile.tiled()) {  // voxnoise merge checks and then drops these (tiles.cpp)
        meta.insertMeta("voxnoise_tile", openvdb::StringMetadata(std::to_string(tile.index) + "/" + std::to_string(tile.count)));
        meta.insertMeta("voxnoise_tile_blocks", openvdb::Int64Metadata(tileBlocks(s)));
    }

    const std::string tmp = temporaryPath(file);
    if (tmp.size() >= sizeof(gTempPath)) throw std::runtime_error("output path too long: " + file);
    std::memcpy(gTempPath, tmp.c_str(), tmp.size() + 1);
    gTempActive = true;
    try {
        openvdb::io::File out(tmp);
        out.setCompression(s.codec == Codec::Blosc ? openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK
                                                   : openvdb::io::COMPRESS_NONE);
        out.write(grids, meta);
        out.close();
        if (std::rename(tmp.c_str(), file.c_str()) != 0)
            throw std::runtime_error("cannot rename " + tmp + " to " + file + ": " + std::strerror(errno));
    } catch (const std::exception& e) {
        gTempActive = false;
        std::remove(tmp.c_str());
        throw std::runtime_error("cannot write " + file + ": " + e.what());
    }
    gTempActive = false;
    std::error_code ec;
    f.stats.fileBytes = uint64_t(std::filesystem::file_size(file, ec));
    f.stats.writeSeconds = seconds(t0);
    return f.stats;
}

std::string temporaryPath(const std::string& file)
{
    const std::filesystem::path p(file);
    const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid());
    return (p.parent_path() / name).string();
}

int removeStaleTemporaries(const std::string& file)
{
    const std::filesystem::path p(file);
    const std::string prefix = "." + p.filename().string() + ".tmp-";
    std::error_code ec;
    const auto dir = p.parent_path().empty() ? std::filesystem::path(".") : p.parent_path();
    int removed = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.compare(0, prefix.size(), prefix) == 0 && std::filesystem::remove(entry.path(), ec)) ++removed;
    }
    return removed;
}

std::shared_ptr<void> limitThreads(int threads)
{
    if (threads <= 0) return nullptr;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

void installInterruptCleanup()
{
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = onInterrupt;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

}  // namespace voxnoise::volumes
