"""The VoxNoise Blender add-on in Debian's Blender 3.4, headless.

Run by ctest (tests/python/CMakeLists.txt) as
    blender -b --factory-startup --python-exit-code 1 --python check_blender_addon.py -- \
        ZIP MODULE_DIR VOXNOISE WORKDIR
with BLENDER_USER_SCRIPTS / BLENDER_USER_CONFIG in WORKDIR.  It installs the add-on from the zip the
build makes and enables it, then checks:
  - the operator "Add VoxNoise Cloud" is in the Add menu, with the presets default + examples/*.json;
  - run through the Python module (frames 2-4): progress for each frame, one new Volume object, a
    sequence of 3 frames from frame 2 whose scene frame f reads cloud_000f.vdb, the grid density at
    the voxel size the resolution asks for, a Principled Volume reading `density`, the scene's frame
    range 2-4, and files whose voxels are those of `voxnoise cloud` for the same scene;
  - "Replace Active" through the executable (frames 1-2, another resolution): the same object,
    its old files gone, 2 new ones, the sequence and frame range updated; a reversed frame range
    and Replace Active on an object that is not a cloud are refused and change nothing;
  - a 96x72 Cycles render shows the cloud: it differs from the same render without the object.
Any failed check raises, and --python-exit-code makes Blender exit 1.
VOXNOISE_SAVE_RENDER=FILE.png also renders a larger picture into FILE.png (the README's).
"""
import glob
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blender"))
import vn_blender as vb  # noqa: E402  (tests/blender: what the Blender checks share)
import bpy  # noqa: E402

zip_path, module_dir, voxnoise_exe, work = vb.args(4)
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
check = vb.Checks("Blender add-on check")


bpy.ops.preferences.addon_install(filepath=zip_path)
bpy.ops.preferences.addon_enable(module="voxnoise_blender")
import voxnoise_blender  # noqa: E402  (installed just above)

check(os.path.dirname(voxnoise_blender.__file__).startswith(os.path.join(work, "scripts")),
      "the add-on runs from the installed zip (%s)" % voxnoise_blender.__file__)
prefs = bpy.context.preferences.addons["voxnoise_blender"].preferences
prefs.module_path = module_dir
prefs.executable = voxnoise_exe

menu_ops = []


class _Layout:
    def operator(self, idname, **kw):
        menu_ops.append(idname)


class _Menu:
    layout = _Layout()


voxnoise_blender._menu(_Menu(), bpy.context)
check(menu_ops == ["object.voxnoise_cloud_add"], "Add menu entry runs object.voxnoise_cloud_add: %s" % menu_ops)
check(bpy.ops.object.voxnoise_cloud_add.get_rna_type().name == "Add VoxNoise Cloud", "the operator is 'Add VoxNoise Cloud'")
presets = [i[0] for i in voxnoise_blender._preset_items(None, bpy.context)]
check(presets == ["default", "cumulus", "loop", "stratus", "wispy"], "presets: default + examples: %s" % presets)

# What the status bar is told, frame by frame (the add-on's _Status.update also sets the text).
reported = []
_update = voxnoise_blender._Status.update


def _recording_update(self, done, frame):
    reported.append((done, self.total, frame))
    _update(self, done, frame)


voxnoise_blender._Status.update = _recording_update

# The factory scene's cube would hide the cloud.
for o in list(bpy.data.objects):
    if o.type == "MESH":
        bpy.data.objects.remove(o)
scene = bpy.context.scene
out_root = os.path.join(work, "clouds")
before = set(bpy.data.objects)
r = bpy.ops.object.voxnoise_cloud_add(preset="default", resolution=40, frame_start=2, frame_end=4,
                                      output_dir=out_root, engine="MODULE", threads=2)
check(r == {"FINISHED"}, "the operator finished through the module (%s)" % r)
check(reported == [(1, 3, 2), (2, 3, 3), (3, 3, 4)], "progress reported per frame: %s" % reported)
del reported[:]
new = [o for o in bpy.data.objects if o not in before]
check(len(new) == 1 and new[0].type == "VOLUME", "one new Volume object: %s" % new)
obj = new[0]
vol = obj.data
folder = obj["voxnoise_folder"]
files = sorted(os.path.basename(f) for f in glob.glob(os.path.join(folder, "*.vdb")))
check(files == ["cloud_0002.vdb", "cloud_0003.vdb", "cloud_0004.vdb"], "frames 2-4 written: %s" % files)
check(vol.is_sequence and vol.frame_start == 2 and vol.frame_duration == 3,
      "a sequence of 3 frames from frame 2 (%s, %d, %d)" % (vol.is_sequence, vol.frame_start, vol.frame_duration))
check(vol.filepath == os.path.join(folder, "cloud_0002.vdb"), "filepath is the first frame: %s" % vol.filepath)
check((scene.frame_start, scene.frame_end) == (2, 4), "scene frame range 2-4: %d-%d" % (scene.frame_start, scene.frame_end))
for f in (2, 3, 4):
    scene.frame_set(f)
    vol.grids.load()
    check(vol.grids.is_loaded and vol.grids.frame_filepath.endswith("cloud_%04d.vdb" % f),
          "scene frame %d loads cloud_%04d.vdb (%s)" % (f, f, vol.grids.frame_filepath))
grids = {g.name: g for g in vol.grids}
check("density" in grids and grids["density"].data_type == "FLOAT", "a float grid density: %s" % sorted(grids))
voxel = 8.0 / 40  # the default domain is 8 m wide
check(abs(grids["density"].matrix_object[0][0] - voxel) < 1e-6, "voxel size 8 m / 40 = %g" % voxel)
mats = [m for m in vol.materials if m]
check(len(mats) == 1 and mats[0].use_nodes, "one node material")
pv = [n for n in mats[0].node_tree.nodes if n.bl_idname == "ShaderNodeVolumePrincipled"]
outs = [n for n in mats[0].node_tree.nodes if n.bl_idname == "ShaderNodeOutputMaterial"]
check(len(pv) == 1 and pv[0].inputs["Density Attribute"].default_value == "density",
      "a Principled Volume reading the attribute density")
check(len(outs) == 1 and outs[0].inputs["Volume"].is_linked and
      outs[0].inputs["Volume"].links[0].from_node == pv[0], "the Principled Volume drives the output's Volume")

# The files are those of `voxnoise cloud` for the scene the add-on wrote beside them.
cli_dir = os.path.join(work, "cli")
subprocess.run([voxnoise_exe, "cloud", os.path.join(folder, "scene.json"), "-o", cli_dir, "--frames", "2-4", "--quiet"],
               check=True)
sys.path.insert(0, module_dir)
import voxnoise  # noqa: E402
for name in files:
    a = voxnoise.read_grid(os.path.join(folder, name))
    b = voxnoise.read_grid(os.path.join(cli_dir, name))
    check(a["active_voxels"] == b["active_voxels"] > 100 and a["index_min"] == b["index_min"] and
          (a["values"] == b["values"]).all(), "%s: the voxels of voxnoise cloud (%d active)" % (name, a["active_voxels"]))
with open(os.path.join(folder, "scene.json")) as f:
    check(json.load(f)["domain"]["voxelSize"] == voxel, "scene.json holds the resolution's voxel size")

# Regenerate in place through the executable: the old files go, the object stays.
bpy.context.view_layer.objects.active = obj
r = bpy.ops.object.voxnoise_cloud_add(preset="stratus", resolution=30, frame_start=1, frame_end=2,
                                      output_dir=out_root, engine="EXECUTABLE", replace_active=True)
check(r == {"FINISHED"}, "the replacing run finished through the executable (%s)" % r)
check(reported == [(1, 2, 1), (2, 2, 2)], "progress read from the executable's lines: %s" % reported)
check([o for o in bpy.data.objects if o.type == "VOLUME"] == [obj], "still one Volume object, the same")
files2 = sorted(os.path.basename(f) for f in glob.glob(os.path.join(folder, "*.vdb")))
check(files2 == ["stratus_0001.vdb", "stratus_0002.vdb"], "old frames replaced by stratus 1-2: %s" % files2)
check(vol.frame_start == 1 and vol.frame_duration == 2 and vol.filepath.endswith("stratus_0001.vdb"),
      "the sequence follows (%d, %d, %s)" % (vol.frame_start, vol.frame_duration, vol.filepath))
check((scene.frame_start, scene.frame_end) == (1, 2), "scene frame range 1-2")
vol.grids.load()
check(abs(vol.grids["density"].matrix_object[0][0] - 12.0 / 30) < 1e-6, "stratus at 12 m / 30 voxels")

# Bad requests are refused with a message (an operator's error report raises in a script) and
# change nothing.
def refused(**kw):
    try:
        bpy.ops.object.voxnoise_cloud_add(output_dir=out_root, **kw)
    except RuntimeError as e:
        return str(e)
    return ""


n_files = len(glob.glob(os.path.join(folder, "*.vdb")))
msg = refused(preset="default", frame_start=5, frame_end=3)
check("End Frame 3 is before Start Frame 5" in msg, "end frame before start frame is refused (%r)" % msg)
bpy.context.view_layer.objects.active = scene.camera
msg = refused(preset="default", resolution=20, frame_start=1, frame_end=1, replace_active=True)
check("is not a VoxNoise cloud" in msg, "Replace Active on the camera is refused (%r)" % msg)
check(len(glob.glob(os.path.join(folder, "*.vdb"))) == n_files and
      [o for o in bpy.data.objects if o.type == "VOLUME"] == [obj], "and nothing changed")
bpy.context.view_layer.objects.active = obj

# Back to the cumulus for the render.
r = bpy.ops.object.voxnoise_cloud_add(preset="default", resolution=48, frame_start=1, frame_end=2,
                                      output_dir=out_root, engine="MODULE", replace_active=True)
check(r == {"FINISHED"}, "a third run (module, replace) finished")
scene.frame_set(1)

cam = scene.camera
cam.location = (0.0, -8.5, 1.9)
cam.rotation_euler = (1.5708, 0.0, 0.0)
vb.sun(scene, (0.7, 0.3, 0.5), 5.0)
vb.world(scene, color=(0.25, 0.4, 0.7, 1.0), strength=0.6)
vb.cycles(scene, 8)


def render(path, width, height, samples):
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = width, height, 100
    scene.cycles.samples = samples
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(path)
    px = list(img.pixels)
    bpy.data.images.remove(img)
    return [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]


with_cloud = render(os.path.join(work, "with_cloud.png"), 96, 72, 8)
obj.hide_render = True
without = render(os.path.join(work, "without.png"), 96, 72, 8)
obj.hide_render = False
diff = [abs(a - b) for a, b in zip(with_cloud, without)]
changed = sum(1 for d in diff if d > 0.05)
mean = sum(with_cloud) / len(with_cloud)
spread = (sum((v - mean) ** 2 for v in with_cloud) / len(with_cloud)) ** 0.5
print("render: mean %.3f, std %.3f, %d of %d pixels changed by the cloud" % (mean, spread, changed, len(diff)))
check(changed > len(diff) // 10, "the cloud shows in the Cycles render (%d of %d pixels)" % (changed, len(diff)))
check(spread > 0.02, "the render is not flat (std %.3f)" % spread)

save = os.environ.get("VOXNOISE_SAVE_RENDER")
if save:
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.voxnoise_cloud_add(preset="default", resolution=160, frame_start=1, frame_end=1,
                                      output_dir=out_root, engine="MODULE", replace_active=True)
    render(os.path.abspath(save), 480, 300, 64)
    print("saved %s" % save)

check.finish()
