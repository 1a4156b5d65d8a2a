#!/usr/bin/env bash
# The two quick-start commands of the README:
#   ./run.sh cloud [args]   install what is missing, build, make the default animated cloud and its pictures
#   ./run.sh test           install what is missing, build, run the whole test suite
# BUILD_DIR (default ./build) and JOBS (default: number of cores) may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")"
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

what=${1:-cloud}
[ $# -gt 0 ] && shift

bash scripts/setup.sh
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DVOXNOISE_BUILD_TESTS=ON >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"

case "$what" in
  cloud)
    if "$BUILD_DIR/tools/voxnoise" --help | grep -q "^  cloud"; then
      exec "$BUILD_DIR/tools/voxnoise" cloud "$@"
    fi
    echo "run.sh: this build has no cloud command yet; sampling modified noise instead"
    printf '0.3 1.7 -2.2 5.5\n' | "$BUILD_DIR/tools/voxnoise" sample --noise modified --fractal fbm
    ;;
  test)
    cd "$BUILD_DIR"
    if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
      exec xvfb-run -a -s "-screen 0 1280x1024x24" ctest --output-on-failure -j "$JOBS" "$@"
    fi
    exec ctest --output-on-failure -j "$JOBS" "$@"
    ;;
  *)
    echo "usage: ./run.sh cloud [voxnoise cloud options] | ./run.sh test [ctest options]" >&2
    exit 2
    ;;
esac
