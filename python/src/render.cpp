// clshade.RenderScene and Engine.render: whole scenes (meshes, camera, lights) rasterized
// and shaded at a frequency, as `clshade render` does (render.hpp).
#include "bindings.hpp"
#include "options.hpp"

#include <pybind11/stl.h>

#include <clshade/defaults.hpp>
#include <clshade/error.hpp>
#include <clshade/render.hpp>
#include <clshade/scene_io.hpp>

namespace clshade::py_binding {

namespace {

const char* const kRenderDoc = R"doc(
Rasterizes and shades a RenderScene, as `clshade render` does, and returns a
clshade.Image (H x W x 3 float32, linear). frequency: "phong" (per pixel: the G-buffer
and the deferred kernel), "gouraud" (per vertex) or "flat" (per facet). samples: n x n
samples per pixel (1 to 16; 1 is one sample at the pixel centre). opaque=False returns
the premultiplied edges with their coverage in Image.alpha (phong, samples > 1);
otherwise the edges are composited over the scene's background. terminator_offset moves
shading points onto the curved patch of coarse smooth meshes (no self-shadowing near the
terminator); mesh_shadows makes the meshes occluders of every shadowed light. The shade
options are shade()'s; last_stats() holds the call's statistics.)doc";

void check_size(int v, const char* field) {
    if (v < 1 || v > kMaxRenderSize)
        throw ValidationError(field, "must be in [1, " + std::to_string(kMaxRenderSize) + "], got " + std::to_string(v));
}

py::object render_image(Engine& engine, const RenderScene& rs, const OptionArgs& args, const std::string& frequency,
                        int samples, bool perspective_correct_colors, bool cull_backfaces, bool mesh_shadows,
                        bool terminator_offset, bool opaque) {
    RenderOptions o;
    o.shade = shade_options(args, nullptr);
    o.frequency = parse_shading_frequency(frequency);
    if (samples < 1 || samples > kMaxRenderSamples)
        throw ValidationError("samples", "must be in [1, " + std::to_string(kMaxRenderSamples) + "], got " +
                                             std::to_string(samples));
    o.samples = samples;
    o.perspective_correct_colors = perspective_correct_colors;
    o.cull_backfaces = cull_backfaces;
    o.mesh_shadows = mesh_shadows;
    o.terminator_offset = terminator_offset;
    o.opaque = opaque;
    Image image;
    opencl_guard();
    {
        py::gil_scoped_release release;
        image = render(engine, rs, o);
    }
    return image_to_array(std::move(image));
}

} // namespace

void bind_render(py::module_& m) {
    py::class_<RenderScene>(m, "RenderScene", R"doc(
A scene to rasterize: the lighting (a clshade.Scene), world-space meshes, a camera and the
image size, from a render scene file (docs/formats.md) or the built-in scene.)doc")
        .def_static(
            "load",
            [](const std::string& path, std::uint64_t max_file_bytes) {
                SceneReadOptions o;
                o.max_file_bytes = max_file_bytes;
                return load_render_scene(path, o);
            },
            py::arg("path"), py::arg("max_file_bytes") = SceneReadOptions::kDefaultMaxFileBytes,
            "Reads a render scene file with its meshes (OBJ paths relative to the file), as `clshade render`.")
        .def_static("from_json", &parse_render_scene, py::arg("text"), py::arg("source_name") = "<scene>",
                    py::arg("base_dir") = ".",
                    "Parses render scene JSON text; relative OBJ paths are resolved against `base_dir`.")
        .def_static(
            "default",
            [](int width, int height) {
                check_size(width, "width");
                check_size(height, "height");
                return default_render_scene(width, height);
            },
            py::arg("width") = 960, py::arg("height") = 540, "The built-in scene `clshade demo` renders.")
        .def_property(
            "width", [](const RenderScene& r) { return r.width; },
            [](RenderScene& r, int v) {
                check_size(v, "width");
                r.width = v;
            })
        .def_property(
            "height", [](const RenderScene& r) { return r.height; },
            [](RenderScene& r, int v) {
                check_size(v, "height");
                r.height = v;
            })
        .def_property(
            "scene", [](const RenderScene& r) { return r.scene; },
            [](RenderScene& r, const py::object& s) { r.scene = scene_from_object(s); },
            "The lighting, a copy (assign a Scene or a dict to change it).")
        .def_property_readonly("mesh_count", [](const RenderScene& r) { return r.meshes.size(); })
        .def("__repr__", [](const RenderScene& r) {
            return "<clshade.RenderScene " + std::to_string(r.width) + "x" + std::to_string(r.height) + ", " +
                   std::to_string(r.meshes.size()) + " meshes, " + std::to_string(r.scene.lights.size()) +
                   " lights>";
        });

    auto engine = py::reinterpret_borrow<py::class_<Engine>>(m.attr("Engine"));
    def_with_options(
        engine, "render",
        [](Engine& e, const RenderScene& rs, CLSHADE_PY_OPTION_PARAMS, const std::string& frequency, int samples,
           bool perspective_correct_colors, bool cull_backfaces, bool mesh_shadows, bool terminator_offset,
           bool opaque) {
            return render_image(e, rs, CLSHADE_PY_OPTION_VALUES, frequency, samples, perspective_correct_colors,
                                cull_backfaces, mesh_shadows, terminator_offset, opaque);
        },
        std::make_tuple(py::arg("scene")),
        std::make_tuple(py::arg("frequency") = "phong", py::arg("samples") = kDefaultRenderSamples,
                        py::arg("perspective_correct_colors") = false, py::arg("cull_backfaces") = false,
                        py::arg("mesh_shadows") = true, py::arg("terminator_offset") = true,
                        py::arg("opaque") = true),
        kRenderDoc);
}

} // namespace clshade::py_binding
