#!/usr/bin/env python3
"""Frames per second of clshade.dask.shade_frames on a LocalCluster against one
`clshade shade` batch of the same frames (docs/python.md "A distributed batch").

    PYTHONPATH=build/python python3 bench/dask_throughput.py build/clshade [frames] [width] [height] [workers]

Both write PNGs of the same G-buffers; the Dask time excludes the cluster's start and
the workers' warm-up (shade_frames' warm=True, timed apart), the CLI's includes its
engine start and program build (a warm PoCL cache). Prints one line each.
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import clshade
import clshade.dask


def sphere(h, w):
    y, x = np.mgrid[0:h, 0:w]
    u, v = (x + 0.5) / w * 2 - 1, 1 - (y + 0.5) / h * 2
    inside = u * u + v * v < 1
    P = np.dstack([u, v, np.sqrt(np.clip(1 - u * u - v * v, 0, None))])
    return clshade.GBuffer(P, np.where(inside[..., None], P, 0.0))


def main():
    cli = sys.argv[1]
    n, w, h, workers = (int(a) for a in (sys.argv[2:] + ["16", "960", "540", "2"][len(sys.argv) - 2:]))
    scene = {"eye": [0, 0, 3], "lights": [{"type": "point", "position": [2, 2, 2], "color": [8, 8, 8]}] * 4,
             "materials": [{"ka": [0.1, 0.1, 0.1], "kd": [0.8, 0.3, 0.2], "ks": [1, 1, 1], "shininess": 32}]}
    with tempfile.TemporaryDirectory() as d:
        for i in range(n):
            clshade.write_gbuffer(os.path.join(d, "in_%04d.exr" % i), sphere(h, w))
        with open(os.path.join(d, "scene.json"), "w") as f:
            json.dump(scene, f)
        inputs = sorted(glob.glob(os.path.join(d, "in_*.exr")))
        t = time.perf_counter()
        subprocess.run([cli, "shade", "--scene", os.path.join(d, "scene.json"), *inputs, "-o",
                        os.path.join(d, "cli", "%04d.png")], check=True, capture_output=True)
        cli_s = time.perf_counter() - t
        from distributed import Client, LocalCluster
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                          silence_logs=40) as c, Client(c) as client:
            t = time.perf_counter()
            clshade.dask.shade_frames(client, inputs[:1], os.path.join(d, "warm", "%04d.png"), scene)
            warm_s = time.perf_counter() - t
            t = time.perf_counter()
            recs = clshade.dask.shade_frames(client, inputs, os.path.join(d, "dask", "%04d.png"), scene, warm=False)
            dask_s = time.perf_counter() - t
        assert all(r["ok"] for r in recs)
        same = all(open(os.path.join(d, "cli", "%04d.png" % i), "rb").read() ==
                   open(os.path.join(d, "dask", "%04d.png" % i), "rb").read() for i in range(n))
        print("%d frames %dx%d, PNG: clshade shade %.2f s (%.1f frames/s); dask %d workers x 1 thread %.2f s "
              "(%.1f frames/s; warm-up %.2f s); identical files: %s"
              % (n, w, h, cli_s, n / cli_s, workers, dask_s, n / dask_s, warm_s, same))


if __name__ == "__main__":
    main()
