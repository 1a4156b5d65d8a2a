/// @file cycles.cpp  Frames through Blender's Cycles: an embedded bpy script run by `blender -b`, each PNG through an AtomicFile.
#include "cycles.h"

#include <voxnoise/io/atomic_file.h>
#include <voxnoise/io/error.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <iostream>
#include <sstream>
#include <unistd.h>

namespace voxnoise::render {

namespace {

/// The bpy script (Blender 3.4).  Arguments after "--": grid, samples, width, height, camera
/// azimuth, elevation, distance (0 = fit), sun azimuth, elevation, extinction, then pairs of
/// (vdb, png).  The camera is placed as the VTK render places it (scene_render.cpp, placeCamera):
/// Z up, azimuth around z from -y, the bounding sphere filling a 30-degree view.  Any failure
/// raises, and --python-exit-code 1 makes Blender exit 1.
constexpr const char* kScript = R"PY(
import math, sys
import bpy
from mathutils import Vector

a = sys.argv[sys.argv.index("--") + 1:]
grid, samples, width, height = a[0], int(a[1]), int(a[2]), int(a[3])
cam_az, cam_el, cam_dist = float(a[4]), float(a[5]), float(a[6])
sun_az, sun_el, extinction = float(a[7]), float(a[8]), float(a[9])
fps, motion_blur = float(a[10]), a[11] == "1"
pairs = list(zip(a[12::2], a[13::2]))

def direction(az, el):
    az, el = math.radians(az), math.radians(el)
    return Vector((math.cos(el) * math.sin(az), -math.cos(el) * math.cos(az), math.sin(el)))

for vdb, png in pairs:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.object.volume_import(filepath=vdb)
    obj = [o for o in scene.objects if o.type == "VOLUME"][0]
    obj.data.grids.load()
    if not obj.data.grids.is_loaded:
        raise SystemExit("cannot load the grids of %s: %s" % (vdb, obj.data.grids.error_message))
    if grid not in [g.name for g in obj.data.grids]:
        raise SystemExit("%s has no grid %r" % (vdb, grid))
    mat = bpy.data.materials.new("cloud")
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    pv = nt.nodes.new("ShaderNodeVolumePrincipled")
    pv.inputs["Density Attribute"].default_value = grid
    pv.inputs["Density"].default_value = extinction   # 1/m at density 1, as voxnoise render --extinction
    pv.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    pv.inputs["Anisotropy"].default_value = 0.3      # clouds scatter forwards
    nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
    obj.data.materials.append(mat)
    # The velocity grid (voxnoise cloud --velocity: world units per second) drives Cycles' motion
    # blur.  Blender 3.4 picks the grid named velocity but reads it per frame unless told SECOND.
    if fps > 0:
        scene.render.fps, scene.render.fps_base = max(1, round(fps)), max(1, round(fps)) / fps
    if motion_blur and "velocity" in [g.name for g in obj.data.grids] and hasattr(obj.data, "velocity_grid"):
        obj.data.velocity_grid = "velocity"
        obj.data.velocity_unit = "SECOND"
        scene.render.use_motion_blur = True
        scene.render.motion_blur_shutter = 0.5
        print("voxnoise-cycles: motion blur from the velocity grid of %s" % vdb)

    corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    lo = Vector([min(c[i] for c in corners) for i in range(3)])
    hi = Vector([max(c[i] for c in corners) for i in range(3)])
    centre, radius = (lo + hi) / 2, (hi - lo).length / 2
    dist = cam_dist if cam_dist > 0 else 3.4 * radius
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    cam.location = centre + dist * direction(cam_az, cam_el)
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    # 30 degrees along the shorter side, as VTK's view angle (vertical) in a landscape image.
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(30)
    scene.camera = cam

    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    scene.collection.objects.link(sun)
    # A sun lamp shines along its -Z: point -Z away from the sun direction.
    sun.rotation_euler = (-direction(sun_az, sun_el)).to_track_quat("-Z", "Y").to_euler()
    sun.data.energy = 2.5
    sun.data.color = (1.0, 0.95, 0.86)
    sun.data.angle = math.radians(1.0)

    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    # A sky gradient on the view direction's height, the VTK preview's colours: pale at the
    # horizon and below (haze), deeper blue at the zenith.
    wn = world.node_tree.nodes
    coord, xyz, ramp = wn.new("ShaderNodeTexCoord"), wn.new("ShaderNodeSeparateXYZ"), wn.new("ShaderNodeValToRGB")
    world.node_tree.links.new(coord.outputs["Generated"], xyz.inputs["Vector"])
    world.node_tree.links.new(xyz.outputs["Z"], ramp.inputs["Fac"])
    ramp.color_ramp.elements[0].position, ramp.color_ramp.elements[0].color = 0.0, (0.30, 0.45, 0.75, 1.0)
    ramp.color_ramp.elements[1].position, ramp.color_ramp.elements[1].color = 0.6, (0.08, 0.18, 0.50, 1.0)
    world.node_tree.links.new(ramp.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 0.5
    scene.world = world

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
    for layer in scene.view_layers:
        layer.cycles.use_denoising = False
    scene.cycles.volume_bounces = 4
    scene.cycles.volume_step_rate = 1.0
    scene.view_settings.view_transform = "Filmic"
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = png
    bpy.ops.render.render(write_still=True)
    print("voxnoise-cycles: %s -> %s" % (vdb, png))
)PY";

/// The last @a n lines of @a text.
std::string tail(const std::string& text, int n)
{
    size_t pos = text.size();
    for (int k = 0; k < n && pos > 0; ++k) {
        pos = text.rfind('\n', pos - 1);
        if (pos == std::string::npos) return text;
    }
    return text.substr(pos + 1);
}

std::string quote(const std::string& s)
{
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace

std::string findBlender()
{
    if (const char* env = std::getenv("VOXNOISE_BLENDER"); env && *env) return access(env, X_OK) == 0 ? env : "";
    const char* path = std::getenv("PATH");
    std::stringstream dirs(path ? path : "/usr/bin");
    for (std::string d; std::getline(dirs, d, ':');) {
        const std::string exe = (d.empty() ? "." : d) + "/blender";
        if (access(exe.c_str(), X_OK) == 0) return exe;
    }
    return "";
}

void renderCycles(const std::vector<std::pair<std::string, std::string>>& frames, const CyclesOptions& o)
{
    const std::string blender = findBlender();
    if (blender.empty())
        throw io::IoError("--engine cycles needs Blender 3.4 (Debian package blender, installed by scripts/setup.sh; "
                          "or set VOXNOISE_BLENDER to its path); none found on PATH. --engine vtk (the default) needs none");
    // The script goes through a temporary file of its own (removed whatever happens).
    io::AtomicFile script("/tmp/voxnoise-cycles.py", /*keepExtension=*/true);
    {
        std::FILE* f = std::fopen(script.tempPath().c_str(), "w");
        if (!f || std::fputs(kScript, f) < 0 || std::fclose(f) != 0)
            throw io::IoError(io::fileMessage(script.tempPath(), "cannot write the Blender script"));
    }
    std::vector<std::unique_ptr<io::AtomicFile>> pngs;
    std::ostringstream cmd;
    cmd << quote(blender) << " -b --factory-startup --python-exit-code 1 --python " << quote(script.tempPath()) << " -- "
        << quote(o.grid) << ' ' << o.samples << ' ' << o.view.width << ' ' << o.view.height << ' ' << o.view.azimuth << ' '
        << o.view.elevation << ' ' << o.view.distance << ' ' << o.sun.azimuth << ' ' << o.sun.elevation << ' '
        << o.sun.extinction << ' ' << o.fps << ' ' << (o.motionBlur ? 1 : 0);
    for (const auto& [vdb, png] : frames) {
        pngs.push_back(std::make_unique<io::AtomicFile>(png, /*keepExtension=*/true));
        cmd << ' ' << quote(vdb) << ' ' << quote(pngs.back()->tempPath());
    }
    cmd << " 2>&1";
    std::FILE* p = popen(cmd.str().c_str(), "r");
    if (!p) throw io::IoError("cannot run Blender (" + blender + ")");
    std::string output;
    std::array<char, 4096> buf{};
    while (size_t n = std::fread(buf.data(), 1, buf.size(), p)) output.append(buf.data(), n);
    const int status = pclose(p);
    if (status != 0)
        throw io::IoError("Blender (" + blender + ") failed rendering with Cycles (exit status " + std::to_string(status) +
                          "); its last lines:\n" + tail(output, 8).substr(0, 2000));
    for (auto& png : pngs) png->commit();
    // What the script says it did beyond the picture (motion blur from a velocity grid).
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);)
        if (line.rfind("voxnoise-cycles: motion blur", 0) == 0) std::cout << line.substr(17) << "\n";
}

}  // namespace voxnoise::render
