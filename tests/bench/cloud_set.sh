#!/usr/bin/env bash
# cloud_set.sh VOXNOISE OUTDIR: the comparison set of the fill (docs/PERFORMANCE.md, "How to measure here"):
# the 48 default frames and frames 1-3 of each examples/*.json, written by the binary VOXNOISE.
# Compare two sets with tests/bench/cloud_compare.py (every byte but the header's UUID).
set -euo pipefail
exe=$1; out=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$out"; mkdir -p "$out"
"$exe" cloud -o "$out/default" --force --quiet
for f in "$root"/examples/*.json; do
  "$exe" cloud "$f" -o "$out/$(basename "$f" .json)" --frames 1-3 --force --quiet
done
