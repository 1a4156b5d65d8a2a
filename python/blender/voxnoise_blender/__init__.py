"""VoxNoise clouds in Blender: Add > VoxNoise Cloud makes an animated cloud sequence and imports it.

The operator writes the frames with the `voxnoise` Python module (the same files as `voxnoise
cloud`), or with the `voxnoise` executable where the module cannot be imported, into a folder of
the object's own, and imports them as one Volume object whose Principled Volume reads the grid
`density` (and whose velocity grid is `velocity` where the files have one).  It sets the scene's
frame range to the cloud's and shows its progress in the status bar.  Run again with "Replace
Active" on a VoxNoise cloud, it deletes that object's files, writes the new ones and reloads them.
"""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

bl_info = {
    "name": "VoxNoise Clouds",
    "author": "VoxNoise",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Add > VoxNoise Cloud",
    "description": "Animated fractal-noise cloud sequences (OpenVDB) made by VoxNoise, imported as a Volume",
    "category": "Add Mesh",
}

_HERE = os.path.dirname(os.path.abspath(__file__))
_FOLDER_KEY = "voxnoise_folder"  # custom property: the object's own output folder


def _preset_dirs():
    """Presets: the zip's presets/ (examples/*.json), else the repository's examples/ (add-on run from python/blender)."""
    return [os.path.join(_HERE, "presets"), os.path.normpath(os.path.join(_HERE, "..", "..", "..", "examples"))]


def _preset_files():
    for d in _preset_dirs():
        files = sorted(glob.glob(os.path.join(d, "*.json")))
        if files:
            return files
    return []


_preset_cache = []  # Blender keeps no reference to a dynamic enum's strings: this list must


def _preset_items(self, context):
    items = [("default", "Default cumulus", "The default animated cumulus (voxnoise cloud with no scene)")]
    for path in _preset_files():
        name = os.path.splitext(os.path.basename(path))[0]
        with open(path, encoding="utf-8") as f:
            first = f.readline().strip()
        items.append((name, name.capitalize(), first.lstrip("/ ") if first.startswith("//") else path))
    _preset_cache[:] = items
    return _preset_cache


def _preset_path(name):
    if name == "default":
        return None
    for path in _preset_files():
        if os.path.splitext(os.path.basename(path))[0] == name:
            return path
    raise ValueError("VoxNoise: no preset %r" % name)


class VoxNoisePreferences(bpy.types.AddonPreferences):
    bl_idname = __name__

    module_path: StringProperty(
        name="Module folder", subtype="DIR_PATH",
        description="Folder holding the voxnoise Python package (e.g. the build's build/python); empty: "
                    "where python3 finds it (cmake --install puts it into dist-packages)")
    executable: StringProperty(
        name="voxnoise executable", subtype="FILE_PATH",
        description="The voxnoise command, used where the module cannot be imported; empty: voxnoise on PATH")

    def draw(self, context):
        self.layout.prop(self, "module_path")
        self.layout.prop(self, "executable")


def _prefs(context):
    addon = context.preferences.addons.get(__name__)
    return addon.preferences if addon else None


def _installed():
    """The module folder and executable of the install this zip came from (installed.json, written
    by cmake --install for its prefix); empty where the zip is the build's."""
    try:
        with open(os.path.join(_HERE, "installed.json"), encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def _import_module(context):
    """The voxnoise module, or None (then the executable does the work)."""
    prefs = _prefs(context)
    for extra in (prefs.module_path if prefs else "", os.environ.get("VOXNOISE_PYTHON_PATH", ""),
                  _installed().get("module_path", "")):
        extra = bpy.path.abspath(extra) if extra else ""
        if extra and os.path.isdir(extra) and extra not in sys.path:
            sys.path.insert(0, extra)
    try:
        import voxnoise
        return voxnoise if getattr(voxnoise, "HAVE_VOLUMES", False) else None
    except ImportError:
        return None


def _executable(context):
    prefs = _prefs(context)
    candidates = (bpy.path.abspath(prefs.executable) if prefs and prefs.executable else "",
                  _installed().get("executable", ""), shutil.which("voxnoise") or "")
    exe = next((c for c in candidates if c and os.path.isfile(c)), "")
    if not exe:
        raise RuntimeError("VoxNoise: neither the voxnoise Python module nor the voxnoise executable was found; "
                           "install VoxNoise (cmake --install) or set the add-on's preferences")
    return exe


def _canonical_scene(module, exe, preset):
    """The preset with every default filled in (what `voxnoise cloud --print-scene` prints)."""
    if module is not None:
        return module.Scene(preset).to_dict()
    r = subprocess.run([exe, "cloud"] + ([preset] if preset else []) + ["--print-scene"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    return json.loads(r.stdout)


def _output_root(path):
    if path.startswith("//") and not bpy.data.filepath:  # an unsaved file has no folder of its own
        return os.path.join(tempfile.gettempdir(), "voxnoise", path[2:])
    return bpy.path.abspath(path)


class _Status:
    """Progress in the status bar and the cursor (also in background mode, where it prints)."""

    def __init__(self, context, total):
        self.wm, self.workspace, self.total = context.window_manager, context.workspace, total
        self.wm.progress_begin(0, total)

    def update(self, done, frame):
        self.wm.progress_update(done)
        text = "VoxNoise: frame %d written (%d of %d)" % (frame, done, self.total)
        if self.workspace is not None:
            self.workspace.status_text_set(text)
            if not bpy.app.background:
                bpy.ops.wm.redraw_timer(type="DRAW_WIN_SWAP", iterations=1)  # show it during the run
        else:
            print(text)

    def end(self):
        self.wm.progress_end()
        if self.workspace is not None:
            self.workspace.status_text_set(None)


def _write_frames(module, exe, scene, folder, first, last, threads, status):
    scene_file = os.path.join(folder, "scene.json")
    with open(scene_file, "w", encoding="utf-8") as f:
        json.dump(scene, f, indent=2)
    if module is not None:
        module.cloud(module.Scene(scene), folder, frames=(first, last), threads=threads, force=True,
                     progress=lambda done, total, info: status.update(done, info["frame"]))
        return
    cmd = [exe, "cloud", scene_file, "-o", folder, "--frames", "%d-%d" % (first, last), "--force",
           "--threads", str(threads)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in p.stdout:
        m = re.match(r"frame (-?\d+) \((\d+)/\d+", line)
        if m:
            status.update(int(m.group(2)), int(m.group(1)))
    err = p.stderr.read()
    if p.wait() != 0:
        raise RuntimeError(err.strip() or "voxnoise cloud failed (exit %d)" % p.returncode)


def _material(name):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.location = (300, 0)
    pv = nt.nodes.new("ShaderNodeVolumePrincipled")
    pv.inputs["Density Attribute"].default_value = "density"  # the grid voxnoise writes
    # voxnoise densities are in [0, 1]; at Blender's 1 per metre a cloud of a few metres is a haze.
    pv.inputs["Density"].default_value = 6.0
    nt.links.new(pv.outputs["Volume"], out.inputs["Volume"])
    return mat


class OBJECT_OT_voxnoise_cloud_add(bpy.types.Operator):
    """Make an animated VoxNoise cloud sequence and import it as a Volume object"""
    bl_idname = "object.voxnoise_cloud_add"
    bl_label = "Add VoxNoise Cloud"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", items=_preset_items, description="Scene: the default cumulus or an example")
    resolution: IntProperty(name="Resolution", default=96, min=8, max=2048,
                            description="Voxels along the longest side of the scene's domain (sets /domain/voxelSize)")
    frame_start: IntProperty(name="Start Frame", default=1, min=0)
    frame_end: IntProperty(name="End Frame", default=24, min=0)
    output_dir: StringProperty(name="Output Folder", subtype="DIR_PATH", default="//voxnoise/",
                               description="Each cloud object writes into a folder of its own name below this one")
    threads: IntProperty(name="Threads", default=0, min=0, description="0 = all cores (the voxels are the same)")
    engine: EnumProperty(name="Writer", default="AUTO", items=[
        ("AUTO", "Automatic", "The Python module where it imports, else the voxnoise executable"),
        ("MODULE", "Python module", "The voxnoise Python module"),
        ("EXECUTABLE", "Executable", "The voxnoise command line")])
    velocity: BoolProperty(name="Velocity", default=False,
                           description="Also write a 'velocity' grid (curl noise, world units per second) for motion blur")
    replace_active: BoolProperty(name="Replace Active", default=False,
                                 description="Regenerate the active VoxNoise cloud: its files are replaced and reloaded")

    def invoke(self, context, event):
        obj = context.active_object
        self.replace_active = bool(obj is not None and _FOLDER_KEY in obj)
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        if self.frame_end < self.frame_start:
            self.report({"ERROR"}, "End Frame %d is before Start Frame %d" % (self.frame_end, self.frame_start))
            return {"CANCELLED"}
        try:
            module = _import_module(context) if self.engine != "EXECUTABLE" else None
            if self.engine == "MODULE" and module is None:
                raise RuntimeError("VoxNoise: the voxnoise Python module does not import; set its folder in the "
                                   "add-on's preferences or use Writer: Executable")
            exe = _executable(context) if module is None else None
            obj = self._run(context, module, exe)
        except (RuntimeError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "VoxNoise: %s, frames %d-%d in %s (%s)" % (
            obj.name, self.frame_start, self.frame_end, obj[_FOLDER_KEY], "module" if module else exe))
        return {"FINISHED"}

    def _run(self, context, module, exe):
        scene = _canonical_scene(module, exe, _preset_path(self.preset))
        lo, hi = scene["domain"]["min"], scene["domain"]["max"]
        scene["domain"]["voxelSize"] = max(hi[a] - lo[a] for a in range(3)) / self.resolution
        if self.velocity:
            scene.setdefault("velocity", {})["enabled"] = True
        target = context.active_object if self.replace_active else None
        if target is not None and (target.type != "VOLUME" or _FOLDER_KEY not in target):
            raise RuntimeError("VoxNoise: the active object %r is not a VoxNoise cloud; turn off Replace Active"
                               % target.name)
        if target is not None:
            folder = target[_FOLDER_KEY]
        else:
            name = "VoxNoise %s" % self.preset
            base = name
            i = 1
            while name in bpy.data.objects or os.path.exists(os.path.join(_output_root(self.output_dir), name)):
                i += 1
                name = "%s.%03d" % (base, i)
            folder = os.path.join(_output_root(self.output_dir), name)
        os.makedirs(folder, exist_ok=True)
        # Regenerating replaces the object's files: none of the old frames may stay behind.
        for old in glob.glob(os.path.join(folder, "*.vdb")):
            os.remove(old)

        status = _Status(context, self.frame_end - self.frame_start + 1)
        try:
            _write_frames(module, exe, scene, folder, self.frame_start, self.frame_end, self.threads, status)
        finally:
            status.end()
        pattern = scene["outputs"]["path"]
        first_file = os.path.join(folder, re.sub(r"#+", lambda m: "%0*d" % (len(m.group(0)), self.frame_start),
                                                 pattern))
        if target is None:
            vol = bpy.data.volumes.new(name)
            obj = bpy.data.objects.new(name, vol)
            context.collection.objects.link(obj)
            vol.materials.append(_material(name))
        else:
            obj, vol = target, target.data
        obj[_FOLDER_KEY] = folder
        obj["voxnoise_preset"] = self.preset
        vol.filepath = first_file
        vol.is_sequence = True
        vol.sequence_mode = "CLIP"
        # Scene frame f shows file f: Blender reads file (f - frame_start + 1) + frame_offset.
        vol.frame_start = self.frame_start
        vol.frame_duration = self.frame_end - self.frame_start + 1
        vol.frame_offset = self.frame_start - 1
        context.scene.frame_start, context.scene.frame_end = self.frame_start, self.frame_end
        context.scene.frame_set(self.frame_start)
        vol.grids.load()
        names = {g.name for g in vol.grids}
        # Motion blur reads the velocity grid (Volume.velocity_grid, Blender 3.4), written by a scene
        # with /velocity/enabled (volumes/velocity.h) in world units per second: Blender's default
        # unit, FRAME, would read them as per frame (24 times the blur at 24 fps).
        if "velocity" in names and hasattr(vol, "velocity_grid"):
            vol.velocity_grid = "velocity"
            vol.velocity_unit = "SECOND"
        if target is None:
            for o in context.view_layer.objects:
                o.select_set(False)
            obj.select_set(True)
            context.view_layer.objects.active = obj
        return obj


def _menu(self, context):
    self.layout.operator(OBJECT_OT_voxnoise_cloud_add.bl_idname, text="VoxNoise Cloud", icon="OUTLINER_OB_VOLUME")


_classes = (VoxNoisePreferences, OBJECT_OT_voxnoise_cloud_add)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.VIEW3D_MT_add.append(_menu)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(_menu)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
