"""Make the installable Blender add-on zip: voxnoise_blender/ with the example scenes as presets.

    python3 make_zip.py OUT.zip ADDON_DIR EXAMPLES_DIR [MODULE_DIR EXECUTABLE]

With MODULE_DIR and EXECUTABLE (cmake --install gives them for its prefix), the zip also holds
installed.json, where the add-on finds the voxnoise module and executable of that install.
"""
import json
import os
import sys
import zipfile

out, addon, examples = sys.argv[1:4]
installed = sys.argv[4:6]
os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    if installed:
        z.writestr("voxnoise_blender/installed.json",
                   json.dumps({"module_path": installed[0], "executable": installed[1]}, indent=2) + "\n")
    for name in sorted(os.listdir(addon)):
        if name.endswith(".py"):
            z.write(os.path.join(addon, name), "voxnoise_blender/" + name)
    for name in sorted(os.listdir(examples)):
        if name.endswith(".json"):
            z.write(os.path.join(examples, name), "voxnoise_blender/presets/" + name)
os.replace(tmp, out)  # never a half-written zip
