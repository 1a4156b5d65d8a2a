/// @file render_main.cpp  voxnoise-render: the only executable that links VTK (and so libGL).
///
/// `voxnoise render` and `voxnoise slice` run this program, because libGL and libOSMesa must
/// never share a process (docs/ENVIRONMENT.md: GL calls then silently do nothing).
#include "cycles.h"
#include "headless.h"
#include "plot.h"
#include "scene_render.h"
#include "slice.h"

#include "runner.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>
#include <voxnoise/io/mesh.h>
#include <voxnoise/version.h>
#include <voxnoise/volumes/displace.h>
#include <voxnoise/volumes/grid_io.h>
#include <voxnoise/volumes/scene.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <dirent.h>
#include <iostream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace {

using namespace voxnoise::render;
namespace volumes = voxnoise::volumes;

/// Bad input exits 2 (runner.h).
using BadInput = voxnoise::io::InputError;
using voxnoise::tools::Command;
using voxnoise::tools::CommandSetup;

/// "cloud_####.vdb" -> the existing files that match, sorted, with their frame numbers.
std::vector<std::pair<int, std::string>> expandSequence(const std::string& pattern)
{
    const size_t a = pattern.find('#');
    const size_t b = pattern.find_first_not_of('#', a);
    const size_t width = (b == std::string::npos ? pattern.size() : b) - a;
    const size_t slash = pattern.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : pattern.substr(0, slash);
    const std::string prefix = pattern.substr(slash == std::string::npos ? 0 : slash + 1, a - (slash == std::string::npos ? 0 : slash + 1));
    const std::string suffix = b == std::string::npos ? "" : pattern.substr(b);
    std::vector<std::pair<int, std::string>> out;
    DIR* d = opendir(dir.c_str());
    if (!d) throw BadInput("cannot open folder '" + dir + "' of the sequence '" + pattern + "'");
    while (dirent* e = readdir(d)) {
        const std::string name = e->d_name;
        if (name.size() != prefix.size() + width + suffix.size()) continue;
        if (name.compare(0, prefix.size(), prefix) != 0 || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
            continue;
        const std::string digits = name.substr(prefix.size(), width);
        if (!std::all_of(digits.begin(), digits.end(), ::isdigit)) continue;
        out.emplace_back(std::stoi(digits), (slash == std::string::npos ? "" : dir + "/") + name);
    }
    closedir(d);
    std::sort(out.begin(), out.end());
    if (out.empty()) throw BadInput("no files match the sequence '" + pattern + "'");
    return out;
}

std::string framed(const std::string& pattern, int frame)
{
    const size_t a = pattern.find('#');
    if (a == std::string::npos) return pattern;
    const size_t b = pattern.find_first_not_of('#', a);
    const size_t width = (b == std::string::npos ? pattern.size() : b) - a;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%0*d", int(width), frame);
    return pattern.substr(0, a) + buf + (b == std::string::npos ? "" : pattern.substr(b));
}

std::string replaceExtension(const std::string& path, const std::string& ext)
{
    const size_t dot = path.rfind('.'), slash = path.rfind('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + ext;
    return path.substr(0, dot) + ext;
}

bool haveFfmpeg() { return std::system("command -v ffmpeg >/dev/null 2>&1") == 0; }

View parseView(const std::string& size, const std::string& camera)
{
    View v;
    if (!size.empty()) {
        int w = 0, h = 0;
        char extra = 0;
        if (std::sscanf(size.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 16 || h < 16 || w > 8192 || h > 8192)
            throw BadInput("--size '" + size + "' must be WxH with 16 <= W, H <= 8192, e.g. 960x720");
        v.width = w;
        v.height = h;
    }
    if (!camera.empty()) {
        double az = 0, el = 0, dist = 0;
        const int n = std::sscanf(camera.c_str(), "%lf,%lf,%lf", &az, &el, &dist);
        if (n < 2 || !std::isfinite(az) || !std::isfinite(el) || !std::isfinite(dist) || dist < 0 || el < -90 || el > 90)
            throw BadInput("--camera '" + camera +
                           "' must be azimuth,elevation[,distance] in degrees (elevation -90..90) and world units (>= 0)");
        v.azimuth = az;
        v.elevation = el;
        v.distance = n == 3 ? dist : 0;
    }
    return v;
}

struct RenderOptions {
    std::string input, output, grid = "density", size, camera, mesh, up;
    uint64_t maxVoxels = 200ull * 200ull * 200ull;
    std::string sun, engine = "vtk", lightGrid;
    double extinction = volumes::SunLight{}.extinction;
    int samples = 32;
    bool extinctionGiven = false;
    bool noMotionBlur = false;
};

/// --sun AZIMUTH,ELEVATION (degrees; the camera's convention) and --extinction into a SunLight.
volumes::SunLight parseSun(const RenderOptions& o)
{
    volumes::SunLight sun;
    if (!o.sun.empty()) {
        double az = 0, el = 0;
        char extra = 0;
        if (std::sscanf(o.sun.c_str(), "%lf,%lf%c", &az, &el, &extra) != 2 || !std::isfinite(az) || !std::isfinite(el) || el < -90 ||
            el > 90)
            throw BadInput("--sun '" + o.sun + "' must be azimuth,elevation in degrees (elevation -90..90), e.g. 300,35");
        sun.azimuth = az;
        sun.elevation = el;
    }
    if (!(o.extinction >= 0) || !std::isfinite(o.extinction))
        throw BadInput("--extinction " + std::to_string(o.extinction) + " must be a finite number >= 0 (per metre at density 1)");
    sun.extinction = o.extinction;
    return sun;
}

int runRender(RenderOptions o, int argc, char** argv)
{
    std::string& input = o.input;
    std::string& output = o.output;
    const std::string& grid = o.grid;
    const uint64_t maxVoxels = o.maxVoxels;
    const std::string& mesh = o.mesh;
    const View view = parseView(o.size, o.camera);
    if (!mesh.empty()) {
        if (!input.empty()) throw BadInput("give either a .vdb file or --mesh, not both");
        // Read and checked before an X display is started for it (and again by the child that
        // ensureDisplay may run under xvfb-run).
        voxnoise::io::Mesh m = voxnoise::io::readMesh(mesh);
        // Turned into the render's Z-up frame, so a Y-up export stands rather than lying on its back.
        volumes::UpAxis up = volumes::conventionalUpAxis(mesh);
        if (o.up == "y" || o.up == "Y") up = volumes::UpAxis::Y;
        else if (o.up == "z" || o.up == "Z") up = volumes::UpAxis::Z;
        else if (!o.up.empty()) throw BadInput("--up must be y or z, got '" + o.up + "'");
        volumes::toSceneFrame(m, up);
        ensureDisplay(argc, argv);
        if (output.empty()) output = replaceExtension(mesh, ".png");
        renderMesh(m, output, view);
        std::cout << "mesh " << mesh << " -> " << output << "\n";
        return 0;
    }
    if (input.empty()) throw BadInput("give a .vdb file (or a cloud_####.vdb sequence), or --mesh FILE");
    if (o.engine != "vtk" && o.engine != "cycles") throw BadInput("--engine '" + o.engine + "' must be vtk or cycles");
    const bool lit = !o.sun.empty() || o.extinctionGiven || !o.lightGrid.empty();
    Lighting lighting{parseSun(o), o.lightGrid};
    if (!o.lightGrid.empty() && (input.find('#') != std::string::npos || o.engine == "cycles"))
        throw BadInput("--light-grid writes the bake of one frame rendered with --engine vtk: give one .vdb file");
    if (o.engine == "cycles") {
        if (o.samples < 1 || o.samples > 4096) throw BadInput("--samples " + std::to_string(o.samples) + " must be 1..4096");
        std::vector<std::pair<std::string, std::string>> pairs;
        if (input.find('#') == std::string::npos) {
            volumes::checkVdbFile(input);
            pairs.emplace_back(input, output.empty() ? replaceExtension(input, ".png") : output);
        } else {
            if (output.empty()) output = replaceExtension(input, ".png");
            if (output.find('#') == std::string::npos)
                throw BadInput("a sequence needs an output pattern with #### for the frame, got '" + output + "'");
            for (const auto& f : expandSequence(input)) pairs.emplace_back(f.second, framed(output, f.first));
        }
        CyclesOptions co;
        co.view = view;
        co.sun = lighting.sun;
        co.samples = o.samples;
        co.grid = grid;
        co.motionBlur = !o.noMotionBlur;
        // The frame rate of the scene that wrote the first file: velocity is in units per second.
        try {
            const std::string text = volumes::sceneOfVdb(pairs.front().first);
            if (!text.empty()) co.fps = volumes::parseScene(text, pairs.front().first).fps;
        } catch (const std::exception&) {
            // a file without a readable scene renders at Blender's default rate
        }
        renderCycles(pairs, co);
        for (const auto& pr : pairs) std::cout << "cycles " << pr.first << " -> " << pr.second << "\n";
        return 0;
    }
    auto reportBake = [&](const VolumeRenderStats& st) {
        if (!lit) return;
        const double perVoxel = st.bake.litVoxels ? st.bake.seconds / double(st.bake.litVoxels) : 0.0;
        std::printf("light: sun %g,%g, extinction %g/m: %llu voxels baked, %.1f steps each, %.3f s (%.0f ns per voxel)%s\n",
                    lighting.sun.azimuth, lighting.sun.elevation, lighting.sun.extinction,
                    static_cast<unsigned long long>(st.bake.litVoxels),
                    st.bake.litVoxels ? double(st.bake.steps) / double(st.bake.litVoxels) : 0.0, st.bake.seconds, perVoxel * 1e9,
                    o.lightGrid.empty() ? "" : (" -> " + o.lightGrid).c_str());
        std::fflush(stdout);
    };
    if (input.find('#') == std::string::npos) {
        volumes::checkVdbFile(input);  // a missing or damaged file is refused before any X server starts
        ensureDisplay(argc, argv);
        if (output.empty()) output = replaceExtension(input, ".png");
        const auto st = renderVolume(input, grid, output, view, maxVoxels, lit ? &lighting : nullptr);
        reportBake(st);
        std::cout << "render " << input << " (" << st.activeVoxels << " active voxels, stride " << st.stride << ") -> "
                  << output << "\n";
        return 0;
    }
    const auto frames = expandSequence(input);
    if (output.empty()) output = replaceExtension(input, ".png");
    if (output.find('#') == std::string::npos)
        throw BadInput("a sequence needs an output pattern with #### for the frame, got '" + output + "'");
    ensureDisplay(argc, argv);
    for (size_t i = 0; i < frames.size(); ++i) {
        const std::string png = framed(output, frames[i].first);
        reportBake(renderVolume(frames[i].second, grid, png, view, maxVoxels, lit ? &lighting : nullptr));
        std::cout << "frame " << frames[i].first << " (" << i + 1 << "/" << frames.size() << ") -> " << png << "\n";
    }
    if (haveFfmpeg()) {
        const size_t a = output.find('#');
        const size_t b = output.find_first_not_of('#', a);
        const std::string ffPattern = output.substr(0, a) + "%0" + std::to_string(b - a) + "d" + output.substr(b);
        std::string mp4 = output.substr(0, a) + output.substr(b);
        mp4 = replaceExtension(mp4, ".mp4");
        // ffmpeg writes the temporary (same extension: it picks the container by it); committed
        // only when ffmpeg succeeded, so a failed or interrupted encode leaves no partial movie.
        voxnoise::io::AtomicFile movie(mp4, /*keepExtension=*/true);
        const std::string ff = "ffmpeg -loglevel error -y -framerate 24 -start_number " + std::to_string(frames[0].first) +
                               " -i '" + ffPattern + "' -pix_fmt yuv420p -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' '" +
                               movie.tempPath() + "'";
        if (std::system(ff.c_str()) == 0) {
            movie.commit();
            std::cout << "movie -> " << mp4 << "\n";
        } else {
            std::cerr << "voxnoise render: ffmpeg failed; the PNGs are complete\n";
        }
    }
    return 0;
}

CommandSetup renderCommand(int argc, char** argv)
{
    return [argc, argv](CLI::App& sub) -> std::function<int()> {
        auto o = std::make_shared<RenderOptions>();
        CLI::App* render = &sub;
        render->add_option("file", o->input, "A .vdb file, or a sequence pattern such as out/cloud_####.vdb");
        render->add_option("-o,--output", o->output, "PNG to write (default: the input with .png; for a sequence, a #### pattern)");
        render->add_option("--size", o->size, "Image size WxH (default 960x720)");
        render->add_option("--camera", o->camera, "azimuth,elevation[,distance]: degrees around and above the z-up centre (default 35,20; distance auto)");
        render->add_option("--grid", o->grid, "Grid to render: a float grid, or a vector grid as NAME (its length) or NAME.x, NAME.y, NAME.z")->capture_default_str();
        render->add_option("--mesh", o->mesh, "Render this mesh (.obj, .ply, .stl) instead of a volume");
        render->add_option("--up", o->up, "With --mesh: y or z, the mesh's up axis (default by format: y for .obj, .gltf, .glb, "
                                          ".fbx; z for .ply, .stl), turned to the render's z up");
        render->add_option("--max-voxels", o->maxVoxels, "Box-filter larger grids down to at most this many voxels")->capture_default_str();
        render->add_option("--sun", o->sun, "azimuth,elevation in degrees (the camera's convention): light the cloud by the sun's transmittance baked through it (default 300,35 when --extinction or --light-grid is given)");
        render->add_option("--extinction", o->extinction, "Optical depth per metre at density 1 for the sun's light (and Cycles' volume density)")
            ->capture_default_str()
            ->each([o](const std::string&) { o->extinctionGiven = true; });
        render->add_option("--light-grid", o->lightGrid, "Also write the baked transmittance as a fog grid `light` to this .vdb (one frame, --engine vtk)");
        render->add_option("--engine", o->engine, "vtk (the default: VTK, lit with --sun) or cycles (Blender 3.4 headless: a sun, a sky and a Principled Volume reading the grid)")
            ->capture_default_str();
        render->add_option("--samples", o->samples, "Cycles samples per pixel")->capture_default_str();
        render->add_flag("--no-motion-blur", o->noMotionBlur,
                         "Cycles: no motion blur (by default a file with a `velocity` grid, voxnoise cloud --velocity, is blurred "
                         "over half a frame at the scene's fps)");
        render->footer("With no DISPLAY, the render re-runs itself under xvfb-run (package xvfb). A sequence also gives an\n"
                       "MP4 next to the PNGs when ffmpeg is installed (VTK). --engine cycles runs $VOXNOISE_BLENDER or blender on PATH;\n"
                       "without Blender it exits 1 and says so.");
        return [o, argc, argv] { return runRender(*o, argc, argv); };
    };
}

struct SliceOptions {
    voxnoise::render::SliceRequest sreq;
    std::string axis = "z";
    double at = 0;
    int index = 0;
    CLI::Option* atOpt = nullptr;
    CLI::Option* indexOpt = nullptr;
};

int runSlice(SliceOptions o)
{
    voxnoise::render::SliceRequest& sreq = o.sreq;
    const std::string& axis = o.axis;
    if (axis != "x" && axis != "y" && axis != "z") throw BadInput("--axis must be x, y or z, got '" + axis + "'");
    volumes::checkVdbFile(sreq.input);  // missing, unreadable or damaged: one message naming it, exit 2
    sreq.axis = axis[0];
    if (o.indexOpt->count()) {
        sreq.byIndex = true;
        sreq.index = o.index;
    } else if (o.atOpt->count()) {
        if (!std::isfinite(o.at)) throw BadInput("--at must be finite");
        sreq.world = o.at;
    } else {
        sreq.byIndex = true;
        sreq.index = INT32_MIN;  // resolved below: the middle of the active box
    }
    if (sreq.output.empty()) sreq.output = replaceExtension(sreq.input, "") + "_" + axis + ".png";
    if (sreq.index == INT32_MIN) {
        // Find the middle by cutting at index 0 first would fail outside the box: read the box.
        sreq.byIndex = false;
        sreq.world = std::numeric_limits<double>::quiet_NaN();
    }
    const int k = voxnoise::render::writeSlice(sreq);
    std::cout << "slice " << axis << " index " << k << " -> " << sreq.output << "\n";
    return 0;
}

CommandSetup sliceCommand()
{
    return [](CLI::App& sub) -> std::function<int()> {
        auto o = std::make_shared<SliceOptions>();
        CLI::App* slice = &sub;
        slice->add_option("file", o->sreq.input, "A .vdb file")->required();
        slice->add_option("--axis", o->axis, "x, y or z")->capture_default_str();
        o->atOpt = slice->add_option("--at", o->at, "World coordinate of the slice along the axis");
        o->indexOpt = slice->add_option("--index", o->index, "Index coordinate K of the slice");
        o->atOpt->excludes(o->indexOpt);
        slice->add_option("-o,--output", o->sreq.output, "out.png or out.exr (default: the input with _<axis><K>.png)");
        slice->add_option("--grid", o->sreq.grid, "Grid to slice: a float grid, or a vector grid as NAME (its length) or NAME.x, NAME.y, NAME.z")->capture_default_str();
        slice->footer("EXR: one FLOAT channel Y, data window = the slice's index window; pixel (x, y) holds voxel (x, y, K)\n"
                      "for --axis z, (K, x, y) for x, (x, K, y) for y. Needs no display. Without --at or --index the\n"
                      "middle of the active voxels is cut.");
        return [o] { return runSlice(*o); };
    };
}

/// voxnoise-render's one command table.
std::vector<Command> renderCommands(int argc, char** argv)
{
    return {
        {"render", "Volume-render a fog grid (or a sequence cloud_####.vdb), or a mesh, to PNG", renderCommand(argc, argv)},
        {"slice", "Cut an axis-aligned slice: colour-mapped PNG, or exact float EXR", sliceCommand()},
        {"plot", "Draw accuracy.png (error against run time, log-log) from voxnoise report's accuracy.csv",
         [argc, argv](CLI::App& sub) { return voxnoise::render::setupPlot(sub, argc, argv); }},
    };
}

}  // namespace

int main(int argc, char** argv)
{
    return voxnoise::tools::runCommandLine(
        {"voxnoise-render", "voxnoise-render " VOXNOISE_VERSION_STRING " - VTK pictures of VoxNoise volumes, slices and meshes",
         "voxnoise-render " VOXNOISE_VERSION_STRING},
        renderCommands(argc, argv), argc, argv);
}
