/// @file bench_volumes.cpp  The cloud fill: the default frame, the same domain dense, the noise part alone, fill + write,
/// and one leaf's compression (leaf_blosc.h: the frame written here against Blosc's own call).
///
/// Run: voxnoise_bench_volumes --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
/// Items are active voxels (fill) or voxel-octaves (noise), so items_per_second reads off directly.
#include <benchmark/benchmark.h>

#include <voxnoise/noise/batch.h>
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include "leaf_blosc.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace voxnoise;

namespace {

volumes::Scene denseScene()
{
    // The default domain and noise with the shape and the threshold removed: a box past the domain
    // by more than the falloff (envelope 1 everywhere), no height gradient, threshold 0.
    return volumes::parseScene(R"({"shape": {"type": "box", "center": [0, 0, 2], "size": [12, 10, 8], "falloff": 1.0,
        "height": {"enabled": false}}, "density": {"threshold": 0}})", "dense");
}

void fill(benchmark::State& state, const volumes::Scene& scene)
{
    auto threads = volumes::limitThreads(int(state.range(0)));
    volumes::FrameStats st;
    int frame = 1;
    double noise = 0, alloc = 0;
    for (auto _ : state) {
        st = volumes::fillFrame(scene, frame);
        noise += st.noiseCpuSeconds;
        alloc += st.allocCpuSeconds;
        frame = frame % 48 + 1;
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(st.activeVoxels));
    state.counters["active"] = double(st.activeVoxels);
    state.counters["evaluated"] = double(st.voxelsEvaluated);
    state.counters["domain"] = double(st.domainVoxels);
    state.counters["octaves"] = st.octaves;
    state.counters["noise_cpu_s"] = noise / double(state.iterations());
    state.counters["alloc_cpu_s"] = alloc / double(state.iterations());
}

void BM_FillDefault(benchmark::State& state) { fill(state, volumes::defaultScene()); }
void BM_FillDense(benchmark::State& state) { fill(state, denseScene()); }

/// The batch noise on one 8^3 leaf of the default cloud's base fractal, single thread.
void BM_NoiseLeaf(benchmark::State& state)
{
    const volumes::Scene s = volumes::defaultScene();
    const volumes::DensityModel m(s, 1);
    float out[512];
    int64_t o[3] = {0, 0, 40};
    for (auto _ : state) {
        noise::evalGrid(m.base(), m.runGrid(o, 1, false), out);
        benchmark::DoNotOptimize(out);
        o[0] = (o[0] + 8) % 160;
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * 512 * m.base().octavesEvaluated());
    state.counters["octaves"] = m.base().octavesEvaluated();
}

void BM_WriteDefault(benchmark::State& state)
{
    auto threads = volumes::limitThreads(int(state.range(0)));
    const volumes::Scene s = volumes::defaultScene();
    const std::string dir = std::filesystem::temp_directory_path() / "voxnoise_bench_volumes";
    std::filesystem::create_directories(dir);
    volumes::FrameStats st;
    double write = 0;
    volumes::FrameSequenceWriter writer([&](const volumes::FrameStats& done, const std::string&) {
        st = done;
        write += done.writeSeconds;
    });
    int frame = 1;
    for (auto _ : state) {
        writer.submit(s, frame, dir + "/cloud_0001.vdb");
        writer.finish();  // one frame at a time: fill, then write (no overlap, unlike the command)
        frame = frame % 48 + 1;
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(st.activeVoxels));
    state.counters["write_s"] = write / double(state.iterations());
    std::filesystem::remove_all(dir);
}

/// The active values of every leaf of the default cloud's frame 1 (a file written and read back).
const std::vector<std::vector<float>>& cloudLeaves()
{
    static const std::vector<std::vector<float>> leaves = [] {
        openvdb::initialize();
        const std::string file = std::filesystem::temp_directory_path() / "voxnoise_bench_leaves.vdb";
        volumes::writeFrame(volumes::defaultScene(), 1, file);
        openvdb::io::File f(file);
        f.open();
        const auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(f.readGrid("density"));
        f.close();
        std::filesystem::remove(file);
        std::vector<std::vector<float>> out;
        for (auto leaf = grid->tree().cbeginLeaf(); leaf; ++leaf) {
            out.emplace_back();
            for (auto it = leaf->cbeginValueOn(); it; ++it) out.back().push_back(*it);
        }
        return out;
    }();
    return leaves;
}

/// One leaf's Blosc bytes, single thread, over the default frame's leaves in tree order:
/// arg 0 through blosc_compress_ctx (OpenVDB's call), arg 1 framed here around LZ4 (the same bytes).
void BM_LeafBlosc(benchmark::State& state)
{
    const auto& leaves = cloudLeaves();
    std::vector<char> out(512 * 4 + 16);
    size_t i = 0, values = 0, bytes = 0;
    for (auto _ : state) {
        const auto& v = leaves[i];
        const int n = state.range(0) ? volumes::bloscLeaf(v.data(), v.size(), out.data())
                                     : volumes::bloscLeafByLibrary(v.data(), v.size(), out.data());
        benchmark::DoNotOptimize(out.data());
        values += v.size();
        bytes += size_t(n);
        i = (i + 1) % leaves.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
    state.counters["values_per_leaf"] = double(values) / double(state.iterations());
    state.counters["ratio"] = double(values * 4) / double(bytes);
    state.counters["framed_here"] = volumes::bloscLeafFramedHere();
}

}  // namespace

BENCHMARK(BM_FillDefault)->Name("volumes/fill/default")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FillDense)->Name("volumes/fill/dense")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NoiseLeaf)->Name("volumes/noise/leaf4d");
BENCHMARK(BM_WriteDefault)->Name("volumes/write/default")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LeafBlosc)->Name("volumes/blosc/leaf")->Arg(0)->Arg(1);
BENCHMARK_MAIN();
