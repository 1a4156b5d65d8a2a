/// @file light_bench.cpp  The sparse light bake's cost per active voxel on the default cloud at a given voxel size (docs/PERFORMANCE.md); built, never run by ctest.
///
///     build/tests/volumes/light_bench [VOXEL_SIZE [FRAME]]   (default: the scene's 0.04, frame 1)
///
/// Fills the frame through volumes::writeFrame into a temporary .vdb, then bakes the `light` grid
/// from it with volumes::bakeLightGrid (sun 300,35, extinction 2: `voxnoise render`'s defaults).
/// The yardstick in the same run: the former dense bake (a march over the array of the active
/// bounding box, TBB over z slices), copied here, on the same frame read at stride 1.
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/light.h>
#include <voxnoise/volumes/scene.h>

#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

using voxnoise::volumes::DenseVolume;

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

/// The former dense bake (volumes/src/light.cpp before the sparse one); returns its steps.
uint64_t denseBake(const DenseVolume& v, const voxnoise::volumes::SunLight& sun, std::vector<float>& light)
{
    double d[3];
    voxnoise::volumes::sunDirection(sun, d);
    const int nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
    light.assign(v.values.size(), 1.0f);
    const double perStep = sun.extinction * v.spacing;
    std::atomic<uint64_t> steps{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int>& r) {
        uint64_t mySteps = 0;
        for (int k = r.begin(); k != r.end(); ++k)
            for (int j = 0; j < ny; ++j)
                for (int i = 0; i < nx; ++i) {
                    const size_t idx = (size_t(k) * size_t(ny) + size_t(j)) * size_t(nx) + size_t(i);
                    if (!(v.values[idx] > 0.0f)) continue;
                    double tau = 0;
                    for (double s = 0.5;; s += 1.0) {
                        const double x = i + s * d[0], y = j + s * d[1], z = k + s * d[2];
                        if (x < -1 || y < -1 || z < -1 || x > nx || y > ny || z > nz) break;
                        tau += perStep * sampleAt(v, x, y, z);
                        ++mySteps;
                        if (tau > 13.8) break;
                    }
                    light[idx] = float(std::exp(-tau));
                }
        steps += mySteps;
    });
    return steps.load();
}

}  // namespace

int main(int argc, char** argv)
{
    using namespace voxnoise::volumes;
    const std::string voxel = argc > 1 ? argv[1] : "";
    const int frame = argc > 2 ? std::atoi(argv[2]) : 1;
    const Scene scene =
        parseScene(voxel.empty() ? "{}" : "{\"domain\": {\"voxelSize\": " + voxel + "}}", "light_bench");
    const auto dir = std::filesystem::temp_directory_path() / ("light_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string in = (dir / "cloud.vdb").string(), out = (dir / "light.vdb").string();
    const FrameStats fill = writeFrame(scene, frame, in);
    const LightBakeStats st = bakeLightGrid(in, "density", SunLight{}, out);
    const double active = double(st.litVoxels);
    std::printf("voxel %g frame %d: fill %.3f s (%llu active voxels, %.1f MB grids), light bake %.3f s: "
                "%llu lit + %llu shell voxels, %.1f steps per baked voxel, %.0f ns per active voxel, "
                "memory %.1f MB (%.1f bytes per active voxel), light file %.1f MB\n",
                scene.voxelSize, frame, fill.fillSeconds, (unsigned long long)fill.activeVoxels, fill.memoryBytes / 1e6,
                st.seconds, (unsigned long long)st.litVoxels, (unsigned long long)st.shellVoxels,
                double(st.steps) / double(st.litVoxels + st.shellVoxels), st.seconds / active * 1e9, st.memoryBytes / 1e6,
                double(st.memoryBytes) / active, double(std::filesystem::file_size(out)) / 1e6);
    // The yardstick, same frame, same run: the dense bake over the active bounding box at stride 1.
    const DenseVolume dv = readDenseVolume(in, "density", ~uint64_t(0));
    std::vector<float> light;
    const auto t0 = std::chrono::steady_clock::now();
    const uint64_t denseSteps = denseBake(dv, SunLight{}, light);
    const double denseSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  dense yardstick: %d x %d x %d = %.1f M samples (%.1f MB array), %.3f s, %.1f steps per active voxel, "
                "%.0f ns per active voxel; sparse / dense time %.2f\n",
                dv.dims[0], dv.dims[1], dv.dims[2], double(dv.values.size()) / 1e6, double(dv.values.size()) * 4 / 1e6,
                denseSeconds, double(denseSteps) / active, denseSeconds / active * 1e9, st.seconds / denseSeconds);
    std::filesystem::remove_all(dir);
    return 0;
}
