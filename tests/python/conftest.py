"""Shared fixtures of the Python tests (run by ctest with PYTHONPATH=build/python)."""
import os

import numpy as np
import pytest

import clshade


def sphere_on_plane(h=48, w=64, dtype=np.float64):
    """P, N (h x w x 3), material (h x w) and mask (h x w): a unit sphere (material 1)
    on a plane y = -1 (material 0) seen orthographically from +z; the top rows are
    masked out (background)."""
    y, x = np.mgrid[0:h, 0:w]
    u = ((x + 0.5) / w * 2 - 1) * (w / h) * 1.5
    v = (1 - (y + 0.5) / h * 2) * 1.5
    r2 = u * u + v * v
    on_sphere = r2 < 1
    z = np.sqrt(np.clip(1 - r2, 0, 1))
    P = np.stack([u, v, np.where(on_sphere, z, -1.0)], -1)
    N = np.where(on_sphere[..., None], np.stack([u, v, z], -1), np.array([0.0, 0.3, 1.0]))
    material = on_sphere.astype(np.uint32)
    mask = np.ones((h, w), np.float32)
    mask[: h // 8] = 0
    return P.astype(dtype), N.astype(dtype), material, mask


SCENE = {
    "eye": [0, 0, 4],
    "ambient": [0.05, 0.05, 0.05],
    "background": [0.1, 0.2, 0.3],
    "materials": [
        {"ka": [0.2, 0.2, 0.2], "kd": [0.5, 0.5, 0.6], "ks": [0.2, 0.2, 0.2], "shininess": 8},
        {"ka": [0.8, 0.3, 0.2], "kd": [0.8, 0.3, 0.2], "ks": [1, 1, 1], "shininess": 40},
    ],
    "lights": [
        {"type": "point", "position": [2, 2, 2], "color": [5, 5, 5]},
        {"type": "directional", "direction": [-1, -1, -1], "color": [0.3, 0.3, 0.4]},
        {"type": "spot", "position": [-2, 2, 2], "direction": [1, -1, -1], "color": [4, 3, 2],
         "outer_angle": 30, "inner_angle": 20},
    ],
    "fog": {"mode": "exp2", "density": 0.05, "color": [0.1, 0.2, 0.3]},
}


@pytest.fixture(scope="session")
def engine():
    # Without build tiers, as the C++ tests' engine (tests/fixtures.hpp): a tiered engine
    # builds each configuration's general program behind its first frame, programs these
    # tests never shade with (the tiers are test_stats.py's and tests/test_tiers.cpp's).
    return clshade.Engine(tiered=False)


@pytest.fixture(scope="session")
def scene():
    return clshade.Scene(SCENE)


@pytest.fixture(scope="session")
def arrays():
    return sphere_on_plane()


@pytest.fixture(scope="session")
def gbuffer(arrays):
    P, N, material, mask = arrays
    return clshade.GBuffer(P, N, material=material, mask=mask)


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("CLSHADE_CLI")
    if not path:
        pytest.skip("CLSHADE_CLI not set (the CLI is not built)")
    return path


@pytest.fixture(scope="session")
def source_dir():
    return os.environ.get("CLSHADE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
