#!/usr/bin/env python3
"""cloud_compare.py [--unpad] A B: the .vdb files under A and B are byte for byte equal but the header's UUID
(36 bytes at offset 21: magic 8, file version 4, library version 4 + 4, has-offsets 1).  --unpad: the
head padding entry (zz_block_padding) taken out of each file first, so that files written with and
without it compare."""
import os
import struct
import sys

UUID_AT, UUID_BYTES = 21, 36


def vdbs(root):
    return sorted(os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs if f.endswith('.vdb'))


args = [v for v in sys.argv[1:] if v != '--unpad']
a, b = args[0], args[1]
fa, fb = vdbs(a), vdbs(b)
if fa != fb:
    print('file lists differ:', sorted(set(fa) ^ set(fb)))
    sys.exit(1)
PAD = b'zz_block_padding'  # volumes/src/vdb_serialize.h kHeadPaddingName


def unpadded(data):
    """The file without its head padding entry: the file metadata's count one less, the entry
    gone, each grid's three stream offsets moved back (the descriptors follow one another: the
    next one starts at the grid's end offset)."""
    at = 57  # magic, versions, has-offsets, UUID
    count = struct.unpack_from('<i', data, at)[0]
    p = at + 4
    for i in range(count):
        start = p
        n = struct.unpack_from('<i', data, p)[0]; name = data[p + 4:p + 4 + n]; p += 4 + n
        n = struct.unpack_from('<i', data, p)[0]; p += 4 + n
        n = struct.unpack_from('<i', data, p)[0]; p += 4 + n
        if name == PAD:
            cut = p - start
            out = bytearray(data[:start] + data[p:])
            struct.pack_into('<i', out, at, count - 1)
            grids = struct.unpack_from('<i', out, p - cut)[0]
            q = p - cut + 4  # after the grid count: the descriptor's three strings, then the offsets
            for _ in range(grids):
                for _ in range(3):
                    q += 4 + struct.unpack_from('<i', out, q)[0]
                for k in range(3):
                    v = struct.unpack_from('<q', out, q + 8 * k)[0]
                    struct.pack_into('<q', out, q + 8 * k, v - cut)
                q = struct.unpack_from('<q', out, q + 16)[0]  # the end offset: the next descriptor
            return bytes(out)
    return data


unpad = '--unpad' in sys.argv
bad = 0
for f in fa:
    x = open(os.path.join(a, f), 'rb').read()
    y = open(os.path.join(b, f), 'rb').read()
    if unpad:
        x, y = unpadded(x), unpadded(y)
    if len(x) != len(y) or x[:UUID_AT] != y[:UUID_AT] or x[UUID_AT + UUID_BYTES:] != y[UUID_AT + UUID_BYTES:]:
        bad += 1
        print('differs:', f, len(x), len(y))
print(len(fa), 'files,', bad, 'differ')
sys.exit(1 if bad or not fa else 0)
