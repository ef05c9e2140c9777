"""clshade.dask.shade_frames' inputs, outputs and scene before and around the tasks, with an
in-process stand-in for distributed.Client (run, scatter, map, gather): patterns and
paths that name no file or one file twice, outputs over inputs, scenes with occluders, a
bad first frame under warm=True."""
import json
import os
import shutil

import numpy as np
import pytest

import clshade
import clshade.dask as cd
from conftest import SCENE, sphere_on_plane


class InlineClient:
    """What shade_frames asks of a distributed.Client, run here and now."""

    def run(self, f, *args):
        return {"inline": f(*args)}

    def scatter(self, items, broadcast=False):
        return list(items)

    def map(self, f, *iterables, pure=True):
        return [f(*a) for a in zip(*iterables)]

    def gather(self, futures):
        return futures


@pytest.fixture()
def frame(tmp_path):
    P, N, m, mask = sphere_on_plane(24, 32)
    path = tmp_path / "in" / "f.exr"
    path.parent.mkdir()
    clshade.write_gbuffer(str(path), clshade.GBuffer(P, N, material=m, mask=mask))
    return str(path)


def test_inputs_must_be_a_sequence_of_paths(frame, tmp_path):
    with pytest.raises(TypeError):
        cd.shade_frames(InlineClient(), frame, str(tmp_path / "o.png"), SCENE)  # a str: every character a path


def test_no_inputs_no_records(tmp_path):
    assert cd.shade_frames(InlineClient(), [], str(tmp_path / "o.png"), SCENE) == []


@pytest.mark.parametrize("pattern", ["o%d%d.png", "{bogus}.png", "{0}.png"])
def test_a_bad_output_pattern_is_a_validation_error(frame, tmp_path, pattern):
    with pytest.raises(clshade.ValidationError) as e:
        cd.shade_frames(InlineClient(), [frame], str(tmp_path / pattern), SCENE)
    assert e.value.path == "output"


def test_two_frames_with_one_output_are_refused(frame, tmp_path):
    other = tmp_path / "b" / "f.exr"
    other.parent.mkdir()
    shutil.copy(frame, other)
    with pytest.raises(clshade.ValidationError) as e:
        cd.shade_frames(InlineClient(), [frame, str(other)], str(tmp_path / "out") + "/", SCENE)
    assert e.value.path == "output" and "f.png" in str(e.value)
    assert not (tmp_path / "out").exists()


def test_an_output_over_an_input_is_refused(frame):
    before = open(frame, "rb").read()
    with pytest.raises(clshade.ValidationError) as e:
        cd.shade_frames(InlineClient(), [frame], os.path.join(os.path.dirname(frame), "{stem}.exr"), SCENE)
    assert e.value.path == "output"
    assert open(frame, "rb").read() == before


def test_occluders_reach_the_workers(frame, tmp_path):
    scene = dict(SCENE, occluders=[{"shape": "sphere", "radius": 0.5, "transform": {"translate": [1.2, 1.2, 1.5]}}])
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    direct = np.asarray(clshade.Engine(tiered=False).shade(clshade.read_gbuffer(frame), clshade.Scene(scene)))
    for given in (scene, str(path)):
        [r] = cd.shade_frames(InlineClient(), [frame], str(tmp_path / "o" / "%04d.exr"), given, warm=False)
        assert r["ok"], r["error"]
        assert np.array_equal(np.asarray(clshade.read_image(r["output"])), direct)
    with pytest.raises(clshade.ValidationError) as e:  # a built Scene cannot carry its meshes
        cd.shade_frames(InlineClient(), [frame], str(tmp_path / "o" / "%04d.exr"), clshade.Scene(scene))
    assert e.value.path == "scene"


def test_a_bad_first_frame_fails_its_record_under_warm(frame, tmp_path):
    records = cd.shade_frames(InlineClient(), [str(tmp_path / "missing.exr"), frame], str(tmp_path / "w%04d.png"),
                              SCENE, warm=True)
    assert not records[0]["ok"] and "missing.exr" in records[0]["error"]
    assert records[1]["ok"]
