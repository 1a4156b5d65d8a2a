#!/usr/bin/env bash
# Install the Debian 12 packages VoxNoise needs. Idempotent: it runs apt-get only when a package is
# missing, and `apt-get update` once before that.
#   scripts/setup.sh cloud   what `./run.sh cloud` needs: build voxnoise and voxnoise-render, run them
#   scripts/setup.sh         everything: also the tests' clients and peers (Blender, Slurm, clang's
#                            libFuzzer, OpenVDB AX, OSMesa for gpu/, the Python module's build)
set -euo pipefail

CLOUD=(
  build-essential cmake git pkg-config ca-certificates ccache
  libcli11-dev nlohmann-json3-dev
  libopenvdb-dev libtbb-dev libtbbmalloc2 libblosc-dev liblz4-dev libboost-iostreams-dev
  libopenexr-dev libimath-dev zlib1g-dev libpng-dev libassimp-dev libfreetype-dev fonts-dejavu-core
  libvtk9-dev xvfb xauth
)
REST=(
  libglm-dev libosmesa6-dev python3-glad
  python3 python3-openvdb libopenvdb-tools
  libgtest-dev libbenchmark-dev libnoise-dev
  slurm-wlm munge libopenvdb-ax-tools blender
  clang libclang-rt-14-dev
  python3-dev python3-pybind11 pybind11-dev python3-pytest python3-numpy
)
case "${1:-all}" in
  cloud) PACKAGES=("${CLOUD[@]}") ;;
  all) PACKAGES=("${CLOUD[@]}" "${REST[@]}") ;;
  *) echo "usage: scripts/setup.sh [cloud|all]" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "setup.sh: these packages are missing and I am not root (and there is no sudo): ${missing[*]}" >&2
    exit 1
  fi
fi
echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
