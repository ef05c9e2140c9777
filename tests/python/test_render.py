"""Engine.render and RenderScene: the rasterized frequencies from Python, bit for bit what
`clshade render` writes, with its options and errors."""
import inspect
import os
import subprocess

import numpy as np
import pytest

import clshade

W, H = 96, 54  # small: the suite renders each variant once


def cli_render(cli, tmp_path, name, args):
    out = tmp_path / (name + ".exr")
    r = subprocess.run([cli, "render", "-q", "--width", str(W), "--height", str(H), *args, "-o", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return clshade.read_image(str(out))


@pytest.mark.parametrize("frequency,samples", [("phong", 3), ("phong", 1), ("gouraud", 2), ("flat", 1)])
def test_render_equals_the_cli_bit_for_bit(engine, cli, tmp_path, frequency, samples):
    rs = clshade.RenderScene.default(W, H)
    img = engine.render(rs, frequency=frequency, samples=samples)
    assert isinstance(img, clshade.Image)
    assert img.shape == (H, W, 3) and img.dtype == np.float32
    assert img.alpha is None  # opaque: the edges composited over the background
    want = cli_render(cli, tmp_path, frequency + str(samples),
                      ["--shading", frequency, "--samples", str(samples)])
    np.testing.assert_array_equal(np.asarray(img), np.asarray(want)[..., :3])
    assert float(np.asarray(img).max()) > 0.1  # something is lit


def test_render_scene_files_and_sizes(engine, source_dir, tmp_path, cli):
    path = os.path.join(source_dir, "examples", "scene.json")
    rs = clshade.RenderScene.load(path)
    assert rs.mesh_count > 0 and rs.scene.light_count > 0
    rs.width, rs.height = W, H
    img = engine.render(rs, samples=1)
    want = cli_render(cli, tmp_path, "example", [path, "--samples", "1"])
    np.testing.assert_array_equal(np.asarray(img), np.asarray(want)[..., :3])
    text = open(path).read()
    again = clshade.RenderScene.from_json(text, "scene.json", os.path.dirname(path))
    again.width, again.height = W, H
    np.testing.assert_array_equal(np.asarray(engine.render(again, samples=1)), np.asarray(img))


def test_render_returns_coverage_when_not_opaque(engine):
    img = engine.render(clshade.RenderScene.default(W, H), samples=3, opaque=False)
    assert img.alpha is not None and img.alpha.shape == (H, W)
    a = np.asarray(img.alpha)
    assert a.min() == 0.0 and a.max() == 1.0
    assert ((a > 0) & (a < 1)).any()  # the edges are fractional


def test_changing_the_lighting_changes_the_picture(engine):
    rs = clshade.RenderScene.default(W, H)
    base = np.asarray(engine.render(rs, samples=1))
    d = rs.scene.to_dict()
    for light in d["lights"]:
        if "color" in light:
            light["color"] = [2 * c for c in light["color"]]
    rs.scene = d
    brighter = np.asarray(engine.render(rs, samples=1))
    assert brighter.sum() > base.sum()


def test_render_signature_and_errors(engine):
    params = inspect.signature(clshade.Engine.render).parameters
    for k in ("scene", "frequency", "samples", "opaque", "terminator_offset", "precision", "shadows"):
        assert k in params
    rs = clshade.RenderScene.default(W, H)
    with pytest.raises(clshade.ValidationError) as e:
        engine.render(rs, samples=0)
    assert e.value.path == "samples"
    with pytest.raises(clshade.ValidationError) as e:
        engine.render(rs, samples=17)
    assert e.value.path == "samples"
    with pytest.raises(clshade.Error):
        engine.render(rs, frequency="raytraced")
    with pytest.raises(clshade.ValidationError) as e:
        rs.width = 0
    assert e.value.path == "width"
    with pytest.raises(clshade.ValidationError):
        clshade.RenderScene.default(20000, 10)
    with pytest.raises(clshade.IoError):
        clshade.RenderScene.load("/nonexistent/scene.json")
    with pytest.raises(TypeError):
        engine.render(rs, bogus=1)
    with pytest.raises(TypeError):
        engine.render(rs.scene)  # a lighting Scene is not a RenderScene
