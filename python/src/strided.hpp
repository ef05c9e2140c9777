// Reading numpy arrays in place: any strides, the dtype dispatched once per array.
// Native-endian float32/float64, (u)int8..64 and bool are read where they lie; other
// dtypes (float16, long double, big-endian) are cast by numpy first: that one extra copy
// is the only one besides the conversion into the engine's planes.
#pragma once
#include <cstdint>
#include <cstring>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <clshade/error.hpp>

namespace clshade::py_binding {

namespace py = pybind11;

/// Arrays with a side beyond this are refused (the engine counts pixels in int).
inline constexpr py::ssize_t kMaxArraySide = py::ssize_t(1) << 20;

struct Strided {
    py::array array; ///< keeps the data alive
    const char* data = nullptr;
    py::ssize_t shape[3]{1, 1, 1};
    py::ssize_t strides[3]{0, 0, 0};
    char kind = 'f';  ///< numpy kind: 'f', 'i', 'u', 'b'
    int itemsize = 4;

    template <class T>
    T get(py::ssize_t y, py::ssize_t x, py::ssize_t c = 0) const {
        T v;
        std::memcpy(&v, data + y * strides[0] + x * strides[1] + c * strides[2], sizeof(T));
        return v;
    }
};

/// Calls f(T{}) with T the array's element type.
template <class F>
void dispatch(const Strided& a, F&& f) {
    switch (a.kind) {
    case 'f': return a.itemsize == 4 ? f(float{}) : f(double{});
    case 'b': return f(std::uint8_t{});
    case 'i':
        switch (a.itemsize) {
        case 1: return f(std::int8_t{});
        case 2: return f(std::int16_t{});
        case 4: return f(std::int32_t{});
        default: return f(std::int64_t{});
        }
    default:
        switch (a.itemsize) {
        case 1: return f(std::uint8_t{});
        case 2: return f(std::uint16_t{});
        case 4: return f(std::uint32_t{});
        default: return f(std::uint64_t{});
        }
    }
}

/// `obj` as an H x W (ndim 2) or H x W x `last` (ndim 3) array of one of `kinds`
/// ("f", "iu", "fb", ...). Shape errors are ValidationErrors naming `name`, dtype errors
/// TypeErrors.
inline Strided strided(const py::handle& obj, const char* name, int ndim, int last, const char* kinds) {
    py::module_ np = py::module_::import("numpy");
    py::array a = py::isinstance<py::array>(obj) ? py::reinterpret_borrow<py::array>(obj)
                                                 : py::array(np.attr("asarray")(obj));
    auto shape_text = [&] {
        std::string s = "(";
        for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
        return s + (a.ndim() == 1 ? ",)" : ")");
    };
    const std::string want = ndim == 2 ? "H x W" : "H x W x " + std::to_string(last);
    if (a.ndim() != ndim || (ndim == 3 && a.shape(2) != last))
        throw ValidationError(name, "must be an " + want + " array, got shape " + shape_text());
    if (a.shape(0) < 1 || a.shape(1) < 1)
        throw ValidationError(name, "must have at least one pixel, got shape " + shape_text());
    py::dtype dt = a.dtype();
    const char kind = dt.kind();
    if (!std::strchr(kinds, kind)) {
        const std::string what = std::strchr(kinds, 'f') ? "a real (float) array" : "an integer array";
        throw py::type_error(std::string(name) + ": expected " + what + ", got dtype " +
                             py::str(dt).cast<std::string>());
    }
    const bool native = dt.attr("isnative").cast<bool>();
    const int size = int(dt.itemsize());
    const bool in_place = native && (kind == 'f' ? (size == 4 || size == 8) : true);
    if (!in_place) {
        // float16 -> float32, long double -> float64, other byte orders -> native.
        const char* to = kind == 'f' ? (size < 4 ? "float32" : "float64")
                                     : nullptr;
        py::object target = to ? np.attr("dtype")(to) : dt.attr("newbyteorder")("=");
        a = py::array(a.attr("astype")(target));
    }
    Strided s;
    s.array = a;
    s.data = static_cast<const char*>(a.data());
    for (py::ssize_t i = 0; i < ndim; ++i) {
        s.shape[i] = a.shape(i);
        s.strides[i] = a.strides(i);
    }
    s.kind = a.dtype().kind();
    s.itemsize = int(a.dtype().itemsize());
    return s;
}

} // namespace clshade::py_binding
