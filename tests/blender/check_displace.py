"""Blender 3.4 re-imports what `voxnoise displace` made of its own Suzanne.

Run by ctest (tests/blender/CMakeLists.txt) after export_suzanne.py (the fixture) as
    blender -b --factory-startup --python-exit-code 1 --python check_displace.py -- VOXNOISE SUZANNE_DIR WORKDIR
It displaces the default OBJ and PLY exports through the real command line (default --up: y for
.obj, z for .ply), imports the results with Blender's own importers, and checks for each:
  - the vertex count: the OBJ one vertex per position (505: Suzanne's 507 vertices, two pairs of
    which coincide; the OBJ writer gives one `v` per position), the PLY as many as Blender's import
    of its own PLY (556, split at the UV seams);
  - a UV layer, with the UVs of the input; the input's faces (quads as quads); the 968 triangles;
  - no new hole: the edges (by position) used by other than two faces are Suzanne's own 42;
  - it stands as the input did (the bounding box within 0.1 of Suzanne's) and it moved;
  - the OBJ and the PLY give the same surface in Blender (the noise is sampled in the scene's
    Z-up frame whichever the file's up axis).
Any failed check raises, and --python-exit-code makes Blender exit 1.
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vn_blender as vb  # noqa: E402  (after the path it is found on)
import bpy  # noqa: E402
from mathutils import kdtree  # noqa: E402

voxnoise, suzanne, work = vb.args(3)
info = json.load(open(os.path.join(suzanne, "suzanne.json")))
check = vb.Checks("Blender displace check")


class Imported:
    """What Blender's importer made of a file, copied out of Blender's data (which the next
    import's factory reset frees)."""

    def __init__(self, path):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if path.endswith(".obj"):
            bpy.ops.wm.obj_import(filepath=path)
        else:
            bpy.ops.import_mesh.ply(filepath=path)
        objs = [o for o in bpy.context.scene.objects if o.type == "MESH"]
        check(len(objs) == 1, "%s: one mesh object (%d)" % (os.path.basename(path), len(objs)))
        o = objs[0]
        # World coordinates: the importer's axis conversion, wherever it put it.
        self.co = [(o.matrix_world @ v.co).copy() for v in o.data.vertices]
        self.polygons = [list(p.vertices) for p in o.data.polygons]
        self.uv_layers = len(o.data.uv_layers)
        self.uvs = {(round(d.uv[0], 4), round(d.uv[1], 4)) for d in o.data.uv_layers[0].data} if o.data.uv_layers else set()


def open_edges_by_position(m):
    key = [tuple(round(c, 5) for c in co) for co in m.co]
    uses = {}
    for vs in m.polygons:
        for i in range(len(vs)):
            e = tuple(sorted((key[vs[i]], key[vs[(i + 1) % len(vs)]])))
            uses[e] = uses.get(e, 0) + 1
    return sum(1 for n in uses.values() if n != 2)


def bounds(m):
    return [(min(co[a] for co in m.co), max(co[a] for co in m.co)) for a in range(3)]


def tree_of(points):
    tree = kdtree.KDTree(len(points))
    for i, co in enumerate(points):
        tree.insert(co, i)
    tree.balance()
    return tree


surfaces = {}
for ext, want_vertices in ((".obj", info["positions"]), (".ply", None)):
    src = os.path.join(suzanne, "suzanne" + ext)
    out = os.path.join(work, "displaced" + ext)
    run = subprocess.run([voxnoise, "displace", "--mesh", src, "-o", out, "--amplitude", "0.05"],
                         capture_output=True, text=True)
    print(run.stdout.strip())
    check(run.returncode == 0, "%s: voxnoise displace exits 0 (%d: %s)" % (ext, run.returncode, run.stderr.strip()[:300]))
    check(("%d positions" % info["positions"]) in run.stdout, "%s: the report counts %d positions" % (ext, info["positions"]))
    original = Imported(src)
    displaced = Imported(out)
    if want_vertices is None:
        want_vertices = len(original.co)
    check(len(displaced.co) == want_vertices, "%s: %d vertices re-imported (want %d)" % (ext, len(displaced.co), want_vertices))
    check(displaced.uv_layers >= 1, "%s: a UV layer" % ext)
    check(displaced.uvs == original.uvs, "%s: the UVs of the input (%d distinct, input %d)"
          % (ext, len(displaced.uvs), len(original.uvs)))
    sizes = lambda m: sorted(len(p) for p in m.polygons)
    check(sizes(displaced) == sizes(original), "%s: the input's faces (%d polygons, %d quads; input %d, %d)"
          % (ext, len(displaced.polygons), sizes(displaced).count(4), len(original.polygons), sizes(original).count(4)))
    tris = sum(len(p) - 2 for p in displaced.polygons)
    check(tris == info["triangles"], "%s: %d triangles (want %d)" % (ext, tris, info["triangles"]))
    positions = len({tuple(co) for co in displaced.co})
    check(positions == info["positions"], "%s: %d distinct positions (want %d)" % (ext, positions, info["positions"]))
    holes = open_edges_by_position(displaced)
    check(holes == info["open_edges"], "%s: %d open edges by position, Suzanne's own %d" % (ext, holes, info["open_edges"]))
    bo, bd = bounds(original), bounds(displaced)
    check(all(abs(bo[a][k] - bd[a][k]) < 0.1 for a in range(3) for k in range(2)),
          "%s: stands as the input (bounds %s vs %s)" % (ext, bd, bo))
    tree = tree_of(original.co)
    moved = max(tree.find(co)[2] for co in displaced.co)
    check(moved > 0.005, "%s: the surface moved (up to %.4f)" % (ext, moved))
    surfaces[ext] = displaced.co

tree = tree_of(surfaces[".ply"])
apart = max(tree.find(co)[2] for co in surfaces[".obj"])
check(apart < 1e-4, "the OBJ (Y up) and the PLY (Z up) give one surface in Blender (%.2g apart)" % apart)

check.finish()
