/// @file bench_volumes.cpp  The cloud fill: the default frame, the same domain dense, the noise part alone, and fill + write.
///
/// Run: voxnoise_bench_volumes --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
/// Items are active voxels (fill) or voxel-octaves (noise), so items_per_second reads off directly.
#include <benchmark/benchmark.h>

#include <voxnoise/noise/batch.h>
#include <voxnoise/volumes/density.h>
#include <voxnoise/volumes/fill.h>
#include <voxnoise/volumes/scene.h>

#include <cstdio>
#include <filesystem>
#include <string>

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

}  // namespace

BENCHMARK(BM_FillDefault)->Name("volumes/fill/default")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FillDense)->Name("volumes/fill/dense")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NoiseLeaf)->Name("volumes/noise/leaf4d");
BENCHMARK(BM_WriteDefault)->Name("volumes/write/default")->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
