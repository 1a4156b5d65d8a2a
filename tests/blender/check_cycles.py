"""voxnoise render --engine cycles renders a cloud frame through Blender 3.4 (the lit-preview issue:
"renders the same frame or sequence through Blender 3.4 with a sun, a sky and a Principled Volume
reading density").

Run by ctest (tests/blender/CMakeLists.txt) as
    blender -b --factory-startup --python-exit-code 1 --python check_cycles.py -- VOXNOISE WORKDIR
It makes a one-frame cloud, renders it with `voxnoise render --engine cycles` (a Blender of its own)
twice, with the sun in front of the camera and behind it, and checks: exit 0, the PNG of the asked
size, the cloud's pixels differ from the sky's, and the cloud lit from the camera's side is brighter
than the cloud lit from behind (the sun lamp and the density drive the picture).  The cloud is made
optically thick (--extinction 20: optical depth about 30 across): a thin one lit from behind glows
brighter than lit from the front (forward scattering, a silver lining), which is right but no test.
"""
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vn_blender as vb  # noqa: E402  (after the path it is found on)
import bpy  # noqa: E402

voxnoise, work = vb.args(2)
check = vb.Checks("Cycles render check")

frames, _ = vb.make_cloud(voxnoise, work, """{
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 1]}
}""")
vdb = os.path.join(frames, "cloud_0001.vdb")


def render(name, sun):
    png = os.path.join(work, name + ".png")
    r = subprocess.run([voxnoise, "render", vdb, "-o", png, "--engine", "cycles", "--size", "48x32", "--samples", "4",
                        "--camera", "0,0", "--sun", sun, "--extinction", "20"], capture_output=True, text=True)
    check(r.returncode == 0, "voxnoise render --engine cycles exits 0 (%d: %s)" % (r.returncode, r.stderr[-400:]))
    check(("-> " + png) in r.stdout, "it names the PNG it wrote: %r" % r.stdout)
    img = bpy.data.images.load(png)
    check(tuple(img.size) == (48, 32), "the PNG is 48 x 32 (%s)" % (tuple(img.size),))
    px = list(img.pixels)
    lum = [0.2126 * px[i] + 0.7152 * px[i + 1] + 0.0722 * px[i + 2] for i in range(0, len(px), 4)]
    # The centre (the cloud) against the corners (the sky).
    w, h = img.size
    centre = [lum[y * w + x] for y in range(h // 2 - 4, h // 2 + 4) for x in range(w // 2 - 4, w // 2 + 4)]
    corners = [lum[y * w + x] for y in (0, 1, h - 2, h - 1) for x in (0, 1, w - 2, w - 1)]
    return sum(centre) / len(centre), sum(corners) / len(corners)


front, sky_front = render("front", "0,10")   # the sun behind the camera: the visible side is lit
back, sky_back = render("back", "180,10")    # the sun behind the cloud: the visible side in shadow
print("cloud centre luminance: lit from the front %.3f, from behind %.3f; sky corners %.3f, %.3f" %
      (front, back, sky_front, sky_back))
check(abs(front - sky_front) > 0.02, "the cloud differs from the sky (%.3f against %.3f)" % (front, sky_front))
# Measured 0.567 against 0.401 (48 x 32, 4 samples); the margin asked: 25%.
check(front > 1.25 * back, "lit from the camera's side brighter than lit from behind (%.3f against %.3f)" % (front, back))

# A cloud with a velocity grid (voxnoise cloud --velocity) is motion-blurred by default, and not
# with --no-motion-blur: the render says so and the two pictures differ (Cycles' fixed seed makes
# two renders of one set-up identical, so any difference is the blur).
moving_dir, _ = vb.make_cloud(voxnoise, work, """{
  "domain": {"min": [-1.2, -1.2, -1.2], "max": [1.2, 1.2, 1.2], "voxelSize": 0.06},
  "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 1.0, "height": {"enabled": false}},
  "density": {"coverage": 2.0},
  "animation": {"frames": [1, 1], "fps": 24},
  "velocity": {"enabled": true, "scale": 40.0}
}""", out_name="moving")
moving = os.path.join(moving_dir, "cloud_0001.vdb")
pictures = {}
for name, extra in (("blurred", []), ("sharp", ["--no-motion-blur"])):
    png = os.path.join(work, name + ".png")
    r = subprocess.run([voxnoise, "render", moving, "-o", png, "--engine", "cycles", "--size", "48x32", "--samples", "4",
                        "--camera", "0,0", "--sun", "0,10", "--extinction", "20"] + extra, capture_output=True, text=True)
    check(r.returncode == 0, "%s: voxnoise render --engine cycles exits 0 (%d: %s)" % (name, r.returncode, r.stderr[-400:]))
    said = "motion blur from the velocity grid" in r.stdout
    check(said == (name == "blurred"), "%s: the render %s motion blur (%r)" % (name, "says" if name == "blurred" else "has no", r.stdout))
    pictures[name] = list(bpy.data.images.load(png).pixels)
diff = sum(abs(a - b) for a, b in zip(pictures["blurred"], pictures["sharp"])) / len(pictures["sharp"])
print("mean pixel difference, blurred against sharp: %.4f" % diff)
check(diff > 1e-3, "the velocity grid blurs the picture (mean difference %.4f)" % diff)

check.finish()
