#!/usr/bin/env python3
"""How evenly `--tile I/N` splits a frame's work.

  tests/bench/tile_balance.py VOXNOISE SCENE [REPS]

For N = 2, 4, 8, 16 it runs `VOXNOISE cloud SCENE --frames 1 --threads 1 --tile I/N --force --quiet`
for every tile, REPS times (default 3), and takes the tile's CPU time: the child's user + sys from
os.wait4 (microseconds; /usr/bin/time's 10 ms ticks are too coarse for 0.1 s tiles), the least of
its runs. It prints the slowest tile over the mean per N. The frames go to a temporary folder.
"""
import os
import subprocess
import sys
import tempfile


def cpu_seconds(args):
    p = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    if status != 0:
        sys.exit(f"tile_balance.py: {' '.join(args)} failed: {p.stderr.read().decode(errors='replace').strip()}")
    return usage.ru_utime + usage.ru_stime


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__.strip())
    voxnoise, scene = sys.argv[1], sys.argv[2]
    reps = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    with tempfile.TemporaryDirectory(prefix="voxnoise_tiles.") as out:
        for n in (2, 4, 8, 16):
            times = []
            for i in range(1, n + 1):
                args = [voxnoise, "cloud", scene, "-o", out, "--frames", "1", "--threads", "1",
                        "--tile", f"{i}/{n}", "--force", "--quiet"]
                times.append(min(cpu_seconds(args) for _ in range(reps)))
            mean = sum(times) / n
            slowest = max(times)
            print(f"N={n}: slowest / mean {slowest / mean:.2f} (mean {mean:.3f} s, slowest {slowest:.3f} s, tile {times.index(slowest) + 1})")


if __name__ == "__main__":
    main()
