"""Exports Blender 3.4's Suzanne as a new user would: File > Export > Wavefront OBJ
and Stanford PLY with the default options (OBJ: UVs and normals, Y up; PLY: UVs and normals,
Z up), and STL.  The fixture of tests/blender's displacement tests; run by ctest as
    blender -b --factory-startup --python-exit-code 1 --python export_suzanne.py -- WORKDIR
Also writes WORKDIR/suzanne.json: what the re-import check compares with (Blender's vertex count,
distinct positions, open edges by position).
"""
import json
import os
import sys

import bpy

work = sys.argv[sys.argv.index("--") + 1:][0]
os.makedirs(work, exist_ok=True)
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_monkey_add()
obj = bpy.context.object
me = obj.data


def open_edges_by_position(mesh):
    """Edges (as pairs of positions) used by other than two faces: the surface's holes."""
    key = {v.index: tuple(v.co) for v in mesh.vertices}
    uses = {}
    for p in mesh.polygons:
        vs = list(p.vertices)
        for i in range(len(vs)):
            e = tuple(sorted((key[vs[i]], key[vs[(i + 1) % len(vs)]])))
            uses[e] = uses.get(e, 0) + 1
    return sum(1 for n in uses.values() if n != 2)


info = {
    "vertices": len(me.vertices),
    "positions": len({tuple(v.co) for v in me.vertices}),
    "triangles": sum(len(p.vertices) - 2 for p in me.polygons),
    "open_edges": open_edges_by_position(me),
}
bpy.ops.wm.obj_export(filepath=os.path.join(work, "suzanne.obj"))
bpy.ops.export_mesh.ply(filepath=os.path.join(work, "suzanne.ply"))
bpy.ops.export_mesh.stl(filepath=os.path.join(work, "suzanne.stl"))
with open(os.path.join(work, "suzanne.json"), "w") as f:
    json.dump(info, f)
print("exported Suzanne:", info)
