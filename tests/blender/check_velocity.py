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
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vn_blender as vb  # noqa: E402  (after the path it is found on)
import bpy  # noqa: E402

voxnoise, work = vb.args(2)
check = vb.Checks("Blender velocity check")

out_dir, files = vb.make_cloud(voxnoise, work, """{
  "domain": {"min": [-1.3, -1.3, -1.3], "max": [1.3, 1.3, 1.3], "voxelSize": 0.05},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 3]},
  "velocity": {"scale": 4.0, "frequency": 0.8}
}""", extra=["--velocity"])
check(files == ["cloud_0001.vdb", "cloud_0002.vdb", "cloud_0003.vdb"], "voxnoise wrote cloud_0001..0003.vdb: %s" % files)

objects = vb.import_sequence(out_dir, files)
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
vb.principled_volume(vol, emission=3.0)
vb.camera(scene, (0.0, -5.5, 0.0))
vb.world(scene)
vb.cycles(scene, 16, (48, 48), seed=1)


def render(name, blur, velocity):
    scene.render.use_motion_blur = blur
    scene.render.motion_blur_shutter = 1.0
    vol.velocity_scale = 1.0 if velocity else 0.0
    scene.frame_set(2)
    lum = vb.render_sums(scene, os.path.join(work, name + ".png"))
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

check.finish()
