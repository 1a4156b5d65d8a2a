"""What the headless Blender 3.4 checks share (tests/blender/check_*.py, tests/python/check_blender_addon.py):
the arguments after `--`, the check list, a cloud made through the real command line, Blender's own
OpenVDB import of a numbered sequence, and the Cycles set-up (CPU, no denoiser, camera, sun, world).

A check script imports it after putting its own folder on sys.path:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import vn_blender as vb
"""
import os
import subprocess
import sys

import bpy


def args(count):
    """The @a count arguments after `--` on Blender's command line; the last one is a work folder,
    made here."""
    argv = sys.argv[sys.argv.index("--") + 1:]
    if len(argv) < count:
        raise SystemExit("expected %d arguments after --, got %r" % (count, argv))
    os.makedirs(argv[count - 1], exist_ok=True)
    return argv[:count]


class Checks:
    """Prints each check as `ok   ...` or `FAIL ...` (ctest fails on the latter) and raises at the end."""

    def __init__(self, name):
        self.name = name
        self.failures = []

    def __call__(self, cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        if not cond:
            self.failures.append(what)

    def finish(self):
        if self.failures:
            raise SystemExit("%s: %d failed: %s" % (self.name, len(self.failures), "; ".join(self.failures)))
        print("%s: all passed" % self.name)


def make_cloud(voxnoise, work, scene_text, out_name="frames", extra=()):
    """Writes @a scene_text to WORK/scene.json, runs `voxnoise cloud` into WORK/OUT_NAME and returns
    (folder, sorted .vdb names)."""
    scene_json = os.path.join(work, "scene.json")
    with open(scene_json, "w") as f:
        f.write(scene_text)
    out_dir = os.path.join(work, out_name)
    subprocess.run([voxnoise, "cloud", scene_json, "-o", out_dir, "--force", "--quiet"] + list(extra), check=True)
    return out_dir, sorted(f for f in os.listdir(out_dir) if f.endswith(".vdb"))


def import_sequence(out_dir, files):
    """An empty scene, then File > Import > OpenVDB of the numbered files; returns the volume objects."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.object.volume_import(filepath=os.path.join(out_dir, files[0]), directory=out_dir,
                                 files=[{"name": f} for f in files])
    return [o for o in bpy.context.scene.objects if o.type == "VOLUME"]


def principled_volume(target, emission=None):
    """A material of one Principled Volume (at its defaults but the emission strength, white, where
    given) on @a target (a mesh or volume's data); returns the node."""
    mat = bpy.data.materials.new("cloud")
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    pv = nt.nodes.new("ShaderNodeVolumePrincipled")
    nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
    if emission is not None:
        pv.inputs["Emission Strength"].default_value = emission
        pv.inputs["Emission Color"].default_value = (1.0, 1.0, 1.0, 1.0)
    target.materials.append(mat)
    return pv


def camera(scene, location, rotation=(1.5708, 0.0, 0.0)):
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    cam.location = location
    cam.rotation_euler = rotation
    scene.camera = cam
    return cam


def sun(scene, rotation, energy):
    s = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    scene.collection.objects.link(s)
    s.rotation_euler = rotation
    s.data.energy = energy
    return s


def world(scene, color=None, strength=0.0):
    """A world of one background colour (black: strength 0)."""
    w = bpy.data.worlds.new("world")
    w.use_nodes = True
    bg = w.node_tree.nodes["Background"]
    if color is not None:
        bg.inputs["Color"].default_value = color
    bg.inputs["Strength"].default_value = strength
    scene.world = w
    return w


def cycles(scene, samples, size=None, seed=None):
    """Cycles on the CPU without a denoiser (Debian's Blender has no OpenImageDenoise), PNG output."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    if seed is not None:
        scene.cycles.seed = seed
    scene.cycles.use_denoising = False
    for layer in scene.view_layers:
        layer.cycles.use_denoising = False
    if size is not None:
        scene.render.resolution_x, scene.render.resolution_y = size
        scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"


def render_sums(scene, path):
    """Renders the scene to @a path and returns each pixel's r + g + b."""
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    px = list(bpy.data.images.load(path).pixels)
    return [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]
