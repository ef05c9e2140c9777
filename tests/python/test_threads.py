"""Threads: the GIL is released while the kernel (and the reference) runs, and
shading from several threads gives the results of shading from one."""
import sys
import threading

import numpy as np

import clshade

from conftest import SCENE, sphere_on_plane


def runs_without_the_gil(call):
    """True when another Python thread ran while `call` was in flight.

    With a switch interval of 100 s the interpreter never takes the GIL from a running
    thread: the main thread, woken by `started`, can run before the worker finishes only
    if the worker's C++ call releases the GIL. Tried a few times, since the operating
    system may not schedule the main thread before a short call ends."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        for _ in range(5):
            started, state = threading.Event(), {"done": False}

            def work():
                started.set()
                call()
                state["done"] = True

            t = threading.Thread(target=work)
            t.start()
            started.wait()
            seen_running = not state["done"]
            t.join()
            if seen_running:
                return True
        return False
    finally:
        sys.setswitchinterval(old)


def big_gbuffer():
    P, N, material, mask = sphere_on_plane(480, 640)
    return clshade.GBuffer(P, N, material=material, mask=mask)


def test_the_gil_is_released_while_shading(engine, scene):
    g = big_gbuffer()
    many = clshade.Scene({**SCENE, "lights": SCENE["lights"] * 20})
    engine.shade(g, many)  # build the program first: the timed part is then the kernel
    assert runs_without_the_gil(lambda: engine.shade(g, many))
    enc = clshade.EncodedGBuffer(g, "half", many.eye)
    engine.shade(enc, many)
    assert runs_without_the_gil(lambda: engine.shade(enc, many))


def test_the_gil_is_released_by_the_reference_and_the_conversion(scene):
    P, N, material, mask = sphere_on_plane(200, 260)
    g = clshade.GBuffer(P, N, material=material, mask=mask)
    assert runs_without_the_gil(lambda: clshade.reference_shade(g, scene))
    P, N, material, mask = sphere_on_plane(800, 1000)
    assert runs_without_the_gil(lambda: clshade.GBuffer(P, N, material=material, mask=mask))


def test_the_check_can_fail():
    # A call that keeps the GIL (pure Python) is reported as such.
    assert not runs_without_the_gil(lambda: sum(range(3_000_000)))


def test_threads_give_the_serial_results(engine, scene):
    gbuffers = [clshade.GBuffer(*sphere_on_plane(40 + 8 * i, 56 + 8 * i)[:2]) for i in range(4)]
    precisions = ["precise", "native", "half", "oct16"]
    serial = [engine.shade(g, scene, precision=p) for g, p in zip(gbuffers, precisions)]
    results = {}

    def shared(i):  # one engine shared by every thread (its calls are serialised)
        for k in range(3):
            results[("shared", i, k)] = engine.shade(gbuffers[i], scene, precision=precisions[i])

    own_engines = [clshade.Engine() for _ in range(2)]

    def own(i):  # an engine per thread
        results[("own", i)] = own_engines[i % 2].shade(gbuffers[i], scene, precision=precisions[i])

    threads = [threading.Thread(target=shared, args=(i,)) for i in range(4)]
    threads += [threading.Thread(target=own, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 16
    for key, rgb in results.items():
        assert np.array_equal(rgb, serial[key[1]]), key
