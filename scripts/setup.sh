#!/usr/bin/env bash
# Install every Debian 12 package VoxNoise needs to build, test and run. Idempotent: it runs
# apt-get only when a package is missing, and `apt-get update` once before that.
set -euo pipefail

PACKAGES=(
  build-essential cmake git pkg-config ca-certificates ccache
  libglm-dev libcli11-dev nlohmann-json3-dev
  libopenvdb-dev libopenvdb-tools libtbb-dev libtbbmalloc2 libblosc-dev liblz4-dev libboost-iostreams-dev
  libopenexr-dev libimath-dev python3 python3-openvdb
  libosmesa6-dev python3-glad zlib1g-dev libpng-dev
  libvtk9-dev xvfb xauth
  libgtest-dev libbenchmark-dev libnoise-dev libassimp-dev
  slurm-wlm munge libopenvdb-ax-tools blender
  clang libclang-rt-14-dev
  python3-dev python3-pybind11 pybind11-dev python3-pytest python3-numpy
)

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
