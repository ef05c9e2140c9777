// _clshade_bench: the C++ side of bench/bench_python.py. It builds bench/workload.hpp's
// G-buffer and scene as the objects the clshade module uses, and times the C++
// Engine::shade calls on them, so that Python's engine.shade and the C++ call shade the
// very same objects in the same process on the same engine.
#include <chrono>
#include <memory>
#include <vector>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <clshade/engine.hpp>

#include "workload.hpp"

namespace py = pybind11;
using namespace clshade;

namespace {

/// Wall milliseconds of each of `reps` calls; `reuse`: into one Image (the C++
/// `shade(g, scene, out, options)`), else a new Image each call (`Image shade(...)`).
template <class G>
std::vector<double> shade_ms(Engine& engine, const G& g, const Scene& scene, const std::string& precision, int reps,
                             bool reuse) {
    ShadeOptions o;
    o.precision = parse_precision(precision);
    std::vector<double> ms;
    py::gil_scoped_release release;
    Image out;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        if (reuse) {
            engine.shade(g, scene, out, o);
        } else {
            Image img = engine.shade(g, scene, o);
            (void)img; // freed here, as Python frees the array it drops
        }
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return ms;
}

} // namespace

PYBIND11_MODULE(_clshade_bench, m) {
    py::module_::import("clshade"); // registers GBuffer, Scene, Engine, EncodedGBuffer
    m.def("workload", [](int width, int height, int lights) {
        return py::make_tuple(std::make_shared<GBuffer>(bench::height_field(width, height)), bench::lcg_scene(lights));
    }, py::arg("width") = 1920, py::arg("height") = 1080, py::arg("lights") = 64);
    m.def("shade_ms", &shade_ms<GBuffer>, py::arg("engine"), py::arg("gbuffer"), py::arg("scene"),
          py::arg("precision"), py::arg("reps"), py::arg("reuse"));
    m.def("shade_ms", &shade_ms<EncodedGBuffer>, py::arg("engine"), py::arg("gbuffer"), py::arg("scene"),
          py::arg("precision"), py::arg("reps"), py::arg("reuse"));
}
