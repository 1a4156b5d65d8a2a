#!/usr/bin/python3
"""Writes a UV sphere as a binary PLY (x y z, nx ny nz, s t), as Blender's UV sphere is laid out:
RINGS bands, SEGMENTS around, the seam column twice (u = 0 and u = 1) and a pole vertex per
segment.  For timing `voxnoise displace` on the vertex path (docs/PERFORMANCE.md):
    make_sphere_mesh.py OUT.ply RINGS SEGMENTS      (1000 1000: 1,001,999 vertices)
"""
import math
import struct
import sys

out, rings, segs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
verts = []
for i in range(segs):
    verts.append((0.0, 0.0, 1.0, (i + 0.5) / segs, 1.0))
for j in range(1, rings):
    th = math.pi * j / rings
    st, ct = math.sin(th), math.cos(th)
    for i in range(segs + 1):
        ph = 2 * math.pi * (i % segs) / segs
        verts.append((st * math.cos(ph), st * math.sin(ph), ct, i / segs, 1.0 - j / rings))
south = len(verts)
for i in range(segs):
    verts.append((0.0, 0.0, -1.0, (i + 0.5) / segs, 0.0))
ring = lambda j, i: segs + (j - 1) * (segs + 1) + i  # noqa: E731
faces = []
for i in range(segs):
    faces.append((i, ring(1, i), ring(1, i + 1)))
    for j in range(1, rings - 1):
        a, b, c, d = ring(j, i), ring(j + 1, i), ring(j + 1, i + 1), ring(j, i + 1)
        faces.append((a, b, c))
        faces.append((a, c, d))
    faces.append((ring(rings - 1, i), south + i, ring(rings - 1, i + 1)))
with open(out, "wb") as f:
    f.write(("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
             "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float s\n"
             "property float t\nelement face %d\nproperty list uchar uint vertex_indices\nend_header\n"
             % (len(verts), len(faces))).encode())
    vs = struct.Struct("<8f")
    f.write(b"".join(vs.pack(x, y, z, x, y, z, u, v) for x, y, z, u, v in verts))
    fs = struct.Struct("<B3I")
    f.write(b"".join(fs.pack(3, *t) for t in faces))
print("%s: %d vertices, %d triangles" % (out, len(verts), len(faces)))
