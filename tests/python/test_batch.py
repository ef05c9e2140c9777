"""clshade.shade_batch: clshade::Batch (what `clshade shade` runs) from Python."""
import copy

import numpy as np
import pytest

import clshade
from conftest import SCENE


def test_shade_batch_per_frame_scenes_match_single_frames(tmp_path, engine, gbuffer):
    inputs, scenes = [], []
    for f in range(3):
        path = str(tmp_path / f"g.{f + 1:04d}.exr")
        clshade.write_gbuffer(path, gbuffer)
        inputs.append(path)
        s = copy.deepcopy(SCENE)
        s["lights"][0]["position"] = [2 - f, 2, 2]  # the key light moves
        scenes.append(s)
    outputs = [str(tmp_path / f"b.{f + 1:04d}.exr") for f in range(3)]
    records = clshade.shade_batch(inputs, outputs, scenes, engine=engine, aov=["diffuse"])
    assert [r["status"] for r in records] == ["ok"] * 3
    assert records[0]["width"] == 64 and records[0]["error"] is None
    images = []
    for f in range(3):
        one = str(tmp_path / f"s.{f}.exr")
        (r,) = clshade.shade_batch([inputs[f]], [one], scenes[f], aov=["diffuse"])
        assert r["status"] == "ok"
        a, b = clshade.read_image(outputs[f]), clshade.read_image(one)
        assert np.array_equal(a, b)
        images.append(a)
    assert not np.array_equal(images[0], images[1])
    # The engine's own shade() gives the same beauty.
    rgb = engine.shade(gbuffer, scenes[1])
    assert np.array_equal(images[1][..., :3], rgb[..., :3])


def test_shade_batch_failed_frames_and_bad_arguments(tmp_path, gbuffer, scene):
    good = str(tmp_path / "g1.exr")
    clshade.write_gbuffer(good, gbuffer)
    records = clshade.shade_batch([str(tmp_path / "missing.exr"), good],
                                  [str(tmp_path / "a.png"), str(tmp_path / "b.png")], scene)
    assert [r["status"] for r in records] == ["failed", "ok"]
    assert "missing.exr" in records[0]["error"]
    assert not (tmp_path / "a.png").exists() and (tmp_path / "b.png").exists()
    with pytest.raises(clshade.ValidationError) as e:
        clshade.shade_batch([good], [], scene)
    assert e.value.path == "outputs"
    with pytest.raises(clshade.ValidationError) as e:
        clshade.shade_batch([good], [str(tmp_path / "c.exr")], [scene, scene])
    assert e.value.path == "scene"
    with pytest.raises(clshade.ValidationError) as e:
        clshade.shade_batch([good], [str(tmp_path / "c.exr")], scene, aov=["difuse"])
    assert e.value.path == "aov[0]"
    with pytest.raises(TypeError):
        clshade.shade_batch([good], [str(tmp_path / "c.exr")], scene, colour=True)
