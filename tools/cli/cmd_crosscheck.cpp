/// @file cmd_crosscheck.cpp  `voxnoise crosscheck`: GPU (OSMesa) noise and displacement against the CPU.
///
/// Prints the table of pairs, optionally writes it as JSON and renders the displaced mesh as PNG;
/// exits 1 when a pair exceeds its tolerance, 2 for bad input.  gpu/README.md explains the pairs.
#include "command.h"

#include <voxnoise/gpu/context.h>
#include <voxnoise/gpu/crosscheck.h>
#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/io/mesh.h>

#ifdef VOXNOISE_HAVE_VOLUMES
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>
#endif

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <chrono>
#include <cstdio>

namespace voxnoise::tools {

namespace {
struct CrosscheckOptions {
    std::string scene, mesh, shape = "sphere", json, png, hash = "bbs61", fractal = "fbm", vdb;
    double vdbVoxel = 0;
    int tableRes = 16, dims = 3, imageSize = 512, frame = 0;
    size_t vertices = 20000;
    double scale = 2.0, time = 0.0, amplitude = 0.15, octaves = 5.0, lacunarity = 2.0, gain = 0.5;
};
#ifdef VOXNOISE_HAVE_VOLUMES
/// The pair the GPU module cannot make on its own: the displacement stored in a VDB grid filled by
/// volumes/ over the mesh's bounding box, sampled trilinearly at the vertices, against the GPU.
void addVdbPair(gpu::CrosscheckReport& rep, const gpu::CrosscheckConfig& cfg, double voxelIn, const std::string& vdbOut)
{
    volumes::Displacement d;
    d.noise = cfg.noise;
    d.noise.mode = noise::Mode::Direct;
    d.noise.precision = noise::Precision::Double;
    d.fractal = cfg.fractal;
    d.frequency = cfg.scale;
    d.offset = cfg.offset;
    d.amplitude = double(cfg.amplitude);
    d.animated = cfg.dims == 4;
    d.w = cfg.time;
    const size_t n = rep.basePositions.size() / 3;
    std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    for (size_t i = 0; i < n; ++i)
        for (size_t a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], rep.basePositions[3 * i + a]);
            hi[a] = std::max(hi[a], rep.basePositions[3 * i + a]);
        }
    double extent = 0;
    for (size_t a = 0; a < 3; ++a) extent = std::max(extent, hi[a] - lo[a]);
    const double h = voxelIn > 0 ? voxelIn : extent / 128.0;
    const auto t0 = std::chrono::steady_clock::now();
    const volumes::DisplacementVolume vol(d, lo, hi, h);
    const auto t1 = std::chrono::steady_clock::now();
    std::vector<double> vdbVals(n), gpuDisp(n);
    vol.sample(rep.basePositions.data(), n, vdbVals.data());
    const auto t2 = std::chrono::steady_clock::now();
    for (size_t i = 0; i < n; ++i) gpuDisp[i] = double(cfg.amplitude) * rep.gpuValues[i];
    // Tolerance: trilinear interpolation of d errs by at most (h^2 / 8) sum_a max|d_aa| over the cell
    // (the product-rule bound of tensor linear interpolation); d_aa is estimated at each vertex by
    // central differences of step h and doubled for the cell's maximum, plus the GPU path's own
    // tolerance (x amplitude) and the float storage of the voxels.
    const noise::Fractal f = d.makeFractal();
    // Per vertex: p, then p +- h on each axis, through the batch point path in one call.
    std::vector<std::array<double, 3>> stencil(7 * n);
    for (size_t i = 0; i < n; ++i) {
        const std::array<double, 3> p{rep.basePositions[3 * i], rep.basePositions[3 * i + 1], rep.basePositions[3 * i + 2]};
        stencil[7 * i] = p;
        for (size_t a = 0; a < 3; ++a) {
            auto q = p, r = p;
            q[a] += h;
            r[a] -= h;
            stencil[7 * i + 1 + 2 * a] = q;
            stencil[7 * i + 2 + 2 * a] = r;
        }
    }
    std::vector<double> dv(stencil.size());
    d.atPoints(stencil.data(), stencil.size(), f, dv.data());
    double curvature = 0;
    for (size_t i = 0; i < n; ++i) {
        const double c = dv[7 * i];
        double sum = 0;
        for (size_t a = 0; a < 3; ++a)
            sum += std::fabs(dv[7 * i + 1 + 2 * a] - 2 * c + dv[7 * i + 2 + 2 * a]) / (h * h);
        curvature = std::max(curvature, sum);
    }
    const double bound = f.amplitudeBound() * std::fabs(double(cfg.amplitude));
    const double gpuTol = bound * (rep.tablePaths ? gpu::toleranceTable(cfg.noise, cfg.dims) : gpu::toleranceFloat(cfg.dims));
    const double tol = 2.0 * h * h / 8.0 * curvature + gpuTol + 2.0 * bound * std::ldexp(1.0, -24);
    gpu::PairStats pair = gpu::comparePair("vdb-trilinear", rep.gpuValuesPath + "-displacement", vdbVals, gpuDisp, tol,
                                           "2 (h^2/8) max sum|d_aa| (trilinear) + the GPU path's tolerance x amplitude");
    rep.pairs.push_back(pair);
    rep.nsPerVertex["vdb-trilinear"] = std::chrono::duration<double, std::nano>(t2 - t1).count() / double(n);
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "VDB pair: %llu voxels of %.4g filled in %.3f s; max abs %.3g = %.3g voxel sizes, rms %.3g = %.3g voxel sizes",
                  static_cast<unsigned long long>(vol.voxels()), h, std::chrono::duration<double>(t1 - t0).count(),
                  pair.maxAbs, pair.maxAbs / h, pair.rms, pair.rms / h);
    rep.notes.push_back(buf);
    if (!vdbOut.empty()) vol.write(vdbOut);
}
#endif

}  // namespace

CommandSetup crosscheckCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto o = std::make_shared<CrosscheckOptions>();
        sub.add_option("scene", o->scene,
                       "Scene JSON (as for `voxnoise cloud`): its noise, fractal, frequency, seed offset and, when "
                       "animated, the w of --frame; needs the volumes module. Without it: the built-in scene below");
        sub.add_option("--frame", o->frame, "Frame of an animated SCENE (default: its first frame)");
        sub.add_option("--mesh", o->mesh, "Mesh to displace instead of a generated shape (.obj, .ply, .stl, .gltf, ...)");
        sub.add_option("--shape", o->shape, "Generated mesh: sphere or plane")->capture_default_str();
        sub.add_option("--vertices", o->vertices, "About this many vertices for the generated mesh")->capture_default_str();
        sub.add_option("--table-res", o->tableRes, "Texels per lattice unit of the noise texture (1-256)")->capture_default_str();
        sub.add_option("--hash", o->hash, noise::hashNames() + " (a hash with no period has no table: analytic paths only; periodic: " + noise::hashNames(true) + ")")->capture_default_str();
        sub.add_option("--dims", o->dims, "3, or 4 with w = --time")->capture_default_str();
        sub.add_option("--time", o->time, "The w coordinate of 4D noise")->capture_default_str();
        sub.add_option("--frequency", o->scale, "Noise point = vertex position * frequency")->capture_default_str();
        sub.add_option("--amplitude", o->amplitude, "Displacement = amplitude * fbm along the normal")->capture_default_str();
        sub.add_option("--fractal", o->fractal, "none, fbm, turbulence or ridged")->capture_default_str();
        sub.add_option("--octaves", o->octaves, "Octaves (may be fractional)")->capture_default_str();
        sub.add_option("--lacunarity", o->lacunarity, "Frequency ratio between octaves")->capture_default_str();
        sub.add_option("--gain", o->gain, "Amplitude ratio between octaves")->capture_default_str();
        sub.add_option("--json", o->json, "Write the pairs and timings as JSON to this file");
        sub.add_option("--vdb-voxel", o->vdbVoxel, "Voxel size of the VDB displacement grid (default: mesh extent / 128)");
        sub.add_option("--vdb", o->vdb, "Also write the VDB displacement grid ('displacement') here");
        sub.add_option("--png", o->png, "Render the displaced, lit mesh (GPU table path) to this PNG");
        sub.add_option("--image-size", o->imageSize, "PNG width and height in pixels")->capture_default_str();
        sub.footer("Pairs: gpu-analytic vs cpu-float, gpu-analytic vs cpu-double, cpu-float vs cpu-double,\n"
                   "gpu-table vs cpu-table (the CPU emulation of GL_LINEAR), gpu-table vs cpu-double, and the\n"
                   "displaced positions. Exit 1 if any pair exceeds its tolerance (see gpu/README.md).");
        return [o, &sub]() -> int {
            gpu::CrosscheckConfig cfg;
            if (!o->mesh.empty())
                for (const char* opt : {"--shape", "--vertices"})
                    if (sub.count(opt)) throw UsageError(std::string(opt) + " applies to the generated meshes, not to --mesh");
            auto hash = noise::parseHash(o->hash);
            if (!hash) throw UsageError("unknown hash '" + o->hash + "'; choose one of: " + noise::hashNames());
            cfg.noise.hash = *hash;
            if (o->tableRes < 1 || o->tableRes > 256)
                throw UsageError("--table-res must be 1 to 256 texels per unit, got " + std::to_string(o->tableRes));
            cfg.noise.tableRes = o->tableRes;
            auto kind = noise::parseFractal(o->fractal);
            if (!kind) throw UsageError("unknown fractal '" + o->fractal + "'; choose none, fbm, turbulence or ridged");
            cfg.fractal.kind = *kind;
            cfg.fractal.octaves = o->octaves;
            cfg.fractal.lacunarity = o->lacunarity;
            cfg.fractal.gain = o->gain;
            if (o->dims != 3 && o->dims != 4) throw UsageError("--dims must be 3 or 4, got " + std::to_string(o->dims));
            cfg.dims = o->dims;
            if (!std::isfinite(o->scale) || o->scale <= 0) throw UsageError("--frequency must be finite and > 0");
            if (!std::isfinite(o->time)) throw UsageError("--time must be finite");
            if (!std::isfinite(o->amplitude) || std::fabs(o->amplitude) > 1e6) throw UsageError("--amplitude must be finite");
            if (o->imageSize < 16 || o->imageSize > 8192) throw UsageError("--image-size must be 16 to 8192");
            cfg.scale = o->scale;
            cfg.time = o->time;
            cfg.amplitude = float(o->amplitude);
            cfg.shape = o->shape;
            cfg.meshFile = o->mesh;
            if (!o->mesh.empty()) {
                try {
                    cfg.meshData = std::make_shared<const voxnoise::io::Mesh>(voxnoise::io::readMesh(o->mesh));
                } catch (const voxnoise::io::InputError& e) {
                    throw UsageError(e.what());
                }
            }
            cfg.vertices = o->vertices;
            cfg.pngPath = o->png;
            cfg.imageSize = o->imageSize;
            if (!o->scene.empty()) {
#ifdef VOXNOISE_HAVE_VOLUMES
                for (const char* opt : {"--hash", "--dims", "--time", "--frequency", "--fractal", "--octaves", "--lacunarity",
                                        "--gain"})
                    if (sub.count(opt))
                        throw UsageError(std::string(opt) + " conflicts with SCENE: the scene sets the noise (only "
                                         "--table-res, --amplitude, --frame and the mesh options apply)");
                volumes::Scene sc;
                try {
                    sc = volumes::loadSceneFile(o->scene);
                } catch (const volumes::SceneError& e) {
                    throw UsageError(e.what());
                }
                const int frame = sub.count("--frame") ? o->frame : sc.frameStart;
                const volumes::Displacement d = volumes::Displacement::fromScene(sc, o->amplitude, frame);
                if (d.noise.variant != noise::Variant::Modified)
                    throw UsageError(std::string("the GPU has GLSL twins of modified noise only; the scene uses '") +
                                     noise::toString(d.noise.variant) + "'");
                const int res = cfg.noise.tableRes;
                cfg.noise = d.noise;
                cfg.noise.tableRes = sub.count("--table-res") ? res : d.noise.tableRes;
                cfg.fractal = d.fractal;
                cfg.scale = d.frequency;
                cfg.offset = d.offset;
                cfg.dims = d.animated ? 4 : 3;
                cfg.time = d.w;
                cfg.scene = o->scene + (d.animated ? ", frame " + std::to_string(frame) : std::string());
#else
                throw UsageError("scene files need the volumes module (voxnoise::volumes), which this build lacks; run "
                                 "without SCENE for the built-in scene");
#endif
            }
            try {
                noise::validate(cfg.fractal, cfg.noise);
            } catch (const std::invalid_argument& e) {
                throw UsageError(e.what());
            }
            gpu::CrosscheckReport rep;
            try {
                gpu::GlContext ctx;
                rep = gpu::runCrosscheck(ctx, cfg);
            } catch (const std::invalid_argument& e) {
                throw UsageError(e.what());
            } catch (const gpu::GlError& e) {
                throw UsageError(std::string("GPU: ") + e.what(), kExitFailure);
            } catch (const io::IoError& e) {  // the --png file: exit 1, not bad input
                throw UsageError(e.what(), kExitFailure);
            } catch (const std::runtime_error& e) {
                throw UsageError(e.what());
            }
#ifdef VOXNOISE_HAVE_VOLUMES
            if (!std::isfinite(o->vdbVoxel) || o->vdbVoxel < 0) throw UsageError("--vdb-voxel must be finite and > 0");
            addVdbPair(rep, cfg, o->vdbVoxel, o->vdb);
#else
            rep.notes.push_back("the VDB displacement-grid pair needs the volumes module, which this build lacks");
#endif
            std::cout << gpu::reportText(rep);
            if (!o->json.empty()) {
                try {
                    io::writeFileAtomically(o->json, gpu::reportJson(rep));
                } catch (const io::IoError& e) {
                    throw UsageError(std::string("--json: ") + e.what(), kExitFailure);
                }
            }
            if (!o->png.empty()) std::cout << "wrote " << o->png << "\n";
            return rep.pass() ? kExitOk : kExitFailure;
        };
    };
}

}  // namespace voxnoise::tools
