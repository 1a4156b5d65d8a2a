#!/usr/bin/env bash
# The cloud issue's comparison with OpenVDB AX, in one run on this machine:
#   - voxnoise: the default animated cumulus, FRAMES frames on 2 threads, per frame: the whole
#     command (start-up included: loading libopenvdb alone takes ~75 ms here), and the frame loop
#     the command reports (fill, allocation, compression and file writing of every frame);
#   - vdb_ax --threads 2 --opt O3: a 6-octave simplexnoise fBm written into the active voxels of
#     frame 1 of that cloud (the same voxels), its execution time as vdb_ax -v reports it (reading,
#     compiling and writing the file are left out: they are not the noise).
# Both are repeated REPS times, interleaved; medians are printed with their ratio.
#   tests/bench/bench_ax.sh [BUILD_DIR] [FRAMES] [REPS]      (needs libopenvdb-ax-tools: scripts/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
frames=${2:-48}
reps=${3:-5}
vn=$(cd "$build/tools" && pwd)/voxnoise
command -v vdb_ax >/dev/null || { echo "bench_ax.sh: vdb_ax not found (apt-get install libopenvdb-ax-tools, or scripts/setup.sh)" >&2; exit 2; }
work=$(mktemp -d /tmp/voxnoise_bench_ax.XXXX)
trap 'rm -rf "$work"' EXIT

printf '{ "animation": {"frames": [1, %d]} }\n' "$frames" > "$work/scene.json"   # the default cumulus
"$vn" cloud "$work/scene.json" -o "$work/warm" --frames 1-1 --quiet           # frame 1: the AX input
cat > "$work/fbm.ax" <<'EOF'
// 6-octave fBm of AX's simplex noise at the voxel's world position (gain 0.5, lacunarity 2)
vec3d p = getvoxelpws();
float sum = 0.0f;
float amp = 1.0f;
float freq = 1.0f;
for (int i = 0; i < 6; ++i) {
    sum += amp * simplexnoise(p * freq);
    amp *= 0.5f;
    freq *= 2.0f;
}
@density = sum;
EOF
active=$("$vn" info "$work/warm/cloud_0001.vdb" | awk '/active voxels:/ { print $3; exit }')

now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
: > "$work/vn.txt"
: > "$work/loop.txt"
: > "$work/ax.txt"
for r in $(seq "$reps"); do
  t0=$(now)
  "$vn" cloud "$work/scene.json" -o "$work/seq" --threads 2 --force > "$work/log.txt"
  t1=$(now)
  awk "BEGIN { print ($t1 - $t0) * 1000 / $frames }" >> "$work/vn.txt"
  sed -n 's/.* \([0-9.]*\) ms per frame written.*/\1/p' "$work/log.txt" >> "$work/loop.txt"
  vdb_ax -v --threads 2 --opt O3 -i "$work/warm/cloud_0001.vdb" -f "$work/fbm.ax" -o "$work/ax.vdb" 2>&1 |
    awk '/Execution success/ { getline; gsub(/[^0-9.]/, "", $0); print; exit }' >> "$work/ax.txt"
done
vn_ms=$(median < "$work/vn.txt")
loop_ms=$(median < "$work/loop.txt")
ax_ms=$(median < "$work/ax.txt")
echo "machine: $(nproc) cores, $(lscpu | awk -F: '/Model name/ { gsub(/^ +/, "", $2); print $2; exit }'); load before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "voxnoise cloud, $frames frames, --threads 2, whole command per frame (ms): $(tr '\n' ' ' < "$work/vn.txt")"
echo "voxnoise cloud, the frame loop per frame (ms): $(tr '\n' ' ' < "$work/loop.txt")"
echo "vdb_ax --threads 2 --opt O3, 6-octave simplexnoise fBm over $active active voxels, execution (ms): $(tr '\n' ' ' < "$work/ax.txt")"
awk -v v="$vn_ms" -v l="$loop_ms" -v a="$ax_ms" -v n="$active" 'BEGIN {
  printf "median: vdb_ax %.1f ms (%.1f ns per voxel-octave); voxnoise %.2f ms per frame whole command: %.1fx; %.2f ms per frame in the frame loop: %.1fx (target >= 10x)\n", a, a * 1e6 / (n * 6), v, a / v, l, a / l }'
