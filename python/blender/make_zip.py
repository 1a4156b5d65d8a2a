"""Make the installable Blender add-on zip: voxnoise_blender/ with the example scenes as presets.

    python3 make_zip.py OUT.zip ADDON_DIR EXAMPLES_DIR
"""
import os
import sys
import zipfile

out, addon, examples = sys.argv[1:4]
tmp = out + ".tmp"
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir(addon)):
        if name.endswith(".py"):
            z.write(os.path.join(addon, name), "voxnoise_blender/" + name)
    for name in sorted(os.listdir(examples)):
        if name.endswith(".json"):
            z.write(os.path.join(examples, name), "voxnoise_blender/presets/" + name)
os.replace(tmp, out)  # never a half-written zip
