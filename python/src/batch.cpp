// clshade.shade_batch: clshade::Batch (batch.hpp), what `clshade shade` runs, from Python.
#include <string>
#include <vector>

#include "bindings.hpp"

#include <pybind11/stl.h>

#include <clshade/batch.hpp>
#include <clshade/error.hpp>

namespace clshade::py_binding {

namespace {

py::dict record_dict(const FrameRecord& r) {
    return py::dict(py::arg("index") = r.frame.index, py::arg("input") = r.frame.input,
                    py::arg("output") = r.frame.output, py::arg("status") = to_string(r.status),
                    py::arg("error") = r.error.empty() ? py::object(py::none()) : py::object(py::str(r.error)),
                    py::arg("width") = r.width, py::arg("height") = r.height, py::arg("bad_pixels") = r.bad_pixels,
                    py::arg("alpha") = r.alpha, py::arg("read_ms") = r.read_ms, py::arg("kernel_ms") = r.kernel_ms,
                    py::arg("shade_ms") = r.shade_ms, py::arg("write_ms") = r.write_ms,
                    py::arg("shadow_planes_built") = r.stats.shadow_planes_built);
}

/// Takes `key` out of `kw` (none: `fallback`).
template <class T>
T take(py::kwargs& kw, const char* key, T fallback) {
    if (!kw.contains(key)) return fallback;
    T v = kw[key].cast<T>();
    PyDict_DelItemString(kw.ptr(), key);
    return v;
}

py::list shade_batch(const std::vector<std::string>& inputs, const std::vector<std::string>& outputs,
                     const py::object& scene, py::kwargs kw) {
    if (inputs.size() != outputs.size())
        throw ValidationError("outputs", "has " + std::to_string(outputs.size()) + " paths for " +
                                             std::to_string(inputs.size()) + " inputs");
    Engine* engine = nullptr;
    if (kw.contains("engine")) {
        if (!kw["engine"].is_none()) engine = kw["engine"].cast<Engine*>();
        PyDict_DelItemString(kw.ptr(), "engine");
    }
    BatchOptions o;
    o.fail_fast = take(kw, "fail_fast", false);
    o.keep_channels = take(kw, "keep_channels", false);
    o.read_ahead = take<std::size_t>(kw, "read_ahead", 2);
    o.read.lenient = take(kw, "lenient", false);
    o.read.layer = take<std::string>(kw, "layer", "");
    o.output.half = take(kw, "half", false);
    if (kw.contains("compression")) o.output.compression = parse_compression(take<std::string>(kw, "compression", ""));
    // One scene for every frame, or a sequence of one per frame.
    std::vector<py::object> per_frame;
    if (py::isinstance<py::list>(scene) || py::isinstance<py::tuple>(scene)) {
        for (py::handle s : scene) per_frame.push_back(py::reinterpret_borrow<py::object>(s));
        if (per_frame.size() != inputs.size())
            throw ValidationError("scene", "has " + std::to_string(per_frame.size()) + " scenes for " +
                                               std::to_string(inputs.size()) + " inputs");
    } else {
        per_frame.push_back(scene);
    }
    std::vector<BatchScene> scenes;
    for (const py::object& s : per_frame) {
        BatchScene b{scene_from_object(s), {}};
        b.aovs = aov_request_from(kw, b.scene);
        b.aovs.half = b.aovs.half || o.output.half;
        scenes.push_back(std::move(b));
    }
    o.shade = shade_options_from(kw);
    std::vector<BatchFrame> frames;
    for (std::size_t k = 0; k < inputs.size(); ++k)
        frames.push_back({k, inputs[k], outputs[k], per_frame.size() > 1 ? k : 0});
    const Batch batch(std::move(frames), std::move(scenes), o);
    BatchResult result;
    opencl_guard();
    {
        py::gil_scoped_release release;
        BatchCallbacks cb;
        cb.stop = [] {
            py::gil_scoped_acquire acquire;
            return PyErr_CheckSignals() != 0;
        };
        result = engine ? batch.run(*engine, cb) : batch.run(EngineOptions{}, cb);
    }
    if (PyErr_Occurred()) throw py::error_already_set();
    py::list records;
    for (const FrameRecord& r : result.records) records.append(record_dict(r));
    return records;
}

} // namespace

void bind_batch(py::module_& m) {
    m.def("shade_batch", &shade_batch, py::arg("inputs"), py::arg("outputs"), py::arg("scene"), R"doc(
shade_batch(inputs, outputs, scene, *, engine=None, fail_fast=False, keep_channels=False,
            half=False, compression=None, lenient=False, layer="", read_ahead=2,
            **shade options)

Shades G-buffer files into image files as `clshade shade` does (clshade::Batch): the
next frames are read while one is shaded and written, a failed frame is recorded and
the batch goes on (fail_fast=True stops). outputs: a path per input (.exr or .png);
scene: a Scene or dict for every frame, or a list of one per frame (a shot). The
shade() options (precision, kernel, shadows, alpha, aov, aov_lights, ...) apply to
every frame; engine= an Engine to use (its programs stay warm), else one is made.
Returns a list of dicts, one per frame: index, input, output, status ("ok", "failed",
"skipped"), error (None or one line), width, height, bad_pixels, alpha, read_ms,
kernel_ms, shade_ms, write_ms, shadow_planes_built. Ctrl-C stops after the frame in
flight (then raises KeyboardInterrupt). The GIL is released while it runs.)doc");
}

} // namespace clshade::py_binding
