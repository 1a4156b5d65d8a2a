#!/usr/bin/env bash
# Benchmark of voxnoise farm slurm on this machine: the same 8-frame sequence run locally, and as a
# Slurm job array with 1 and 2 slots (sbatch --array=...%K) on a local single-node cluster; prints
# the wall times and the per-task overhead ((Slurm 1-slot time - local time) / tasks).
#   tests/bench/bench_farm.sh [BUILD_DIR]     (as root; needs slurm-wlm and munge)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
vn=$(cd "$build/tools" && pwd)/voxnoise
work=$(mktemp -d /tmp/voxnoise_bench_farm.XXXX)
trap 'scancel -u root 2>/dev/null || true; bash scripts/slurm-local.sh stop "$work/cluster" >/dev/null 2>&1 || true' EXIT
chmod 755 "$work"   # munged runs as the munge user and must reach the cluster folder
conf=$(bash scripts/slurm-local.sh start "$work/cluster")
eval "$conf"
printf '{ "animation": {"frames": [1, 8]} }\n' > "$work/scene.json"   # the default cumulus, 8 frames

now() { date +%s.%N; }
calc() { awk "BEGIN { print $1 }"; }
wait_queue() { while [ -n "$(squeue -h -o %i)" ]; do sleep 0.1; done; }

t0=$(now); "$vn" cloud "$work/scene.json" -o "$work/local" --threads 1 --quiet; t1=$(now)
local_s=$(calc "$t1 - $t0")
for slots in 1 2; do
  t0=$(now)
  "$vn" farm slurm "$work/scene.json" -o "$work/slurm$slots" --max-running "$slots" >/dev/null
  wait_queue
  t1=$(now)
  eval "slurm_$slots=$(calc "$t1 - $t0")"
  # (the outputs equal the local run voxel for voxel: tests/farm checks that; the files' bytes differ
  # by the random UUID OpenVDB writes into every header)
  n=$(ls "$work/slurm$slots"/cloud_*.vdb | wc -l); [ "$n" -eq 8 ] || echo "warning: $n of 8 frames written with $slots slots"
done
overhead=$(calc "($slurm_1 - $local_s) / 8")
printf 'local, 1 thread, 8 frames:   %.2f s\n' "$local_s"
printf 'Slurm, 1 slot, 8 tasks:      %.2f s\n' "$slurm_1"
printf 'Slurm, 2 slots, 8 tasks:     %.2f s\n' "$slurm_2"
printf 'per-task overhead (1 slot):  %.2f s\n' "$overhead"
