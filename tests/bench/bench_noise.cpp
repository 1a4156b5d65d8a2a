/// @file bench_noise.cpp  voxnoise_bench: every registered variant (scalar point loop and batch grid), fBm, SIMD levels, libnoise peers.
///
/// Work per iteration: a 64^3 block filled leaf by leaf (512 VDB leaves of 8^3, the cloud
/// fill's unit), step 1/16 lattice units per voxel, origin (10.3, -4.7, 3.1, 0.37); items
/// processed = evaluations (points), so items/s reads as evaluations per second.
/// Extra flag: --voxnoise_target=NAME runs every batch benchmark on that SIMD level.
#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>

#include <benchmark/benchmark.h>
#include <libnoise/noise.h>

#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

using namespace voxnoise::noise;

namespace {

constexpr int kLeaf = 8;
constexpr int kLeaves = 8;  // per axis: 64^3 voxels per iteration
constexpr int kSide = kLeaf * kLeaves;
constexpr size_t kVoxels = size_t(kSide) * kSide * kSide;
constexpr double kStep = 1.0 / 16.0;
constexpr double kOrigin[4] = {10.3, -4.7, 3.1, 0.37};

std::vector<float>& outBuffer()
{
    static std::vector<float> buf(kVoxels, 1.0f);  // touched once here, not in the timed loop
    return buf;
}

GridSpec leafGrid(int lx, int ly, int lz, int dims)
{
    GridSpec g;
    g.origin[0] = kOrigin[0] + double(lx * kLeaf) * kStep;
    g.origin[1] = kOrigin[1] + double(ly * kLeaf) * kStep;
    g.origin[2] = kOrigin[2] + double(lz * kLeaf) * kStep;
    g.origin[3] = kOrigin[3];
    g.step[0] = g.step[1] = g.step[2] = kStep;
    g.dims = dims < 4 ? 3 : 4;
    return g;
}

/// The label: the SIMD level, or that the batch call ran the scalar loop for this configuration.
std::string batchLabel(const Noise& n) { return batchVectorised(n.spec(), n.dims()) ? batchTarget() : "scalar loop"; }
std::string batchLabel(const Fractal& f) { return batchLabel(f.noise()); }

template <class EvalT>
void runBatch(benchmark::State& state, const EvalT& ev, int dims)
{
    float* out = outBuffer().data();
    for (auto _ : state) {
        size_t o = 0;
        for (int lx = 0; lx < kLeaves; ++lx)
            for (int ly = 0; ly < kLeaves; ++ly)
                for (int lz = 0; lz < kLeaves; ++lz) {
                    evalGrid(ev, leafGrid(lx, ly, lz, dims), out + o);
                    o += size_t(kLeaf) * kLeaf * kLeaf;
                }
        benchmark::DoNotOptimize(out);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kVoxels));
    state.SetLabel(batchLabel(ev));
}

template <class EvalT>
void runWholeGrid(benchmark::State& state, const EvalT& ev, int dims)
{
    float* out = outBuffer().data();
    GridSpec g = leafGrid(0, 0, 0, dims);
    g.count[0] = g.count[1] = g.count[2] = kSide;
    for (auto _ : state) {
        evalGrid(ev, g, out);
        benchmark::DoNotOptimize(out);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kVoxels));
    state.SetLabel(batchLabel(ev));
}

template <class EvalT>
void runScalar(benchmark::State& state, const EvalT& ev)
{
    // The same 64^3 points through the point evaluator, one call per point.
    float* out = outBuffer().data();
    for (auto _ : state) {
        size_t o = 0;
        double p[4] = {0, 0, 0, kOrigin[3]};
        for (int i = 0; i < kSide; ++i) {
            p[0] = kOrigin[0] + double(i) * kStep;
            for (int j = 0; j < kSide; ++j) {
                p[1] = kOrigin[1] + double(j) * kStep;
                for (int k = 0; k < kSide; ++k) {
                    p[2] = kOrigin[2] + double(k) * kStep;
                    out[o++] = float(ev.eval(p));
                }
            }
        }
        benchmark::DoNotOptimize(out);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kVoxels));
}

/// Arbitrary points: 262,144 uniform random points in [-256, 256)^dims (fixed seed), the
/// workload of issue 12's table (FastNoise2's GenPositionArray on the same count).
constexpr size_t kRandomPoints = size_t(1) << 18;

const std::vector<double>& randomPoints(int dims)
{
    static std::vector<double> pts[5];
    std::vector<double>& v = pts[dims];
    if (v.empty()) {
        std::mt19937_64 rng(20261215u + uint64_t(dims));
        std::uniform_real_distribution<double> u(-256.0, 256.0);
        v.resize(kRandomPoints * size_t(dims));
        for (double& x : v) x = u(rng);
    }
    return v;
}

std::vector<float>& pointOut()
{
    static std::vector<float> buf(kRandomPoints, 1.0f);
    return buf;
}

/// One evalPoints call over all the random points per iteration.
template <class EvalT>
void runPoints(benchmark::State& state, const EvalT& ev, int dims)
{
    const std::vector<double>& pts = randomPoints(dims);
    float* out = pointOut().data();
    for (auto _ : state) {
        evalPoints(ev, pts.data(), kRandomPoints, out);
        benchmark::DoNotOptimize(out);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kRandomPoints));
    state.SetLabel(batchLabel(ev));
}

/// The same random points through a point evaluator, one call per point (the scalar path).
template <class EvalT>
void runPointsScalar(benchmark::State& state, const EvalT& ev, int dims)
{
    const std::vector<double>& pts = randomPoints(dims);
    float* out = pointOut().data();
    for (auto _ : state) {
        for (size_t i = 0; i < kRandomPoints; ++i) out[i] = float(ev.eval(pts.data() + i * size_t(dims)));
        benchmark::DoNotOptimize(out);
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kRandomPoints));
}

/// One evalPointsGrad call over all the random points per iteration (float values and gradients).
template <class EvalT>
void runPointsGrad(benchmark::State& state, const EvalT& ev, int dims)
{
    const std::vector<double>& pts = randomPoints(dims);
    float* out = pointOut().data();
    static std::vector<float> grad(kRandomPoints * 4, 1.0f);
    for (auto _ : state) {
        evalPointsGrad(ev, pts.data(), kRandomPoints, out, grad.data());
        benchmark::DoNotOptimize(out);
        benchmark::DoNotOptimize(grad.data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kRandomPoints));
    state.SetLabel(batchLabel(ev));
}

std::vector<Mode> modesOf(const VariantInfo& info, int dims)
{
    std::vector<Mode> r = {Mode::Direct};
    if (info.hasModes)
        for (Mode m : {Mode::Factored, Mode::Table})
            if (dims >= modeMinDims(m)) r.push_back(m);
    return r;
}

void registerAll()
{
    for (const VariantInfo& info : variantRegistry()) {
        for (int dims = info.minDims; dims <= info.maxDims; ++dims) {
            for (Mode mode : modesOf(info, dims)) {
                NoiseSpec spec;
                spec.variant = info.variant;
                spec.mode = mode;
                const std::string base = std::string("noise/") + info.name + "/" + std::to_string(dims) + "d/" +
                                         toString(mode) + "/";
                benchmark::RegisterBenchmark((base + "scalar").c_str(), [spec, dims](benchmark::State& st) {
                    const Noise n(spec, dims);
                    runScalar(st, n);
                });
                benchmark::RegisterBenchmark((base + "batch").c_str(), [spec, dims](benchmark::State& st) {
                    const Noise n(spec, dims);
                    runBatch(st, n, dims);
                });
            }
            NoiseSpec spec;
            spec.variant = info.variant;
            FractalSpec fs;
            fs.kind = FractalKind::Fbm;
            fs.octaves = 6;
            benchmark::RegisterBenchmark(
                (std::string("fbm6/") + info.name + "/" + std::to_string(dims) + "d/batch").c_str(),
                [spec, fs, dims](benchmark::State& st) {
                    const Fractal f(spec, fs, dims);
                    runBatch(st, f, dims);
                });
        }
    }

    // The same batch work on each SIMD level this CPU runs (the dispatch's choice is the first).
    for (const std::string& target : batchTargets()) {
        for (int dims : {3, 4}) {
            const std::string name = "simd/" + target + "/modified/" + std::to_string(dims) + "d/direct/batch";
            benchmark::RegisterBenchmark(name.c_str(), [target, dims](benchmark::State& st) {
                const std::string before = batchTarget();
                setBatchTarget(target);
                const Noise n(NoiseSpec{}, dims);
                runBatch(st, n, dims);
                setBatchTarget(before);
            });
        }
        benchmark::RegisterBenchmark(("simd/" + target + "/fbm6/modified/3d/batch").c_str(),
                                     [target](benchmark::State& st) {
                                         const std::string before = batchTarget();
                                         setBatchTarget(target);
                                         FractalSpec fs;
                                         fs.octaves = 6;
                                         const Fractal f(NoiseSpec{}, fs, 3);
                                         runBatch(st, f, 3);
                                         setBatchTarget(before);
                                     });
    }

    // One 64^3 grid per call instead of 512 leaves: the per-call set-up amortised over 64x more voxels.
    for (int dims : {3, 4}) {
        benchmark::RegisterBenchmark(("grid64/modified/" + std::to_string(dims) + "d/direct/batch").c_str(),
                                     [dims](benchmark::State& st) {
                                         const Noise n(NoiseSpec{}, dims);
                                         runWholeGrid(st, n, dims);
                                     });
    }
    // The 0.005 frame's noise boxes (fill.cpp octaveBox): a run of 8 leaves along x over one leaf's
    // 8 x 8 cross-section (64 x 8 x 8, 4D at one time), at the six octaves' lattice cells of
    // 200 / 2^k voxels (voxel 0.005, frequency 1, lacunarity 2); each call a new place.
    // Mode rows (the same boxes, modifiedRawRows' order) as fillbox/modified/4d/rows/octaveK.
    for (Mode mode : {Mode::Direct, Mode::Rows})
    for (int k = 0; k < 6; ++k) {
        const std::string name = std::string("fillbox/modified/4d/") + (mode == Mode::Rows ? "rows/" : "") + "octave" + std::to_string(k);
        benchmark::RegisterBenchmark(name.c_str(), [k, mode](benchmark::State& st) {
            NoiseSpec ns;
            ns.mode = mode;
            const Noise n(ns, 4);
            float* out = outBuffer().data();
            GridSpec g;
            g.dims = 4;
            g.count[0] = 64;
            g.count[1] = g.count[2] = 8;
            g.step[0] = g.step[1] = g.step[2] = double(1 << k) / 200.0;
            g.origin[3] = 0.37;
            int64_t call = 0;
            for (auto _ : st) {
                g.origin[0] = 0.123 + double(call % 97) * 0.77;
                g.origin[1] = 0.456 + double(call % 7) * 0.3;
                g.origin[2] = 0.789 + double(call % 5) * 0.21;
                ++call;
                evalGrid(n, g, out);
                benchmark::DoNotOptimize(out);
                benchmark::ClobberMemory();
            }
            st.SetItemsProcessed(int64_t(st.iterations()) * int64_t(g.size()));
            st.SetLabel(batchVectorised(n.spec(), 4) ? batchTarget() : "scalar loop");
        });
    }
    benchmark::RegisterBenchmark("grid64/fbm6/modified/3d/batch", [](benchmark::State& st) {
        FractalSpec fs;
        fs.octaves = 6;
        const Fractal f(NoiseSpec{}, fs, 3);
        runWholeGrid(st, f, 3);
    });

    // Arbitrary points (evalPoints), and the same points through the scalar evaluator.
    for (int dims : {3, 4}) {
        const std::string base = "noise/modified/" + std::to_string(dims) + "d/direct/";
        benchmark::RegisterBenchmark((base + "points").c_str(), [dims](benchmark::State& st) {
            const Noise n(NoiseSpec{}, dims);
            runPoints(st, n, dims);
        });
        benchmark::RegisterBenchmark((base + "points-scalar").c_str(), [dims](benchmark::State& st) {
            const Noise n(NoiseSpec{}, dims);
            runPointsScalar(st, n, dims);
        });
        // Mode rows: the lane kernels (fused, as direct's) and the scalar evaluator.
        const std::string rows = "noise/modified/" + std::to_string(dims) + "d/rows/";
        benchmark::RegisterBenchmark((rows + "points").c_str(), [dims](benchmark::State& st) {
            NoiseSpec ns;
            ns.mode = Mode::Rows;
            runPoints(st, Noise(ns, dims), dims);
        });
        benchmark::RegisterBenchmark((rows + "points-scalar").c_str(), [dims](benchmark::State& st) {
            NoiseSpec ns;
            ns.mode = Mode::Rows;
            runPointsScalar(st, Noise(ns, dims), dims);
        });
    }
    benchmark::RegisterBenchmark("fbm6/modified/3d/points", [](benchmark::State& st) {
        FractalSpec fs;
        fs.octaves = 6;
        const Fractal f(NoiseSpec{}, fs, 3);
        runPoints(st, f, 3);
    });
    benchmark::RegisterBenchmark("peer/libnoise/gradient3d/points", [](benchmark::State& st) {
        struct {
            double eval(const double* p) const { return noise::GradientCoherentNoise3D(p[0], p[1], p[2], 0, noise::QUALITY_STD); }
        } gradient;
        runPointsScalar(st, gradient, 3);
    });

    // Peers from Debian: libnoise 1.0 on the same 64^3 points, through the same loop as the
    // scalar point evaluators (runScalar).
    benchmark::RegisterBenchmark("peer/libnoise/gradient3d", [](benchmark::State& st) {
        struct {
            double eval(const double* p) const { return noise::GradientCoherentNoise3D(p[0], p[1], p[2], 0, noise::QUALITY_STD); }
        } gradient;
        runScalar(st, gradient);
    });
    benchmark::RegisterBenchmark("peer/libnoise/perlin6", [](benchmark::State& st) {
        struct {
            noise::module::Perlin perlin;
            double eval(const double* p) const { return perlin.GetValue(p[0], p[1], p[2]); }
        } perlin6;
        perlin6.perlin.SetOctaveCount(6);
        runScalar(st, perlin6);
    });
}

/// Value against value + gradient on the same random points (evalPoints / evalPointsGrad, one
/// call per iteration, float outputs): names end in /value and /value+grad, so that the ratio of
/// a pair reads as the cost of the gradient.
void registerGradient()
{
    for (int dims : {3, 4}) {
        const std::string d = std::to_string(dims) + "d";
        benchmark::RegisterBenchmark(("grad/modified/" + d + "/points/value").c_str(), [dims](benchmark::State& st) {
            const Noise n(NoiseSpec{}, dims);
            runPoints(st, n, dims);
        });
        benchmark::RegisterBenchmark(("grad/modified/" + d + "/points/value+grad").c_str(), [dims](benchmark::State& st) {
            const Noise n(NoiseSpec{}, dims);
            runPointsGrad(st, n, dims);
        });
        benchmark::RegisterBenchmark(("grad/fbm6/modified/" + d + "/points/value").c_str(), [dims](benchmark::State& st) {
            FractalSpec fs;
            fs.octaves = 6;
            const Fractal f(NoiseSpec{}, fs, dims);
            runPoints(st, f, dims);
        });
        benchmark::RegisterBenchmark(("grad/fbm6/modified/" + d + "/points/value+grad").c_str(), [dims](benchmark::State& st) {
            FractalSpec fs;
            fs.octaves = 6;
            const Fractal f(NoiseSpec{}, fs, dims);
            runPointsGrad(st, f, dims);
        });
        // Mode rows, the same pairs.
        NoiseSpec rows;
        rows.mode = Mode::Rows;
        benchmark::RegisterBenchmark(("grad/modified/" + d + "/rows/points/value").c_str(), [dims, rows](benchmark::State& st) {
            runPoints(st, Noise(rows, dims), dims);
        });
        benchmark::RegisterBenchmark(("grad/modified/" + d + "/rows/points/value+grad").c_str(), [dims, rows](benchmark::State& st) {
            runPointsGrad(st, Noise(rows, dims), dims);
        });
    }
}

}  // namespace

int main(int argc, char** argv)
{
    // Our own flag first, then Google Benchmark's.
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i) {
        const char* kFlag = "--voxnoise_target=";
        if (std::strncmp(argv[i], kFlag, std::strlen(kFlag)) == 0) {
            const char* name = argv[i] + std::strlen(kFlag);
            if (!setBatchTarget(name)) {
                std::fprintf(stderr, "voxnoise_bench: SIMD target '%s' is not available on this CPU (have:", name);
                for (const std::string& t : batchTargets()) std::fprintf(stderr, " %s", t.c_str());
                std::fprintf(stderr, ")\n");
                return 2;
            }
            continue;
        }
        args.push_back(argv[i]);
    }
    int n = int(args.size());
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
    benchmark::AddCustomContext("voxnoise_batch_target", batchTarget());
    registerAll();
    registerGradient();
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
