#!/usr/bin/env bash
# Sets up clshade on Debian 12: installs the Debian packages that are missing
# (idempotent: nothing is fetched when all are there), then configures and builds.
# Run as root, or as a user with sudo. Usage: bash scripts/bootstrap.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build_dir=${1:-build}

packages=(
  build-essential cmake git
  pocl-opencl-icd ocl-icd-opencl-dev opencl-clhpp-headers opencl-c-headers clinfo
  libglm-dev libopenimageio-dev openimageio-tools catch2 nlohmann-json3-dev libcli11-dev libfmt-dev
  libbenchmark-dev libtinyobjloader-dev gnuplot-nox libembree-dev libtbb-dev
  python3-dev pybind11-dev python3-numpy python3-pytest pkg-config
  python3-setuptools python3-wheel python3-build python3-pip
  python3-distributed parallel python3-mypy
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
