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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vn_blender as vb  # noqa: E402  (after the path it is found on)
import bpy  # noqa: E402

voxnoise, work = vb.args(2)
check = vb.Checks("Blender import check")

out_dir, files = vb.make_cloud(voxnoise, work, """{
  "domain": {"min": [-1.6, -1.2, 0.0], "max": [1.6, 1.2, 2.4], "voxelSize": 0.05},
  "shape": {"type": "ellipsoid", "center": [0.2, 0.0, 1.2], "radii": [1.3, 0.9, 0.8]},
  "animation": {"frames": [1, 3]},
  "outputs": {"temperature": true}
}""")
check(files == ["cloud_0001.vdb", "cloud_0002.vdb", "cloud_0003.vdb"], "voxnoise wrote cloud_0001..0003.vdb: %s" % files)

info = subprocess.run([voxnoise, "info", os.path.join(out_dir, files[0])], check=True, capture_output=True, text=True).stdout
m = re.search(r"world bbox:\s*\[([^\]]+)\]\s*\.\.\s*\[([^\]]+)\]", info)
lo = [float(v) for v in m.group(1).split(",")]
hi = [float(v) for v in m.group(2).split(",")]

objects = vb.import_sequence(out_dir, files)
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
pv = vb.principled_volume(vol)
check(pv.inputs["Density Attribute"].default_value == "density",
      "Principled Volume reads the attribute 'density' by default")
# Emission (as much as the density) makes the check independent of the lighting.
pv.inputs["Emission Strength"].default_value = 2.0
pv.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
vb.camera(scene, (0.2, -9.0, 1.2))
vb.sun(scene, (0.6, 0.2, 0.3), 8.0)
vb.world(scene)
vb.cycles(scene, 8, (48, 32))


def lit_pixels(attribute):
    pv.inputs["Density Attribute"].default_value = attribute
    lum = vb.render_sums(scene, os.path.join(work, "render_%s.png" % attribute))
    print("render with density attribute %r: max %.3f, mean %.4f" % (attribute, max(lum), sum(lum) / len(lum)))
    return sum(1 for v in lum if v > 0.02)


lit = lit_pixels("density")
dark = lit_pixels("no_such_grid")
total = scene.render.resolution_x * scene.render.resolution_y
check(lit > total // 20, "the cloud shows in a Cycles render (%d of %d pixels lit)" % (lit, total))
check(dark == 0, "with another density attribute nothing shows (%d pixels lit)" % dark)

check.finish()
