"""EXR G-buffers and image files with the CLI's options (lenient, size limits,
material count, half output)."""
import numpy as np
import pytest

import clshade

from conftest import sphere_on_plane


def test_half_gbuffer_round_trip(tmp_path, gbuffer):
    path = str(tmp_path / "h.exr")
    clshade.write_gbuffer(path, gbuffer, half=True)
    back, report = clshade.read_gbuffer(path, return_report=True)
    assert report["half"] is True and report["bad_pixels"] == 0
    assert report["channels"][:6] == ["P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"]
    assert np.array_equal(back.P, gbuffer.P.astype(np.float16).astype(np.float32))
    assert np.array_equal(back.material, gbuffer.material)


def test_lenient_reading_and_material_count(tmp_path):
    P, N, material, mask = sphere_on_plane()
    P[10, 7, 0] = np.inf
    material[20, 30] = 9
    path = str(tmp_path / "bad.exr")
    clshade.write_gbuffer(path, clshade.GBuffer(P, N, material=material, mask=mask))
    with pytest.raises(clshade.ValidationError) as e:
        clshade.read_gbuffer(path)
    assert e.value.file == path and e.value.path == "P.X" and "(7, 10)" in str(e.value)
    g, report = clshade.read_gbuffer(path, lenient=True, material_count=2, return_report=True)
    assert report["bad_pixels"] == 2
    assert {(i["x"], i["y"], i["channel"]) for i in report["issues"]} == {(7, 10, "P.X"), (30, 20, "material")}
    assert (g.N[10, 7] == 0).all() and (g.N[20, 30] == 0).all()  # made background
    with pytest.raises(clshade.ValidationError) as e:
        clshade.read_gbuffer(path, lenient=False, material_count=2)
    with pytest.raises(clshade.IoError):
        clshade.read_gbuffer(path, max_side=16)
    with pytest.raises(clshade.IoError):
        clshade.read_gbuffer(path, max_pixels=100)


def test_png_and_exr_images(tmp_path, engine, scene, gbuffer):
    rgb = engine.shade(gbuffer, scene)
    clshade.write_image(str(tmp_path / "a.png"), rgb)
    png = clshade.read_image(str(tmp_path / "a.png"))
    assert png.shape == rgb.shape
    # The PNG holds to_srgb8's bytes: decoding and re-encoding gives them back.
    assert np.array_equal(clshade.to_srgb8(png), clshade.to_srgb8(rgb))
    clshade.write_image(str(tmp_path / "a.exr"), rgb)
    assert np.array_equal(clshade.read_image(str(tmp_path / "a.exr")), rgb)
    s8 = clshade.to_srgb8(np.float32([[[0, 0.5, 2.0]]]))
    assert s8.dtype == np.uint8 and s8.tolist() == [[[0, 188, 255]]]


def test_an_existing_output_survives_a_failed_write(tmp_path, engine, scene, gbuffer):
    path = tmp_path / "keep.png"
    path.write_bytes(b"old")
    with pytest.raises(clshade.ValidationError):
        clshade.write_image(str(path), np.zeros((4, 4, 2), np.float32))
    assert path.read_bytes() == b"old"
