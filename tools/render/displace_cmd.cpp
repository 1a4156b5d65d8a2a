/// @file displace_cmd.cpp  `voxnoise displace`: vertex path, volume path, EXR displacement map.
#include "displace_cmd.h"

#include <voxnoise/io/mesh.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace voxnoise::render {

namespace {

struct Options {
    std::string scene, mesh, output, frames, vdb, map, mapSize = "1024x1024";
    double amplitude = 0, voxelSize = 0, extent = 0, foldWarn = 0.01;
    int subdivideLevels = 0;
    bool volume = false, tileable = false;
};

struct BadInput : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

volumes::Scene loadScene(const std::string& path)
{
    try {
        return volumes::loadSceneFile(path);
    } catch (const volumes::SceneError& e) {
        throw BadInput(e.what());
    }
}

double diagonal(const volumes::TriMesh& m)
{
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const auto& p : m.points)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], p[size_t(a)]);
            hi[a] = std::max(hi[a], p[size_t(a)]);
        }
    return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

std::string framed(const std::string& pattern, int frame) { return volumes::framePath(pattern, frame); }

int run(const Options& o)
{
    if (!std::isfinite(o.amplitude) || o.amplitude < 0) throw BadInput("--amplitude must be finite and >= 0");
    if (!std::isfinite(o.voxelSize) || o.voxelSize < 0) throw BadInput("--voxel-size must be finite and > 0");
    if (!std::isfinite(o.foldWarn) || o.foldWarn < 0 || o.foldWarn > 1) throw BadInput("--foldover-warn must be in [0, 1]");
    if (o.subdivideLevels < 0 || o.subdivideLevels > 6) throw BadInput("--subdivide must be 0 to 6 (each level x4 triangles)");
    if (o.mesh.empty() && o.map.empty()) throw BadInput("give --mesh IN -o OUT, or --map OUT.exr (or both)");
    const volumes::Scene scene = loadScene(o.scene);
    int first = scene.frameStart, last = scene.frameStart;
    if (!o.frames.empty()) {
        if (std::sscanf(o.frames.c_str(), "%d-%d", &first, &last) != 2) {
            if (std::sscanf(o.frames.c_str(), "%d", &first) != 1) throw BadInput("--frames must be A-B or A, got '" + o.frames + "'");
            last = first;
        }
        if (first > last) throw BadInput("--frames " + o.frames + ": the first frame is after the last");
        if (!scene.animated() && first != last)
            throw BadInput("--frames gives several frames but the scene is static (animation/evolution is 0)");
    }
    if (!o.map.empty()) {
        int w = 0, h = 0;
        if (std::sscanf(o.mapSize.c_str(), "%dx%d", &w, &h) != 2) throw BadInput("--map-size must be WxH, got '" + o.mapSize + "'");
        const double extent = o.extent > 0 ? o.extent : 1.0 / scene.frequency * 4;
        const double amp = o.amplitude > 0 ? o.amplitude : 1.0;
        const auto disp = volumes::Displacement::fromScene(scene, amp, first);
        volumes::writeDisplacementMap(disp, extent, w, h, o.tileable, o.map);
        std::cout << "map " << w << "x" << h << " over " << extent << " x " << extent << " world units"
                  << (o.tileable ? ", tileable" : "") << " -> " << o.map << "\n";
    }
    if (o.mesh.empty()) return 0;
    if (o.output.empty()) throw BadInput("give the output mesh with -o OUT.{obj,ply,stl}");
    if (!io::isWritableMeshPath(o.output)) throw BadInput("-o '" + o.output + "' must end in .obj, .ply or .stl");
    if (first != last && o.output.find('#') == std::string::npos)
        throw BadInput("several frames need an output pattern with #### for the frame, e.g. out/rock_####.obj");
    volumes::TriMesh base = io::readMesh(o.mesh);
    if (base.skippedPrimitives)
        std::cerr << "voxnoise displace: warning: '" << o.mesh << "': " << base.skippedPrimitives
                  << " points or line segments are not triangles and are left out\n";
    if (o.subdivideLevels > 0) volumes::subdivide(base, o.subdivideLevels);
    const double amp = o.amplitude > 0 ? o.amplitude : 0.05 * diagonal(base);
    for (int frame = first; frame <= last; ++frame) {
        const auto disp = volumes::Displacement::fromScene(scene, amp, frame);
        const std::string out = framed(o.output, frame);
        if (o.volume) {
            const double vs = o.voxelSize > 0 ? o.voxelSize : std::max(diagonal(base) / 128.0, amp / 60.0);
            const auto r = volumes::displaceThroughVolume(base, disp, vs, o.vdb.empty() ? "" : framed(o.vdb, frame));
            io::writeMesh(r.mesh, out);
            std::cout << "frame " << frame << ": volume path, voxel " << vs << ", band " << r.halfWidth << " voxels, "
                      << r.activeVoxels << " active voxels; |grad phi| before rebuild " << r.gradMinBefore << " .. "
                      << r.gradMaxBefore << ", after " << r.gradMinAfter << " .. " << r.gradMaxAfter << "; "
                      << r.mesh.triangles.size() << " triangles, " << volumes::countNonManifoldEdges(r.mesh)
                      << " non-manifold edges -> " << out << "\n";
        } else {
            volumes::TriMesh moved = base;
            const auto d = volumes::displaceVertices(moved, disp);
            const uint64_t folds = volumes::countFoldOvers(base, moved);
            double dmin = d.empty() ? 0 : d[0], dmax = dmin;
            for (double v : d) {
                dmin = std::min(dmin, v);
                dmax = std::max(dmax, v);
            }
            io::writeMesh(moved, out);
            std::cout << "frame " << frame << ": " << moved.points.size() << " vertices moved by " << dmin << " .. " << dmax
                      << " (amplitude " << amp << "), " << folds << " of " << moved.triangles.size()
                      << " triangles fold over -> " << out << "\n";
            if (double(folds) > o.foldWarn * double(moved.triangles.size()))
                std::cerr << "voxnoise displace: warning: " << folds << " triangles ("
                          << 100.0 * double(folds) / double(moved.triangles.size())
                          << "%) flipped; subdivide first (--subdivide 2) or use the volume path (--volume)\n";
        }
    }
    return 0;
}

}  // namespace

std::function<int()> setupDisplace(CLI::App& sub)
{
    auto o = std::make_shared<Options>();
    sub.add_option("scene", o->scene, "Scene JSON whose noise, fractal, frequency and seed are used (default: the default cloud's)");
    sub.add_option("--mesh", o->mesh, "Input mesh .obj, .ply or .stl (or .gltf, .glb, .fbx: what Assimp reads); its UVs are kept");
    sub.add_option("-o,--output", o->output, "Output mesh .obj, .ply or .stl (#### for the frame with --frames)");
    sub.add_option("--amplitude", o->amplitude, "Displacement amplitude in world units (default 5% of the mesh diagonal)");
    sub.add_option("--subdivide", o->subdivideLevels, "Split each triangle into 4 this many times first (0-6)")->capture_default_str();
    sub.add_option("--frames", o->frames, "A-B: one mesh per frame of an animated (4D) scene");
    sub.add_flag("--volume", o->volume, "Large amplitudes: mesh -> level set - displacement -> rebuilt distance field -> mesh");
    sub.add_option("--voxel-size", o->voxelSize, "Voxel size of the volume path (default max(diagonal/128, amplitude/60))");
    sub.add_option("--vdb", o->vdb, "With --volume: also write the level set ('surface') and a fog ('density') here");
    sub.add_option("--map", o->map, "Write a 32-bit float EXR displacement map over the xy square [0, extent]^2");
    sub.add_option("--map-size", o->mapSize, "Map size WxH")->capture_default_str();
    sub.add_option("--extent", o->extent, "Map side in world units (default 4 / frequency)");
    sub.add_flag("--tileable", o->tileable, "Make the map tile seamlessly (periodic noise; extent x frequency must be whole)");
    sub.add_option("--foldover-warn", o->foldWarn, "Warn when more than this fraction of triangles flips")->capture_default_str();
    return [o] { return run(*o); };
}

}  // namespace voxnoise::render
