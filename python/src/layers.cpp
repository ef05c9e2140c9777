// Split-output layers in and out: a float layer is a float32 clshade.Image, a half
// layer (aov_half=True) a float16 one, each viewing its layer in place; arrays given
// to write_image become layers of their own dtype's format.
#include <cstring>

#include "bindings.hpp"
#include "strided.hpp"

#include <clshade/error.hpp>

namespace clshade::py_binding {

namespace {

constexpr const char* kLayerCapsule = "clshade.Layer";

void delete_layer(PyObject* capsule) {
    delete static_cast<Layer*>(PyCapsule_GetPointer(capsule, kLayerCapsule));
}

/// The half layer a float16 array from layer_to_array views (whole, unsliced); else null.
Layer* half_layer_of_array(const py::array& arr) {
    auto* layer = static_cast<Layer*>(capsule_base(arr, kLayerCapsule));
    if (!layer || !is_whole_rgb(arr, layer->image.width, layer->image.height, 2, layer->half_rgb.data()))
        return nullptr;
    return layer;
}

/// A half layer holding a copy of an H x W x 3 float16 array's bits, with its windows
/// (a clshade.Image's).
Layer half_layer_from(const py::array& arr, const char* field) {
    if (arr.ndim() != 3 || arr.shape(2) != 3) throw ValidationError(field, "a float16 layer must be H x W x 3");
    if (arr.shape(0) > kMaxArraySide || arr.shape(1) > kMaxArraySide)
        throw ValidationError(field, "side above 2^20 pixels");
    const py::array c = py::module_::import("numpy").attr("ascontiguousarray")(arr, py::arg("dtype") = "float16");
    Layer l;
    l.format = LayerFormat::Half;
    l.image.width = int(arr.shape(1));
    l.image.height = int(arr.shape(0));
    image_attributes(arr, field, l.image);
    if (!l.image.alpha.empty()) throw ValidationError(field, "a layer is RGB (H x W x 3); its alpha is the image's");
    l.half_rgb.assign(3 * padded_pixels(l.image.pixel_count()), 0);
    std::memcpy(l.half_rgb.data(), c.data(), 3 * l.image.pixel_count() * sizeof(std::uint16_t));
    return l;
}

} // namespace

py::object layer_to_array(Layer&& layer) {
    if (!layer.is_half()) return image_to_array(std::move(layer.image));
    auto* owned = new Layer(std::move(layer));
    PyObject* cap = PyCapsule_New(owned, kLayerCapsule, delete_layer);
    if (!cap) {
        delete owned;
        throw py::error_already_set();
    }
    py::object base = py::reinterpret_steal<py::object>(cap);
    const py::ssize_t h = owned->image.height, w = owned->image.width, f = 2;
    py::array rgb(py::dtype("float16"), {h, w, py::ssize_t(3)}, {w * 3 * f, 3 * f, f}, owned->half_rgb.data(), base);
    return wrap_image(rgb, py::none(), owned->image);
}

py::dict layers_dict(std::vector<Layer>&& layers) {
    py::dict d;
    for (Layer& l : layers) {
        const py::str name(l.name); // before the move: the right side of = runs first
        d[name] = layer_to_array(std::move(l));
    }
    return d;
}

Layer layer_from_array(const std::string& name, const py::handle& obj, const char* field) {
    Layer l;
    if (py::isinstance<py::array>(obj)) {
        const py::array arr = py::reinterpret_borrow<py::array>(obj);
        if (Layer* held = half_layer_of_array(arr)) l = *held; // a copy, windows kept
        else if (arr.dtype().kind() == 'f' && arr.dtype().itemsize() == 2) l = half_layer_from(arr, field);
    }
    if (!l.is_half()) {
        if (Image* image = image_of_array(obj)) l.image = *image; // a copy, windows kept
        else l.image = array_to_image(obj, field);
        if (!l.image.alpha.empty()) throw ValidationError(field, "a layer is RGB (H x W x 3); its alpha is the image's");
    }
    l.name = name;
    return l;
}

} // namespace clshade::py_binding
