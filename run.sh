#!/usr/bin/env bash
# The two quick-start commands of the README:
#   ./run.sh cloud [args]   install what is missing, build, make the default animated cloud and its pictures
#   ./run.sh test           install what is missing, build, run the whole test suite: the Release
#                           build, then the same suite built with ASan + UBSan (preset asan,
#                           build-asan/), then the libFuzzer targets (preset fuzz, build-fuzz/)
#   ./run.sh test --fast    the Release suite only
# Options after `test` go to every ctest run (e.g. -R name, -L label). BUILD_DIR (default ./build)
# and JOBS (default: number of cores) may be set in the environment.
set -euo pipefail
cd "$(dirname "$0")"
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

what=${1:-cloud}
[ $# -gt 0 ] && shift

fast=0
if [ "$what" = test ] && [ "${1:-}" = --fast ]; then fast=1; shift; fi
case "$what" in
  cloud|test) ;;
  *) echo "usage: ./run.sh cloud [voxnoise cloud options] | ./run.sh test [--fast] [ctest options]" >&2; exit 2 ;;
esac

# Each step's wall time, so that a slow step shows where the time goes.
t0=$SECONDS
took() { echo "run.sh: $1 took $((SECONDS - t0)) s"; t0=$SECONDS; }

if [ "$what" = cloud ]; then
  # Only what the cloud and its pictures need: its packages, and the two executables. A build tree
  # made here first leaves out the tests, gpu/, the reports and the Python module; `./run.sh test`
  # turns them on.
  bash scripts/setup.sh cloud
  took "the packages"
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DVOXNOISE_BUILD_TESTS=OFF -DVOXNOISE_BUILD_GPU=OFF \
      -DVOXNOISE_BUILD_PYTHON=OFF -DVOXNOISE_BUILD_REPORTS=OFF >/dev/null
  fi
  cmake --build "$BUILD_DIR" -j "$JOBS" --target voxnoise voxnoise-render
  took "the build of voxnoise and voxnoise-render"
else
  bash scripts/setup.sh
  took "the packages"
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DVOXNOISE_BUILD_TESTS=ON -DVOXNOISE_BUILD_GPU=ON \
    -DVOXNOISE_BUILD_PYTHON=ON -DVOXNOISE_BUILD_REPORTS=ON >/dev/null
  cmake --build "$BUILD_DIR" -j "$JOBS"
  took "the Release build"
fi

# ctest in DIR with the given options, under a virtual display when there is none (VTK renders).
run_ctest() {
  local dir=$1; shift
  if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
    xvfb-run -a -s "-screen 0 1280x1024x24" ctest --test-dir "$dir" --output-on-failure -j "$JOBS" "$@"
  else
    ctest --test-dir "$dir" --output-on-failure -j "$JOBS" "$@"
  fi
}

case "$what" in
  cloud)
    vn="$BUILD_DIR/tools/voxnoise"
    "$vn" cloud "$@"
    took "the frames"
    # The pictures, next to the VDB files: the sequence rendered (numbered PNGs, and an MP4 when
    # ffmpeg is installed) and a slice through the first frame.
    out=out; prev=""
    for a in "$@"; do
      case "$prev" in -o|--output) out=$a ;; esac
      case "$a" in --output=*) out=${a#--output=} ;; --print-scene|-h|--help) exit 0 ;; esac
      prev=$a
    done
    first=$(ls "$out"/*[0-9].vdb 2>/dev/null | sort | head -n 1 || true)
    if [ -z "$first" ]; then echo "run.sh: no .vdb files in $out to picture"; exit 0; fi
    if ! "$vn" --help | grep -q "^  render"; then
      echo "run.sh: this build has no VTK renderer (VOXNOISE_BUILD_RENDER=OFF): no pictures"; exit 0
    fi
    digits=$(basename "$first" .vdb | grep -o '[0-9]*$')
    pattern="${first%"$digits.vdb"}$(printf '%*s' ${#digits} '' | tr ' ' '#').vdb"
    "$vn" render "$pattern" --size 640x480
    "$vn" slice "$first" --axis y -o "${first%.vdb}_slice_y.png"
    "$vn" slice "$first" --axis z -o "${first%.vdb}_slice_z.png"
    took "the pictures"
    echo "run.sh: the cloud and its pictures are in $out/"
    ;;
  test)
    run_ctest "$BUILD_DIR" "$@"
    took "the Release suite"
    [ "$fast" = 1 ] && exit 0
    # The whole suite again with ASan + UBSan (cmake/VoxnoiseSanitize.cmake); any report fails its test.
    echo "run.sh: the suite under ASan + UBSan (build-asan/)"
    cmake --preset asan >/dev/null
    cmake --build --preset asan -j "$JOBS"
    took "the ASan + UBSan build"
    run_ctest build-asan "$@"
    took "the ASan + UBSan suite"
    # The libFuzzer targets, a clang tree of their own (tests/fuzz/CMakeLists.txt).
    echo "run.sh: the fuzz targets (build-fuzz/)"
    cmake --preset fuzz >/dev/null
    cmake --build --preset fuzz -j "$JOBS"
    took "the fuzz build"
    run_ctest build-fuzz -L fuzz "$@"
    took "the fuzz targets"
    ;;
esac
