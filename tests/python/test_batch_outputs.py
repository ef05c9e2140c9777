"""clshade.Batch (shade_batch from Python) refuses, before anything is read or written,
an output that is one of its inputs (the same file, whatever the path) and two frames
writing one file: the library's own check, not only the CLI's."""
import os
import shutil

import pytest

import clshade
from conftest import SCENE, sphere_on_plane


@pytest.fixture()
def frame(tmp_path):
    P, N, m, mask = sphere_on_plane(24, 32)
    path = tmp_path / "f.exr"
    clshade.write_gbuffer(str(path), clshade.GBuffer(P, N, material=m, mask=mask))
    return path


@pytest.mark.parametrize("alias", ["same", "dotdot", "hardlink"])
def test_an_output_over_an_input_is_refused(frame, tmp_path, alias):
    before = frame.read_bytes()
    if alias == "same":
        out = str(frame)
    elif alias == "dotdot":
        (tmp_path / "d").mkdir()
        out = str(tmp_path / "d" / ".." / "f.exr")
    else:
        out = str(tmp_path / "link.exr")
        os.link(frame, out)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.shade_batch([str(frame)], [out], SCENE)
    assert "input" in str(e.value)
    assert frame.read_bytes() == before


def test_two_frames_writing_one_file_are_refused(frame, tmp_path):
    other = tmp_path / "g.exr"
    shutil.copy(frame, other)
    with pytest.raises(clshade.ValidationError) as e:
        clshade.shade_batch([str(frame), str(other)], [str(tmp_path / "o.png")] * 2, SCENE)
    assert "o.png" in str(e.value)
    assert not (tmp_path / "o.png").exists()
