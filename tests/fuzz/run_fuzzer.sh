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
# Artifacts of earlier runs stay for inspection; this run's are those not listed here.
before=$(ls -A "$artifacts")
dict=()
[ -f "$corpus.dict" ] && dict=("-dict=$corpus.dict")
# -timeout: one input taking 10 s is a finding (a hang); -rss_limit_mb: so is 2 GiB of memory.
# -print_final_stats: the executions and coverage in the test's output.
set +e
"$fuzzer" "$work" "${dict[@]}" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$artifacts/" -print_final_stats=1 -close_fd_mask=1 2>&1 | tail -c 8000
rc=${PIPESTATUS[0]}
set -e
new=$(comm -13 <(echo "$before") <(ls -A "$artifacts"))
if [ "$rc" -ne 0 ]; then
  echo "run_fuzzer.sh: $(basename "$fuzzer") failed (exit $rc); the input is in $artifacts/:" >&2
  echo "$new" | head -20 >&2
elif [ -n "$new" ]; then
  # libFuzzer passed, yet something wrote an input as a finding (a forked child with the
  # fuzzer's crash handlers, say): a run that leaves artifacts is not a clean run.
  echo "run_fuzzer.sh: $(basename "$fuzzer") exited 0 but left $(echo "$new" | wc -l) artifacts in $artifacts/, first:" >&2
  echo "$new" | head -5 >&2
  rc=1
fi
exit "$rc"
