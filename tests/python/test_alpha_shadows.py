"""Alpha coverage, per-pixel colours and shadows through the Python module, against the
scalar reference (docs/model.md sections 7 and 9)."""
import numpy as np
import pytest

import clshade
from conftest import SCENE, sphere_on_plane


def covered(dtype=np.float64):
    """The sphere-on-plane arrays with an alpha that falls to 0.3 at the right edge:
    the colours premultiplied by it, as a renderer's pixel filter leaves them, and P as
    stored (renderers write it from one sample)."""
    P, N, material, mask = sphere_on_plane(dtype=dtype)
    h, w = mask.shape
    alpha = np.tile(np.linspace(1.0, 0.3, w, dtype=np.float32), (h, 1)) * mask
    kd = np.broadcast_to(np.array([0.2, 0.7, 0.4]), P.shape) * alpha[..., None]
    return P.astype(dtype), N, material, alpha, kd.astype(np.float32)


def test_alpha_gives_premultiplied_rgba_matching_the_reference(engine, scene):
    P, N, material, alpha, kd = covered()
    g = clshade.GBuffer(P, N, material=material, alpha=alpha, kd=kd)
    assert g.alpha is not None and g.kd is not None and g.ks is None
    out = engine.shade(g, scene)
    ref = clshade.reference_shade(g, scene)
    # Always three channels; the coverage is the image's alpha (premultiplied RGB).
    assert out.shape == (48, 64, 3) and ref.shape == (48, 64, 3)
    assert isinstance(out, clshade.Image) and out.alpha is not None and ref.alpha is not None
    np.testing.assert_array_equal(out.alpha, ref.alpha)
    np.testing.assert_array_equal(out.alpha, alpha)
    np.testing.assert_allclose(out, ref, rtol=1e-4, atol=1e-4)
    assert out.rgba.shape == (48, 64, 4)
    np.testing.assert_array_equal(out.rgba[..., 3], alpha)
    # Background (alpha 0) is 0 in every channel, whatever the scene's background.
    assert np.all(out[alpha == 0] == 0)


def test_composite_is_rgb_over_the_background(engine, scene):
    P, N, material, alpha, kd = covered()
    g = clshade.GBuffer(P, N, material=material, alpha=alpha, kd=kd)
    rgba = engine.shade(g, scene)
    rgb = engine.shade(g, scene, alpha="composite")
    assert rgb.shape == (48, 64, 3)
    bg = np.array(SCENE["background"], np.float32)
    assert rgb.alpha is None and rgba.alpha is not None
    want = rgba + (1 - rgba.alpha[..., None]) * bg
    np.testing.assert_allclose(rgb, want, rtol=1e-5, atol=1e-6)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(g, scene, alpha="straight")
    assert e.value.path == "alpha"


def test_out_refuses_an_rgba_result(engine, scene):
    P, N, material, alpha, kd = covered()
    g = clshade.GBuffer(P, N, material=material, alpha=alpha)
    plain = engine.shade(clshade.GBuffer(P, N, material=material), scene)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(g, scene, out=plain)
    assert e.value.path == "out"


def shadow_scene():
    s = dict(SCENE)
    s["lights"] = [{"type": "point", "position": [0, 3, 0.2], "color": [6, 6, 6]}]
    s.pop("fog")
    # A small sphere between the light and the big one's top.
    s["occluders"] = [{"shape": "sphere", "radius": 0.3, "segments": 32, "rings": 16,
                       "transform": {"translate": [0, 1.8, 0.2]}}]
    return s


def test_shadows_exact_and_fast_match_the_reference(engine):
    P, N, material, mask = sphere_on_plane()
    g = clshade.GBuffer(P, N, material=material, mask=mask)
    scene = clshade.Scene(shadow_scene())
    ref = clshade.reference_shade(g, scene)
    lit = clshade.reference_shade(g, clshade.Scene({k: v for k, v in shadow_scene().items() if k != "occluders"}))
    exact, _, stats = engine.shade_layers(g, scene, shadows="exact")
    assert stats.shadow_planes == 1 and stats.shadow_rays > 0
    np.testing.assert_allclose(exact, ref, rtol=1e-4, atol=1e-4)
    hidden = np.any(np.abs(ref - lit) > 1e-3, axis=-1)
    assert hidden.sum() > 20  # the occluder does shadow part of the frame
    fast = engine.shade(g, scene, shadows="fast", shadow_stride=4)
    differ = np.any(np.abs(fast - ref) > 1e-3, axis=-1)
    assert differ.mean() < 0.02
    # Reused: the same G-buffer and lights build nothing the second time.
    _, _, again = engine.shade_layers(g, scene, shadows="exact")
    assert again.shadow_planes_built == 0


def test_frame_id_reuses_visibility_without_comparing_and_a_new_id_rebuilds(engine):
    P, N, material, mask = sphere_on_plane()
    g = clshade.GBuffer(P, N, material=material, mask=mask)
    scene = clshade.Scene(shadow_scene())
    first, _, s1 = engine.shade_layers(g, scene, frame_id=7)
    assert s1.shadow_planes_built == 1
    same, _, s2 = engine.shade_layers(g, scene, frame_id=7)
    assert s2.shadow_planes_built == 0 and s2.shadow_rays == 0
    np.testing.assert_array_equal(same, first)
    # A new id is a new G-buffer: the plane is built again, to the same image.
    again, _, s3 = engine.shade_layers(g, scene, frame_id=8)
    assert s3.shadow_planes_built == 1 and s3.shadow_rays > 0
    np.testing.assert_array_equal(again, first)
    with pytest.raises(ValueError, match="frame_id"):
        engine.shade(g, scene, frame_id=-1)


def test_read_gbuffer_positions_and_its_report(tmp_path):
    """Positions with alpha are read as stored (a covered edge pixel at (0, 0, 0) takes a
    neighbour's) or, with positions="filtered", divided by alpha; the report says so."""
    P, N, material, alpha, kd = covered(np.float32)
    P[20, 63] = 0  # an edge pixel (alpha 0.3) whose first sample missed
    path = str(tmp_path / "a.exr")
    clshade.write_gbuffer(path, clshade.GBuffer(P, N, material=material, alpha=alpha, kd=kd))
    g, report = clshade.read_gbuffer(path, return_report=True)
    assert report["positions"] == "stored"
    assert report["positions_estimated"] == 1 and report["positions_left_out"] == 0
    assert report["lossy"] == []
    assert np.any(g.P[20, 63] != 0) and np.array_equal(g.P[21, 63], P[21, 63])
    f, report = clshade.read_gbuffer(path, positions="filtered", return_report=True)
    assert report["positions"] == "filtered" and report["positions_estimated"] == 0
    np.testing.assert_allclose(f.P[21, 63], P[21, 63] / alpha[21, 63], rtol=1e-6)
    with pytest.raises(clshade.ValidationError):
        clshade.read_gbuffer(path, positions="premultiplied")
