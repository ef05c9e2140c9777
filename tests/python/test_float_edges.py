"""Numbers at the edges of float (docs/model.md section 11): the engine against the double
reference where a scene value has no float form (a radius or fog density beyond float
range, a saturated result under fog, a fog colour beyond float range, an attenuation
whose denominator is below float range), and the reference itself for normals of any
magnitude."""
import copy

import numpy as np
import pytest

import clshade

from conftest import sphere_on_plane


def sphere(h=24, w=32):
    """P, N (h x w x 3 float32) of conftest's sphere on a plane, without its mask."""
    P, N, _, _ = sphere_on_plane(h, w, np.float32)
    return P, N


BASE = {
    "eye": [0, 0, 4], "ambient": [0.05, 0.05, 0.05],
    "materials": [{"ka": [0.2, 0.2, 0.2], "kd": [0.6, 0.5, 0.4], "ks": [0.5, 0.5, 0.5], "shininess": 20}],
    "lights": [{"type": "point", "position": [2, 2, 2], "color": [5, 5, 5]}],
}


def scene(**kw):
    d = copy.deepcopy(BASE)
    d.update(kw)
    return clshade.Scene(d)


def point(**kw):
    light = {"type": "point", "position": [2, 2, 2], "color": [5, 5, 5]}
    light.update(kw)
    return light


def rel_err(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-3)))


def assert_matches_reference(engine, s, P=None, N=None, tol=1e-4):
    if P is None:
        P, N = sphere()
    g = clshade.GBuffer(P, N)
    img = np.asarray(engine.shade(g, s))
    ref = np.asarray(clshade.reference_shade(g, s))
    assert np.isfinite(img).all() and (img >= 0).all()
    assert rel_err(img, ref) <= tol, (img.max(), ref.max())


@pytest.fixture(scope="module")
def engine():
    return clshade.Engine(tiered=False)  # no general programs behind the frames (conftest.py)


def test_a_radius_beyond_float_range_is_the_radius_of_every_point(engine):
    # radius 1e39 has no float form (FLT_MAX in the kernel): att = 1 / (kc + kl r + kq r^2)
    # = 1 with [1, 0, 0], and 0 to float precision with any kl or kq a float holds
    assert_matches_reference(engine, scene(lights=[point(attenuation=[1, 0, 0], radius=1e39)]))
    assert_matches_reference(engine, scene(lights=[point(attenuation=[1, 1e-30, 0], radius=1e39)]))


@pytest.mark.parametrize("mode", ["exp", "exp2"])
def test_a_fog_density_beyond_float_range_leaves_the_eye_point_unfogged(engine, mode):
    P, N = sphere()
    eye = [float(v) for v in P[12, 16]]  # z = 0 at that pixel: f = exp(-density * 0) = 1
    s = scene(eye=eye, fog={"mode": mode, "density": 1e39, "color": [0.1, 0.2, 0.3]})
    assert_matches_reference(engine, s, P, N)


@pytest.mark.parametrize("light", [
    point(color=[5e-39] * 3, attenuation=[0, 0, 1e-40]),    # the denominator kq d^2 below float range
    point(attenuation=[1e-46, 1e-46, 1e-46]),
    point(color=[1e-40] * 3, attenuation=[0, 0, 1e-40]),    # colour and att below it, their product about 1
    point(color=[1e-30] * 3, attenuation=[0, 1e-30, 0]),
])
def test_an_attenuation_below_float_range_is_evaluated_as_its_quotient(engine, light):
    assert_matches_reference(engine, scene(lights=[light]))


@pytest.mark.parametrize("kw", [
    {"lights": [point(color=[1e300] * 3)]},                 # a light colour beyond float range
    {"ambient": [1e300] * 3},                               # ka Ia beyond float range
])
def test_a_result_beyond_float_range_stays_saturated_under_fog(engine, kw):
    # f I + (1 - f) far with I beyond float range is beyond it too (f > 0): FLT_MAX, not f FLT_MAX
    s = scene(fog={"mode": "linear", "start": 0, "end": 7, "color": [0.1, 0.2, 0.3]}, **kw)
    assert_matches_reference(engine, s)


@pytest.mark.parametrize("fog", [
    {"mode": "linear", "start": 0, "end": 7, "color": [1e300, 1e300, 1e300]},
    {"mode": "exp", "density": 0.2, "color": [1e39, 0, 0]},
])
def test_a_fog_colour_beyond_float_range_saturates(engine, fog):
    assert_matches_reference(engine, scene(fog=fog))


@pytest.mark.parametrize("scale", [1e300, 1e-300, 1e-320])
def test_the_reference_normalises_normals_of_any_magnitude(scale):
    s = scene()
    unit = clshade.reference_shade_point(s, [0, 0, 1], [1, 1, 0])
    got = clshade.reference_shade_point(s, [0, 0, 1], [scale, scale, 0])
    assert np.allclose(got, unit, rtol=1e-12), (got, unit)


OCCLUDER = [{"shape": "sphere", "radius": 0.3, "transform": {"translate": [1, 1, 1.6]}}]


@pytest.mark.parametrize("case", ["bias", "far points", "far directional"])
def test_shadow_rays_far_from_the_occluders(engine, case):
    # Embree takes ray origins within about 1.8e18 of the occluders' centre (beyond it
    # its ray check aborts the process): a ray that starts farther is moved along itself
    # to the occluders' bounds first, or needs none where it cannot reach them.
    P, N = sphere()
    kw = {"occluders": OCCLUDER}
    if case == "bias":
        kw["shadow_bias"] = 1e30
    elif case == "far points":  # the occluder near the origin, the points and light at 1e19
        P = P + np.float32(1e19)
        kw.update(eye=[1e19, 1e19, 1e19 + 4], lights=[point(position=[1e19 + 2, 1e19 + 2, 1e19 + 2])])
    else:  # rays from 1e19 towards -D pass the occluder at the origin
        P = P + np.float32(1e19)
        kw.update(eye=[1e19, 1e19, 1e19 + 4], lights=[{"type": "directional", "direction": [1, 1, 1], "color": [1, 1, 1]}],
                  occluders=[{"shape": "sphere", "radius": 1e18}])
    if case == "bias":
        # P + 1e30 n holds nothing of P in double either: no reference to match, only an image
        img = np.asarray(engine.shade(clshade.GBuffer(P, N), scene(**kw)))
        assert np.isfinite(img).all() and (img >= 0).all()
        return
    assert_matches_reference(engine, scene(**kw), P, N)


def test_occluders_spread_beyond_embree_range_are_an_error():
    # The occluders are cast in float relative to their bounding box's centre: a box
    # reaching beyond 1e18 from it has no ray that Embree takes (docs/model.md section 7).
    far = OCCLUDER + [{"shape": "sphere", "radius": 1, "transform": {"translate": [0, 0, -1e20]}}]
    with pytest.raises(clshade.ValidationError) as e:
        scene(occluders=far)
    assert e.value.path == "occluders"


@pytest.mark.parametrize("plane", ["P", "N"])
def test_write_gbuffer_half_refuses_values_beyond_half_range(tmp_path, plane):
    # half holds up to 65504: a position of 1e5 became Inf in the file, every pixel then bad
    P, N = sphere()
    arrays = {"P": P + np.float32(1e5), "N": N} if plane == "P" else {"P": P, "N": N * np.float32(1e5)}
    g = clshade.GBuffer(arrays["P"], arrays["N"])
    with pytest.raises(clshade.ValidationError) as e:
        clshade.write_gbuffer(str(tmp_path / "g.exr"), g, half=True)
    assert e.value.path.startswith(plane + ".") and "65504" in e.value.message
    assert not (tmp_path / "g.exr").exists()
    clshade.write_gbuffer(str(tmp_path / "g.exr"), g)  # float holds them
    bg = clshade.GBuffer(np.full_like(P, 1e6), np.zeros_like(N))  # background pixels are not checked
    clshade.write_gbuffer(str(tmp_path / "bg.exr"), bg, half=True)


def test_half_precision_refuses_points_beyond_half_range_of_its_origin(engine):
    # Half stores P - origin (the eye, or EncodedGBuffer's origin) in 16 bits, up to
    # 65504: a point farther was stored as Inf and the image came out ambient only.
    P, N = sphere()
    far = clshade.GBuffer(P + np.float32(7e4), N)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(far, scene(), precision="half")  # the eye at (0, 0, 4)
    assert e.value.path.startswith("P.") and "65504" in e.value.message
    with pytest.raises(clshade.ValidationError):
        clshade.EncodedGBuffer(far, "half", (0, 0, 0))
    near = clshade.EncodedGBuffer(far, "half", (7e4, 7e4, 7e4 + 4))  # an origin near the points: fine
    s = scene(eye=[7e4, 7e4, 7e4 + 4], lights=[point(position=[7e4 + 2] * 3)])
    assert np.asarray(engine.shade(near, s)).max() > 0.1
