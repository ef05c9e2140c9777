"""A distributed batch: G-buffer frames shaded over a Dask ``distributed.Client``.

    from distributed import Client
    import clshade.dask
    client = Client("scheduler:8786")                 # or LocalCluster(...)
    records = clshade.dask.shade_frames(client, sorted(glob.glob("frames/*.exr")),
                                        "out/%04d.png", "scene.json", exposure=0.5)

Each worker process holds one clshade.Engine (made on its first frame, or when
shade_frames warms the workers) and keeps it, with its program cache, for every later
frame and call. What goes through the scheduler is small: the scene as JSON text
(scattered to the workers once), the options, the G-buffer paths and output paths, and
back a record per frame. Pixels never do: each worker reads its G-buffers from the path
and writes its outputs itself, so inputs and outputs must be on storage every worker
sees (a shared file system), as for ``clshade shade --shard``.

The outputs are the files ``clshade shade`` writes for the same inputs, scene and options
(the tests compare the bytes): the same reader (the scene's material count checked),
kernel and writer, the input's header attributes kept in EXR outputs.
"""
import inspect
import os
import re
import threading
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import clshade

SceneLike = Union[str, "os.PathLike[str]", "clshade.Scene", Mapping[str, Any]]

_READ = ("layer", "lenient", "max_side", "max_pixels")
_engine: Optional["clshade.Engine"] = None
_engine_lock = threading.Lock()


def _bad_output(message: str) -> "clshade.ValidationError":
    err = clshade.ValidationError("output: " + message)
    err.path, err.message = "output", message
    return err


def output_paths(inputs: Sequence[str], output: str) -> List[str]:
    """The output of each input, as ``clshade shade -o`` names them: a printf pattern
    (``out/%04d.png``: the input's place in the list), a ``{index}``/``{stem}`` format
    string, or a directory (ending in ``/`` or existing: ``<stem>.png``). A pattern that
    does not format is a ValidationError naming ``output``."""
    try:
        if re.search(r"%0?\d*d", output):
            return [output % i for i in range(len(inputs))]
        if "{" in output:
            return [output.format(index=i, stem=os.path.splitext(os.path.basename(p))[0])
                    for i, p in enumerate(inputs)]
    except (TypeError, ValueError, KeyError, IndexError) as e:
        raise _bad_output("%r is not a pattern of one %%d, {index} or {stem} (%s: %s)" %
                          (output, type(e).__name__, e)) from None
    if output.endswith("/") or os.path.isdir(output):
        return [os.path.join(output, os.path.splitext(os.path.basename(p))[0] + ".png") for p in inputs]
    if len(inputs) != 1:
        raise clshade.ValidationError("%d inputs need an output directory or a pattern such as out/%%04d.png" %
                                      len(inputs))
    return [output]


def _check_outputs(inputs: Sequence[str], outputs: Sequence[str]) -> None:
    """As ``clshade shade``: no two frames write one file, and no output is an input
    (the same file, by device and inode, whatever the path says)."""
    seen: Dict[str, int] = {}
    for k, out in enumerate(outputs):
        key = os.path.realpath(out)
        if key in seen:
            raise _bad_output("frames %d (%s) and %d (%s) would both write %s" %
                              (seen[key], inputs[seen[key]], k, inputs[k], out))
        seen[key] = k
    ids = {}
    for p in inputs:
        try:
            st = os.stat(p)
            ids[(st.st_dev, st.st_ino)] = p
        except OSError:
            pass  # a missing input fails its own record
    for k, out in enumerate(outputs):
        try:
            st = os.stat(out)
        except OSError:
            continue
        if (st.st_dev, st.st_ino) in ids:
            raise _bad_output("frame %d would write %s over the input %s" % (k, out, ids[(st.st_dev, st.st_ino)]))


def _split_options(options: Mapping[str, Any]) -> Dict[str, Dict[str, Any]]:
    """shade_frames' keywords, sorted into those of Engine.shade, read_gbuffer and
    write_image by their signatures; any other is a TypeError here, before any task."""
    shade = set(inspect.signature(clshade.Engine.shade).parameters) - {"self", "gbuffer", "scene", "out"}
    write = set(inspect.signature(clshade.write_image).parameters) - {"path", "rgb"}
    out: Dict[str, Dict[str, Any]] = {"shade": {}, "read": {}, "write": {}}
    for k, v in options.items():
        if k in shade:
            out["shade"][k] = v
        elif k in _READ:
            out["read"][k] = v
        elif k in write:
            out["write"][k] = v
        else:
            raise TypeError("shade_frames: unexpected keyword %r (the keywords of Engine.shade, read_gbuffer's %s "
                            "and write_image's)" % (k, ", ".join(_READ)))
    return out


def worker_engine(device: str = "") -> "clshade.Engine":
    """This process's Engine, made once (every task on the worker shares it)."""
    global _engine
    with _engine_lock:
        if _engine is None:
            _engine = clshade.Engine(device=device)
        return _engine


SceneSource = Tuple[str, str, str]  # JSON text, its name in errors, the directory of its OBJ paths


def _scene(source: SceneSource) -> "clshade.Scene":
    text, name, base_dir = source
    return clshade.Scene.from_json(text, name, base_dir)


def _scene_source(scene: SceneLike) -> Tuple["clshade.Scene", SceneSource]:
    """The scene and what the workers parse: the file's text (or the dict's JSON) with the
    directory its OBJ paths are relative to, so that occluders are built there too
    (Scene.to_json writes no meshes back). A Scene object with occluders cannot be sent."""
    from ._scene import dict_to_json

    if isinstance(scene, (str, os.PathLike)):
        path = os.path.abspath(os.fspath(scene))
        obj = clshade.Scene.load(path)
        with open(path, encoding="utf-8") as f:
            return obj, (f.read(), path, os.path.dirname(path))
    if isinstance(scene, clshade.Scene):
        text = scene.to_json()
        if clshade.Scene.from_json(text) != scene:
            err = clshade.ValidationError("scene: this Scene does not survive Scene.to_json (occluders' meshes, "
                                          "or a material built in code whose ka follows a kd pass, are not written), "
                                          "so it cannot be sent to the workers; pass the scene file's path or its dict")
            err.path, err.message = "scene", str(err)[len("scene: "):]
            raise err
        return scene, (text, "<scene>", os.getcwd())
    obj = clshade.Scene(scene)
    return obj, (dict_to_json(scene), "<dict>", os.getcwd())


def _warm(path: str, scene_json: SceneSource, opts: Dict[str, Dict[str, Any]], device: str) -> Dict[str, Any]:
    """On each worker: its Engine, and the program the frames will use built (prepare).
    A first frame that cannot be read only skips the warm-up: its own record fails."""
    engine = worker_engine(device)
    scene = _scene(scene_json)
    try:
        g = clshade.read_gbuffer(path, material_count=scene.material_count, **opts["read"])
        stats = engine.prepare(g, scene, **opts["shade"])
    except clshade.Error as e:
        return {"error": str(e), "device": engine.device["name"]}
    return {"build_ms": stats.build_ms, "cache_hit": stats.cache_hit, "device": engine.device["name"]}


def _shade_one(index: int, path: str, output: str, scene_json: SceneSource, opts: Dict[str, Dict[str, Any]],
               device: str) -> Dict[str, Any]:
    import time

    t0 = time.perf_counter()
    record: Dict[str, Any] = {"index": index, "input": path, "output": output, "ok": False, "pixels": 0,
                              "kernel_ms": 0.0, "total_ms": 0.0, "error": None}
    try:
        engine = worker_engine(device)
        scene = _scene(scene_json)
        g, report = clshade.read_gbuffer(path, material_count=scene.material_count, return_report=True,
                                         **opts["read"])
        image = engine.shade(g, scene, **opts["shade"])
        stats = engine.last_stats()
        write = dict(opts["write"])
        if output.lower().endswith(".exr"):
            write.setdefault("header", path)  # as the CLI: the input's header attributes kept
            if report.get("layer"):
                write.setdefault("view_layer", report["layer"])
        d = os.path.dirname(output)
        if d:
            os.makedirs(d, exist_ok=True)
        clshade.write_image(output, image, **write)
        record.update(ok=True, pixels=g.width * g.height, kernel_ms=stats.kernel_ms)
    except clshade.Error as e:  # a bad frame is reported; the batch goes on
        record["error"] = str(e)
    record["total_ms"] = (time.perf_counter() - t0) * 1e3
    try:
        from distributed import get_worker

        record["worker"] = get_worker().address
    except (ImportError, ValueError):
        record["worker"] = None
    return record


def shade_frames(
    client: Any,
    inputs: Sequence[str],
    output: str,
    scene: SceneLike,
    *,
    device: str = "",
    warm: bool = True,
    **options: Any,
) -> List[Dict[str, Any]]:
    """Shades the G-buffer EXRs ``inputs`` under ``scene`` (a Scene, a dict or a scene
    file's path) over ``client``'s workers and writes each to its output (``output``: a
    pattern or directory, as output_paths names them). ``options``: the keywords of
    Engine.shade (precision, kernel, shadows, alpha, ...), read_gbuffer's layer,
    lenient, max_side, max_pixels, and write_image's (half, compression, exposure, ...).
    warm=True first builds the frames' program on every worker (Engine.prepare on the
    first input), once per worker; device= picks each worker's device.

    Returns one record per input, in order: index, input, output, ok, pixels,
    kernel_ms, total_ms (on the worker), error (one line, or None), worker. A bad frame
    fails its record, not the batch; an unknown keyword or a bad scene is an error here,
    before any task runs."""
    _, scene_json = _scene_source(scene)  # validated here, parsed again on each worker
    opts = _split_options(options)
    if isinstance(inputs, (str, bytes, os.PathLike)):
        raise TypeError("shade_frames: inputs must be a sequence of paths, not one path (%r): [path]" % (inputs,))
    inputs = [os.path.abspath(os.fspath(p)) for p in inputs]
    if not inputs:
        return []
    outputs = [os.path.abspath(p) for p in output_paths(inputs, output)]
    _check_outputs(inputs, outputs)
    if warm:
        client.run(_warm, inputs[0], scene_json, opts, device)
    [scene_future] = client.scatter([scene_json], broadcast=True)
    futures = client.map(_shade_one, range(len(inputs)), inputs, outputs, [scene_future] * len(inputs),
                         [opts] * len(inputs), [device] * len(inputs), pure=False)
    return client.gather(futures)
