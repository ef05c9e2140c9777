// numpy arrays in and out: an Image seen as an H x W x 3 array in place, and arrays of
// any strides and real dtype copied into an Image.
#include <cstring>

#include "bindings.hpp"
#include "strided.hpp"

#include <clshade/error.hpp>

namespace clshade::py_binding {

namespace {

constexpr const char* kImageCapsule = "clshade.Image";

void delete_image(PyObject* capsule) {
    delete static_cast<Image*>(PyCapsule_GetPointer(capsule, kImageCapsule));
}

} // namespace

void* capsule_base(const py::array& arr, const char* name) {
    // A clshade.Image is a view of the plain array over the capsule: walk up to it.
    py::object base_obj = arr.base();
    for (int depth = 0; depth < 4 && py::isinstance<py::array>(base_obj); ++depth)
        base_obj = py::reinterpret_borrow<py::array>(base_obj).base();
    PyObject* base = base_obj.ptr();
    if (!base || !PyCapsule_CheckExact(base) || std::strcmp(PyCapsule_GetName(base), name) != 0) return nullptr;
    return PyCapsule_GetPointer(base, name);
}

bool is_whole_rgb(const py::array& arr, int width, int height, py::ssize_t elem, const void* data) {
    const py::ssize_t w = width;
    return arr.ndim() == 3 && arr.shape(0) == height && arr.shape(1) == w && arr.shape(2) == 3 &&
           arr.strides(0) == w * 3 * elem && arr.strides(1) == 3 * elem && arr.strides(2) == elem &&
           arr.data() == data;
}

py::object wrap_image(const py::array& rgb, const py::object& alpha, const Image& image) {
    const Window dw = image.data_window(), disp = image.display_window();
    return py::module_::import("clshade._image")
        .attr("_wrap")(rgb, alpha, py::make_tuple(dw.x, dw.y, dw.width, dw.height),
                       py::make_tuple(disp.x, disp.y, disp.width, disp.height));
}

py::object image_to_array(Image&& image) {
    auto* owned = new Image(std::move(image));
    PyObject* cap = PyCapsule_New(owned, kImageCapsule, delete_image);
    if (!cap) {
        delete owned;
        throw py::error_already_set();
    }
    py::object base = py::reinterpret_steal<py::object>(cap);
    const py::ssize_t h = owned->height, w = owned->width, f = sizeof(float);
    py::array rgb(py::dtype::of<float>(), {h, w, py::ssize_t(3)}, {w * 3 * f, 3 * f, f}, owned->rgb.data(), base);
    py::object alpha = py::none();
    if (!owned->alpha.empty()) alpha = py::array(py::dtype::of<float>(), {h, w}, {w * f, f}, owned->alpha.data(), base);
    return wrap_image(rgb, alpha, *owned);
}

Image* image_of_array(const py::handle& obj) {
    if (!py::isinstance<py::array>(obj)) return nullptr;
    py::array arr = py::reinterpret_borrow<py::array>(obj);
    auto* image = static_cast<Image*>(capsule_base(arr, kImageCapsule));
    if (!image || !is_whole_rgb(arr, image->width, image->height, sizeof(float), image->rgb.data()) ||
        !arr.writeable())
        return nullptr;
    return image;
}

void image_attributes(const py::handle& obj, const char* name, Image& image) {
    if (!py::hasattr(obj, "display_window") || !py::hasattr(obj, "alpha")) return;
    const py::object alpha = obj.attr("alpha");
    if (!alpha.is_none()) {
        if (!image.alpha.empty()) throw ValidationError(name, "is H x W x 4 and has an alpha attribute too");
        const std::string field = std::string(name) + ".alpha";
        const Strided a = strided(alpha, field.c_str(), 2, 0, "fiub");
        if (a.shape[0] != image.height || a.shape[1] != image.width)
            throw ValidationError(field, "is " + std::to_string(a.shape[0]) + " x " + std::to_string(a.shape[1]) +
                                             ", the image " + std::to_string(image.height) + " x " +
                                             std::to_string(image.width));
        image.alpha.resize(padded_pixels(image.pixel_count()));
        dispatch(a, [&](auto t) {
            using T = decltype(t);
            for (py::ssize_t y = 0; y < a.shape[0]; ++y)
                for (py::ssize_t x = 0; x < a.shape[1]; ++x)
                    image.alpha[std::size_t(y) * std::size_t(image.width) + std::size_t(x)] = float(a.get<T>(y, x));
        });
    }
    const std::string dw = std::string(name) + ".data_window", disp = std::string(name) + ".display_window";
    const Window d = window_arg(obj.attr("data_window"), dw.c_str(), image.width, image.height);
    image.origin_x = d.x;
    image.origin_y = d.y;
    const Window f = window_arg(obj.attr("display_window"), disp.c_str(), 0, 0);
    image.display = f == d ? Window{} : f;
}

namespace {

Image array_to_image_plain(const py::handle& obj, const char* name);

} // namespace

Image array_to_image(const py::handle& obj, const char* name) {
    Image image = array_to_image_plain(obj, name);
    image_attributes(obj, name, image);
    return image;
}

namespace {

Image array_to_image_plain(const py::handle& obj, const char* name) {
    // H x W x 4: RGB (premultiplied) and alpha, as shade() returns with alpha.
    if (py::isinstance<py::array>(obj)) {
        py::array arr = py::reinterpret_borrow<py::array>(obj);
        if (arr.ndim() == 3 && arr.shape(2) == 4) {
            const Strided a = strided(obj, name, 3, 4, "fiub");
            if (a.shape[0] > kMaxArraySide || a.shape[1] > kMaxArraySide)
                throw ValidationError(name, "side above 2^20 pixels");
            Image image(int(a.shape[1]), int(a.shape[0]));
            image.alpha.resize(padded_pixels(image.pixel_count()));
            py::gil_scoped_release release;
            dispatch(a, [&](auto t) {
                using T = decltype(t);
                const std::size_t w = std::size_t(a.shape[1]);
                for (py::ssize_t y = 0; y < a.shape[0]; ++y)
                    for (py::ssize_t x = 0; x < a.shape[1]; ++x) {
                        const std::size_t i = std::size_t(y) * w + std::size_t(x);
                        for (int c = 0; c < 3; ++c) image.rgb[3 * i + std::size_t(c)] = float(a.get<T>(y, x, c));
                        image.alpha[i] = float(a.get<T>(y, x, 3));
                    }
            });
            return image;
        }
    }
    const Strided a = strided(obj, name, 3, 3, "fiub");
    if (a.shape[0] > kMaxArraySide || a.shape[1] > kMaxArraySide)
        throw ValidationError(name, "side above 2^20 pixels");
    Image image(int(a.shape[1]), int(a.shape[0]));
    py::gil_scoped_release release;
    dispatch(a, [&](auto t) {
        using T = decltype(t);
        const std::size_t w = std::size_t(a.shape[1]);
        for (py::ssize_t y = 0; y < a.shape[0]; ++y)
            for (py::ssize_t x = 0; x < a.shape[1]; ++x)
                for (int c = 0; c < 3; ++c)
                    image.rgb[3 * (std::size_t(y) * w + std::size_t(x)) + std::size_t(c)] = float(a.get<T>(y, x, c));
    });
    return image;
}

} // namespace

} // namespace clshade::py_binding
