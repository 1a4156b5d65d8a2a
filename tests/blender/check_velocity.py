"""Blender 3.4 takes the `velocity` grid of a voxnoise cloud as the volume's velocity and blurs with it
(the cloud issue, item 4: "Blender 3.4 picks the grid up as the volume's velocity (the Blender test
checks velocity_grid and renders a motion-blurred frame)").

Run by ctest (tests/blender/CMakeLists.txt) as
    blender -b --factory-startup --python-exit-code 1 --python check_velocity.py -- VOXNOISE WORKDIR
It makes a 3-frame cloud with `voxnoise cloud --velocity` (a fast curl field: scale 4, speeds of
several world units per second, so that a shutter of one frame moves the density by a few voxels;
at scale 40 the blur smears the whole 48 x 48 picture white), imports the
numbered files with Blender's own operator (File > Import > OpenVDB), and checks:
  - the grid `velocity` is a 3-channel float vector grid and Volume.velocity_grid is "velocity"
    (Blender's importer picks the name; velocity_unit is then set to SECOND, as voxnoise's values
    are world units per second and Blender's default, FRAME, would read them as per frame);
  - a Cycles render of frame 2 with motion blur differs from the same render without it, and by far
    more than the render with motion blur whose velocity is scaled to 0 (Volume.velocity_scale): the
    velocity grid is what blurs the picture (that render is the sharp one, pixel for pixel).
Any failed check raises, and --python-exit-code makes Blender exit 1.
"""
import os
import subprocess
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
voxnoise, work = argv[0], argv[1]
os.makedirs(work, exist_ok=True)
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


scene_json = os.path.join(work, "scene.json")
with open(scene_json, "w") as f:
    f.write("""{
  "domain": {"min": [-1.3, -1.3, -1.3], "max": [1.3, 1.3, 1.3], "voxelSize": 0.05},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 3]},
  "velocity": {"scale": 4.0, "frequency": 0.8}
}""")
out_dir = os.path.join(work, "frames")
subprocess.run([voxnoise, "cloud", scene_json, "-o", out_dir, "--velocity", "--force", "--quiet"], check=True)
files = sorted(f for f in os.listdir(out_dir) if f.endswith(".vdb"))
check(files == ["cloud_0001.vdb", "cloud_0002.vdb", "cloud_0003.vdb"], "voxnoise wrote cloud_0001..0003.vdb: %s" % files)

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.object.volume_import(filepath=os.path.join(out_dir, files[0]), directory=out_dir,
                             files=[{"name": f} for f in files])
objects = [o for o in bpy.context.scene.objects if o.type == "VOLUME"]
check(len(objects) == 1, "one volume object imported (%d)" % len(objects))
obj = objects[0]
vol = obj.data
scene = bpy.context.scene
scene.frame_set(2)
vol.grids.load()
check(vol.grids.is_loaded and not vol.grids.error_message, "grids load (%r)" % vol.grids.error_message)
grids = {g.name: g for g in vol.grids}
check(set(grids) == {"density", "velocity"}, "grids density and velocity: %s" % sorted(grids))
g = grids.get("velocity")
check(g is not None and g.data_type == "VECTOR_FLOAT" and g.channels == 3,
      "velocity is a 3-channel float vector grid (%r)" % (((g.data_type, g.channels),) if g else (None,)))
check(vol.velocity_grid == "velocity", "Blender's import picked 'velocity' as Volume.velocity_grid (%r)" % vol.velocity_grid)
if vol.velocity_grid != "velocity":
    vol.velocity_grid = "velocity"
print("velocity_unit after import: %s, velocity_scale %.3g" % (vol.velocity_unit, vol.velocity_scale))
vol.velocity_unit = "SECOND"  # voxnoise writes world units per second (docs/SCENES.md, "Velocity")

# An emissive Principled Volume (lighting-independent), a camera along +y, a black world.
mat = bpy.data.materials.new("cloud")
mat.use_nodes = True
nt = mat.node_tree
for n in list(nt.nodes):
    nt.nodes.remove(n)
out = nt.nodes.new("ShaderNodeOutputMaterial")
pv = nt.nodes.new("ShaderNodeVolumePrincipled")
nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
pv.inputs["Emission Strength"].default_value = 3.0
pv.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
vol.materials.append(mat)
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
cam.location = (0.0, -5.5, 0.0)
cam.rotation_euler = (1.5708, 0.0, 0.0)
scene.camera = cam
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 16
scene.cycles.seed = 1
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
for layer in scene.view_layers:
    layer.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 48, 48, 100
scene.render.image_settings.file_format = "PNG"


def render(name, blur, velocity):
    scene.render.use_motion_blur = blur
    scene.render.motion_blur_shutter = 1.0
    vol.velocity_scale = 1.0 if velocity else 0.0
    scene.frame_set(2)
    scene.render.filepath = os.path.join(work, name + ".png")
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(scene.render.filepath)
    px = list(img.pixels)
    lum = [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]
    print("render %s: mean %.4f, max %.3f, %d pixels above 0.05" % (name, sum(lum) / len(lum), max(lum), sum(1 for v in lum if v > 0.05)))
    return lum


sharp = render("sharp", False, True)
blurred = render("blurred", True, True)
still = render("blur_velocity_scale_0", True, False)


def mean_abs(a, b):
    return sum(abs(x - y) for x, y in zip(a, b)) / len(a)


lit = sum(1 for v in sharp if v > 0.05)
check(lit > len(sharp) // 10, "the cloud shows (%d of %d pixels lit)" % (lit, len(sharp)))
d_velocity = mean_abs(blurred, sharp)
d_none = mean_abs(still, sharp)
print("mean |pixel difference| against the sharp frame: motion blur with velocity %.4f, with velocity_scale 0 %.4f"
      % (d_velocity, d_none))
check(d_velocity > 0.01, "the motion-blurred frame differs from the sharp one (%.4f)" % d_velocity)
check(d_velocity > 3.0 * d_none, "the velocity grid makes the blur: %.4f against %.4f with velocity_scale 0" % (d_velocity, d_none))

if failures:
    raise SystemExit("Blender velocity check: %d failed: %s" % (len(failures), "; ".join(failures)))
print("Blender velocity check: all passed")
