/// @file accuracy.cpp  Error against run time for every evaluation path (issue 6, `voxnoise report accuracy`).
#include "accuracy.h"

#include "report_io.h"

#include <voxnoise/noise/batch.h>
#include <voxnoise/noise/fractal.h>
#include <voxnoise/noise/noise.h>
#include <voxnoise/volumes/density.h>

#ifdef VOXNOISE_HAVE_GPU
#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/gpu_noise.h>
#endif

#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace voxnoise::report {

namespace {

using noise::Fractal;
using noise::FractalSpec;
using noise::GridSpec;
using noise::Mode;
using noise::NoiseSpec;
using noise::Precision;

struct Errors {
    double maxAbs = 0, rms = 0;
};

Errors compare(const std::vector<double>& v, const std::vector<double>& ref)
{
    Errors e;
    double sum = 0;
    for (size_t i = 0; i < ref.size(); ++i) {
        const double d = std::fabs(v[i] - ref[i]);
        e.maxAbs = std::max(e.maxAbs, std::isfinite(d) ? d : HUGE_VAL);
        sum += d * d;
    }
    e.rms = ref.empty() ? 0 : std::sqrt(sum / double(ref.size()));
    return e;
}

/// Point (i, j, k) of @a g exactly as batch.h defines it, so the point evaluators see the grid's points.
std::vector<double> gridPoints(const GridSpec& g)
{
    std::vector<double> pts;
    pts.reserve(g.size() * size_t(g.dims));
    for (int i = 0; i < g.count[0]; ++i)
        for (int j = 0; j < g.count[1]; ++j)
            for (int k = 0; k < g.count[2]; ++k) {
                pts.push_back(g.origin[0] + double(g.first[0] + i) * g.step[0]);
                pts.push_back(g.origin[1] + double(g.first[1] + j) * g.step[1]);
                pts.push_back(g.origin[2] + double(g.first[2] + k) * g.step[2]);
                if (g.dims == 4) pts.push_back(g.origin[3]);
            }
    return pts;
}

}  // namespace

const std::vector<std::string>& accuracyColumns()
{
    static const std::vector<std::string> k = {"path", "detail", "points", "octaves", "max_abs", "rms",
                                               "ns_per_point", "pareto", "reference"};
    return k;
}

void markPareto(std::vector<AccuracyRow>& rows)
{
    for (auto& a : rows) {
        a.pareto = true;
        for (const auto& b : rows) {
            if (&a == &b) continue;
            // Errors within 1% of each other count as equal: float batch, float direct and the GPU twin
            // differ only in the last bits of their float rounding, which is no reason to pick a slower path.
            const bool noWorse = b.nsPerPoint <= a.nsPerPoint && b.maxAbs <= a.maxAbs * 1.01;
            const bool better = b.nsPerPoint < a.nsPerPoint || b.maxAbs * 1.01 < a.maxAbs;
            if (noWorse && better) {
                a.pareto = false;
                break;
            }
        }
    }
}

AccuracyReport runAccuracy(const AccuracyOptions& opt)
{
    const volumes::Scene& scene = opt.scene;
    AccuracyReport rep;
    const int reps = opt.quick ? 3 : 7;
    const int dims = scene.noiseDims();

    // The points: a block of the scene's voxel grid around the shape's centre, at the first frame,
    // in noise coordinates as the fill computes them (DensityModel::runGrid).
    const volumes::DensityModel model(scene, scene.frameStart);
    const volumes::IndexBox box = volumes::domainIndexBox(scene);
    int64_t origin[3];
    const int count[3] = {opt.quick ? 16 : 64, opt.quick ? 16 : 64, opt.quick ? 8 : 16};
    for (int a = 0; a < 3; ++a) {
        const int64_t mid = (box.lo[size_t(a)] + box.hi[size_t(a)]) / 2;
        origin[a] = std::max(box.lo[size_t(a)], mid - count[a] / 2);
    }
    GridSpec grid = model.runGrid(origin, 1, false);
    for (int a = 0; a < 3; ++a) grid.count[a] = count[a];
    const std::vector<double> pts = gridPoints(grid);
    const size_t n = grid.size();
    {
        std::ostringstream g;
        g << count[0] << " x " << count[1] << " x " << count[2] << " = " << n << " voxel centres of the scene (voxel size "
          << num(scene.voxelSize) << ", frame " << scene.frameStart << ", " << dims << "D noise), starting at voxel ("
          << origin[0] << ", " << origin[1] << ", " << origin[2] << "); noise step " << num(grid.step[0]) << " lattice units";
        rep.grid = g.str();
    }

    NoiseSpec base = scene.noise;
    base.mode = Mode::Direct;
    FractalSpec fs = scene.fractal;
    fs.footprint = 0;  // the reference has every octave
    FractalSpec bandLimited = scene.fractal;
    bandLimited.footprint = scene.voxelSize * scene.frequency;

    auto withMode = [&](Mode m, Precision p, int res = 16) {
        NoiseSpec s = base;
        s.mode = m;
        s.precision = p;
        s.tableRes = res;
        return s;
    };

    // Reference: double, direct, every octave.
    const Fractal ref(withMode(Mode::Direct, Precision::Double), fs, dims);
    std::vector<double> refValues(n);
    auto addRow = [&](const std::string& path, const std::string& detail, int octaves, const std::vector<double>& v,
                      double seconds) {
        AccuracyRow r;
        r.path = path;
        r.detail = detail;
        r.points = n;
        r.octaves = octaves;
        const Errors e = compare(v, refValues);
        r.maxAbs = e.maxAbs;
        r.rms = e.rms;
        r.nsPerPoint = seconds * 1e9 / double(n);
        rep.rows.push_back(r);
    };
    auto scalarPath = [&](const Fractal& f, std::vector<double>& out) {
        return medianSeconds([&] { f.evalPoints(pts.data(), n, out.data()); }, reps);
    };
    {
        const double t = scalarPath(ref, refValues);
        addRow("double direct", "reference: double, direct, scalar point evaluator, every octave", ref.octavesEvaluated(),
               refValues, t);
        rep.rows.back().reference = true;
    }
    // Float direct, scalar and batch (SIMD).
    const Fractal fdirect(withMode(Mode::Direct, Precision::Float), fs, dims);
    std::vector<double> scalarFloat(n);
    {
        const double t = scalarPath(fdirect, scalarFloat);
        addRow("float direct", "float kernels after a split in double, scalar point evaluator (Fractal::eval, octave sum in double)",
               fdirect.octavesEvaluated(), scalarFloat, t);
    }
    std::vector<float> buf(n);
    std::vector<double> v(n);
    auto batchPath = [&](const Fractal& f) {
        const double t = medianSeconds([&] { noise::evalGrid(f, grid, buf.data()); }, reps);
        for (size_t i = 0; i < n; ++i) v[i] = double(buf[i]);
        return t;
    };
    {
        const double t = batchPath(fdirect);
        size_t differ = 0;
        for (size_t i = 0; i < n; ++i) differ += v[i] != double(float(scalarFloat[i]));
        const bool simd = noise::batchVectorised(fdirect.noise().spec(), dims);
        addRow("float batch", std::string("noise::evalGrid, ") + (simd ? noise::batchTarget() : "scalar loop (not vectorised)") +
                                  ", band limit off; differs from the scalar float path at " + std::to_string(differ) +
                                  " points",
               fdirect.octavesEvaluated(), v, t);
    }
    // The same batch call on every lower SIMD level this CPU runs, down to the scalar loop: what the
    // vectorisation itself buys (the values must not change: batch.h promises bit identity).
    {
        const std::string best = noise::batchTarget();
        const std::vector<float> bestValues = buf;
        for (const std::string& target : noise::batchTargets()) {
            if (target == best || !noise::setBatchTarget(target)) continue;
            const double t = batchPath(fdirect);
            size_t differ = 0;
            for (size_t i = 0; i < n; ++i) differ += buf[i] != bestValues[i];
            addRow("float batch " + target, "noise::evalGrid forced to " + target + " (setBatchTarget); differs from " + best +
                                                " at " + std::to_string(differ) + " points",
                   fdirect.octavesEvaluated(), v, t);
        }
        noise::setBatchTarget(best);
    }
    // Factored.
    for (Precision p : {Precision::Float, Precision::Double}) {
        const Fractal f(withMode(Mode::Factored, p), fs, dims);
        const double t = scalarPath(f, v);
        addRow(std::string("factored ") + noise::toString(p),
               "3D from two, 4D from four 2D evaluations per octave, scalar point evaluator", f.octavesEvaluated(), v, t);
    }
    // By x rows (mode rows, docs/NOISE-SPEC.md): the grid kernel in float, the point evaluator in double.
    if (dims >= 2) {
        const Fractal f(withMode(Mode::Rows, Precision::Float), fs, dims);
        const double t = batchPath(f);
        const bool simd = noise::batchVectorised(f.noise().spec(), dims);
        addRow("rows float batch", std::string("mode rows (the direct sum by x rows of a cell: other last bits), noise::evalGrid, ") +
                                       (simd ? noise::batchTarget() : "scalar loop (not vectorised)"),
               f.octavesEvaluated(), v, t);
        const Fractal fd(withMode(Mode::Rows, Precision::Double), fs, dims);
        const double td = scalarPath(fd, v);
        addRow("rows double", "mode rows in double, scalar point evaluator", fd.octavesEvaluated(), v, td);
    }
    // Tables.
    const bool tableHash = base.hash != noise::Hash::Pcg && dims >= 2 && base.period[0] == 0 && base.period[1] == 0;
    if (tableHash) {
        for (int r : opt.tableRes) {
            const Fractal f(withMode(Mode::Table, Precision::Float, r), fs, dims);
            const double t = scalarPath(f, v);
            const uint64_t W = noise::hashPeriod(base.hash) * uint64_t(r);
            addRow("table r=" + std::to_string(r),
                   "CPU emulation of the GL_LINEAR (T, Gz, Gw) table, " + std::to_string(W) + "^2 texels, float, scalar",
                   f.octavesEvaluated(), v, t);
        }
    } else {
        rep.notes.push_back(std::string("table rows left out: hash ") + noise::toString(base.hash) +
                            " has no period (table mode needs bbs61 or perm289)");
    }
    // GPU (OSMesa llvmpipe, a software rasteriser on the CPU).
#ifdef VOXNOISE_HAVE_GPU
    if (opt.gpu) {
        try {
            // One llvmpipe thread, so that the GPU rows are timed on one core like the others.
            setenv("LP_NUM_THREADS", "1", 0);
            gpu::GlContext gl;
            std::vector<std::pair<std::string, NoiseSpec>> gpuPaths = {{"GPU analytic", withMode(Mode::Direct, Precision::Float)}};
            if (tableHash) gpuPaths.push_back({"GPU table r=16", withMode(Mode::Table, Precision::Float, 16)});
            for (const auto& [name, ns] : gpuPaths) {
                gpu::GpuNoise g(gl, ns, fs, dims);
                std::vector<double> out = g.evalPoints(pts.data(), n);  // warm-up: shader compile, texture upload
                // Process CPU time of the whole call (upload, draw, read-back): llvmpipe's threads included.
                const double t = medianSeconds([&] { out = g.evalPoints(pts.data(), n); }, reps);
                addRow(name,
                       std::string(ns.mode == Mode::Table ? "RGBA32F texture, GL_REPEAT + GL_LINEAR" : "GLSL twin computed in the shader") +
                           ", transform feedback, " + gl.info().renderer + " (LP_NUM_THREADS=" +
                           (std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "?") + "); CPU time of upload, draw and read-back",
                       ref.octavesEvaluated(), out, t);
            }
        } catch (const std::exception& e) {
            rep.notes.push_back(std::string("GPU rows left out: ") + e.what());
        }
    } else {
        rep.notes.push_back("GPU rows left out (--no-gpu)");
    }
#else
    rep.notes.push_back("GPU rows left out: this build has no gpu/ (VOXNOISE_BUILD_GPU=OFF)");
#endif
    // Band limit on (the fill's setting for this voxel size), float batch.
    {
        const Fractal f(withMode(Mode::Direct, Precision::Float), bandLimited, dims);
        const double t = batchPath(f);
        addRow("band limit on", "float batch with footprint voxelSize x frequency = " + num(bandLimited.footprint) + ": " +
                                    std::to_string(f.octavesEvaluated()) + " of " + std::to_string(f.octavesRequested()) +
                                    " octaves evaluated (band limit off = the float batch row)",
               f.octavesEvaluated(), v, t);
    }
    // Half-float storage of the float batch values (what --half writes).
    {
        std::vector<float> halfOut(n);
        const double t = medianSeconds(
            [&] {
                noise::evalGrid(fdirect, grid, buf.data());
                for (size_t i = 0; i < n; ++i) halfOut[i] = float(Imath::half(buf[i]));
            },
            reps);
        for (size_t i = 0; i < n; ++i) v[i] = double(halfOut[i]);
        addRow("half storage", "float batch rounded through Imath::half (16-bit storage, as outputs/half)",
               fdirect.octavesEvaluated(), v, t);
    }
    // Fewer octaves: the first octaves keep their weights (rescaled to the full sum's normalisation).
    for (int cut : {2, 4}) {
        FractalSpec c = fs;
        c.octaves = fs.octaves - cut;
        if (c.octaves < 1 || scene.fractal.kind == noise::FractalKind::None) continue;
        const Fractal f(withMode(Mode::Direct, Precision::Float), c, dims);
        const double ratio = ref.octaveWeight(0) / f.octaveWeight(0);
        const double t = batchPath(f);
        for (double& x : v) x *= ratio;
        addRow("octaves " + num(c.octaves), "float batch with " + num(c.octaves) + " of " + num(fs.octaves) +
                                                " octaves (same weights as the full sum)",
               f.octavesEvaluated(), v, t);
    }
    markPareto(rep.rows);
    rep.notes.push_back(std::string("times: median of ") + std::to_string(reps) +
                        " samples (each at least 30 ms of repeated calls) after one warm-up, process CPU time (CLOCK_PROCESS_CPUTIME_ID: time the "
                        "core spends on other processes does not count, but a shared host still moves it), one thread, ns per "
                        "voxel for the whole fractal sum");
    return rep;
}

void writeAccuracyFiles(const AccuracyReport& rep, const std::string& dir, const std::string& header)
{
    std::ostringstream csv, md;
    const auto& cols = accuracyColumns();
    for (size_t i = 0; i < cols.size(); ++i) csv << (i ? "," : "") << cols[i];
    csv << "\n";
    for (const auto& r : rep.rows)
        csv << csvField(r.path) << "," << csvField(r.detail) << "," << r.points << "," << r.octaves << "," << num(r.maxAbs, 6)
            << "," << num(r.rms, 6) << "," << num(r.nsPerPoint, 6) << "," << (r.pareto ? 1 : 0) << "," << (r.reference ? 1 : 0)
            << "\n";
    md << header << "\n"
       << "Points: " << rep.grid << ".\n\n"
       << "| path | max abs error | RMS error | ns per voxel | octaves | Pareto | detail |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (const auto& r : rep.rows)
        md << "| " << mdCell(r.path) << " | " << (r.reference ? "(reference)" : num(r.maxAbs)) << " | "
           << (r.reference ? "" : num(r.rms)) << " | " << num(r.nsPerPoint) << " | " << r.octaves << " | "
           << (r.pareto ? "yes" : "") << " | " << mdCell(r.detail) << " |\n";
    md << "\nErrors are against the reference at the same points, in noise units of the fractal (its range is "
          "[-1, 1] for fbm, [0, 1] for turbulence and ridged). Pareto: no other row is at least as fast with a max abs "
          "error at most 1% larger (errors within 1% count as equal), and better in one of the two.\n";
    // Headline numbers, computed from the rows above.
    std::map<std::string, const AccuracyRow*> by;
    for (const auto& r : rep.rows) by[r.path] = &r;
    md << "\n## Summary (computed from the table)\n\n";
    if (by.count("float batch") && by.count("float direct"))
        md << "- SIMD batch against the scalar float point evaluator: " << num(by["float direct"]->nsPerPoint / by["float batch"]->nsPerPoint)
           << "x faster (" << num(by["float batch"]->nsPerPoint) << " against " << num(by["float direct"]->nsPerPoint)
           << " ns per voxel), same values up to the final rounding to float.\n";
    for (const auto& r : rep.rows)
        if (r.path.rfind("float batch ", 0) == 0 && by.count("float batch"))
            md << "- " << r.path << ": " << num(r.nsPerPoint / by["float batch"]->nsPerPoint) << "x the time of the best SIMD level.\n";
    const AccuracyRow* prev = nullptr;
    int prevR = 0;
    for (const auto& r : rep.rows) {
        if (r.path.rfind("table r=", 0) != 0) continue;
        const int res = std::stoi(r.path.substr(8));
        if (prev && prevR > 0 && r.maxAbs > 0)
            md << "- table r=" << prevR << " -> r=" << res << ": max error " << num(prev->maxAbs) << " -> " << num(r.maxAbs)
               << ", observed order " << num(std::log(prev->maxAbs / r.maxAbs) / std::log(double(res) / prevR), 3)
               << " (bilinear reconstruction: 2)\n";
        prev = &r;
        prevR = res;
    }
    if (!rep.notes.empty()) {
        md << "\nNotes:\n\n";
        for (const auto& s : rep.notes) md << "- " << s << "\n";
    }
    writeText(dir + "/accuracy.csv", csv.str());
    writeText(dir + "/accuracy.md", md.str());
}

}  // namespace voxnoise::report
