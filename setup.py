"""The clshade Python package: setuptools drives CMake to build the pybind11 module.

    pip install .                                  # Debian 12: see README "Installing"
    python3 -m build --wheel --no-isolation        # a wheel in dist/

Offline, with Debian's packages only (python3-setuptools, python3-wheel, python3-build,
pybind11-dev, python3-dev, python3-numpy and the library's own -dev packages). There is
no pyproject.toml on purpose: with one, pip builds in an isolated environment and would
download setuptools; without, pip (and `build --no-isolation`) use the setuptools that
is installed.

The extension is built by CMake (python/CMakeLists.txt) with the library linked
statically, in build-wheel/ unless CLSHADE_CMAKE_BUILD_DIR names an existing build
tree of a static build for this interpreter (then only the module target is brought up
to date: nothing is rebuilt that is built already).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent
VERSION = re.search(r"project\(clshade VERSION ([0-9][0-9.]*)", (ROOT / "CMakeLists.txt").read_text()).group(1)


def cache_value(cache, key):
    m = re.search(r"^%s:[A-Z]+=(.*)$" % re.escape(key), cache, flags=re.M)
    return m.group(1) if m else None


class CMakeBuild(build_ext):
    """Configures (once) and builds the CMake target clshade_python, then copies the
    module it made into the wheel's tree."""

    def build_extension(self, ext):
        given = os.environ.get("CLSHADE_CMAKE_BUILD_DIR")
        build_dir = Path(given).resolve() if given else ROOT / "build-wheel"
        cache_file = build_dir / "CMakeCache.txt"
        if cache_file.exists():
            cache = cache_file.read_text()
            if (cache_value(cache, "BUILD_SHARED_LIBS") or "OFF").upper() in ("ON", "1", "TRUE", "YES"):
                sys.exit("setup.py: %s is a shared build (BUILD_SHARED_LIBS=ON): the wheel needs the "
                         "library linked statically; unset CLSHADE_CMAKE_BUILD_DIR" % build_dir)
            exe = cache_value(cache, "Python3_EXECUTABLE")
            if exe and os.path.realpath(exe) != os.path.realpath(sys.executable):
                sys.exit("setup.py: %s builds the module for %s, not for %s; unset "
                         "CLSHADE_CMAKE_BUILD_DIR or use that interpreter" % (build_dir, exe, sys.executable))
        else:
            if given:
                sys.exit("setup.py: CLSHADE_CMAKE_BUILD_DIR=%s has no CMakeCache.txt" % given)
            subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                                   "-DBUILD_SHARED_LIBS=OFF", "-DCLSHADE_BUILD_TESTS=OFF",
                                   "-DCLSHADE_BUILD_BENCH=OFF", "-DCLSHADE_BUILD_CLI=OFF",
                                   "-DCLSHADE_BUILD_PYTHON=ON", "-DPython3_EXECUTABLE=" + sys.executable])
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 2)
        subprocess.check_call(["cmake", "--build", str(build_dir), "--target", "clshade_python", "-j", jobs])
        built = sorted((build_dir / "python" / "clshade").glob("_clshade*.so"))
        if not built:
            sys.exit("setup.py: CMake built no %s/python/clshade/_clshade*.so (is pybind11-dev installed? "
                     "CMake's output says what is missing)" % build_dir)
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[-1], target)


setup(
    name="clshade",
    version=VERSION,
    description="Deferred Phong shading of G-buffers with OpenCL kernels (PoCL), from numpy",
    long_description=(ROOT / "README.md").read_text(encoding="utf-8"),
    long_description_content_type="text/markdown",
    license="Apache-2.0",
    python_requires=">=3.7",
    install_requires=["numpy"],
    package_dir={"": "python"},
    packages=["clshade"],
    package_data={"clshade": ["py.typed", "*.pyi"]},
    ext_modules=[Extension("clshade._clshade", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
