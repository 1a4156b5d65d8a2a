"""voxnoise.sample on 1M random 3D points against the C++ batch path on the same points.

    PYTHONPATH=build/python /usr/bin/python3 tests/python/bench_sample.py [N] [REPEATS]

The yardstick is voxnoise._voxnoise._eval_points_raw: noise::evalPoints called directly on the
same C-contiguous float64 points into float32, no checks, no conversion (what a C++ caller of the
batch path gets).  The runs are interleaved, so load from other processes hits both alike; the
ratio of the medians is the figure (docs/PERFORMANCE.md).  Not run by ctest: a timing asserts nothing.
"""
import statistics
import sys
import time

import numpy as np

import voxnoise
from voxnoise import _voxnoise as core

n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 15
pts = np.random.default_rng(1).uniform(-50.0, 50.0, (n, 3))
configs = [
    ("modified float (default)", {}, ["--noise", "modified"]),
    ("modified float, fbm 6 octaves", {"fractal": "fbm", "octaves": 6.0}, ["--noise", "modified", "--fractal", "fbm", "--octaves", "6"]),
]
print("N = %d points, %d interleaved repeats, batch target %s" % (n, repeats, voxnoise.batch_target()))
for label, kw, args in configs:
    times = {"C++ evalPoints (float32)": [], "sample(dtype=float32)": [], "sample() float64": []}
    for _ in range(repeats):
        t = time.perf_counter(); ref = core._eval_points_raw(pts, args); times["C++ evalPoints (float32)"].append(time.perf_counter() - t)
        t = time.perf_counter(); a = voxnoise.sample(pts, dtype=np.float32, **kw); times["sample(dtype=float32)"].append(time.perf_counter() - t)
        t = time.perf_counter(); b = voxnoise.sample(pts, **kw); times["sample() float64"].append(time.perf_counter() - t)
    assert np.array_equal(a, ref)
    base = statistics.median(times["C++ evalPoints (float32)"])
    print(label)
    for name, ts in times.items():
        med = statistics.median(ts)
        print("  %-26s median %8.2f ms  (%6.2f ns/point)  %.3fx" % (name, med * 1e3, med * 1e9 / n, med / base))
