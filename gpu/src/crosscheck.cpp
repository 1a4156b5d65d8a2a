/// @file crosscheck.cpp  The CPU/GPU cross-check: mesh, paths, pairs, tolerances and the report.
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/gpu/png.h>
#include <voxnoise/gpu/render.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace voxnoise::gpu {

namespace {

double now()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

PairStats comparePair(const std::string& a, const std::string& b, const std::vector<double>& va,
                      const std::vector<double>& vb, double tolerance, const std::string& why)
{
    if (va.size() != vb.size()) throw std::logic_error("comparePair: " + a + " and " + b + " differ in length");
    PairStats s;
    s.a = a;
    s.b = b;
    s.count = va.size();
    s.tolerance = tolerance;
    s.why = why;
    bool finite = true;
    double sum2 = 0;
    for (size_t i = 0; i < va.size(); ++i) {
        const double d = std::fabs(va[i] - vb[i]);
        if (!std::isfinite(d)) {
            finite = false;
            continue;
        }
        if (d > s.maxAbs) {
            s.maxAbs = d;
            s.worst = i;
        }
        sum2 += d * d;
        s.maxRel = std::max(s.maxRel, d / std::max(std::fabs(vb[i]), kRelFloor));
    }
    s.rms = va.empty() ? 0 : std::sqrt(sum2 / double(va.size()));
    s.pass = finite && s.maxAbs <= tolerance;
    return s;
}

// ---- Tolerances (gpu/README.md, "Tolerances", has the derivations and the measurements) ----

double toleranceFloat(int dims)
{
    // Float kernel against double: a few float roundings of values |raw| <= n/2 in a chain of about
    // 10 n operations; measured up to 7.0e-7 (`voxnoise crosscheck --vertices 200000`, 3D fBm);
    // 2e-6 is the spec's own "float path" bound for factored == direct.
    (void)dims;
    return 2e-6;
}

double toleranceAnalytic(int dims)
{
    // Same operations in the same order on both sides (lattice split in double, kernel in float
    // without contraction, sum in double), so llvmpipe gives the CPU's bits; the allowance is for
    // a driver that fuses a*b+c into one FMA despite `precise` (a few float ulps of values <= 1).
    (void)dims;
    return 1e-6;
}

double toleranceFilter(const noise::NoiseSpec& noise, int dims)
{
    // GL_LINEAR on llvmpipe blends RGBA32F texels with float weights (no 8-bit weights: the
    // measured error does not shrink with r), but the texel position comes from a float texture
    // coordinate s = (X r + f r) / W, X r < W = R r: s W - 0.5 carries float's 24 bits at
    // magnitude W, i.e. about W 2^-24 texels, and a texel step changes the value by about
    // slope / r, so the error is a small multiple of R 2^-24, independent of r.  Measured worst
    // (200,000 random points per case, r = 4, 16, 32, 2D-4D, bbs61 and perm289): 3.9 R 2^-24;
    // the tolerance is twice that, plus the float kernel's own rounding.
    (void)dims;
    const double R = double(noise::hashPeriod(noise.hash));
    return 8.0 * R * std::ldexp(1.0, -24) + 1e-6;
}

double toleranceTable(const noise::NoiseSpec& noise, int dims)
{
    // Bilinear reconstruction of the C^2 functions T, Gz, Gw from samples at spacing h = 1/r errs
    // by about h^2 / 8 (|f_xx| + |f_yy|), so the error falls as r^-2.  Measured worst times r^2
    // (same 200,000-point runs): 2D 2.26, 3D 1.65, 4D 1.24 (the 2/n scale and the blends of the
    // 3D and 4D steps average the lookups' errors).  The tolerance is twice that, plus the filter's.
    const double c = dims == 2 ? 4.5 : dims == 3 ? 3.3 : 2.5;
    const double r = double(noise.tableRes);
    return c / (r * r) + toleranceFilter(noise, dims);
}

bool CrosscheckReport::pass() const
{
    for (const auto& p : pairs)
        if (!p.pass) return false;
    return !pairs.empty();
}

CrosscheckReport runCrosscheck(GlContext& ctx, const CrosscheckConfig& cfg)
{
    if (cfg.dims != 3 && cfg.dims != 4)
        throw std::invalid_argument("the cross-check displaces a mesh with 3D noise or 4D noise (w = time), not " +
                                    std::to_string(cfg.dims) + "D");
    if (!std::isfinite(cfg.scale) || cfg.scale <= 0) throw std::invalid_argument("scale must be finite and > 0");
    if (!std::isfinite(cfg.time)) throw std::invalid_argument("time must be finite");
    for (double o : cfg.offset)
        if (!std::isfinite(o)) throw std::invalid_argument("offset must be finite");
    if (!std::isfinite(cfg.amplitude)) throw std::invalid_argument("amplitude must be finite");
    if (cfg.fractal.kind == noise::FractalKind::Ridged)
        throw std::invalid_argument("the cross-check's tolerances are derived for sums that are 1-Lipschitz in each "
                                    "octave (none, fbm, turbulence); ridged multiplies errors between octaves");
    CrosscheckReport rep;
    rep.gl = ctx.info();

    Mesh mesh;
    if (!cfg.meshFile.empty()) {
        mesh = fromIoMesh(cfg.meshData ? *cfg.meshData : io::readMesh(cfg.meshFile));  // InputError naming a damaged file
        rep.mesh = cfg.meshFile;
    } else {
        if (cfg.vertices < 16 || cfg.vertices > 20000000)
            throw std::invalid_argument("vertices must be 16 .. 20000000, got " + std::to_string(cfg.vertices));
        if (cfg.shape == "sphere") {
            const int rings = std::max(2, int(std::lround(std::sqrt(double(cfg.vertices) / 2.0))));
            mesh = makeSphere(rings, 2 * rings, 1.0f);
            rep.mesh = "sphere " + std::to_string(rings) + "x" + std::to_string(2 * rings);
        } else if (cfg.shape == "plane") {
            const int n = std::max(1, int(std::lround(std::sqrt(double(cfg.vertices)))) - 1);
            mesh = makePlane(n, 2.0f);
            rep.mesh = "plane " + std::to_string(n) + "x" + std::to_string(n);
        } else {
            throw std::invalid_argument("unknown shape '" + cfg.shape + "'; choose sphere or plane (or give --mesh)");
        }
    }
    const size_t n = mesh.vertexCount();
    rep.vertices = n;
    const int dims = cfg.dims;

    // The noise points, in double exactly as displace.vert forms them: dvec3(p) * scale + offset,
    // w = time + offset_w (volumes' Displacement::at does the same).
    std::vector<double> pts(n * size_t(dims));
    for (size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a)
            pts[i * size_t(dims) + size_t(a)] = double(mesh.positions[3 * i + size_t(a)]) * cfg.scale + cfg.offset[size_t(a)];
        if (dims == 4) pts[i * 4 + 3] = cfg.time + cfg.offset[3];
    }
    rep.scene = cfg.scene.empty() ? "built-in" : cfg.scene;

    rep.tablePaths = noise::hashInfo(cfg.noise.hash).periodic();
    // Each octave's error enters the sum with its weight: the tolerances of one noise evaluation
    // scale by the sum of |weights| (1 for a normalised fbm).
    const double bound = noise::Fractal(cfg.noise, cfg.fractal, dims).amplitudeBound();
    auto spec = [&](noise::Mode m, noise::Precision p) {
        noise::NoiseSpec s = cfg.noise;
        s.variant = noise::Variant::Modified;
        s.mode = m;
        s.precision = p;
        return s;
    };
    auto cpuEval = [&](const noise::NoiseSpec& s, const std::string& name) {
        const noise::Fractal f(s, cfg.fractal, dims);
        std::vector<double> out(n);
        const double t0 = now();
        f.evalPoints(pts.data(), n, out.data());
        rep.nsPerVertex[name] = (now() - t0) * 1e9 / double(n);
        return out;
    };
    const std::vector<double> cpuDouble = cpuEval(spec(noise::Mode::Direct, noise::Precision::Double), "cpu-double");
    const std::vector<double> cpuFloat = cpuEval(spec(noise::Mode::Direct, noise::Precision::Float), "cpu-float");

    GpuNoise analytic(ctx, spec(noise::Mode::Direct, noise::Precision::Float), cfg.fractal, dims, cfg.analyticOptions);
    analytic.displace(mesh, cfg.scale, cfg.time, cfg.amplitude, cfg.offset);  // warm-up: shader JIT on first draw
    const DisplaceResult gpuA = analytic.displace(mesh, cfg.scale, cfg.time, cfg.amplitude, cfg.offset);
    rep.nsPerVertex["gpu-analytic"] = gpuA.seconds * 1e9 / double(n);

    rep.pairs.push_back(comparePair("gpu-analytic", "cpu-float", gpuA.values, cpuFloat, bound * toleranceAnalytic(dims),
                                    "same operations in the same order; allowance for FMA contraction"));
    rep.pairs.push_back(comparePair("gpu-analytic", "cpu-double", gpuA.values, cpuDouble, bound * toleranceFloat(dims),
                                    "float rounding of the kernel"));
    rep.pairs.push_back(comparePair("cpu-float", "cpu-double", cpuFloat, cpuDouble, bound * toleranceFloat(dims),
                                    "float rounding of the kernel"));

    const DisplaceResult* shown = &gpuA;
    DisplaceResult gpuT;
    if (rep.tablePaths) {
        const std::vector<double> cpuTable = cpuEval(spec(noise::Mode::Table, noise::Precision::Float), "cpu-table");
        GpuNoise table(ctx, spec(noise::Mode::Table, noise::Precision::Float), cfg.fractal, dims, cfg.tableOptions);
        if (cfg.patchTable) cfg.patchTable(table);
        table.displace(mesh, cfg.scale, cfg.time, cfg.amplitude, cfg.offset);
        gpuT = table.displace(mesh, cfg.scale, cfg.time, cfg.amplitude, cfg.offset);
        rep.nsPerVertex["gpu-table"] = gpuT.seconds * 1e9 / double(n);
        const noise::NoiseSpec ts = spec(noise::Mode::Table, noise::Precision::Float);
        rep.pairs.push_back(comparePair("gpu-table", "cpu-table", gpuT.values, cpuTable, bound * toleranceFilter(ts, dims),
                                        "GL_LINEAR arithmetic: float texture coordinate at magnitude W"));
        rep.pairs.push_back(comparePair("gpu-table", "cpu-double", gpuT.values, cpuDouble, bound * toleranceTable(ts, dims),
                                        "bilinear reconstruction of the table, h^2/8 |f''|"));
        // Displaced positions, in mesh units: the CPU table value through the same float formula.
        std::vector<double> gpuPos(n * 3), cpuPos(n * 3);
        double extent = 0;
        for (float c : mesh.positions) extent = std::max(extent, std::fabs(double(c)));
        for (size_t i = 0; i < n; ++i)
            for (int a = 0; a < 3; ++a) {
                const size_t k = 3 * i + size_t(a);
                gpuPos[k] = gpuT.displaced[k];
                cpuPos[k] = double(mesh.positions[k] + mesh.normals[k] * (cfg.amplitude * float(cpuTable[i])));
            }
        rep.pairs.push_back(comparePair("gpu-table-displaced", "cpu-table-displaced", gpuPos, cpuPos,
                                        std::fabs(double(cfg.amplitude)) * bound * toleranceFilter(ts, dims) +
                                            2.0 * (extent + std::fabs(double(cfg.amplitude)) * bound) * std::ldexp(1.0, -23),
                                        "amplitude x the filter tolerance, plus float rounding of p + n a v"));
        shown = &gpuT;
    } else {
        rep.notes.push_back(std::string(noise::toString(cfg.noise.hash)) +
                            " has no period, so it has no table: only the analytic paths were compared");
    }
    rep.basePositions.assign(mesh.positions.begin(), mesh.positions.end());
    rep.gpuValues = rep.tablePaths ? gpuT.values : gpuA.values;
    rep.gpuValuesPath = rep.tablePaths ? "gpu-table" : "gpu-analytic";

    if (!cfg.pngPath.empty()) {
        const std::vector<float> normals = vertexNormals(shown->displaced, mesh.indices);
        std::vector<float> values(shown->values.begin(), shown->values.end());
        const Image img = renderMesh(ctx, shown->displaced, normals, values, mesh.indices, cfg.imageSize, cfg.imageSize);
        writePng(cfg.pngPath, img);
        rep.imageVariance = lumaVariance(img);
    }
    return rep;
}

std::string reportText(const CrosscheckReport& r)
{
    std::string out;
    char line[512];
    std::snprintf(line, sizeof line, "GL: %s | %s\nscene: %s\nmesh: %s, %zu vertices\n\n", r.gl.renderer.c_str(),
                  r.gl.version.c_str(), r.scene.c_str(), r.mesh.c_str(), r.vertices);
    out += line;
    std::snprintf(line, sizeof line, "%-20s %-20s %12s %12s %12s %12s  %s\n", "a", "b", "max_abs", "rms", "max_rel",
                  "tolerance", "pass");
    out += line;
    for (const auto& p : r.pairs) {
        std::snprintf(line, sizeof line, "%-20s %-20s %12.4g %12.4g %12.4g %12.4g  %s\n", p.a.c_str(), p.b.c_str(), p.maxAbs,
                      p.rms, p.maxRel, p.tolerance, p.pass ? "yes" : "NO");
        out += line;
    }
    out += "\ntime per vertex:\n";
    for (const auto& [k, v] : r.nsPerVertex) {
        std::snprintf(line, sizeof line, "  %-14s %10.1f ns\n", k.c_str(), v);
        out += line;
    }
    for (const auto& note : r.notes) out += "note: " + note + "\n";
    out += r.pass() ? "all pairs within tolerance\n" : "SOME PAIRS EXCEED THEIR TOLERANCE\n";
    return out;
}

std::string reportJson(const CrosscheckReport& r)
{
    nlohmann::json j;
    j["pairs"] = nlohmann::json::array();
    for (const auto& p : r.pairs)
        j["pairs"].push_back({{"a", p.a}, {"b", p.b}, {"count", p.count}, {"max_abs", p.maxAbs}, {"rms", p.rms},
                              {"max_rel", p.maxRel}, {"worst_vertex", p.worst}, {"tolerance", p.tolerance},
                              {"tolerance_why", p.why}, {"pass", p.pass}});
    nlohmann::json t;
    for (const auto& [k, v] : r.nsPerVertex) t[k + "_ns_per_vertex"] = v;
    j["timings"] = t;
    j["vertices"] = r.vertices;
    j["mesh"] = r.mesh;
    j["scene"] = r.scene;
    j["gl_renderer"] = r.gl.renderer;
    j["gl_version"] = r.gl.version;
    j["rel_floor"] = kRelFloor;
    j["notes"] = r.notes;
    if (r.imageVariance >= 0) j["image_luma_variance"] = r.imageVariance;
    j["pass"] = r.pass();
    return j.dump(2) + "\n";
}

}  // namespace voxnoise::gpu
