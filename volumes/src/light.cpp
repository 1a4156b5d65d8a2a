/// @file light.cpp  Beer-Lambert transmittance towards the sun through a sparse OpenVDB grid (light.h), and the `light` grid files.
#include <voxnoise/volumes/light.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include "grid_read.h"
#include "vdb_serialize.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

namespace voxnoise::volumes {

void sunDirection(const SunLight& sun, double dir[3])
{
    const double az = sun.azimuth * M_PI / 180, el = sun.elevation * M_PI / 180;
    dir[0] = std::cos(el) * std::sin(az);
    dir[1] = -std::cos(el) * std::cos(az);
    dir[2] = std::sin(el);
}

namespace {

constexpr double kDeepest = 13.8;  // T = exp(-13.8) = 1e-6: darker changes no pixel

using DensityAccessor = openvdb::FloatGrid::ConstAccessor;

/// Density at the continuous index position (x, y, z), trilinear, 0 at inactive voxels: the
/// formula and operation order of the former dense bake, so that both give the same bits.  When
/// the 2x2x2 stencil lies in one leaf (343 of 512 positions) its values are read from that leaf
/// directly instead of through eight accessor probes (the same values).
float sampleAt(const DensityAccessor& acc, double x, double y, double z)
{
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const int i0 = int(fx), j0 = int(fy), k0 = int(fz);
    const double tx = x - fx, ty = y - fy, tz = z - fz;
    using Leaf = openvdb::FloatTree::LeafNodeType;
    const Leaf* leaf = ((i0 & 7) != 7 && (j0 & 7) != 7 && (k0 & 7) != 7) ? acc.probeConstLeaf(openvdb::Coord(i0, j0, k0))
                                                                           : nullptr;
    auto at = [&](int i, int j, int k) -> double {
        if (leaf) {
            const openvdb::Index off = Leaf::coordToOffset(openvdb::Coord(i, j, k));
            return leaf->isValueOn(off) ? double(leaf->getValue(off)) : 0.0;
        }
        float v = 0.0f;
        return acc.probeValue(openvdb::Coord(i, j, k), v) ? double(v) : 0.0;
    };
    const double c00 = at(i0, j0, k0) * (1 - tx) + at(i0 + 1, j0, k0) * tx;
    const double c10 = at(i0, j0 + 1, k0) * (1 - tx) + at(i0 + 1, j0 + 1, k0) * tx;
    const double c01 = at(i0, j0, k0 + 1) * (1 - tx) + at(i0 + 1, j0, k0 + 1) * tx;
    const double c11 = at(i0, j0 + 1, k0 + 1) * (1 - tx) + at(i0 + 1, j0 + 1, k0 + 1) * tx;
    return float((c00 * (1 - ty) + c10 * ty) * (1 - tz) + (c01 * (1 - ty) + c11 * ty) * tz);
}

struct SparseBake {
    openvdb::FloatGrid::Ptr light;  // T on the baked voxels (active), background 0
    LightBakeStats stats;
};

/// The bake in the index space of @a density (uniform, axis-aligned voxels; index axes = world
/// axes), @a perStep = extinction x voxel size: the optical depth of one voxel at density 1.
SparseBake bakeSparse(const openvdb::FloatGrid& density, const double dir[3], double perStep)
{
    const auto t0 = std::chrono::steady_clock::now();
    SparseBake out;
    out.light = openvdb::FloatGrid::create(0.0f);
    out.light->setTransform(density.transform().copy());
    if (density.tree().activeVoxelCount() == 0) return out;

    // Where T is wanted, which is also where the march must look: the active voxels and the
    // one-voxel shell around them (face, edge and vertex neighbours: every voxel of a trilinear
    // stencil that touches the cloud).  Tiles are made voxels: T varies inside a constant tile.
    auto mask = openvdb::BoolGrid::create(false);
    mask->setTransform(density.transform().copy());
    mask->tree().topologyUnion(density.tree());
    openvdb::tools::dilateActiveValues(mask->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::EXPAND_TILES);
    mask->tree().voxelizeActiveTiles();
    out.light->tree().topologyUnion(mask->tree());

    // The march ends where it leaves the mask's bounding box (one voxel of margin, as the dense
    // bake's box test): beyond it no stencil holds density.
    const openvdb::CoordBBox box = mask->evalActiveVoxelBoundingBox();
    const double lo[3] = {box.min().x() - 1.0, box.min().y() - 1.0, box.min().z() - 1.0};
    const double hi[3] = {box.max().x() + 1.0, box.max().y() + 1.0, box.max().z() + 1.0};
    const double d[3] = {dir[0], dir[1], dir[2]};
    std::atomic<uint64_t> lit{0}, shell{0}, steps{0};
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out.light->tree());
    tbb::parallel_for(leaves.leafRange(), [&](const openvdb::tree::LeafManager<openvdb::FloatTree>::LeafRange& r) {
        DensityAccessor acc = density.getConstAccessor();
        auto maskAcc = mask->getConstAccessor();
        uint64_t myLit = 0, myShell = 0, mySteps = 0;
        for (auto leaf = r.begin(); leaf; ++leaf)
            for (auto it = leaf->beginValueOn(); it; ++it) {
                const openvdb::Coord c = it.getCoord();
                float rho = 0.0f;
                if (acc.probeValue(c, rho) && rho > 0.0f)
                    ++myLit;
                else
                    ++myShell;
                const double o[3] = {double(c.x()), double(c.y()), double(c.z())};
                double tau = 0;
                // Midpoint rule: the density at s = 0.5, 1.5, ... voxels towards the sun.  A leaf-level
                // DDA over the mask: a sample whose voxel has no mask leaf has no density in its
                // stencil (the mask is the density dilated by one voxel), so it adds exactly 0, and
                // the march jumps to the last sample at or before the ray's exit from that 8^3
                // block (those skipped lie at least a voxel inside it); the samples with density
                // are added in the same order as in the dense march, so tau has its bits.
                for (long m = 0;; ++m) {
                    const double s = double(m) + 0.5;
                    const double x = o[0] + s * d[0], y = o[1] + s * d[1], z = o[2] + s * d[2];
                    if (x < lo[0] || y < lo[1] || z < lo[2] || x > hi[0] || y > hi[1] || z > hi[2]) break;
                    const openvdb::Coord v(int(std::floor(x)), int(std::floor(y)), int(std::floor(z)));
                    if (!maskAcc.probeConstLeaf(v)) {
                        double exit = std::numeric_limits<double>::infinity();
                        for (int a = 0; a < 3; ++a) {
                            if (d[a] == 0) continue;
                            const double b = double(v[a] & ~7);
                            exit = std::min(exit, ((d[a] > 0 ? b + 8.0 : b) - o[a]) / d[a]);
                        }
                        const double last = std::floor(exit - 0.5);  // sample index at or before the exit
                        if (last - 1.0 > double(m)) m = long(last) - 1;  // the loop's ++m lands on it
                        continue;
                    }
                    tau += perStep * sampleAt(acc, x, y, z);
                    ++mySteps;
                    if (tau > kDeepest) break;
                }
                it.setValue(float(std::exp(-tau)));
            }
        lit += myLit;
        shell += myShell;
        steps += mySteps;
    });
    out.stats.litVoxels = lit.load();
    out.stats.shellVoxels = shell.load();
    out.stats.steps = steps.load();
    out.stats.memoryBytes = out.light->tree().memUsage() + mask->tree().memUsage();
    out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

void writeGrid(const std::string& path, openvdb::FloatGrid::Ptr grid, const char* creator)
{
    grid->setName("light");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
    VdbScratch scratch;  // io::File's bytes, as every .vdb of the project (fill.h, VdbWriter)
    try {
        openvdb::MetaMap meta;
        meta.insertMeta("creator", openvdb::StringMetadata(creator));
        serializeVdb(scratch, openvdb::GridCPtrVec{grid}, meta, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(path, std::string("cannot serialise the light grid: ") + e.what()));
    }
    io::writeFileAtomically(path, scratch.file.data(), scratch.file.size());
}

}  // namespace

std::vector<float> bakeTransmittance(const DenseVolume& v, const SunLight& sun, LightBakeStats* stats)
{
    openvdb::initialize();
    const auto t0 = std::chrono::steady_clock::now();
    double d[3];
    sunDirection(sun, d);
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    // The samples with density become the active voxels of a grid on the samples' lattice (index
    // (i, j, k) = sample (i, j, k)); the rest of the array is empty space, as in a fog grid.
    auto density = openvdb::FloatGrid::create(0.0f);
    {
        auto acc = density->getAccessor();
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const float x = v.values[(size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i)];
                    if (x > 0.0f) acc.setValue(openvdb::Coord(i, j, k), x);
                }
    }
    SparseBake b = bakeSparse(*density, d, sun.extinction * v.spacing);
    std::vector<float> light(v.values.size(), 1.0f);
    for (auto it = b.light->tree().cbeginValueOn(); it; ++it) {
        const openvdb::Coord c = it.getCoord();
        if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= nx || c.y() >= ny || c.z() >= nz) continue;
        light[(size_t(c.z()) * size_t(ny) + size_t(c.y())) * size_t(nx) + size_t(c.x())] = *it;
    }
    if (stats) {
        *stats = b.stats;
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    return light;
}

void writeLightGrid(const std::string& path, const DenseVolume& v, const std::vector<float>& light)
{
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    auto xf = openvdb::math::Transform::createLinearTransform(v.spacing);
    // Sample (0, 0, 0) at v.origin: index (0, 0, 0) of this lattice is there.
    xf->postTranslate(openvdb::Vec3d(v.origin[0], v.origin[1], v.origin[2]));
    grid->setTransform(xf);
    auto acc = grid->getAccessor();
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const size_t idx = (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i);
                if (v.values[idx] > 0.0f) acc.setValue(openvdb::Coord(i, j, k), light[idx]);
            }
    writeGrid(path, grid, "voxnoise render --light-grid");
}

LightBakeStats bakeLightGrid(const std::string& densityPath, const std::string& gridName, const SunLight& sun,
                             const std::string& lightPath)
{
    openvdb::initialize();
    const detail::VdbContents contents = detail::readVdbContents(densityPath);
    openvdb::FloatGrid::Ptr density;
    for (const auto& g : *contents.grids)
        if (g->getName() == gridName) density = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
    if (!density)
        throw io::InputError(io::fileMessage(densityPath, "has no float grid '" + gridName +
                                                              "' to bake the light from; pick one with --grid"));
    const openvdb::math::Transform& xf = density->transform();
    const openvdb::Vec3d vs = xf.voxelSize();
    // Index axes must be the world axes (a scale and a translation): the sun direction is a world one.
    const openvdb::Vec3d ex = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    const openvdb::Vec3d ey = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
    if (!xf.isLinear() || !density->hasUniformVoxels() || std::fabs(ex[1]) + std::fabs(ex[2]) > 1e-9 * vs[0] ||
        std::fabs(ey[0]) + std::fabs(ey[2]) > 1e-9 * vs[0] || ex[0] <= 0 || ey[1] <= 0)
        throw io::InputError(io::fileMessage(densityPath, "grid '" + gridName +
                                                              "' has no uniform axis-aligned voxels; the light bake "
                                                              "needs a scale-and-translate transform"));
    double d[3];
    sunDirection(sun, d);
    SparseBake b = bakeSparse(*density, d, sun.extinction * vs[0]);
    writeGrid(lightPath, b.light, "voxnoise light bake");
    return b.stats;
}

}  // namespace voxnoise::volumes
