"""The Python package as pip installs it: a wheel built from a copy of the source tree
(`python3 -m build --wheel --no-isolation`, setuptools driving CMake), installed with
`pip install --no-index --no-deps --target`, imported from another directory with no
PYTHONPATH to the build tree; its version, dist-info, py.typed and stubs; and mypy on
the README's Python example against those stubs (when Debian's python3-mypy is there).

The wheel reuses this build tree (CLSHADE_CMAKE_BUILD_DIR, set from ctest's
CLSHADE_BUILD_DIR): setup.py only brings the module target up to date, so nothing is
compiled again. A fresh `pip install .` configures and builds its own tree
(build-wheel/, minutes): scripts/check_wheel.sh does that.
"""
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import zipfile

import pytest

from test_readme_example import readme_example


def cmake_version(source_dir):
    text = open(os.path.join(source_dir, "CMakeLists.txt"), encoding="utf-8").read()
    return re.search(r"project\(clshade VERSION ([0-9.]+)", text).group(1)


def source_copy(source_dir, dest):
    """The source tree without build trees, outputs or git (setuptools writes its
    build/ and egg-info into the tree it builds)."""
    def ignore(d, names):
        if os.path.abspath(d) != os.path.abspath(source_dir):
            return {n for n in names if n == "__pycache__"}
        return {n for n in names if n.startswith(("build", "dist", "out")) or n.startswith(".git")
                or n.endswith(".egg-info") or n == "__pycache__"}
    shutil.copytree(source_dir, dest, ignore=ignore, symlinks=True)


@pytest.fixture(scope="module")
def installed(tmp_path_factory, source_dir):
    build_dir = os.environ.get("CLSHADE_BUILD_DIR")
    if not build_dir:
        pytest.skip("CLSHADE_BUILD_DIR (the CMake build tree; ctest sets it) is not set")
    cache = open(os.path.join(build_dir, "CMakeCache.txt"), encoding="utf-8").read()
    if re.search(r"^BUILD_SHARED_LIBS:BOOL=(ON|TRUE|1)$", cache, flags=re.M):
        pytest.skip("a shared build: the wheel links the library statically (scripts/check_wheel.sh)")
    for mod, deb in (("build", "python3-build"), ("setuptools", "python3-setuptools"), ("wheel", "python3-wheel"),
                     ("pip", "python3-pip")):
        assert importlib.util.find_spec(mod), f"{sys.executable} has no {mod} (Debian: {deb}; scripts/bootstrap.sh)"
    tmp = tmp_path_factory.mktemp("wheel")
    src, dist, target, elsewhere = tmp / "src", tmp / "dist", tmp / "site", tmp / "elsewhere"
    source_copy(source_dir, src)
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["CLSHADE_CMAKE_BUILD_DIR"] = build_dir
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(src)],
                   env=env, check=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    wheels = list(dist.glob("clshade-*.whl"))
    assert len(wheels) == 1, wheels
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-index", "--no-deps", "--target", str(target),
                    str(wheels[0])], env=env, check=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    return {"wheel": wheels[0], "target": target, "elsewhere": elsewhere, "env": env}


def test_wheel_holds_the_package_its_metadata_and_stubs(installed, source_dir):
    version = cmake_version(source_dir)
    assert installed["wheel"].name.startswith(f"clshade-{version}-")
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    for want in ("clshade/__init__.py", "clshade/py.typed", "clshade/_clshade.pyi",
                 f"clshade-{version}.dist-info/METADATA", f"clshade-{version}.dist-info/RECORD"):
        assert want in names, (want, names)
    assert any(re.fullmatch(r"clshade/_clshade\.cpython-.*\.so", n) for n in names), names


def test_installed_wheel_imports_and_shades_from_another_directory(installed, source_dir):
    code = (
        "import numpy as np, clshade\n"
        "P = np.dstack([np.zeros((4, 4)), np.zeros((4, 4)), np.ones((4, 4))])\n"
        "s = {'eye': [0, 0, 3], 'materials': [{'ka': [0.1] * 3, 'kd': [0.7] * 3, 'ks': [0.3] * 3, 'shininess': 8}],"
        " 'lights': [{'type': 'point', 'position': [0, 0, 2], 'color': [1, 1, 1]}]}\n"
        "rgb = clshade.Engine().shade(clshade.GBuffer(P, P.copy()), s)\n"
        "print(clshade.__version__, clshade.__file__, float(rgb[0, 0, 0]))\n")
    env = dict(installed["env"], PYTHONPATH=str(installed["target"]))  # the pip target, not the build tree
    out = subprocess.run([sys.executable, "-c", code], cwd=installed["elsewhere"], env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    version, path, red = out[0], out[1], float(out[2])
    assert version == cmake_version(source_dir)
    assert os.path.realpath(path).startswith(os.path.realpath(installed["target"])), path
    assert red > 0


def test_readme_example_type_checks_against_the_stubs(installed, source_dir):
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("no mypy for this interpreter (Debian: python3-mypy)")
    example = installed["elsewhere"] / "readme_example.py"
    example.write_text(readme_example(source_dir))
    env = dict(installed["env"], MYPYPATH=str(installed["target"]))
    r = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", os.devnull,
                        "--python-executable", sys.executable, str(example)],
                       cwd=installed["elsewhere"], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
