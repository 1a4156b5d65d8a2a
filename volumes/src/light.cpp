/// @file light.cpp  Beer-Lambert transmittance towards the sun on a cloud's voxels (light.h), and the `light` grid file.
#include <voxnoise/volumes/light.h>

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include "vdb_serialize.h"

#include <openvdb/openvdb.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>

namespace voxnoise::volumes {

void sunDirection(const SunLight& sun, double dir[3])
{
    const double az = sun.azimuth * M_PI / 180, el = sun.elevation * M_PI / 180;
    dir[0] = std::cos(el) * std::sin(az);
    dir[1] = -std::cos(el) * std::cos(az);
    dir[2] = std::sin(el);
}

namespace {

/// Density at the continuous sample position (x, y, z) (sample units), trilinear, 0 outside.
float sampleAt(const DenseVolume& v, double x, double y, double z)
{
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const int i0 = int(fx), j0 = int(fy), k0 = int(fz);
    const double tx = x - fx, ty = y - fy, tz = z - fz;
    auto at = [&](int i, int j, int k) -> double {
        if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) return 0.0;
        return v.values[(size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i)];
    };
    const double c00 = at(i0, j0, k0) * (1 - tx) + at(i0 + 1, j0, k0) * tx;
    const double c10 = at(i0, j0 + 1, k0) * (1 - tx) + at(i0 + 1, j0 + 1, k0) * tx;
    const double c01 = at(i0, j0, k0 + 1) * (1 - tx) + at(i0 + 1, j0, k0 + 1) * tx;
    const double c11 = at(i0, j0 + 1, k0 + 1) * (1 - tx) + at(i0 + 1, j0 + 1, k0 + 1) * tx;
    return float((c00 * (1 - ty) + c10 * ty) * (1 - tz) + (c01 * (1 - ty) + c11 * ty) * tz);
}

}  // namespace

std::vector<float> bakeTransmittance(const DenseVolume& v, const SunLight& sun, LightBakeStats* stats)
{
    const auto t0 = std::chrono::steady_clock::now();
    double d[3];
    sunDirection(sun, d);
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    std::vector<float> light(v.values.size(), 1.0f);
    // Optical depth per step of one sample: extinction * density * spacing.
    const double perStep = sun.extinction * v.spacing;
    constexpr double kDeepest = 13.8;  // T = exp(-13.8) = 1e-6: darker changes no pixel
    std::atomic<uint64_t> lit{0}, steps{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
        uint64_t myLit = 0, mySteps = 0;
        for (int k = r.begin(); k != r.end(); ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const size_t idx = (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i);
                    if (!(v.values[idx] > 0.0f)) continue;
                    ++myLit;
                    double tau = 0;
                    // Midpoint rule: the density at s = 0.5, 1.5, ... samples towards the sun, until
                    // the ray leaves the box (where the density is 0).
                    for (double s = 0.5;; s += 1.0) {
                        const double x = i + s * d[0], y = j + s * d[1], z = k + s * d[2];
                        if (x < -1 || y < -1 || z < -1 || x > nx || y > ny || z > nz) break;
                        tau += perStep * sampleAt(v, x, y, z);
                        ++mySteps;
                        if (tau > kDeepest) break;
                    }
                    light[idx] = float(std::exp(-tau));
                }
        lit += myLit;
        steps += mySteps;
    });
    if (stats) {
        stats->litVoxels = lit.load();
        stats->steps = steps.load();
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    return light;
}

void writeLightGrid(const std::string& path, const DenseVolume& v, const std::vector<float>& light)
{
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("light");
    grid->setGridClass(openvdb::GRID_FOG_VOLUME);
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
    VdbScratch scratch;  // io::File's bytes, as every .vdb of the project (fill.h, VdbWriter)
    try {
        openvdb::MetaMap meta;
        meta.insertMeta("creator", openvdb::StringMetadata("voxnoise render --light-grid"));
        serializeVdb(scratch, openvdb::GridCPtrVec{grid}, meta, openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK);
    } catch (const std::exception& e) {
        throw io::IoError(io::fileMessage(path, std::string("cannot serialise the light grid: ") + e.what()));
    }
    io::writeFileAtomically(path, scratch.file.data(), scratch.file.size());
}

}  // namespace voxnoise::volumes
