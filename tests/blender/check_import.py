"""Blender 3.4 imports a voxnoise cloud sequence as it is (the cloud issue: "density drives
Principled Volume as is, and the numbered files import as one sequence").

Run by ctest (tests/blender/CMakeLists.txt) as
    blender -b --factory-startup --python-exit-code 1 --python check_import.py -- VOXNOISE WORKDIR
It makes a small 3-frame cloud with a temperature grid through the real command line, imports
the numbered files with Blender's own operator (File > Import > OpenVDB), and checks:
  - one volume object, a sequence of 3 frames starting at frame 1;
  - grids `density` and `temperature`, float, the voxel-size transform;
  - the object's bounds hold the active voxels' world box from `voxnoise info`, Z up, no rotation;
  - frame 2 of the scene loads cloud_0002.vdb;
  - a Cycles render with a Principled Volume left at its defaults (density attribute "density")
    shows the cloud, and the same render with the attribute renamed shows nothing: the grid
    named density is what drives the shader.
Any failed check raises, and --python-exit-code makes Blender exit 1.
"""
import os
import re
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
  "domain": {"min": [-1.6, -1.2, 0.0], "max": [1.6, 1.2, 2.4], "voxelSize": 0.05},
  "shape": {"type": "ellipsoid", "center": [0.2, 0.0, 1.2], "radii": [1.3, 0.9, 0.8]},
  "animation": {"frames": [1, 3]},
  "outputs": {"temperature": true}
}""")
out_dir = os.path.join(work, "frames")
subprocess.run([voxnoise, "cloud", scene_json, "-o", out_dir, "--force", "--quiet"], check=True)
files = sorted(f for f in os.listdir(out_dir) if f.endswith(".vdb"))
check(files == ["cloud_0001.vdb", "cloud_0002.vdb", "cloud_0003.vdb"], "voxnoise wrote cloud_0001..0003.vdb: %s" % files)

info = subprocess.run([voxnoise, "info", os.path.join(out_dir, files[0])], check=True, capture_output=True, text=True).stdout
m = re.search(r"world bbox:\s*\[([^\]]+)\]\s*\.\.\s*\[([^\]]+)\]", info)
lo = [float(v) for v in m.group(1).split(",")]
hi = [float(v) for v in m.group(2).split(",")]

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.object.volume_import(filepath=os.path.join(out_dir, files[0]), directory=out_dir,
                             files=[{"name": f} for f in files])
objects = [o for o in bpy.context.scene.objects if o.type == "VOLUME"]
check(len(objects) == 1, "one volume object imported (%d)" % len(objects))
obj = objects[0]
vol = obj.data
check(vol.is_sequence, "the numbered files are one sequence")
check(vol.frame_duration == 3 and vol.frame_start == 1,
      "sequence of 3 frames from frame 1 (%d from %d)" % (vol.frame_duration, vol.frame_start))

bpy.context.scene.frame_set(1)
vol.grids.load()
check(vol.grids.is_loaded and not vol.grids.error_message, "grids load (%r)" % vol.grids.error_message)
grids = {g.name: g for g in vol.grids}
check(set(grids) == {"density", "temperature"}, "grids density and temperature: %s" % sorted(grids))
for name in ("density", "temperature"):
    g = grids.get(name)
    check(g is not None and g.data_type == "FLOAT" and g.channels == 1, "%s is a float grid" % name)
    if g is not None:
        mat = [list(r) for r in g.matrix_object]
        scale_ok = all(abs(mat[i][j] - (0.05 if i == j and i < 3 else (1.0 if i == j else 0.0))) < 1e-6
                       for i in range(4) for j in range(4))
        check(scale_ok, "%s transform is the voxel size 0.05, no rotation: %s" % (name, mat))

# Blender's bounds come from the active voxels and tiles (a pruned constant leaf is a whole 8^3
# tile): each side lies within one leaf of the active box that voxnoise info prints.
corners = [tuple(obj.matrix_world @ __import__("mathutils").Vector(c)) for c in obj.bound_box]
blo = [min(c[a] for c in corners) for a in range(3)]
bhi = [max(c[a] for c in corners) for a in range(3)]
leaf = 8 * 0.05 + 0.05
check(all(abs(blo[a] - lo[a]) <= leaf and abs(bhi[a] - hi[a]) <= leaf for a in range(3)),
      "bounds %s..%s hold the active world box %s..%s (Z up, same world units)" % (blo, bhi, lo, hi))

bpy.context.scene.frame_set(2)
vol.grids.load()
check(vol.grids.frame == 2 and vol.grids.frame_filepath.endswith("cloud_0002.vdb"),
      "scene frame 2 loads cloud_0002.vdb (%d, %s)" % (vol.grids.frame, vol.grids.frame_filepath))

# A Principled Volume at its defaults, a camera looking along +y, a sun, a black world.
scene = bpy.context.scene
mat = bpy.data.materials.new("cloud")
mat.use_nodes = True
nt = mat.node_tree
for n in list(nt.nodes):
    nt.nodes.remove(n)
out = nt.nodes.new("ShaderNodeOutputMaterial")
pv = nt.nodes.new("ShaderNodeVolumePrincipled")
nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
check(pv.inputs["Density Attribute"].default_value == "density",
      "Principled Volume reads the attribute 'density' by default")
# Emission (as much as the density) makes the check independent of the lighting.
pv.inputs["Emission Strength"].default_value = 2.0
pv.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
vol.materials.append(mat)
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
scene.collection.objects.link(cam)
cam.location = (0.2, -9.0, 1.2)
cam.rotation_euler = (1.5708, 0.0, 0.0)
scene.camera = cam
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
scene.collection.objects.link(sun)
sun.rotation_euler = (0.6, 0.2, 0.3)
sun.data.energy = 8.0
world = bpy.data.worlds.new("black")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
scene.world = world
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 8
scene.cycles.use_denoising = False  # Debian's Blender has no OpenImageDenoise
for layer in scene.view_layers:
    layer.cycles.use_denoising = False
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 48, 32, 100
scene.render.image_settings.file_format = "PNG"


def lit_pixels(attribute):
    pv.inputs["Density Attribute"].default_value = attribute
    scene.render.filepath = os.path.join(work, "render_%s.png" % attribute)
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(scene.render.filepath)
    px = list(img.pixels)
    lum = [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]
    print("render with density attribute %r: max %.3f, mean %.4f" % (attribute, max(lum), sum(lum) / len(lum)))
    return sum(1 for v in lum if v > 0.02)


lit = lit_pixels("density")
dark = lit_pixels("no_such_grid")
total = scene.render.resolution_x * scene.render.resolution_y
check(lit > total // 20, "the cloud shows in a Cycles render (%d of %d pixels lit)" % (lit, total))
check(dark == 0, "with another density attribute nothing shows (%d pixels lit)" % dark)

if failures:
    raise SystemExit("Blender import check: %d failed: %s" % (len(failures), "; ".join(failures)))
print("Blender import check: all passed")
