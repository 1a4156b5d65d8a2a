"""A prefix install (cmake --install BUILD --prefix P) as the docs say to use it, in Debian's Blender 3.4.

Run by ctest (tests/python/CMakeLists.txt) as
    blender -b --factory-startup --python-exit-code 1 --python check_prefix_install.py -- BUILD WORK
with BLENDER_USER_SCRIPTS / BLENDER_USER_CONFIG in WORK.  It installs BUILD into WORK/prefix, then
checks that /usr/bin/python3 imports that prefix's module with the one PYTHONPATH line the install
prints, and that the add-on installed from P/share/voxnoise/voxnoise_blender.zip, with empty
preferences, finds that prefix's module and executable.  Any failed check makes Blender exit 1.
"""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blender"))
import vn_blender as vb  # noqa: E402
import bpy  # noqa: E402

build, work = vb.args(2)
prefix = os.path.join(work, "prefix")
shutil.rmtree(prefix, ignore_errors=True)
check = vb.Checks("prefix install check")

r = subprocess.run(["cmake", "--install", build, "--prefix", prefix], capture_output=True, text=True)
check(r.returncode == 0, "cmake --install --prefix exits 0: %s" % r.stderr[-400:])
hint = [line for line in r.stdout.splitlines() if "PYTHONPATH=" in line]
check(len(hint) == 1, "the install prints the module's PYTHONPATH line once: %s" % hint)
site = hint[0].split("PYTHONPATH=")[1].split()[0] if hint else ""
check(site.startswith(prefix + "/"), "the line names a folder of the prefix: %s" % site)
p = subprocess.run(["/usr/bin/python3", "-c", "import voxnoise; print(voxnoise.__file__)"],
                   env=dict(os.environ, PYTHONPATH=site), capture_output=True, text=True)
check(p.returncode == 0 and p.stdout.startswith(site), "python3 imports the prefix's module: %s %s" % (p.stdout, p.stderr))

zip_path = os.path.join(prefix, "share", "voxnoise", "voxnoise_blender.zip")
bpy.ops.preferences.addon_install(filepath=zip_path)
bpy.ops.preferences.addon_enable(module="voxnoise_blender")
import voxnoise_blender  # noqa: E402  (installed just above)

prefs = bpy.context.preferences.addons["voxnoise_blender"].preferences
check(prefs.module_path == "" and prefs.executable == "", "the preferences are empty")
module = voxnoise_blender._import_module(bpy.context)
check(module is not None and module.__file__.startswith(site),
      "the add-on imports the prefix's module: %s" % (module.__file__ if module else None))
check(voxnoise_blender._executable(bpy.context) == os.path.join(prefix, "bin", "voxnoise"),
      "the add-on runs the prefix's voxnoise: %s" % voxnoise_blender._executable(bpy.context))
check.finish()
