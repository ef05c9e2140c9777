// The scalar reference (include/clshade/reference.hpp) from Python, for checking.
#include <pybind11/stl.h>

#include "bindings.hpp"

#include <clshade/error.hpp>
#include <clshade/reference.hpp>

#include <cmath>
#include <sstream>
#include <utility>

namespace clshade::py_binding {

namespace {

/// Material indices against the scene before the reference indexes with them.
void check_materials(const GBuffer& g, const Scene& scene) {
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i)
        if (!g.is_background(i) && g.material_at(i) >= scene.materials.size())
            throw ValidationError("material", "index " + std::to_string(g.material_at(i)) + " out of range [0, " +
                                                  std::to_string(scene.materials.size()) + ") at pixel (" +
                                                  std::to_string(i % std::size_t(g.width)) + ", " +
                                                  std::to_string(i / std::size_t(g.width)) + ")");
}

std::string shown(const std::vector<double>& v) {
    std::ostringstream o;
    o << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
    return o.str();
}

} // namespace

void bind_reference(py::module_& m) {
    m.def(
        "reference_shade",
        [](const GBuffer& g, const py::object& scene_obj, const std::string& dtype) {
            const Scene scene = scene_from_object(scene_obj);
            if (dtype != "float64" && dtype != "float32")
                throw ValidationError("dtype", "must be 'float64' or 'float32', got '" + dtype + "'");
            validate(scene);
            check_materials(g, scene);
            Image image;
            {
                py::gil_scoped_release release;
                image = dtype == "float64" ? reference::shade_image<double>(g, scene)
                                           : reference::shade_image<float>(g, scene);
            }
            return image_to_array(std::move(image));
        },
        py::arg("gbuffer"), py::arg("scene"), py::arg("dtype") = "float64",
        R"doc(docs/model.md evaluated in plain C++ (the definition every kernel is held to), in
double ("float64") or float ("float32"), rounded to float: an H x W x 3 float32 array.
Slow (one pixel at a time); the GIL is released while it runs.)doc");
    m.def(
        "reference_shade_point",
        [](const py::object& scene_obj, std::vector<double> P, std::vector<double> N, std::uint32_t material,
           std::uint32_t pixel_x, std::uint32_t pixel_y) {
            const Scene scene = scene_from_object(scene_obj);
            validate(scene);
            if (P.size() != 3) throw ValidationError("P", "must have 3 components");
            if (N.size() != 3) throw ValidationError("N", "must have 3 components");
            for (const auto& [v, name] : {std::pair{&P, "P"}, std::pair{&N, "N"}})
                for (double x : *v)
                    if (!std::isfinite(x)) throw ValidationError(name, "must be finite, got " + shown(*v));
            if (N[0] == 0 && N[1] == 0 && N[2] == 0)
                throw ValidationError("N", "must be non-zero (a zero normal is a background pixel), got [0, 0, 0]");
            if (material >= scene.materials.size())
                throw ValidationError("material", "index " + std::to_string(material) + " out of range [0, " +
                                                      std::to_string(scene.materials.size()) + ")");
            const reference::vec3<double> I = reference::shade_point<double>(
                scene, reference::vec3<double>(P[0], P[1], P[2]), reference::vec3<double>(N[0], N[1], N[2]), material,
                nullptr, pixel_x, pixel_y);
            return py::make_tuple(I.x, I.y, I.z);
        },
        py::arg("scene"), py::arg("P"), py::arg("N"), py::arg("material") = 0, py::arg("x") = 0, py::arg("y") = 0,
        "The lit colour (r, g, b) at one surface point in double, with fog and without saturation. (x, y): the\n"
        "point's pixel (the i-th vertex or facet: (i, 0)), which picks the points its area lights' samples are\n"
        "tested for visibility towards (docs/model.md section 6).");
}

} // namespace clshade::py_binding
