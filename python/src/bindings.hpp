// The Python module _clshade (pybind11): one bind_* function a concept, each in its
// own file, and the numpy helpers they share (arrays.cpp).
#pragma once
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <clshade/engine.hpp>
#include <clshade/image.hpp>
#include <clshade/output.hpp>
#include <clshade/scene.hpp>

namespace clshade::py_binding {

namespace py = pybind11;

void bind_errors(py::module_& m);    // errors.cpp: C++ exceptions -> clshade.Error and subclasses
void bind_scene(py::module_& m);     // scene.cpp: Scene from a dict, JSON text or a file
void bind_gbuffer(py::module_& m);   // gbuffer.cpp: GBuffer from numpy, EncodedGBuffer
void bind_engine(py::module_& m);    // engine.cpp: Engine, shade options, statistics
void bind_io(py::module_& m);        // io.cpp: EXR G-buffers, image files
void bind_reference(py::module_& m); // reference.cpp: the scalar reference
void bind_batch(py::module_& m);     // batch.cpp: shade_batch, clshade::Batch
void bind_render(py::module_& m);    // render.cpp: RenderScene, Engine.render (after bind_engine)

/// A clshade.Image (python/clshade/_image.py): an H x W x 3 float32 array that views
/// `image`'s pixels in place (the array owns the image; nothing is copied), its `alpha`
/// an H x W view of the alpha plane (None without), its windows the image's.
py::object image_to_array(Image&& image);
/// The Image an array from image_to_array views, when `array` is one (whole, unsliced,
/// writeable, or a view of such with the same layout); nullptr otherwise.
Image* image_of_array(const py::handle& array);
/// An Image holding a copy of an H x W x 3 float array (any strides, float32 or float64;
/// other real dtypes cast by numpy), or of an H x W x 4 one (RGB premultiplied, then
/// alpha: the image's alpha plane). `name` is the argument's name in errors.
Image array_to_image(const py::handle& array, const char* name);

/// What the capsule named `name` at the base of `array` (through its views) holds;
/// null where there is none.
void* capsule_base(const py::array& array, const char* name);
/// Whether `array` is the whole height x width x 3 array of interleaved `elem`-byte
/// samples at `data`, unsliced.
bool is_whole_rgb(const py::array& array, int width, int height, py::ssize_t elem, const void* data);
/// A clshade.Image over `rgb` with `alpha` (or None) and `image`'s windows.
py::object wrap_image(const py::array& rgb, const py::object& alpha, const Image& image);

/// A clshade.Image's alpha and windows (python/clshade/_image.py) into `image` (whose
/// size is set); other arrays have none.
void image_attributes(const py::handle& array, const char* name, Image& image);

/// A layer as a clshade.Image viewing it in place: float32 for a float layer, float16
/// (its bits as the kernel stored them) for a half layer (layers.cpp).
py::object layer_to_array(Layer&& layer);
/// The layers as a dict name -> layer_to_array, in order.
py::dict layers_dict(std::vector<Layer>&& layers);
/// The layer `name` from an H x W x 3 array (`field` in errors): a float16 array gives a
/// half layer (its bits kept), any other real dtype a float layer; a clshade.Image's
/// windows are kept.
Layer layer_from_array(const std::string& name, const py::handle& array, const char* field);

/// A window from (x, y, width, height) (`field` in errors); None: (0, 0, width, height).
/// width > 0: the window's size must be width x height.
Window window_arg(const py::object& obj, const char* field, py::ssize_t width, py::ssize_t height);

/// A Scene from what Python passed: a clshade.Scene, or a dict (scene file keys).
Scene scene_from_object(const py::handle& obj);

/// The ShadeOptions named by shade()'s keywords (a TypeError for others but out,
/// return_stats, aov, aov_lights, aov_half), and the split outputs aov=, aov_lights=
/// and aov_half= ask for of `scene` (engine.cpp).
ShadeOptions shade_options_from(const py::kwargs& kw);
AovRequest aov_request_from(const py::kwargs& kw, const Scene& scene);

/// Before every call that reaches OpenCL (fork_guard.cpp): throws DeviceError in a child
/// forked after an Engine was created, whose OpenCL calls would never return.
void opencl_guard();

/// `obj` (an instance of T's Python class) as a T, a TypeError where its __init__ never
/// ran (`T.__new__(T)`: pybind11 would hand out an unconstructed object).
template <class T>
const T& constructed(const py::handle& obj, const char* what) {
    auto* inst = reinterpret_cast<py::detail::instance*>(obj.ptr());
    if (!inst->get_value_and_holder(py::detail::get_type_info(typeid(T))).holder_constructed())
        throw py::type_error(std::string(what) + ": this object's __init__ was never called");
    return obj.cast<const T&>();
}

/// The precision mode named by a string ("precise", ..., ValidationError otherwise).
Precision precision_from(const py::handle& obj);

} // namespace clshade::py_binding
