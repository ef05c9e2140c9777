"""Errors: ValidationError (a ValueError) with the field path, the same from a dict,
JSON text and a file; IoError (an OSError); TypeError for wrong types."""
import copy
import json

import numpy as np
import pytest

import clshade

from conftest import SCENE


def bad_spot():
    s = copy.deepcopy(SCENE)
    s["lights"][2]["inner_angle"] = 40
    return s


def test_scene_errors_are_the_same_from_a_dict_text_and_a_file(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(bad_spot()))
    errors = []
    for make in (lambda: clshade.Scene(bad_spot()),
                 lambda: clshade.Scene.from_json(json.dumps(bad_spot()), "s.json"),
                 lambda: clshade.Scene.load(str(path))):
        with pytest.raises(clshade.ValidationError) as e:
            make()
        assert isinstance(e.value, ValueError) and isinstance(e.value, clshade.Error)
        errors.append(e.value)
    for err in errors:
        assert err.path == "lights[2].inner_angle"
        assert err.message == "must not exceed outer_angle 30, got 40"
    assert [e.file for e in errors] == ["<dict>", "s.json", str(path)]
    assert str(errors[2]) == f"{path}: lights[2].inner_angle: must not exceed outer_angle 30, got 40"


def test_json_syntax_error_names_line_and_column():
    with pytest.raises(clshade.ValidationError) as e:
        clshade.Scene.from_json('{\n  "eye": [0, 0,, 3]\n}', "t.json")
    assert e.value.path == ""
    assert e.value.file.startswith("t.json:2:")
    assert "invalid JSON" in str(e.value)


def test_non_finite_and_numpy_values_in_a_dict():
    s = copy.deepcopy(SCENE)
    s["lights"][0]["color"] = np.array([1.0, np.inf, 1.0])
    with pytest.raises(clshade.ValidationError) as e:
        clshade.Scene(s)
    assert e.value.path == "lights[0].color[1]" and "finite" in e.value.message
    s["lights"][0]["color"] = np.array([1.0, 2.0, 3.0], np.float32)
    s["lights"][0]["position"] = [np.float64(2), np.int64(2), 2]
    assert clshade.Scene(s).to_dict()["lights"][0]["color"] == [1.0, 2.0, 3.0]
    s["lights"][0]["color"] = object()
    with pytest.raises(TypeError):
        clshade.Scene(s)


def test_scene_round_trips_through_dict_and_json(scene):
    assert clshade.Scene(scene.to_dict()) == scene
    assert clshade.Scene.from_json(scene.to_json()) == scene
    assert scene.light_count == 3 and scene.material_count == 2 and scene.eye == (0.0, 0.0, 4.0)


def test_io_errors_are_oserrors(tmp_path):
    with pytest.raises(clshade.IoError) as e:
        clshade.read_gbuffer(str(tmp_path / "missing.exr"))
    assert isinstance(e.value, OSError) and "missing.exr" in str(e.value)
    (tmp_path / "junk.exr").write_bytes(b"not an exr file at all")
    with pytest.raises(clshade.IoError):
        clshade.read_gbuffer(str(tmp_path / "junk.exr"))
    with pytest.raises(clshade.IoError):
        clshade.Scene.load(str(tmp_path / "missing.json"))
    with pytest.raises(clshade.IoError):
        clshade.Scene.load("/dev/zero")
    big = tmp_path / "big.json"
    big.write_text(json.dumps(SCENE) + " " * 2048)
    with pytest.raises(clshade.IoError):
        clshade.Scene.load(str(big), max_file_bytes=1024)


def test_gbuffer_argument_errors(arrays):
    P, N, material, mask = arrays
    cases = [
        (lambda: clshade.GBuffer(P[..., :2], N), "P", "H x W x 3"),
        (lambda: clshade.GBuffer(P, N[:-1]), "N", "does not match"),
        (lambda: clshade.GBuffer(P[:0], N[:0]), "P", "at least one pixel"),
        (lambda: clshade.GBuffer(P, N, material=material[None]), "material", "H x W"),
        (lambda: clshade.GBuffer(P, N, material=material[:, :-1]), "material", "does not match"),
        (lambda: clshade.GBuffer(P, N, material=material.astype(np.int32) - 1), "material", "negative index -1 at pixel (0, 0)"),
        (lambda: clshade.GBuffer(P, N, material=np.full(material.shape, 2**40)), "material", "above 2^32"),
        (lambda: clshade.GBuffer(P, N, mask=np.full(mask.shape, np.nan)), "mask", "NaN at pixel (0, 0)"),
    ]
    for make, path, text in cases:
        with pytest.raises(clshade.ValidationError) as e:
            make()
        assert e.value.path == path and text in str(e.value), (path, text, str(e.value))
    for bad in (P.astype(np.complex64), P.astype(np.int32), np.full(P.shape, "a")):
        with pytest.raises(TypeError):
            clshade.GBuffer(bad, N)
    with pytest.raises(TypeError):  # float indices are taken when integer-valued (test_api), complex never
        clshade.GBuffer(P, N, material=material.astype(np.complex64))


def test_shade_errors(engine, scene, gbuffer, arrays):
    P, N, material, mask = arrays
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, precision="quick")
    assert e.value.path == "precision"
    # The removed mode: a ValueError that names it, says why and lists the valid modes.
    for call in (engine.shade, engine.prepare):
        with pytest.raises(ValueError) as e:
            call(gbuffer, scene, precision="fast")
        assert isinstance(e.value, clshade.ValidationError) and e.value.path == "precision"
        assert str(e.value) == ("precision: precision mode 'fast' was removed (it was at most 1.17x faster than "
                                "precise at 100x the error); expected precise, native, half or oct16")
    with pytest.raises(ValueError, match="'fast' was removed"):
        clshade.EncodedGBuffer(gbuffer, "fast")
    with pytest.raises(TypeError):
        engine.shade(gbuffer, scene, precision=1)
    with pytest.raises(TypeError):
        engine.shade(gbuffer, scene, colour=True)
    with pytest.raises(TypeError):
        engine.shade(gbuffer, '{"eye": [0, 0, 3]}')
    with pytest.raises(TypeError):
        engine.shade(P, scene)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, kernel="fastest")
    assert e.value.path == "kernel"
    enc = clshade.EncodedGBuffer(gbuffer, "half", scene.eye)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(enc, scene, precision="precise")
    assert e.value.path == "options.precision"
    # A material index beyond the scene's materials.
    g = clshade.GBuffer(P, N, material=material * 5, mask=mask)
    with pytest.raises(clshade.ValidationError):
        engine.shade(g, scene)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.reference_shade(g, scene)
    assert e.value.path == "material"


def test_nan_pixels_are_rejected_or_masked_and_counted(engine, scene, arrays):
    P, N, material, mask = arrays
    P = P.copy()
    P[30, 20, 1] = np.nan
    g = clshade.GBuffer(P, N, material=material, mask=mask)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(g, scene)
    assert "(20, 30)" in str(e.value) and e.value.path == "gbuffer.P.y"
    rgb, _, stats = engine.shade_layers(g, scene, mask_invalid=True)
    assert stats.invalid_pixels == 1
    assert np.isfinite(rgb).all()
    assert np.array_equal(rgb[30, 20], np.float32([0.1, 0.2, 0.3]))
    enc = clshade.EncodedGBuffer(g, "precise")
    assert enc.invalid_pixels == 1
    with pytest.raises(clshade.ValidationError):
        engine.shade(enc, scene)


def test_no_such_device_is_a_device_error():
    with pytest.raises(clshade.DeviceError) as e:
        clshade.Engine(device="no-such-device-xyz")
    assert isinstance(e.value, RuntimeError) and "no-such-device-xyz" in str(e.value)


def test_bad_image_extension(tmp_path, engine, scene, gbuffer):
    rgb = engine.shade(gbuffer, scene)
    with pytest.raises(clshade.ValidationError):
        clshade.write_image(str(tmp_path / "x.jpx"), rgb)
    with pytest.raises(clshade.IoError):
        clshade.write_image(str(tmp_path / "no" / "dir" / "x.png"), rgb)
    assert not (tmp_path / "no").exists()


# --- Issue 28 (items 13, 14, 17) ---------------------------------------------------

@pytest.mark.parametrize("exposure", [float("nan"), float("inf"), 1e300, -65, 64.5])
def test_write_image_exposure_out_of_range_is_an_error(tmp_path, exposure):
    rgb = np.full((4, 5, 3), 0.5, np.float32)
    out = tmp_path / "x.png"
    with pytest.raises(clshade.ValidationError) as e:
        clshade.write_image(str(out), rgb, exposure=exposure)
    assert e.value.path == "exposure"
    assert "[-64, 64]" in e.value.message
    assert not out.exists()
    clshade.write_image(str(out), rgb, exposure=-64)
    assert out.exists()


def test_reference_shade_point_rejects_zero_and_nonfinite_vectors(scene):
    for N in ([0, 0, 0], [float("nan"), 0, 1], [0, float("inf"), 1]):
        with pytest.raises(clshade.ValidationError) as e:
            clshade.reference_shade_point(scene, [0, 0, 0], N)
        assert e.value.path == "N"
    with pytest.raises(clshade.ValidationError) as e:
        clshade.reference_shade_point(scene, [float("nan"), 0, 0], [0, 0, 1])
    assert e.value.path == "P"


def test_reference_background_beyond_float_saturates_like_the_engine(engine, arrays):
    P, N, material, mask = arrays
    s = json.loads(json.dumps(SCENE))
    s["background"] = [1e300, 1e39, 0.5]
    s["fog"] = {"mode": "none"}
    scene = clshade.Scene(s)
    g = clshade.GBuffer(P, N, material=material, mask=mask)
    ref = clshade.reference_shade(g, scene)
    got = engine.shade(g, scene)
    bg = mask == 0
    assert np.all(np.isfinite(ref))
    fmax = np.finfo(np.float32).max
    assert np.all(ref[bg][:, 0] == fmax) and np.all(ref[bg][:, 1] == fmax)
    assert np.array_equal(got[bg], ref[bg])


def test_gbuffer_from_arrays_has_a_pixel_limit_before_allocating():
    z = np.broadcast_to(np.zeros(3, np.float32), (40000, 40000, 3))
    with pytest.raises(clshade.ValidationError) as e:
        clshade.GBuffer(z, z)
    assert e.value.path == "P"
    assert "pixels" in e.value.message and "1600000000" in e.value.message
    # One side above the limit alone (a long strip) is refused too.
    z = np.broadcast_to(np.zeros(3, np.float32), (1, 1 << 21, 3))
    with pytest.raises(clshade.ValidationError):
        clshade.GBuffer(z, z)


@pytest.mark.parametrize("bad", [2**70, -2**70, 2**63])
def test_aov_lights_index_beyond_64_bits_is_a_validation_error(engine, gbuffer, scene, bad):
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade_layers(gbuffer, scene, aov=["lights"], aov_lights=[bad])
    assert e.value.path == "aov_lights[0]"
    assert "out of range" in e.value.message


@pytest.mark.parametrize("kw", [{"max_side": 0}, {"max_pixels": 0}, {"max_side": -1}])
def test_read_gbuffer_limits_must_be_at_least_one(tmp_path, kw):
    with pytest.raises(clshade.ValidationError) as e:
        clshade.read_gbuffer(str(tmp_path / "x.exr"), **kw)
    assert e.value.path == next(iter(kw))


@pytest.mark.parametrize("t", [float("nan"), -1.0, float("inf")])
def test_cull_threshold_must_be_finite_and_non_negative(engine, gbuffer, scene, t):
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, cull_threshold=t)
    assert e.value.path == "cull_threshold"
