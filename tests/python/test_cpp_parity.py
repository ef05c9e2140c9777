"""The Python module gives the C++ results bit for bit: the same G-buffer and scene
shaded by `clshade shade` (the C++ library through the CLI, float EXR out) and by
clshade.Engine.shade, in every precision mode, from a GBuffer and an EncodedGBuffer."""
import json
import subprocess

import numpy as np
import pytest

import clshade

from conftest import SCENE


@pytest.fixture(scope="module")
def cpp_outputs(tmp_path_factory, cli, gbuffer):
    d = tmp_path_factory.mktemp("parity")
    clshade.write_gbuffer(str(d / "g.exr"), gbuffer)
    (d / "scene.json").write_text(json.dumps(SCENE))
    out = {}
    for p in clshade.PRECISIONS:
        target = d / f"{p}.exr"
        r = subprocess.run([cli, "shade", "--scene", str(d / "scene.json"), str(d / "g.exr"), "-o", str(target),
                            "--precision", p, "-q"], capture_output=True, text=True, timeout=240)
        assert r.returncode == 0, r.stderr
        out[p] = clshade.read_image(str(target))
    return d, out


def test_the_exr_round_trip_keeps_the_gbuffer_exactly(cpp_outputs, gbuffer):
    d, _ = cpp_outputs
    back = clshade.read_gbuffer(str(d / "g.exr"))
    for field in ("P", "N", "material", "mask"):
        assert np.array_equal(getattr(back, field), getattr(gbuffer, field)), field


@pytest.mark.parametrize("precision", clshade.PRECISIONS)
def test_shade_equals_the_cpp_result_bit_for_bit(cpp_outputs, engine, gbuffer, scene, precision):
    _, out = cpp_outputs
    rgb = engine.shade(gbuffer, scene, precision=precision)
    assert rgb.shape == out[precision].shape == (gbuffer.height, gbuffer.width, 3)
    assert rgb.dtype == np.float32
    assert np.array_equal(rgb, out[precision])
    # The same from an encoded G-buffer (its own precision by default), and from a dict.
    enc = clshade.EncodedGBuffer(gbuffer, precision, scene.eye)
    assert np.array_equal(engine.shade(enc, scene), out[precision])
    assert np.array_equal(engine.shade(gbuffer, SCENE, precision=precision), out[precision])


def test_modes_differ_from_each_other_and_stay_near_the_reference(cpp_outputs, gbuffer, scene):
    _, out = cpp_outputs
    ref = clshade.reference_shade(gbuffer, scene)
    assert not np.array_equal(out["precise"], out["half"])  # the comparison can tell modes apart
    for p, tol in {"precise": 1e-5, "native": 1e-4, "half": 1e-2, "oct16": 1e-3}.items():
        rel = np.abs(out[p] - ref) / np.maximum(np.abs(ref), 1e-3)
        assert rel.max() < tol, p
    # Background pixels (masked rows) take the background colour, unfogged.
    assert np.array_equal(out["precise"][0, 0], np.float32([0.1, 0.2, 0.3]))


def test_reference_point_matches_the_reference_image(gbuffer, scene, arrays):
    P, N, material, _ = arrays
    ref = clshade.reference_shade(gbuffer, scene)
    y, x = 30, 32
    I = clshade.reference_shade_point(scene, P[y, x].astype(np.float32).tolist(),
                                      N[y, x].astype(np.float32).tolist(), int(material[y, x]), x=x, y=y)
    assert np.allclose(ref[y, x], I, rtol=1e-6)
    f = clshade.reference_shade(gbuffer, scene, dtype="float32")
    assert np.allclose(f, ref, rtol=1e-4, atol=1e-6)
