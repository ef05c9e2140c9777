#!/usr/bin/env bash
# Checks an installed clshade the way another program uses it: builds (shared by
# default), installs under a fresh prefix, then
#   - runs the installed CLI (`--version`) and shows what it links;
#   - checks that the installed public headers include nothing but the standard
#     library, glm and clshade;
#   - builds tests/install/consumer against the CMake package: for a shared build with
#     OpenCL, OpenImageIO, nlohmann_json, tinyobjloader, Threads and embree hidden from
#     find_package (CMAKE_DISABLE_FIND_PACKAGE_<name>), so that a package config that
#     asked for one of them would fail; then runs it;
#   - builds the same program with pkg-config's flags only (`--libs`, and for a static
#     build `--libs --static` too), and runs it;
#   - checks that the installed Python module's RUNPATH points into the prefix;
#   - imports the installed Python package from the prefix and shades with it.
# The consumer (tests/install/consumer) writes a G-buffer EXR, reads it back, shades it,
# writes EXR and PNG and reads the EXR back: OpenCL, OpenImageIO and Imath must link.
# Usage: bash scripts/check_install.sh [BUILD_DIR] [PREFIX] [shared|static]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build=${1:-build-shared}
prefix=${2:-/tmp/clshade-prefix}
kind=${3:-shared}
[ "$kind" = shared ] && shared=ON || shared=OFF
rm -rf "$prefix"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=$shared -DCLSHADE_BUILD_TESTS=OFF \
  -DCLSHADE_BUILD_BENCH=OFF -DCMAKE_INSTALL_PREFIX="$prefix" >/dev/null
cmake --build "$build" -j2 >/dev/null
cmake --install "$build" >/dev/null
libdir=$(dirname "$(find "$prefix" -name 'libclshade.*' | head -1)")
echo "== installed ($kind) under $prefix:"; (cd "$prefix" && find . -name 'libclshade*' -o -name '*.pc' -o -name '_clshade*' | sort)

echo "== CLI"; "$prefix/bin/clshade" --version
ldd "$prefix/bin/clshade" | grep -E 'clshade|OpenImageIO|OpenCL' || true

echo "== public headers include only the standard library, glm and clshade"
bad=$(grep -h '^#include' "$prefix"/include/clshade/*.hpp | grep -v -E '<(clshade|glm)/|<[a-z_]+>' || true)
if [ -n "$bad" ]; then echo "unexpected includes: $bad"; exit 1; fi
echo ok

work=$(mktemp -d)
hide=()
if [ "$kind" = shared ]; then
  for d in OpenCL OpenImageIO nlohmann_json tinyobjloader Threads embree; do hide+=("-DCMAKE_DISABLE_FIND_PACKAGE_$d=ON"); done
fi
echo "== CMake consumer ${hide[*]:-}"
cmake -S tests/install/consumer -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" "${hide[@]}" >/dev/null
cmake --build "$work/cmake" >/dev/null
"$work/cmake/consumer" "$work"

export PKG_CONFIG_PATH="$libdir/pkgconfig"
modes=("")
[ "$kind" = static ] && modes+=(--static)
for static in "${modes[@]}"; do
  echo "== pkg-config consumer ($kind${static:+, $static})"
  flags=$(pkg-config --cflags --libs $static clshade)
  echo "pkg-config --cflags --libs $static clshade: $flags"
  g++ -std=c++17 tests/install/consumer/main.cpp -o "$work/pc_consumer" $flags -Wl,-rpath,"$libdir"
  "$work/pc_consumer" "$work"
done

site=$(dirname "$(find "$prefix" -type d -name clshade -path '*-packages/clshade' | head -1)")
if [ "$site" != . ]; then
  echo "== Python from $site"
  (cd "$work" && PYTHONPATH="$site" "${PYTHON:-/usr/bin/python3}" -c "
import numpy as np, clshade
print('clshade', clshade.__version__, 'from', clshade.__file__)
P = np.dstack([np.zeros((4, 4)), np.zeros((4, 4)), np.ones((4, 4))]); N = P.copy()
s = {'eye': [0, 0, 3], 'materials': [{'ka': [0.1] * 3, 'kd': [0.7] * 3, 'ks': [0.3] * 3, 'shininess': 8}],
     'lights': [{'type': 'point', 'position': [0, 0, 2], 'color': [1, 1, 1]}]}
print('shaded', clshade.Engine().shade(clshade.GBuffer(P, N), s)[0, 0])")
  mod=$(find "$site/clshade" -name '_clshade*.so')
  runpath=$(readelf -d "$mod" | sed -n 's/.*R\(UN\)\?PATH.*\[\(.*\)\]/\2/p')
  echo "RUNPATH of $mod: ${runpath:-(none)}"
  if [ "$kind" = shared ]; then
    resolved=$(cd "$(dirname "$mod")" && cd "${runpath//\$ORIGIN/.}" 2>/dev/null && pwd -P || true)
    if [ "$resolved" != "$(cd "$libdir" && pwd -P)" ]; then
      echo "the module's RUNPATH ($runpath) does not lead to $libdir"; exit 1
    fi
    ldd "$mod" | grep clshade
  fi
fi
rm -rf "$work"
echo "check_install.sh: $kind install under $prefix works"
