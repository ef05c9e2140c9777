"""Precision modes, statistics, prepare() and the program cache from Python."""
import numpy as np

import clshade


def test_every_precision_mode_and_its_statistics(engine, scene, gbuffer):
    assert clshade.PRECISIONS == ("precise", "native", "half", "oct16")
    for p in clshade.PRECISIONS:
        rgb, _, stats = engine.shade_layers(gbuffer, scene, precision=p)
        assert isinstance(stats, clshade.ShadeStats)
        assert stats.precision == p
        assert stats.kernel_ms > 0 and stats.total_ms >= stats.kernel_ms
        assert stats.lights_per_pixel == 3
        assert "MATH_MODE" in stats.build_options
        d = stats.to_dict()
        assert d["precision"] == p and d["kernel_ms"] == stats.kernel_ms
        assert engine.last_stats().total_ms == stats.total_ms
        assert np.isfinite(rgb).all()


def test_prepare_builds_what_shade_uses(scene, gbuffer):
    e = clshade.Engine(program_cache_capacity=4)
    first = e.prepare(gbuffer, scene, precision="native")
    assert not first.cache_hit
    _, _, stats = e.shade_layers(gbuffer, scene, precision="native")
    assert stats.cache_hit and stats.build_ms == 0 and stats.build_options == first.build_options
    enc = clshade.EncodedGBuffer(gbuffer, "oct16")
    assert e.prepare(enc, scene).precision == "oct16"
    c = e.cache_stats()
    assert c["builds"] == 2 and c["hits"] >= 1 and c["capacity"] == 4


def test_options_change_the_kernel(engine, scene, gbuffer):
    a, _, sa = engine.shade_layers(gbuffer, scene)
    b, _, sb = engine.shade_layers(gbuffer, scene, kernel="generic", cull=False)
    assert sa.build_options != sb.build_options
    assert np.allclose(a, b, rtol=1e-5, atol=1e-7)


def test_encoded_gbuffer_properties(gbuffer, scene):
    enc = clshade.EncodedGBuffer(gbuffer, "half", scene.eye)
    assert enc.shape == gbuffer.shape and enc.width == gbuffer.width and enc.height == gbuffer.height
    assert enc.precision == "half" and enc.origin == scene.eye and enc.invalid_pixels == 0
    assert "half" in repr(enc)


def test_devices_and_version():
    devices = clshade.Engine.list_devices()
    assert devices and all({"platform", "name", "version", "compute_units", "is_cpu"} <= set(d) for d in devices)
    assert clshade.Engine().device["name"] in [d["name"] for d in devices]
    major, minor, patch = (int(x) for x in clshade.__version__.split("."))
    assert (major, minor, patch) >= (0, 1, 0)


def test_build_tiers_shade_a_structural_change_at_once(gbuffer):
    from conftest import SCENE

    base = clshade.Scene({k: v for k, v in SCENE.items() if k != "fog"})
    changed = clshade.Scene(SCENE)  # fog switched on
    e = clshade.Engine()  # tiered
    blocking = clshade.Engine(tiered=False)
    _, _, first = e.shade_layers(gbuffer, base)
    assert first.tier == "specialised" and first.to_dict()["tier"] == "specialised"
    e.wait_for_builds()
    assert e.cache_stats()["background_builds"] == 1
    now, _, stats = e.shade_layers(gbuffer, changed)
    assert stats.tier == "general" and stats.build_ms == 0
    e.wait_for_builds()
    later, _, stats2 = e.shade_layers(gbuffer, changed)
    assert stats2.tier == "specialised"
    want, _, _ = blocking.shade_layers(gbuffer, changed)
    assert np.array_equal(np.asarray(now), np.asarray(want))
    assert np.array_equal(np.asarray(later), np.asarray(want))
