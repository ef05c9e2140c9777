// clshade.Scene: from a dict (the keys of a scene file), JSON text or a file, all
// through the one parser (src/io/scene_io.cpp), so every error is the same
// ValidationError with the field path.
#include "bindings.hpp"

#include <pybind11/stl.h>

#include <clshade/scene_io.hpp>

namespace clshade::py_binding {

namespace {

Scene scene_from_dict(const py::dict& d) {
    const std::string text = py::module_::import("clshade._scene").attr("dict_to_json")(d).cast<std::string>();
    return parse_scene(text, "<dict>");
}

py::tuple tuple3(const dvec3& v) { return py::make_tuple(v.x, v.y, v.z); }

} // namespace

Scene scene_from_object(const py::handle& obj) {
    if (py::isinstance<Scene>(obj)) return constructed<Scene>(obj, "scene");
    if (py::isinstance<py::dict>(obj)) return scene_from_dict(py::reinterpret_borrow<py::dict>(obj));
    throw py::type_error("scene: expected a clshade.Scene or a dict, got " +
                         py::str(py::type::of(obj).attr("__name__")).cast<std::string>() +
                         " (text: Scene.from_json(text); a file: Scene.load(path))");
}

void bind_scene(py::module_& m) {
    py::class_<Scene>(m, "Scene", R"doc(
Lights, materials, fog, eye: everything the illumination equation needs besides the
G-buffer (docs/formats.md's scene file). Scene(dict) takes the file's keys;
Scene.from_json(text) and Scene.load(path) read text and files. Every value is
validated; a bad one raises clshade.ValidationError naming the field
(err.path == "lights[2].inner_angle") and the source (err.file).)doc")
        .def(py::init([](const py::object& d) {
                 if (d.is_none()) return Scene{};
                 if (!py::isinstance<py::dict>(d))
                     throw py::type_error("Scene(dict): expected a dict (text: Scene.from_json; a file: Scene.load)");
                 return scene_from_dict(d);
             }),
             py::arg("scene") = py::none())
        .def_static("from_json", &parse_scene, py::arg("text"), py::arg("source_name") = "<scene>",
                    py::arg("base_dir") = ".",
                    "Parses scene JSON text; `source_name` names it in errors; relative OBJ paths of "
                    "`occluders` are resolved against `base_dir`.")
        .def_static(
            "load",
            [](const std::string& path, std::uint64_t max_file_bytes) {
                SceneReadOptions o;
                o.max_file_bytes = max_file_bytes;
                return load_scene(path, o);
            },
            py::arg("path"), py::arg("max_file_bytes") = SceneReadOptions::kDefaultMaxFileBytes,
            "Reads a scene file (as `clshade shade --scene`; --max-scene-mb is max_file_bytes).")
        .def("to_json", [](const Scene& s, int indent) { return scene_to_json(s, indent); }, py::arg("indent") = 2)
        .def("to_dict", [](const Scene& s) { return py::module_::import("json").attr("loads")(scene_to_json(s, -1)); })
        .def_property_readonly("eye", [](const Scene& s) { return tuple3(s.eye); })
        .def_property_readonly("light_count", [](const Scene& s) { return s.lights.size(); })
        .def_property_readonly("material_count", [](const Scene& s) { return s.materials.size(); })
        .def("__eq__", [](const Scene& a, const Scene& b) { return scenes_equal(a, b); })
        // Another type: NotImplemented, so that Python falls back to identity (False).
        .def("__eq__", [](const Scene&, const py::object&) { return py::reinterpret_borrow<py::object>(Py_NotImplemented); })
        .def("__repr__", [](const Scene& s) {
            return "<clshade.Scene " + std::to_string(s.lights.size()) + " lights, " +
                   std::to_string(s.materials.size()) + " materials>";
        });
    py::implicitly_convertible<py::dict, Scene>();
}

} // namespace clshade::py_binding
