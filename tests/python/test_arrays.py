"""numpy in and out: every dtype and memory layout gives the same G-buffer and image;
the output views the engine's image in place and outlives the engine."""
import gc

import numpy as np
import pytest

import clshade

from conftest import sphere_on_plane


def layouts(a):
    """The same H x W x C values in different memory layouts and dtypes."""
    yield "C float64", np.ascontiguousarray(a, np.float64)
    yield "C float32", np.ascontiguousarray(a, np.float32)
    yield "Fortran", np.asfortranarray(a)
    yield "channels first, transposed", np.ascontiguousarray(np.moveaxis(a, -1, 0)).transpose(1, 2, 0)
    yield "width-major, swapped", np.ascontiguousarray(a.swapaxes(0, 1)).swapaxes(0, 1)
    big = np.zeros((a.shape[0] * 2, a.shape[1] * 3, 5), a.dtype)
    big[::2, ::3, 1:4] = a
    yield "strided slice of a larger array", big[::2, ::3, 1:4]
    yield "reversed rows of a reversed copy", np.ascontiguousarray(a[::-1])[::-1]
    yield "big-endian", a.astype(">f8")
    yield "float16 (cast first)", a.astype(np.float16).astype(np.float64).astype(np.float16)
    yield "read-only", np.require(a, requirements="C").copy()


def test_every_layout_gives_the_same_gbuffer_and_image(engine, scene):
    P, N, material, mask = sphere_on_plane()
    # float16 round values, so that the float16 layout holds the same numbers.
    P = P.astype(np.float16).astype(np.float64)
    N = N.astype(np.float16).astype(np.float64)
    base = clshade.GBuffer(P, N, material=material, mask=mask)
    expected = engine.shade(base, scene)
    for (name, p), (_, n) in zip(layouts(P), layouts(N)):
        if name == "read-only":
            p.flags.writeable = False
            n.flags.writeable = False
        g = clshade.GBuffer(p, n, material=material, mask=mask)
        assert np.array_equal(g.P, base.P), name
        assert np.array_equal(g.N, base.N), name
        assert np.array_equal(engine.shade(g, scene), expected), name


def test_material_and_mask_dtypes(engine, scene, arrays):
    P, N, material, mask = arrays
    base = clshade.GBuffer(P, N, material=material, mask=mask)
    expected = engine.shade(base, scene)
    for dt in (np.int8, np.uint8, np.int16, np.uint16, np.int32, np.int64, np.uint64, bool, ">i4"):
        g = clshade.GBuffer(P, N, material=material.astype(dt), mask=mask)
        assert np.array_equal(g.material, material), dt
        assert np.array_equal(engine.shade(g, scene), expected), dt
    for dt in (np.float64, bool, np.uint8):
        g = clshade.GBuffer(P, N, material=material, mask=mask.astype(dt))
        assert np.array_equal(engine.shade(g, scene), expected), dt
    # A material column taken with a stride.
    wide = np.repeat(material, 2, axis=1)
    g = clshade.GBuffer(P, N, material=wide[:, ::2], mask=mask)
    assert np.array_equal(engine.shade(g, scene), expected)


def test_lists_are_accepted_as_arrays(engine, scene):
    P = [[[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]]]
    N = [[[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]]
    rgb = engine.shade(clshade.GBuffer(P, N), scene)
    assert rgb.shape == (1, 2, 3)
    assert np.array_equal(rgb[0, 1], np.float32([0.1, 0.2, 0.3]))  # zero normal: background


def test_without_material_and_mask(engine, scene, arrays):
    P, N, _, _ = arrays
    g = clshade.GBuffer(P, N)
    assert g.material is None and g.mask is None
    assert g.shape == (P.shape[0], P.shape[1])
    rgb = engine.shade(g, scene)
    assert np.isfinite(rgb).all() and (rgb >= 0).all()


def test_output_is_a_view_that_outlives_the_engine(scene, arrays):
    P, N, material, mask = arrays
    e = clshade.Engine()
    rgb = e.shade(clshade.GBuffer(P, N, material=material, mask=mask), scene)
    assert rgb.flags.c_contiguous and rgb.flags.writeable and rgb.dtype == np.float32
    copy = rgb.copy()
    del e
    gc.collect()
    assert np.array_equal(rgb, copy)
    view = rgb[10:20, ::2]
    del rgb
    gc.collect()
    assert np.array_equal(view, copy[10:20, ::2])


def test_out_reuses_an_earlier_result(engine, scene, gbuffer):
    first = engine.shade(gbuffer, scene)
    ptr = first.ctypes.data
    first[:] = -1
    again = engine.shade(gbuffer, scene, out=first)
    assert again is first and first.ctypes.data == ptr
    assert np.array_equal(first, engine.shade(gbuffer, scene))
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, out=np.zeros((gbuffer.height, gbuffer.width, 3), np.float32))
    assert e.value.path == "out"
    with pytest.raises(clshade.ValidationError):
        engine.shade(gbuffer, scene, out=first[1:])  # a slice is not the whole image
    other = engine.shade(clshade.GBuffer(np.zeros((2, 2, 3)), np.zeros((2, 2, 3))), scene)
    with pytest.raises(clshade.ValidationError) as e:
        engine.shade(gbuffer, scene, out=other)
    assert "2 x 2" in str(e.value)


def test_write_image_takes_any_layout(tmp_path, engine, scene, gbuffer):
    rgb = engine.shade(gbuffer, scene)
    clshade.write_image(str(tmp_path / "a.exr"), rgb)
    clshade.write_image(str(tmp_path / "b.exr"), np.asfortranarray(rgb.astype(np.float64)))
    assert np.array_equal(clshade.read_image(str(tmp_path / "a.exr")), rgb)
    assert np.array_equal(clshade.read_image(str(tmp_path / "b.exr")), rgb)
    assert np.array_equal(clshade.to_srgb8(rgb), clshade.to_srgb8(np.asfortranarray(rgb)))
