#!/usr/bin/env bash
# Checks the Python package the way pip users get it, from scratch: builds a wheel from
# the source tree (`python3 -m build --wheel --no-isolation`: setuptools drives CMake in
# a fresh build tree, the library linked statically; minutes on 2 cores, ccache helps),
# installs it with pip into a temporary target (offline: --no-index --no-deps), and
# imports and shades with it from another directory, with no PYTHONPATH to any build
# tree. With mypy there (Debian: python3-mypy), also type-checks the README's example
# against the installed stubs.
# Usage: bash scripts/check_wheel.sh [BUILD_DIR]   (default: a temporary directory;
# an existing static build tree for the same interpreter is reused as it is)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=${PYTHON:-/usr/bin/python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export CLSHADE_CMAKE_BUILD_DIR=${1:-$work/cmake}
if [ ! -f "$CLSHADE_CMAKE_BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$CLSHADE_CMAKE_BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DBUILD_SHARED_LIBS=OFF \
    -DCLSHADE_BUILD_TESTS=OFF -DCLSHADE_BUILD_BENCH=OFF -DCLSHADE_BUILD_CLI=OFF -DPython3_EXECUTABLE="$py" >/dev/null
fi
# A copy of the source tree: setuptools writes build/ and *.egg-info into the tree it builds.
mkdir "$work/src"
tar --exclude='./build*' --exclude='./.git' --exclude='./dist' --exclude='*.egg-info' -cf - . | tar -xf - -C "$work/src"
unset PYTHONPATH
echo "== wheel (build tree $CLSHADE_CMAKE_BUILD_DIR)"
"$py" -m build --wheel --no-isolation --outdir "$work/dist" "$work/src" >"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; exit 1; }
wheel=$(ls "$work"/dist/clshade-*.whl)
echo "$(basename "$wheel"):"; "$py" -m zipfile -l "$wheel" | awk 'NR > 1 {print "  " $1}'
echo "== pip install --no-index --no-deps --target"
"$py" -m pip install -q --no-index --no-deps --target "$work/site" "$wheel"
mkdir "$work/elsewhere"
echo "== import from $work/elsewhere"
(cd "$work/elsewhere" && PYTHONPATH="$work/site" "$py" -c "
import numpy as np, clshade
print('clshade', clshade.__version__, 'from', clshade.__file__)
P = np.dstack([np.zeros((4, 4)), np.zeros((4, 4)), np.ones((4, 4))])
s = {'eye': [0, 0, 3], 'materials': [{'ka': [0.1] * 3, 'kd': [0.7] * 3, 'ks': [0.3] * 3, 'shininess': 8}],
     'lights': [{'type': 'point', 'position': [0, 0, 2], 'color': [1, 1, 1]}]}
print('shaded', clshade.Engine().shade(clshade.GBuffer(P, P.copy()), s)[0, 0])")
if "$py" -c "import mypy" 2>/dev/null; then
  echo "== mypy on the README's Python example"
  "$py" - "$work/elsewhere/readme_example.py" <<'PY'
import re, sys
text = open("README.md", encoding="utf-8").read()
block = re.search(r"<!-- python-example:begin -->\s*```python\n(.*?)```\s*<!-- python-example:end -->", text, re.S)
open(sys.argv[1], "w").write(block.group(1))
PY
  (cd "$work/elsewhere" && MYPYPATH="$work/site" "$py" -m mypy --no-incremental --cache-dir /dev/null readme_example.py)
fi
echo "check_wheel.sh: the wheel installs and works"
