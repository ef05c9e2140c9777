"""Split outputs (aov=) and the output description (write_image's half, compression,
exposure, layers, keep) through the Python module, against `clshade shade` (the C++
library through the CLI) bit for bit, and their errors."""
import json
import subprocess

import numpy as np
import pytest

import clshade
from conftest import SCENE

# The conftest scene without fog: the layers add up to the beauty before fog.
NO_FOG = {k: v for k, v in SCENE.items() if k != "fog"}
NO_FOG["lights"] = [dict(l, name=n) for l, n in zip(SCENE["lights"], ["key", "sky", "rim"])]


def pass_name(layer):
    """The pass a split output is written as by default (layer_model "view-layer")."""
    return "Relit_" + (layer[len("light."):] if layer.startswith("light.") else layer)


def run_cli(cli, *args):
    r = subprocess.run([cli, "shade", "-q", *args], capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="module")
def files(tmp_path_factory, gbuffer):
    d = tmp_path_factory.mktemp("outputs")
    clshade.write_gbuffer(str(d / "g.exr"), gbuffer)
    (d / "scene.json").write_text(json.dumps(NO_FOG))
    return d


def test_layers_equal_the_cli_bit_for_bit(files, cli, engine, gbuffer):
    d = files
    run_cli(cli, "--scene", str(d / "scene.json"), str(d / "g.exr"), "-o", str(d / "cli.exr"),
            "--aov", "ambient,diffuse,specular,lights", "--aov-lights", "key,rim")
    rgb, layers, _ = engine.shade_layers(gbuffer, NO_FOG, aov="ambient,diffuse,specular,lights", aov_lights=["key", "rim"])
    assert list(layers) == ["ambient", "diffuse", "specular", "light.key", "light.rim"]
    back = clshade.read_layers(str(d / "cli.exr"))
    assert set(back) == {""} | {pass_name(n) for n in layers}
    np.testing.assert_array_equal(back[""], rgb)
    for name, a in layers.items():
        assert a.shape == (gbuffer.height, gbuffer.width, 3) and a.dtype == np.float32, name
        np.testing.assert_array_equal(back[pass_name(name)], a, err_msg=name)
    # The same from a sequence, by index and as light.<name>; an EncodedGBuffer too.
    _, again, _ = engine.shade_layers(gbuffer, NO_FOG, aov=["lights"], aov_lights=[0, 2])
    assert list(again) == ["light.key", "light.rim"]
    np.testing.assert_array_equal(again["light.rim"], layers["light.rim"])
    _, one, _ = engine.shade_layers(clshade.EncodedGBuffer(gbuffer, "precise", NO_FOG["eye"]), NO_FOG, aov=["light.rim"])
    np.testing.assert_array_equal(one["light.rim"], layers["light.rim"])


def test_layers_add_up_to_the_beauty_before_fog(engine, gbuffer):
    rgb, layers, stats = engine.shade_layers(gbuffer, NO_FOG, aov=["ambient", "diffuse", "specular", "lights"])
    assert isinstance(stats, clshade.ShadeStats) and "#define AOV_LIGHTS 3" in stats.build_options
    lit = gbuffer.N.any(axis=-1) & (gbuffer.mask > 0)
    parts = layers["ambient"] + layers["diffuse"] + layers["specular"]
    per_light = layers["ambient"] + layers["light.key"] + layers["light.sky"] + layers["light.rim"]
    np.testing.assert_allclose(parts[lit], rgb[lit], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(per_light[lit], rgb[lit], rtol=1e-5, atol=1e-6)
    for a in layers.values():
        assert np.all(a[~lit] == 0)  # background 0, not the background colour
    # Without aov= shade() returns the array alone, bit-identical to the beauty above.
    np.testing.assert_array_equal(engine.shade(gbuffer, NO_FOG), rgb)


def test_half_layers_are_the_float_layers_rounded_to_half(engine, gbuffer):
    _, f, _ = engine.shade_layers(gbuffer, NO_FOG, aov=["diffuse", "specular", "lights"])
    _, h, stats = engine.shade_layers(gbuffer, NO_FOG, aov=["diffuse", "specular", "lights"], aov_half=True)
    assert "#define AOV_HALF 1" in stats.build_options
    assert list(h) == list(f)
    for name in f:
        # The kernel's halves, as float16 (numpy rounds float32 to float16 to nearest
        # even, as the kernel does), with the image's windows.
        assert h[name].dtype == np.float16 and f[name].dtype == np.float32
        assert isinstance(h[name], clshade.Image) and h[name].shape == f[name].shape
        assert h[name].data_window == f[name].data_window
        np.testing.assert_array_equal(h[name], f[name].astype(np.float16), err_msg=name)
    assert any(not np.array_equal(h[n].astype(np.float32), f[n]) for n in f)  # the comparison can tell them apart


def test_float16_layers_are_written_as_they_are(files, engine, gbuffer):
    d = files
    rgb, h, _ = engine.shade_layers(gbuffer, NO_FOG, aov="diffuse", aov_half=True)
    mine = {"diffuse": h["diffuse"], "copy": np.array(h["diffuse"][::-1])}  # a plain float16 array
    for half in (True, False):
        path = str(d / f"f16_{half}.exr")
        clshade.write_image(path, rgb, half=half, layers=mine, layer_model="flat")
        back = clshade.read_layers(path)
        np.testing.assert_array_equal(back["diffuse"], h["diffuse"].astype(np.float32))
        np.testing.assert_array_equal(back["copy"], h["diffuse"][::-1].astype(np.float32))


def test_write_image_options_equal_the_cli(files, cli, engine, gbuffer):
    d = files
    for codec in ("piz", "dwaa"):
        run_cli(cli, "--scene", str(d / "scene.json"), str(d / "g.exr"), "-o", str(d / f"cli_{codec}.exr"),
                "--aov", "diffuse,lights", "--half", "--compression", codec)
        # aov_half: the kernel's half layers give the same file as float layers converted.
        for aov_half in (False, True):
            rgb, layers, _ = engine.shade_layers(gbuffer, NO_FOG, aov="diffuse,lights", aov_half=aov_half)
            path = str(d / f"py_{codec}_{aov_half}.exr")
            clshade.write_image(path, rgb, half=True, compression=codec, layers=layers)
            a, b = clshade.read_layers(path), clshade.read_layers(str(d / f"cli_{codec}.exr"))
            # (OpenEXR stores channels sorted by name: light.rim before light.sky)
            assert sorted(a) == sorted(b) == ["", "Relit_diffuse", "Relit_key", "Relit_rim", "Relit_sky"]
            for name in a:
                np.testing.assert_array_equal(a[name], b[name], err_msg=f"{codec} {aov_half} {name}")
    # --keep-channels / keep=: the input's channels as stored, the result as layer "relit".
    run_cli(cli, "--scene", str(d / "scene.json"), str(d / "g.exr"), "-o", str(d / "cli_keep.exr"),
            "--keep-channels", "--layer-name", "lit")
    rgb = engine.shade(gbuffer, NO_FOG)
    kept = clshade.read_input_channels(str(d / "g.exr"))
    assert kept.parts == 1 and {"P.X", "N.Z", "material", "mask"} <= set(kept.channel_names)
    for keep in (str(d / "g.exr"), kept):
        clshade.write_image(str(d / "py_keep.exr"), rgb, keep=keep, layer_name="lit")
        mine, theirs = clshade.read_input_channels(str(d / "py_keep.exr")), clshade.read_input_channels(
            str(d / "cli_keep.exr"))
        assert mine.channel_names == theirs.channel_names and "lit.R" in mine.channel_names
        assert mine.data_window() == theirs.data_window() == (0, 0, gbuffer.width, gbuffer.height)
        a, b = clshade.read_layers(str(d / "py_keep.exr")), clshade.read_layers(str(d / "cli_keep.exr"))
        np.testing.assert_array_equal(a["lit"], b["lit"])
        np.testing.assert_array_equal(a["lit"], rgb)
    # PNG with an exposure: the CLI's pixels, and 2^1 = the image scaled by 2.
    run_cli(cli, "--scene", str(d / "scene.json"), str(d / "g.exr"), "-o", str(d / "cli.png"), "--exposure", "1")
    clshade.write_image(str(d / "py.png"), rgb, exposure=1.0)
    clshade.write_image(str(d / "py2.png"), rgb * 2)
    np.testing.assert_array_equal(clshade.read_image(str(d / "py.png")), clshade.read_image(str(d / "cli.png")))
    np.testing.assert_array_equal(clshade.read_image(str(d / "py.png")), clshade.read_image(str(d / "py2.png")))
    assert not np.array_equal(clshade.read_image(str(d / "py.png")), clshade.to_srgb8(rgb) / 255.0)


def test_rgba_is_written_with_its_alpha(tmp_path, engine, arrays):
    P, N, material, mask = arrays
    alpha = mask * np.tile(np.linspace(1.0, 0.25, P.shape[1], dtype=np.float32), (P.shape[0], 1))
    g = clshade.GBuffer(P, N, material=material, alpha=alpha)
    img, layers, _ = engine.shade_layers(g, NO_FOG, aov=["diffuse"])
    assert img.shape[-1] == 3 and img.alpha is not None and layers["diffuse"].shape[-1] == 3
    path = str(tmp_path / "rgba.exr")
    clshade.write_image(path, img, layers=layers)
    back = clshade.read_layers(path)
    np.testing.assert_array_equal(back[""], img.rgba)
    np.testing.assert_array_equal(back["Relit_diffuse"], layers["diffuse"])
    # A copy of the image (not the engine's) writes the same pixels, as do an H x W x 4
    # array and an Image built from numpy arrays.
    for i, copy in enumerate([img.copy(), img.rgba, clshade.as_image(np.array(img), np.array(img.alpha))]):
        clshade.write_image(str(tmp_path / f"copy{i}.exr"), copy)
        np.testing.assert_array_equal(clshade.read_layers(str(tmp_path / f"copy{i}.exr"))[""], img.rgba, err_msg=str(i))


def test_errors_name_the_field_and_value(tmp_path, engine, gbuffer):
    rgb, layers, _ = engine.shade_layers(gbuffer, NO_FOG, aov=["diffuse"])
    with pytest.raises(ValueError) as e:
        clshade.write_image(str(tmp_path / "x.exr"), rgb, compression="zipp")
    assert isinstance(e.value, clshade.ValidationError) and e.value.path == "compression"
    assert "'zipp'" in str(e.value) and "dwab" in str(e.value)
    assert not (tmp_path / "x.exr").exists()
    with pytest.raises(clshade.ValidationError) as e:
        clshade.write_image(str(tmp_path / "x.png"), rgb, layers=layers)
    assert e.value.path == "output" and ".exr" in str(e.value)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.write_image(str(tmp_path / "x.exr"), rgb, layers={"bad name": layers["diffuse"]})
    assert e.value.path == "layers[0]" and "bad name" in str(e.value)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.write_image(str(tmp_path / "x.exr"), rgb, layers={"small": layers["diffuse"][:4]})
    assert "small" in str(e.value)
    with pytest.raises(clshade.IoError):
        clshade.write_image(str(tmp_path / "x.exr"), rgb, keep=str(tmp_path / "missing.exr"))
    cases = [
        (dict(aov=["difuse"]), "aov[0]", '"difuse"'),
        (dict(aov="diffuse,light.nope"), "aov[1]", '"nope"'),
        (dict(aov=["lights"], aov_lights=["key", "moon"]), "aov_lights[1]", '"moon"'),
        (dict(aov=["lights"], aov_lights=[7]), "aov_lights[0]", "7"),
        (dict(aov=["diffuse"], aov_lights=["key"]), "aov_lights", "lights"),
    ]
    for kw, path, value in cases:
        with pytest.raises(clshade.ValidationError) as e:
            engine.shade_layers(gbuffer, NO_FOG, **kw)
        assert e.value.path == path and value in str(e.value), (kw, str(e.value))
    ambient = dict(NO_FOG, lights=NO_FOG["lights"] + [{"type": "ambient", "color": [0.1, 0.1, 0.1]}])
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade_layers(gbuffer, ambient, aov=["lights"], aov_lights=[3])
    assert e.value.path == "aov_lights[0]" and "ambient" in str(e.value)
    _, only, _ = engine.shade_layers(gbuffer, ambient, aov=["lights"])  # "lights": the non-ambient ones
    assert list(only) == ["light.key", "light.sky", "light.rim"]
    with pytest.raises(TypeError):
        engine.shade_layers(gbuffer, NO_FOG, aovs=["diffuse"])
    with pytest.raises(TypeError):  # shade() returns the image alone: the layers are shade_layers()'
        engine.shade(gbuffer, NO_FOG, aov=["diffuse"])
    with pytest.raises(TypeError):
        engine.shade(gbuffer, NO_FOG, return_stats=True)
    assert set(clshade.COMPRESSIONS) == {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"}


def test_layer_models_header_and_lossless_kept_data(files, engine, gbuffer):
    """The result and split outputs as passes of the input's view layer (or flat), the
    input's header attributes, kept data never re-encoded lossily unless asked."""
    d = files
    g, report = clshade.read_gbuffer(str(d / "g.exr"), return_report=True)
    assert report["layer"] == "" and isinstance(report["header"], list)
    rgb, layers, _ = engine.shade_layers(gbuffer, NO_FOG, aov="diffuse,lights", aov_lights=["key"])
    out = str(d / "vl.exr")
    clshade.write_image(out, rgb, keep=str(d / "g.exr"), layers=layers, view_layer="ViewLayer",
                        header=str(d / "g.exr"))
    names = clshade.read_input_channels(out).channel_names
    assert {"ViewLayer.Relit.R", "ViewLayer.Relit_diffuse.G", "ViewLayer.Relit_key.B", "P.X"} <= set(names)
    clshade.write_image(out, rgb, keep=str(d / "g.exr"), layers=layers, layer_model="flat")
    assert {"relit.R", "diffuse.G", "light.key.B"} <= set(clshade.read_input_channels(out).channel_names)
    # DWAA: the kept channels in a zip part of their own (P.Y bit for bit), the result DWAA.
    clshade.write_image(out, rgb, keep=str(d / "g.exr"), compression="dwaa")
    kept = clshade.read_input_channels(out)
    assert kept.parts == 2 and "Relit.R" in kept.channel_names
    p_in = clshade.read_gbuffer(str(d / "g.exr")).P
    p_out = clshade.read_gbuffer(out).P
    np.testing.assert_array_equal(p_out, p_in)
    clshade.write_image(out, rgb, keep=str(d / "g.exr"), compression="dwaa", lossy_data=True)
    assert clshade.read_input_channels(out).parts == 1
    # An option of the other format is an error naming it; nothing written.
    for path, kw, field in [("x.png", dict(compression="zip"), "compression"), ("x.exr", dict(exposure=1.0), "exposure"),
                            ("x.png", dict(layer_model="flat"), "layer_model"),
                            ("x.exr", dict(lossy_data=True), "lossy_data"),
                            ("x.exr", dict(keep=str(d / "g.exr"), layer_name="P"), "layer_name"),
                            ("x.exr", dict(layer_model="nuke"), "layer_model")]:
        with pytest.raises(clshade.ValidationError) as e:
            clshade.write_image(str(d / path), rgb, **kw)
        assert e.value.path == field, (path, kw, str(e.value))
        assert not (d / path).exists()
    with pytest.raises(clshade.IoError):
        clshade.write_image(str(d / "x.exr"), rgb, header=str(d / "missing.exr"))
