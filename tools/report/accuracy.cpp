/// @file accuracy.cpp  Error against run time for every evaluation path (`voxnoise report accuracy`).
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

namespace {

/// What the rows of one accuracy run share: the scene's points, the reference values, the specs
/// the paths vary, and how each path is timed.
struct AccuracyRun {
    AccuracyRun(const AccuracyOptions& o, AccuracyReport& r) : opt(o), rep(r) {}
    const AccuracyOptions& opt;
    AccuracyReport& rep;
    int reps = 0, dims = 0;
    GridSpec grid;
    std::vector<double> pts;
    size_t n = 0;
    NoiseSpec base;
    FractalSpec fs;                         ///< the scene's fractal with every octave (the reference's)
    std::vector<double> refValues;
    std::vector<float> buf;                 ///< batchPath()'s float output
    std::vector<double> v;                  ///< batchPath()'s output in double, and the rows' scratch

    NoiseSpec withMode(Mode m, Precision p, int res = 16) const
    {
        NoiseSpec s = base;
        s.mode = m;
        s.precision = p;
        s.tableRes = res;
        return s;
    }
    void addRow(const std::string& path, const std::string& detail, int octaves, const std::vector<double>& values,
                double seconds)
    {
        AccuracyRow r;
        r.path = path;
        r.detail = detail;
        r.points = n;
        r.octaves = octaves;
        const Errors e = compare(values, refValues);
        r.maxAbs = e.maxAbs;
        r.rms = e.rms;
        r.nsPerPoint = seconds * 1e9 / double(n);
        rep.rows.push_back(r);
    }
    double scalarPath(const Fractal& f, std::vector<double>& out) const
    {
        return medianSeconds([&] { f.evalPoints(pts.data(), n, out.data()); }, reps);
    }
    double batchPath(const Fractal& f)
    {
        const double t = medianSeconds([&] { noise::evalGrid(f, grid, buf.data()); }, reps);
        for (size_t i = 0; i < n; ++i) v[i] = double(buf[i]);
        return t;
    }
};

/// The points: a block of the scene's voxel grid around the shape's centre, at the first frame,
/// in noise coordinates as the fill computes them (DensityModel::runGrid).
void setUpPoints(AccuracyRun& run)
{
    const volumes::Scene& scene = run.opt.scene;
    const volumes::DensityModel model(scene, scene.frameStart);
    const volumes::IndexBox box = volumes::domainIndexBox(scene);
    int64_t origin[3];
    const int count[3] = {run.opt.quick ? 16 : 64, run.opt.quick ? 16 : 64, run.opt.quick ? 8 : 16};
    for (int a = 0; a < 3; ++a) {
        const int64_t mid = (box.lo[size_t(a)] + box.hi[size_t(a)]) / 2;
        origin[a] = std::max(box.lo[size_t(a)], mid - count[a] / 2);
    }
    run.grid = model.runGrid(origin, 1, false);
    for (int a = 0; a < 3; ++a) run.grid.count[a] = count[a];
    run.pts = gridPoints(run.grid);
    run.n = run.grid.size();
    std::ostringstream g;
    g << count[0] << " x " << count[1] << " x " << count[2] << " = " << run.n << " voxel centres of the scene (voxel size "
      << num(scene.voxelSize) << ", frame " << scene.frameStart << ", " << run.dims << "D noise), starting at voxel ("
      << origin[0] << ", " << origin[1] << ", " << origin[2] << "); noise step " << num(run.grid.step[0]) << " lattice units";
    run.rep.grid = g.str();
}

/// Float direct, scalar and batch (SIMD), and the same batch call on every lower SIMD level this
/// CPU runs, down to the scalar loop: what the vectorisation itself buys (the values must not
/// change: batch.h promises bit identity).
void floatRows(AccuracyRun& run, const Fractal& fdirect)
{
    std::vector<double> scalarFloat(run.n);
    {
        const double t = run.scalarPath(fdirect, scalarFloat);
        run.addRow("float direct", "float kernels after a split in double, scalar point evaluator (Fractal::eval, octave sum in double)",
                   fdirect.octavesEvaluated(), scalarFloat, t);
    }
    {
        const double t = run.batchPath(fdirect);
        size_t differ = 0;
        for (size_t i = 0; i < run.n; ++i) differ += run.v[i] != double(float(scalarFloat[i]));
        const bool simd = noise::batchVectorised(fdirect.noise().spec(), run.dims);
        run.addRow("float batch", std::string("noise::evalGrid, ") + (simd ? noise::batchTarget() : "scalar loop (not vectorised)") +
                                      ", band limit off; differs from the scalar float path at " + std::to_string(differ) +
                                      " points",
                   fdirect.octavesEvaluated(), run.v, t);
    }
    const std::string best = noise::batchTarget();
    const std::vector<float> bestValues = run.buf;
    for (const std::string& target : noise::batchTargets()) {
        if (target == best || !noise::setBatchTarget(target)) continue;
        const double t = run.batchPath(fdirect);
        size_t differ = 0;
        for (size_t i = 0; i < run.n; ++i) differ += run.buf[i] != bestValues[i];
        run.addRow("float batch " + target, "noise::evalGrid forced to " + target + " (setBatchTarget); differs from " + best +
                                                " at " + std::to_string(differ) + " points",
                   fdirect.octavesEvaluated(), run.v, t);
    }
    noise::setBatchTarget(best);
}

/// Factored, by x rows (mode rows, docs/NOISE-SPEC.md: the grid kernel in float, the point
/// evaluator in double) and the tables; returns whether the hash has a table.
bool modeRows(AccuracyRun& run)
{
    const FractalSpec& fs = run.fs;
    const int dims = run.dims;
    for (Precision p : {Precision::Float, Precision::Double}) {
        const Fractal f(run.withMode(Mode::Factored, p), fs, dims);
        const double t = run.scalarPath(f, run.v);
        run.addRow(std::string("factored ") + noise::toString(p),
                   "3D from two, 4D from four 2D evaluations per octave, scalar point evaluator", f.octavesEvaluated(), run.v, t);
    }
    if (dims >= 2) {
        const Fractal f(run.withMode(Mode::Rows, Precision::Float), fs, dims);
        const double t = run.batchPath(f);
        const bool simd = noise::batchVectorised(f.noise().spec(), dims);
        run.addRow("rows float batch", std::string("mode rows (the direct sum by x rows of a cell: other last bits), noise::evalGrid, ") +
                                           (simd ? noise::batchTarget() : "scalar loop (not vectorised)"),
                   f.octavesEvaluated(), run.v, t);
        const Fractal fd(run.withMode(Mode::Rows, Precision::Double), fs, dims);
        const double td = run.scalarPath(fd, run.v);
        run.addRow("rows double", "mode rows in double, scalar point evaluator", fd.octavesEvaluated(), run.v, td);
    }
    const NoiseSpec& base = run.base;
    const bool tableHash = noise::hashInfo(base.hash).periodic() && dims >= 2 && base.period[0] == 0 && base.period[1] == 0;
    if (tableHash) {
        for (int r : run.opt.tableRes) {
            const Fractal f(run.withMode(Mode::Table, Precision::Float, r), fs, dims);
            const double t = run.scalarPath(f, run.v);
            const uint64_t W = noise::hashPeriod(base.hash) * uint64_t(r);
            run.addRow("table r=" + std::to_string(r),
                       "CPU emulation of the GL_LINEAR (T, Gz, Gw) table, " + std::to_string(W) + "^2 texels, float, scalar",
                       f.octavesEvaluated(), run.v, t);
        }
    } else {
        run.rep.notes.push_back(std::string("table rows left out: hash ") + noise::toString(base.hash) +
                                " has no period (table mode needs " + noise::hashNames(true) + ")");
    }
    return tableHash;
}

/// GPU (OSMesa llvmpipe, a software rasteriser on the CPU): the analytic twin, and the table
/// where the hash has one.
void gpuRows(AccuracyRun& run, const Fractal& ref, bool tableHash)
{
#ifdef VOXNOISE_HAVE_GPU
    if (!run.opt.gpu) {
        run.rep.notes.push_back("GPU rows left out (--no-gpu)");
        return;
    }
    try {
        // One llvmpipe thread, so that the GPU rows are timed on one core like the others.
        setenv("LP_NUM_THREADS", "1", 0);
        gpu::GlContext gl;
        std::vector<std::pair<std::string, NoiseSpec>> gpuPaths = {{"GPU analytic", run.withMode(Mode::Direct, Precision::Float)}};
        if (tableHash) gpuPaths.push_back({"GPU table r=16", run.withMode(Mode::Table, Precision::Float, 16)});
        for (const auto& [name, ns] : gpuPaths) {
            gpu::GpuNoise g(gl, ns, run.fs, run.dims);
            std::vector<double> out = g.evalPoints(run.pts.data(), run.n);  // warm-up: shader compile, texture upload
            // Process CPU time of the whole call (upload, draw, read-back): llvmpipe's threads included.
            const double t = medianSeconds([&] { out = g.evalPoints(run.pts.data(), run.n); }, run.reps);
            run.addRow(name,
                       std::string(ns.mode == Mode::Table ? "RGBA32F texture, GL_REPEAT + GL_LINEAR" : "GLSL twin computed in the shader") +
                           ", transform feedback, " + gl.info().renderer + " (LP_NUM_THREADS=" +
                           (std::getenv("LP_NUM_THREADS") ? std::getenv("LP_NUM_THREADS") : "?") + "); CPU time of upload, draw and read-back",
                       ref.octavesEvaluated(), out, t);
        }
    } catch (const std::exception& e) {
        run.rep.notes.push_back(std::string("GPU rows left out: ") + e.what());
    }
#else
    (void)ref;
    (void)tableHash;
    run.rep.notes.push_back("GPU rows left out: this build has no gpu/ (VOXNOISE_BUILD_GPU=OFF)");
#endif
}

/// The float batch with the band limit on (the fill's setting for this voxel size), in half-float
/// storage (what --half writes), and with fewer octaves (the first octaves keep their weights,
/// rescaled to the full sum's normalisation).
void reducedRows(AccuracyRun& run, const Fractal& ref, const Fractal& fdirect)
{
    const volumes::Scene& scene = run.opt.scene;
    const int dims = run.dims;
    {
        FractalSpec bandLimited = scene.fractal;
        bandLimited.footprint = scene.voxelSize * scene.frequency;
        const Fractal f(run.withMode(Mode::Direct, Precision::Float), bandLimited, dims);
        const double t = run.batchPath(f);
        run.addRow("band limit on", "float batch with footprint voxelSize x frequency = " + num(bandLimited.footprint) + ": " +
                                        std::to_string(f.octavesEvaluated()) + " of " + std::to_string(f.octavesRequested()) +
                                        " octaves evaluated (band limit off = the float batch row)",
                   f.octavesEvaluated(), run.v, t);
    }
    {
        std::vector<float> halfOut(run.n);
        const double t = medianSeconds(
            [&] {
                noise::evalGrid(fdirect, run.grid, run.buf.data());
                for (size_t i = 0; i < run.n; ++i) halfOut[i] = float(Imath::half(run.buf[i]));
            },
            run.reps);
        for (size_t i = 0; i < run.n; ++i) run.v[i] = double(halfOut[i]);
        run.addRow("half storage", "float batch rounded through Imath::half (16-bit storage, as outputs/half)",
                   fdirect.octavesEvaluated(), run.v, t);
    }
    const FractalSpec& fs = run.fs;
    for (int cut : {2, 4}) {
        FractalSpec c = fs;
        c.octaves = fs.octaves - cut;
        if (c.octaves < 1 || scene.fractal.kind == noise::FractalKind::None) continue;
        const Fractal f(run.withMode(Mode::Direct, Precision::Float), c, dims);
        const double ratio = ref.octaveWeight(0) / f.octaveWeight(0);
        const double t = run.batchPath(f);
        for (double& x : run.v) x *= ratio;
        run.addRow("octaves " + num(c.octaves), "float batch with " + num(c.octaves) + " of " + num(fs.octaves) +
                                                    " octaves (same weights as the full sum)",
                   f.octavesEvaluated(), run.v, t);
    }
}

}  // namespace

AccuracyReport runAccuracy(const AccuracyOptions& opt)
{
    AccuracyReport rep;
    AccuracyRun run(opt, rep);
    run.reps = opt.quick ? 3 : 7;
    run.dims = opt.scene.noiseDims();
    setUpPoints(run);
    run.base = opt.scene.noise;
    run.base.mode = Mode::Direct;
    run.fs = opt.scene.fractal;
    run.fs.footprint = 0;  // the reference has every octave
    run.refValues.resize(run.n);
    run.buf.resize(run.n);
    run.v.resize(run.n);

    // Reference: double, direct, every octave.
    const Fractal ref(run.withMode(Mode::Direct, Precision::Double), run.fs, run.dims);
    {
        const double t = run.scalarPath(ref, run.refValues);
        run.addRow("double direct", "reference: double, direct, scalar point evaluator, every octave", ref.octavesEvaluated(),
                   run.refValues, t);
        rep.rows.back().reference = true;
    }
    const Fractal fdirect(run.withMode(Mode::Direct, Precision::Float), run.fs, run.dims);
    floatRows(run, fdirect);
    const bool tableHash = modeRows(run);
    gpuRows(run, ref, tableHash);
    reducedRows(run, ref, fdirect);
    markPareto(rep.rows);
    rep.notes.push_back(std::string("times: median of ") + std::to_string(run.reps) +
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
