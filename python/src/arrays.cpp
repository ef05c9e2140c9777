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

py::array image_to_array(Image&& image) {
    if (!image.alpha.empty()) {
        // RGBA: the image keeps alpha in a plane of its own, so the four channels are
        // interleaved into a new array (one copy; rgb stays premultiplied, as in Image).
        const py::ssize_t h = image.height, w = image.width;
        py::array_t<float> out({h, w, py::ssize_t(4)});
        float* o = out.mutable_data();
        const std::size_t n = image.pixel_count();
        {
            py::gil_scoped_release release;
            for (std::size_t i = 0; i < n; ++i) {
                o[4 * i] = image.rgb[3 * i];
                o[4 * i + 1] = image.rgb[3 * i + 1];
                o[4 * i + 2] = image.rgb[3 * i + 2];
                o[4 * i + 3] = image.alpha[i];
            }
        }
        return std::move(out);
    }
    auto* owned = new Image(std::move(image));
    PyObject* cap = PyCapsule_New(owned, kImageCapsule, delete_image);
    if (!cap) {
        delete owned;
        throw py::error_already_set();
    }
    py::object base = py::reinterpret_steal<py::object>(cap);
    const py::ssize_t h = owned->height, w = owned->width, f = sizeof(float);
    return py::array(py::dtype::of<float>(), {h, w, py::ssize_t(3)}, {w * 3 * f, 3 * f, f},
                     owned->rgb.data(), base);
}

Image* image_of_array(const py::handle& obj) {
    if (!py::isinstance<py::array>(obj)) return nullptr;
    py::array arr = py::reinterpret_borrow<py::array>(obj);
    py::object base_obj = arr.base();
    PyObject* base = base_obj.ptr();
    if (!base || !PyCapsule_CheckExact(base) || std::strcmp(PyCapsule_GetName(base), kImageCapsule) != 0)
        return nullptr;
    auto* image = static_cast<Image*>(PyCapsule_GetPointer(base, kImageCapsule));
    const py::ssize_t f = sizeof(float);
    if (arr.ndim() != 3 || arr.shape(0) != image->height || arr.shape(1) != image->width || arr.shape(2) != 3 ||
        arr.strides(0) != image->width * 3 * f || arr.strides(1) != 3 * f || arr.strides(2) != f ||
        arr.data() != image->rgb.data() || !arr.writeable())
        return nullptr;
    return image;
}

Image array_to_image(const py::handle& obj, const char* name) {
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

} // namespace clshade::py_binding
