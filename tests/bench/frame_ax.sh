#!/usr/bin/env bash
# One production-scale frame against OpenVDB AX in the same run.
#   - vdb_ax -v --threads 2 --opt O3: bench_ax.sh's 6-octave simplexnoise fBm written into the active
#     voxels of frame 1 of SCENE (made once, first), its execution time as vdb_ax -v reports it;
#   - then twice: voxnoise cloud SCENE --frames 1 --threads 2 --force --verbose, the frame loop and the fill
#     it reports, and /usr/bin/time's user, sys and peak RSS;
# ROUNDS times, interleaved, one line a run with the ratios AX / loop and AX / fill.
#   tests/bench/frame_ax.sh [BUILD_DIR] [SCENE] [ROUNDS]
# SCENE defaults to the default cumulus at voxel size 0.005 (1.54 G domain voxels, 92 M active).
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
vn=$(cd "$build/tools" && pwd)/voxnoise
rounds=${3:-3}
command -v vdb_ax >/dev/null || { echo "frame_ax.sh: vdb_ax not found (apt-get install libopenvdb-ax-tools, or scripts/setup.sh)" >&2; exit 2; }
work=$(mktemp -d /tmp/voxnoise_frame_ax.XXXX)
trap 'rm -rf "$work"' EXIT
if [ -n "${2:-}" ]; then scene=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); else
  scene=$work/s5.json
  printf '{"domain": {"voxelSize": 0.005}}\n' > "$scene"
fi
sed -n '/^cat > "$work\/fbm.ax" <<.EOF.$/,/^EOF$/p' tests/bench/bench_ax.sh | sed '1d;$d' > "$work/fbm.ax"   # bench_ax.sh's program
"$vn" cloud "$scene" -o "$work/in" --frames 1 --threads 2 --quiet
input=$(ls "$work"/in/*.vdb | head -1)
for r in $(seq "$rounds"); do
  ax=$(vdb_ax -v --threads 2 --opt O3 -i "$input" -f "$work/fbm.ax" -o "$work/ax.vdb" 2>&1 |
       awk '/Execution success/ { getline; gsub(/[^0-9.]/, "", $0); print; exit }')
  for k in 1 2; do
    /usr/bin/time -f "%U %S %M" -o "$work/t.txt" "$vn" cloud "$scene" -o "$work/out" --frames 1 --threads 2 --force --verbose > "$work/log.txt" 2>&1
    fill=$(sed -n 's/.*fill \([0-9.]*\) s + write \([0-9.]*\) s.*/\1/p' "$work/log.txt")
    loop=$(sed -n 's/.*frame loop \([0-9.]*\) s.*/\1/p' "$work/log.txt")
    read -r usr sys rss < "$work/t.txt"
    awk -v r="$r" -v ax="$ax" -v loop="$loop" -v fill="$fill" -v u="$usr" -v s="$sys" -v m="$rss" 'BEGIN {
      printf "round %s: vdb_ax %.1f s, frame loop %.3f s, fill %.3f s, user %s s, sys %s s, peak RSS %s KB: AX / loop %.2fx, AX / fill %.2fx\n",
             r, ax, loop, fill, u, s, m, ax / loop, ax / fill }'
  done
done
