#!/usr/bin/env python3
"""cloud_compare.py A B: the .vdb files under A and B are byte for byte equal but the header's UUID
(36 bytes at offset 21: magic 8, file version 4, library version 4 + 4, has-offsets 1)."""
import os
import sys

UUID_AT, UUID_BYTES = 21, 36


def vdbs(root):
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs if f.endswith('.vdb'))


a, b = sys.argv[1], sys.argv[2]
fa, fb = vdbs(a), vdbs(b)
if fa != fb:
    print('file lists differ:', sorted(set(fa) ^ set(fb)))
    sys.exit(1)
bad = 0
for f in fa:
    x = open(os.path.join(a, f), 'rb').read()
    y = open(os.path.join(b, f), 'rb').read()
    if len(x) != len(y) or x[:UUID_AT] != y[:UUID_AT] or x[UUID_AT + UUID_BYTES:] != y[UUID_AT + UUID_BYTES:]:
        bad += 1
        print('differs:', f, len(x), len(y))
print(len(fa), 'files,', bad, 'differ')
sys.exit(1 if bad or not fa else 0)
