"""The batch beyond one process (issue 29): clshade.dask.shade_frames on a LocalCluster of
two worker processes, and the CLI's --shard under GNU parallel, each writing the files
(byte for byte) that one local `clshade shade` batch writes for the same frames."""
import filecmp
import json
import os
import shutil
import subprocess

import pytest

import clshade
from conftest import SCENE, sphere_on_plane

FRAMES = 4


@pytest.fixture(scope="module")
def frames(tmp_path_factory, cli):
    """A few small G-buffers, a scene file, and the CLI's own batch of them (PNG and EXR)."""
    d = tmp_path_factory.mktemp("frames")
    (d / "in").mkdir()
    for i in range(FRAMES):
        P, N, m, mask = sphere_on_plane(40 + 8 * i, 56)
        clshade.write_gbuffer(str(d / "in" / f"shot_{i:04d}.exr"), clshade.GBuffer(P, N, material=m, mask=mask))
    (d / "scene.json").write_text(json.dumps(SCENE))
    inputs = sorted(str(p) for p in (d / "in").glob("*.exr"))
    for ext in ("png", "exr"):
        subprocess.run([cli, "shade", "--scene", str(d / "scene.json"), *inputs, "-o", str(d / "cli" / f"%04d.{ext}")],
                       check=True, capture_output=True)
    return d, inputs


def same_files(a, b, names):
    for n in names:
        assert filecmp.cmp(a / n, b / n, shallow=False), n


def test_dask_batch_on_two_workers_writes_the_cli_files(frames):
    distributed = pytest.importorskip("distributed")
    import clshade.dask

    d, inputs = frames
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        recs = clshade.dask.shade_frames(client, inputs, str(d / "dask" / "%04d.png"), str(d / "scene.json"))
        recs += clshade.dask.shade_frames(client, inputs, str(d / "dask" / "%04d.exr"), SCENE)
        # A bad frame fails its record only; an unknown keyword fails before any task.
        bad = d / "in" / "bad.exr"
        bad.write_bytes(b"not an exr")
        mixed = clshade.dask.shade_frames(client, [inputs[0], str(bad)], str(d / "mixed" / "%d.png"), SCENE)
        with pytest.raises(TypeError):
            clshade.dask.shade_frames(client, inputs, str(d / "x" / "%d.png"), SCENE, exposur=1.0)
    assert [r["ok"] for r in recs] == [True] * (2 * FRAMES), [r["error"] for r in recs]
    assert [r["index"] for r in recs] == list(range(FRAMES)) * 2
    assert len({r["worker"] for r in recs}) == 2  # both workers shaded
    assert all(r["pixels"] > 0 for r in recs)
    same_files(d / "cli", d / "dask", [f"{i:04d}.{e}" for i in range(FRAMES) for e in ("png", "exr")])
    assert mixed[0]["ok"] and not mixed[1]["ok"] and "bad.exr" in mixed[1]["error"]
    assert not (d / "mixed" / "1.png").exists()


def test_shards_under_gnu_parallel_write_the_cli_files(frames, cli):
    if shutil.which("parallel") is None:
        pytest.skip("GNU parallel is not installed (Debian: parallel)")
    d, inputs = frames
    out = d / "parallel"
    # What a Slurm array runs with $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT, here 2 jobs at once.
    subprocess.run(["parallel", "--will-cite", "--halt", "now,fail=1", "-j2", cli, "shade", "--scene",
                    str(d / "scene.json"), *inputs, "-o", str(out / "%04d.png"), "--shard", "{}/3", ":::",
                    "0", "1", "2"], check=True, capture_output=True)
    assert sorted(os.listdir(out)) == [f"{i:04d}.png" for i in range(FRAMES)]
    same_files(d / "cli", out, [f"{i:04d}.png" for i in range(FRAMES)])
