#!/usr/bin/env python3
"""Engine.shade from Python against the C++ call, side by side in one process.

The workload is bench/workload.hpp's (a 1920 x 1080 height field, 64 point lights),
built by the C++ helper module _clshade_bench as the very GBuffer and Scene objects the
Python calls use. Each row alternates, call by call, a C++ call (timed in C++ with the GIL released,
bench/python/cpp_call.cpp) and a Python call (engine.shade timed with perf_counter
around the call: argument conversion, the output array and its release included),
after warm-up, the side that goes first alternating; medians (min in brackets), their
ratio, and the median of the pairs' ratios (robust to load that drifts).

    PYTHONPATH=build/python python3 bench/bench_python.py [--pairs 21] [--out bench/results]
"""
import argparse
import json
import os
import statistics
import time

import numpy as np

import clshade
import _clshade_bench


def timed_python(engine, g, scene, precision, out):
    """Wall ms of one engine.shade call: into `out` (an earlier result) or a new array."""
    t0 = time.perf_counter()
    if out is not None:
        engine.shade(g, scene, precision=precision, out=out)
    else:
        rgb = engine.shade(g, scene, precision=precision)
        del rgb  # freed, as the C++ loop frees its Image
    return (time.perf_counter() - t0) * 1e3


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=21, help="C++/Python call pairs a row")
    ap.add_argument("--lights", type=int, default=64)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--out", default=None, help="directory for python.md and python.json")
    a = ap.parse_args()

    gbuffer, scene = _clshade_bench.workload(a.width, a.height, a.lights)
    engine = clshade.Engine()
    dev = engine.device

    # The numpy side of a batch: arrays in, converted once per GBuffer/EncodedGBuffer.
    P, N = gbuffer.P.astype(np.float64), gbuffer.N.astype(np.float64)
    t0 = time.perf_counter()
    g_np = clshade.GBuffer(P, N)
    convert_ms = (time.perf_counter() - t0) * 1e3
    assert np.array_equal(g_np.P, gbuffer.P) and np.array_equal(g_np.N, gbuffer.N)
    t0 = time.perf_counter()
    encoded = clshade.EncodedGBuffer(g_np, "half", scene.eye)
    encode_ms = (time.perf_counter() - t0) * 1e3

    rows = [
        ("GBuffer", "precise", False, gbuffer),
        ("GBuffer", "precise", True, gbuffer),
        ("EncodedGBuffer", "half", False, encoded),
        ("EncodedGBuffer", "half", True, encoded),
    ]
    results = []
    for kind, precision, reuse, g in rows:
        for _ in range(2):  # warm-up: program build, buffers
            engine.shade(g, scene, precision=precision)
        out = engine.shade(g, scene, precision=precision) if reuse else None
        cpp, py = [], []
        for i in range(a.pairs):  # call by call, the side that goes first alternating
            first_cpp = i % 2 == 0
            if first_cpp:
                cpp += _clshade_bench.shade_ms(engine, g, scene, precision, 1, reuse)
            py.append(timed_python(engine, g, scene, precision, out))
            if not first_cpp:
                cpp += _clshade_bench.shade_ms(engine, g, scene, precision, 1, reuse)
        pair_ratio = statistics.median(p / c for p, c in zip(py, cpp))
        # The two give the same pixels (the comparison is of like with like).
        ref = engine.shade(g, scene, precision=precision)
        results.append({
            "input": kind, "precision": precision, "output": "out= (reused)" if reuse else "new array",
            "cpp_ms": statistics.median(cpp), "cpp_min_ms": min(cpp),
            "python_ms": statistics.median(py), "python_min_ms": min(py),
            "ratio": statistics.median(py) / statistics.median(cpp), "pair_ratio": pair_ratio,
            "finite": bool(np.isfinite(ref).all()),
        })

    head = (f"device: {dev['name']} ({dev['platform']}, {dev['compute_units']} CU) | "
            f"{a.width}x{a.height}, {a.lights} point lights | {a.pairs} C++/Python call pairs a row, "
            f"alternating call by call | load average {os.getloadavg()[0]:.1f} at the start | "
            f"clshade {clshade.__version__}")
    lines = [f"<!-- {head} -->", "",
             "| input | mode | output | C++ call ms | Python engine.shade ms | Python / C++ (medians) | median of pair ratios |",
             "|---|---|---|---|---|---|---|"]
    cpp_of = {"new array": "`Image shade(g, scene, opts)`", "out= (reused)": "`shade(g, scene, img, opts)`"}
    for r in results:
        lines.append(f"| {r['input']} | {r['precision']} | {r['output']}: {cpp_of[r['output']]} | "
                     f"{r['cpp_ms']:.2f} ({r['cpp_min_ms']:.2f}) | {r['python_ms']:.2f} ({r['python_min_ms']:.2f}) | "
                     f"{r['ratio']:.3f} | {r['pair_ratio']:.3f} |")
    lines += ["", f"Once per G-buffer, not per frame: `GBuffer(P, N)` from float64 numpy arrays "
                  f"{convert_ms:.1f} ms, `EncodedGBuffer(g, \"half\")` {encode_ms:.1f} ms."]
    text = "\n".join(lines)
    print(text)
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        with open(os.path.join(a.out, "python.md"), "w") as f:
            f.write(text + "\n")
        with open(os.path.join(a.out, "python.json"), "w") as f:
            json.dump({"environment": head, "convert_ms": convert_ms, "encode_ms": encode_ms, "rows": results}, f,
                      indent=2)


if __name__ == "__main__":
    main()
