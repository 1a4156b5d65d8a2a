#!/usr/bin/env bash
# run_fuzzer.sh FUZZER CORPUS ARTIFACTS SECONDS MAX_LEN: one bounded libFuzzer run (tests/fuzz/CMakeLists.txt).
# The committed corpus is copied to a temporary folder that the run may add to, so the
# checkout is never changed; a crashing, leaking or slow input is kept in ARTIFACTS and its
# path printed. Exit status: libFuzzer's (0 when SECONDS passed with no finding).
set -euo pipefail
fuzzer=$1 corpus=$2 artifacts=$3 seconds=$4 max_len=$5
work=$(mktemp -d "${TMPDIR:-/tmp}/voxnoise-fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT
cp -r "$corpus/." "$work/"
mkdir -p "$artifacts"
dict=()
[ -f "$corpus.dict" ] && dict=("-dict=$corpus.dict")
# -timeout: one input taking 10 s is a finding (a hang); -rss_limit_mb: so is 2 GiB of memory.
# -print_final_stats: the executions and coverage in the test's output.
set +e
"$fuzzer" "$work" "${dict[@]}" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$artifacts/" -print_final_stats=1 -close_fd_mask=1 2>&1 | tail -c 8000
rc=${PIPESTATUS[0]}
set -e
if [ "$rc" -ne 0 ]; then
  echo "run_fuzzer.sh: $(basename "$fuzzer") failed (exit $rc); the input is in $artifacts/:" >&2
  ls -l "$artifacts" >&2
fi
exit "$rc"
