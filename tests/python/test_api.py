"""The Python API's shape (issue 29): one call one return type, real signatures,
read_gbuffer(layer=), float material indices, windows on GBuffers and images."""
import inspect
import subprocess

import numpy as np
import pytest

import clshade
from conftest import SCENE, sphere_on_plane

OPTIONS = ["precision", "kernel", "cull", "cull_threshold", "mask_invalid", "cull_stats", "shadows",
           "shadow_stride", "frame_id", "alpha"]


def keywords(f):
    return {n: p for n, p in inspect.signature(f).parameters.items() if p.kind == p.KEYWORD_ONLY}


def test_signatures_list_every_keyword_with_its_default():
    shade = inspect.signature(clshade.Engine.shade)
    assert list(shade.parameters)[:3] == ["self", "gbuffer", "scene"]
    assert list(keywords(clshade.Engine.shade)) == OPTIONS + ["out"]
    assert list(keywords(clshade.Engine.shade_layers)) == OPTIONS + ["aov", "aov_lights", "aov_half"]
    assert list(keywords(clshade.Engine.prepare)) == OPTIONS
    kw = keywords(clshade.Engine.shade)
    assert kw["kernel"].default == "specialised" and kw["shadow_stride"].default == 16 and kw["out"].default is None
    assert keywords(clshade.read_gbuffer)["layer"].default == ""
    assert not any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in shade.parameters.values())
    assert clshade.Engine.shade.__doc__ and "clshade.Image" in clshade.Engine.shade.__doc__


def test_shade_returns_an_image_and_shade_layers_a_result(engine, scene, gbuffer):
    img = engine.shade(gbuffer, scene)
    assert isinstance(img, clshade.Image) and isinstance(img, np.ndarray)
    assert img.shape == (gbuffer.height, gbuffer.width, 3) and img.dtype == np.float32 and img.alpha is None
    r = engine.shade_layers(gbuffer, scene)
    assert isinstance(r, clshade.ShadeResult) and r.layers == {} and isinstance(r.stats, clshade.ShadeStats)
    np.testing.assert_array_equal(r.image, img)
    image, layers, stats = engine.shade_layers(gbuffer, scene, aov="diffuse")
    assert list(layers) == ["diffuse"] and stats.kernel_ms >= 0
    np.testing.assert_array_equal(image, img)
    # out= takes the Image back and returns it, written in place.
    again = engine.shade(gbuffer, scene, out=img)
    assert again is img


def test_alpha_is_an_attribute_and_the_rgb_stays_three_channels(engine, scene):
    P, N, material, mask = sphere_on_plane()
    alpha = (mask * 0.5).astype(np.float32)
    g = clshade.GBuffer(P * alpha[..., None], N, material=material, alpha=alpha)
    img = engine.shade(g, scene)
    assert img.shape == (48, 64, 3) and img.alpha is not None and img.alpha.shape == (48, 64)
    np.testing.assert_array_equal(img.alpha, alpha)
    assert (img * 2).alpha is img.alpha  # derived arrays of the same shape keep it
    assert img[4:8].alpha is None  # slices do not
    assert engine.shade(g, scene, alpha="composite").alpha is None


def test_read_gbuffer_layer(tmp_path, gbuffer):
    path = tmp_path / "g.exr"
    clshade.write_gbuffer(str(path), gbuffer)
    two = tmp_path / "two.exr"
    pn = "P.X,P.Y,P.Z,N.X,N.Y,N.Z"
    subprocess.run(["oiiotool", str(path), "--ch", pn, "--chnames", pn.replace("P.", "A.P.").replace("N.", "A.N."),
                    str(path), "--ch", pn, "--mulc", "2,2,2,1,1,1",
                    "--chnames", pn.replace("P.", "B.P.").replace("N.", "B.N."), "--chappend", "-d", "float",
                    "-o", str(two)], check=True)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.read_gbuffer(str(two))
    assert "A (A.P.X" in str(e.value) and 'layer="NAME"' in str(e.value) and "--layer" not in str(e.value)
    a = clshade.read_gbuffer(str(two), layer="A")
    b = clshade.read_gbuffer(str(two), layer="B")
    np.testing.assert_array_equal(a.P, gbuffer.P)
    np.testing.assert_array_equal(b.P, 2 * gbuffer.P)
    with pytest.raises(clshade.ValidationError):
        clshade.read_gbuffer(str(two), layer="C")


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_integer_valued_float_materials_are_indices(engine, scene, dtype):
    P, N, material, mask = sphere_on_plane()
    ints = clshade.GBuffer(P, N, material=material, mask=mask)
    floats = clshade.GBuffer(P, N, material=material.astype(dtype), mask=mask)  # Blender's IndexMA is float
    np.testing.assert_array_equal(floats.material, ints.material)
    np.testing.assert_array_equal(engine.shade(floats, scene), engine.shade(ints, scene))
    for bad, what in [(0.5, "0.5"), (-1.0, "-1"), (np.nan, "NaN"), (np.inf, "inf")]:
        m = material.astype(dtype)
        m[3, 7] = bad
        with pytest.raises(clshade.ValidationError) as e:
            clshade.GBuffer(P, N, material=m, mask=mask)
        assert e.value.path == "material" and what in str(e.value) and "(7, 3)" in str(e.value), str(e.value)


def test_windows_on_gbuffers_and_images(tmp_path, engine, scene):
    P, N, material, mask = sphere_on_plane()
    g = clshade.GBuffer(P, N, material=material, mask=mask, data_window=(10, -4, 64, 48),
                        display_window=(0, 0, 96, 64))
    assert g.data_window == (10, -4, 64, 48) and g.display_window == (0, 0, 96, 64)
    assert clshade.GBuffer(P, N).data_window == (0, 0, 64, 48) == clshade.GBuffer(P, N).display_window
    img = engine.shade(g, scene)
    assert img.data_window == (10, -4, 64, 48) and img.display_window == (0, 0, 96, 64)
    clshade.write_image(str(tmp_path / "a.exr"), img)
    ch = clshade.read_input_channels(str(tmp_path / "a.exr"))
    assert ch.data_window() == (10, -4, 64, 48) and ch.display_window() == (0, 0, 96, 64)
    # The same windows on an image built from numpy, and a copy's.
    built = clshade.as_image(np.array(img), data_window=(10, -4, 64, 48), display_window=(0, 0, 96, 64))
    for i, im in enumerate([built, img.copy()]):
        clshade.write_image(str(tmp_path / f"b{i}.exr"), im)
        ch = clshade.read_input_channels(str(tmp_path / f"b{i}.exr"))
        assert ch.data_window() == (10, -4, 64, 48) and ch.display_window() == (0, 0, 96, 64)
    for kw, field in [(dict(data_window=(0, 0, 10, 10)), "data_window"), (dict(display_window=(0, 0, 0, 5)), "display_window")]:
        with pytest.raises(clshade.ValidationError) as e:
            clshade.GBuffer(P, N, **kw)
        assert e.value.path == field, str(e.value)
    with pytest.raises(TypeError):
        clshade.GBuffer(P, N, data_window="big")


API_EXAMPLE = '''
import numpy as np
import clshade

P = np.zeros((4, 4, 3)); N = np.zeros((4, 4, 3)); N[..., 2] = 1
g = clshade.GBuffer(P, N, material=np.zeros((4, 4), np.float32), data_window=(0, 0, 4, 4))
engine = clshade.Engine()
img: clshade.Image = engine.shade(g, {"eye": [0, 0, 3]}, shadows="fast", frame_id=1)
alpha = img.alpha
x, y, w, h = img.display_window
image, layers, stats = engine.shade_layers(g, {"eye": [0, 0, 3]}, aov=["diffuse"], aov_half=True)
ms: float = stats.kernel_ms
d: np.ndarray = layers["diffuse"]
clshade.write_image("x.exr", clshade.as_image(np.asarray(image), alpha, display_window=(0, 0, 8, 8)))
r: clshade.GBuffer = clshade.read_gbuffer("g.exr", layer="ViewLayer")
'''


def test_stubs_type_check_the_api_and_the_readme_example(tmp_path, source_dir):
    import importlib.util
    import os
    import sys

    from test_readme_example import readme_example
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("no mypy for this interpreter (Debian: python3-mypy)")
    (tmp_path / "api.py").write_text(API_EXAMPLE)
    (tmp_path / "readme.py").write_text(readme_example(source_dir))
    bad = tmp_path / "bad.py"
    bad.write_text("import clshade\nclshade.Engine().shade(clshade.read_gbuffer('g.exr'), {}, return_stats=True)\n")
    pkg = os.path.dirname(os.path.dirname(clshade.__file__))
    env = dict(os.environ, MYPYPATH=pkg)
    run = lambda f: subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", os.devnull,
                                    str(f)], cwd=tmp_path, env=env, capture_output=True, text=True)
    for f in ("api.py", "readme.py"):
        r = run(tmp_path / f)
        assert r.returncode == 0, f + ": " + r.stdout + r.stderr
    r = run(bad)  # the stubs do catch a keyword shade() no longer has
    assert r.returncode != 0 and "return_stats" in r.stdout, r.stdout


def test_gouraud_and_flat_frequencies_match_the_reference_at_their_points(engine, scene):
    positions = np.array([[0, 0, 0.5], [0.8, 0, 0.2], [0, 0.8, 0.2], [0.6, 0.6, -0.1]], np.float64)
    normals = positions / np.linalg.norm(positions + 1e-9, axis=1, keepdims=True)
    normals[0] = [0, 0, 1]
    indices = np.array([[0, 1, 2], [1, 3, 2]])
    v = engine.shade_vertices(positions, normals, indices, scene, material=1)
    assert v.shape == (4, 3) and v.dtype == np.float32
    for i in range(4):
        ref = clshade.reference_shade_point(scene, positions[i], normals[i], 1, x=i)
        np.testing.assert_allclose(v[i], ref, rtol=1e-4, atol=1e-5)
    f = engine.shade_facets(positions, normals, indices, scene, triangle_material=[0, 1])
    assert f.shape == (2, 3)
    for t, tri in enumerate(indices):
        a, b, c = positions[tri]
        n = np.cross(b - a, c - a)
        ref = clshade.reference_shade_point(scene, (a + b + c) / 3, n / np.linalg.norm(n), t, x=t)
        np.testing.assert_allclose(f[t], ref, rtol=1e-4, atol=1e-5)
    assert "triangle_material" in keywords(clshade.Engine.shade_facets) or \
        "triangle_material" in inspect.signature(clshade.Engine.shade_facets).parameters
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade_vertices(positions, normals, [[0, 1, 9]], scene)
    assert e.value.path == "indices" and "9" in str(e.value)
