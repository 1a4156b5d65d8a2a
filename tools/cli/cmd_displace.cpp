/// @file cmd_displace.cpp  `voxnoise displace`: vertex path, volume path, EXR displacement map.
#include "command.h"

#include <voxnoise/io/error.h>

#include <voxnoise/io/mesh.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/scene.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

namespace voxnoise::tools {

namespace {

struct Options {
    std::string scene, mesh, output, frames, vdb, map, mapSize = "1024x1024", up;
    double amplitude = 0, voxelSize = 0, extent = 0, foldWarn = 0.01;
    int subdivideLevels = 0;
    bool volume = false, tileable = false, keepHardEdges = false;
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

volumes::UpAxis parseUp(const std::string& up, const std::string& mesh)
{
    if (up.empty()) return volumes::conventionalUpAxis(mesh);
    if (up == "y" || up == "Y") return volumes::UpAxis::Y;
    if (up == "z" || up == "Z") return volumes::UpAxis::Z;
    throw BadInput("--up must be y or z, got '" + up + "'");
}

/// Mean edge length, world units.
double meanEdge(const volumes::TriMesh& m)
{
    double sum = 0;
    for (const auto& t : m.triangles)
        for (int c = 0; c < 3; ++c) {
            const auto& a = m.points[t[size_t(c)]];
            const auto& b = m.points[t[size_t((c + 1) % 3)]];
            sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        }
    return m.triangles.empty() ? 0 : sum / (3.0 * double(m.triangles.size()));
}

/// What to try next against fold-overs, given what this run already used.  Folds come from
/// triangles that are coarse against the noise (its features are about 1 / frequency across), or
/// from an amplitude large against the surface's curvature; the volume path has neither limit.
std::string foldAdvice(const Options& o, const volumes::TriMesh& base, double amp, double frequency)
{
    std::ostringstream a;
    const double edge = meanEdge(base), feature = frequency > 0 ? 1.0 / frequency : 0;
    a << "try ";
    // Subdividing helps while an edge is more than a tenth of a noise feature, and the limit allows it.
    if (o.subdivideLevels < 6 && feature > 0 && edge > 0.1 * feature) {
        const int next = std::min(6, o.subdivideLevels + (edge > 0.4 * feature ? 2 : 1));
        a << "--subdivide " << next << " (triangle edges average " << edge << ", noise features are about " << feature
          << " across), or ";
    }
    a << "a smaller --amplitude (now " << amp << "; e.g. " << amp / 2 << "), or the volume path (--volume), which cannot fold";
    return a.str();
}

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
    // Everything below works in the scene's Z-up frame (the noise is sampled there); the output is
    // turned back into the input's frame.
    const volumes::UpAxis up = parseUp(o.up, o.mesh);
    volumes::toSceneFrame(base, up);
    if (o.subdivideLevels > 0) volumes::subdivide(base, o.subdivideLevels);
    const double amp = o.amplitude > 0 ? o.amplitude : 0.05 * diagonal(base);
    for (int frame = first; frame <= last; ++frame) {
        const auto disp = volumes::Displacement::fromScene(scene, amp, frame);
        const std::string out = framed(o.output, frame);
        if (o.volume) {
            const double vs = o.voxelSize > 0 ? o.voxelSize : std::max(diagonal(base) / 128.0, amp / 60.0);
            auto r = volumes::displaceThroughVolume(base, disp, vs, o.vdb.empty() ? "" : framed(o.vdb, frame));
            volumes::fromSceneFrame(r.mesh, up);
            io::writeMesh(r.mesh, out);
            std::cout << "frame " << frame << ": volume path, voxel " << vs << ", band " << r.halfWidth << " voxels, "
                      << r.activeVoxels << " active voxels; |grad phi| before rebuild " << r.gradMinBefore << " .. "
                      << r.gradMaxBefore << ", after " << r.gradMinAfter << " .. " << r.gradMaxAfter << "; "
                      << r.mesh.triangles.size() << " triangles, " << volumes::countNonManifoldEdges(r.mesh)
                      << " non-manifold edges -> " << out << "\n";
        } else {
            volumes::TriMesh moved = base;
            volumes::VertexDisplaceStats st;
            volumes::displaceVertices(moved, disp, &st, o.keepHardEdges);
            const uint64_t folds = volumes::countFoldOvers(base, moved);
            volumes::fromSceneFrame(moved, up);
            io::writeMesh(moved, out);
            std::cout << "frame " << frame << ": " << st.positions << " positions (" << moved.points.size()
                      << " vertices: UV seams and split normals share them) moved by " << st.dMin << " .. " << st.dMax
                      << " (amplitude " << amp << "; noise " << st.noiseSeconds << " s), " << folds << " of "
                      << moved.triangles.size() << " triangles fold over -> " << out << "\n";
            if (double(folds) > o.foldWarn * double(moved.triangles.size()))
                std::cerr << "voxnoise displace: warning: " << folds << " triangles ("
                          << 100.0 * double(folds) / double(moved.triangles.size()) << "%) flipped; "
                          << foldAdvice(o, base, amp, scene.frequency) << "\n";
        }
    }
    return 0;
}

/// A missing input mesh is bad input (exit 2), whichever reader would have met it first.
void requireMesh(const std::string& path)
{
    if (path.empty()) return;
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        std::fclose(f);
        return;
    }
    const int err = errno;
    if (err == ENOENT) throw io::InputError(io::fileMessage(path, "no such file (mesh, --mesh)"));
    throw io::InputError(io::fileMessage(path, "cannot read the mesh (--mesh)", err));
}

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
    sub.add_option("--up", o->up,
                   "y or z: the input's up axis (default by format: y for .obj, .gltf, .glb, .fbx, as Blender's OBJ exporter "
                   "writes; z for .ply and .stl, as Blender's PLY and STL exporters write). The noise is sampled in the "
                   "scene's z-up frame; the output is written in the input's frame");
    sub.add_flag("--keep-hard-edges", o->keepHardEdges,
                 "Vertex path: where the input's normals differ at one position (a hard edge, flat shading), keep them "
                 "apart: each vertex's normal from its own faces (default: smooth normals, one per position)");
    sub.add_option("--foldover-warn", o->foldWarn, "Warn when more than this fraction of triangles flips")->capture_default_str();
    sub.footer("Vertex path: vertices at one position (the two sides of a UV seam or of a hard edge) move as one point,\n"
               "along the corner-angle-weighted normal of all faces around it, so no seam opens. The output keeps the\n"
               "vertices, the file's faces (quads and n-gons stay what they were in OBJ and PLY; STL holds triangles;\n"
               "--subdivide makes triangles) and UVs, and gets smooth normals of the moved surface (hard edges are\n"
               "smoothed unless --keep-hard-edges).");
    return [o] {
        requireMesh(o->mesh);
        return run(*o);
    };
}

}  // namespace

CommandSetup displaceCommand() { return setupDisplace; }

}  // namespace voxnoise::tools
