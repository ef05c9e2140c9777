// clshade.GBuffer from numpy arrays, and clshade.EncodedGBuffer.
//
// The engine reads a padded structure-of-arrays G-buffer (include/clshade/gbuffer.hpp:
// one 64-byte aligned plane a component, padded to 16 pixels), and numpy's H x W x 3
// arrays are interleaved: so building a GBuffer reads the arrays in place (any strides,
// float32 or float64) and writes each value once into the planes, with the GIL released.
// That is the one copy; shading a GBuffer or an EncodedGBuffer copies nothing more.
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "bindings.hpp"
#include "strided.hpp"

#include <pybind11/stl.h>

#include <clshade/error.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/io.hpp>

namespace clshade::py_binding {

namespace {

std::string format_number(double v) {
    std::ostringstream o;
    o.precision(9);
    o << v;
    return o.str();
}

std::string pixel(py::ssize_t x, py::ssize_t y) {
    return "(" + std::to_string(x) + ", " + std::to_string(y) + ")";
}

/// The three components of an H x W x 3 array into three planes.
void fill_planes(const Strided& a, GBuffer& g, AlignedVector<float>& p0, AlignedVector<float>& p1,
                 AlignedVector<float>& p2) {
    dispatch(a, [&](auto t) {
        using T = decltype(t);
        for (py::ssize_t y = 0; y < a.shape[0]; ++y)
            for (py::ssize_t x = 0; x < a.shape[1]; ++x) {
                const std::size_t i = g.index(int(x), int(y));
                p0[i] = float(a.get<T>(y, x, 0));
                p1[i] = float(a.get<T>(y, x, 1));
                p2[i] = float(a.get<T>(y, x, 2));
            }
    });
}

void fill_material(const Strided& a, GBuffer& g) {
    std::string error;
    dispatch(a, [&](auto t) {
        using T = decltype(t);
        for (py::ssize_t y = 0; y < a.shape[0] && error.empty(); ++y)
            for (py::ssize_t x = 0; x < a.shape[1]; ++x) {
                const T v = a.get<T>(y, x);
                if constexpr (std::is_floating_point_v<T>) {
                    // Blender's IndexMA is float: integer values are indices, as the EXR
                    // reader takes them (4294967296, not 2^32 - 1: that rounds up in float).
                    if (!std::isfinite(v)) {
                        error = (std::isnan(v) ? "NaN" : "inf") + std::string(" at pixel ") + pixel(x, y);
                        break;
                    }
                    if (v != std::floor(v) || v < T(0) || double(v) >= 4294967296.0) {
                        error = format_number(double(v)) + " at pixel " + pixel(x, y) +
                                " is not a material index (a non-negative integer)";
                        break;
                    }
                    g.material[g.index(int(x), int(y))] = std::uint32_t(v);
                    continue;
                } else if constexpr (std::is_signed_v<T>) {
                    if (v < 0) {
                        error = "negative index " + std::to_string(v) + " at pixel " + pixel(x, y);
                        break;
                    }
                }
                if (std::uint64_t(v) > std::numeric_limits<std::uint32_t>::max()) {
                    error = "index " + std::to_string(v) + " above 2^32 - 1 at pixel " + pixel(x, y);
                    break;
                }
                g.material[g.index(int(x), int(y))] = std::uint32_t(v);
            }
    });
    if (!error.empty()) throw ValidationError("material", error);
}

void fill_mask(const Strided& a, GBuffer& g, AlignedVector<float>& plane, const char* field) {
    std::string error;
    dispatch(a, [&](auto t) {
        using T = decltype(t);
        for (py::ssize_t y = 0; y < a.shape[0] && error.empty(); ++y)
            for (py::ssize_t x = 0; x < a.shape[1]; ++x) {
                const double v = double(a.get<T>(y, x));
                if (!std::isfinite(v)) {
                    error = (std::isnan(v) ? "NaN" : "inf") + std::string(" at pixel ") + pixel(x, y);
                    break;
                }
                plane[g.index(int(x), int(y))] = float(v);
            }
    });
    if (!error.empty()) throw ValidationError(field, error);
}

py::tuple window_tuple(const Window& w) { return py::make_tuple(w.x, w.y, w.width, w.height); }

} // namespace

Window window_arg(const py::object& obj, const char* field, py::ssize_t width, py::ssize_t height) {
    Window w;
    if (obj.is_none()) {
        w.width = int(width);
        w.height = int(height);
        return w;
    }
    std::vector<long long> v;
    try {
        v = obj.cast<std::vector<long long>>();
    } catch (const py::cast_error&) {
        throw py::type_error(std::string(field) + ": expected (x, y, width, height), integers");
    }
    if (v.size() != 4) throw ValidationError(field, "has " + std::to_string(v.size()) + " values; expected (x, y, width, height)");
    const long long lim = 1ll << 30;
    for (long long c : v)
        if (c < -lim || c > lim) throw ValidationError(field, "value " + std::to_string(c) + " out of range");
    // The end x + width (y + height) stays within the same range: int arithmetic on
    // the windows (their union, an output's extent) must not overflow.
    if (v[0] + v[2] > lim || v[1] + v[3] > lim)
        throw ValidationError(field, "ends at (" + std::to_string(v[0] + v[2]) + ", " + std::to_string(v[1] + v[3]) +
                                         "), beyond 2^30");
    w = Window{int(v[0]), int(v[1]), int(v[2]), int(v[3])};
    if (w.width <= 0 || w.height <= 0)
        throw ValidationError(field, "is " + std::to_string(w.width) + " x " + std::to_string(w.height) + "; expected a positive size");
    if (width > 0 && (w.width != width || w.height != height))
        throw ValidationError(field, "is " + std::to_string(w.width) + " x " + std::to_string(w.height) +
                                         ", the arrays " + std::to_string(width) + " x " + std::to_string(height) +
                                         " (width x height)");
    return w;
}

namespace {

/// GBuffer(P, N, material=None, mask=None, alpha=None, kd=None, ks=None).
std::shared_ptr<GBuffer> gbuffer_from_arrays(const py::object& P, const py::object& N, const py::object& material,
                                             const py::object& mask, const py::object& alpha,
                                             const py::object& kd, const py::object& ks, std::uint64_t max_pixels,
                                             const py::object& data_window, const py::object& display_window) {
    const Strided p = strided(P, "P", 3, 3, "f");
    const Strided n = strided(N, "N", 3, 3, "f");
    auto same = [&](const Strided& a, const char* name, const char* what) {
        if (a.shape[0] != p.shape[0] || a.shape[1] != p.shape[1])
            throw ValidationError(name, std::string(what) + " " + std::to_string(a.shape[0]) + " x " +
                                            std::to_string(a.shape[1]) + " does not match P's " +
                                            std::to_string(p.shape[0]) + " x " + std::to_string(p.shape[1]));
    };
    same(n, "N", "size");
    if (p.shape[0] > kMaxArraySide || p.shape[1] > kMaxArraySide)
        throw ValidationError("P", "side above 2^20 pixels");
    // The planes are allocated and written in full (a broadcast 40000 x 40000 array is
    // 24 GB of them): the pixel limit of read_gbuffer, checked before allocating.
    if (std::uint64_t(p.shape[0]) * std::uint64_t(p.shape[1]) > max_pixels)
        throw ValidationError("P", std::to_string(p.shape[1]) + " x " + std::to_string(p.shape[0]) + " = " +
                                       std::to_string(std::uint64_t(p.shape[0]) * std::uint64_t(p.shape[1])) +
                                       " pixels, above max_pixels = " + std::to_string(max_pixels) +
                                       " (GBuffer(..., max_pixels=N) raises it)");
    Strided m, k, a, d, sp;
    if (!material.is_none()) {
        m = strided(material, "material", 2, 0, "fiub");
        same(m, "material", "size");
    }
    if (!mask.is_none()) {
        k = strided(mask, "mask", 2, 0, "fiub");
        same(k, "mask", "size");
    }
    if (!alpha.is_none()) {
        a = strided(alpha, "alpha", 2, 0, "f");
        same(a, "alpha", "size");
    }
    if (!kd.is_none()) {
        d = strided(kd, "kd", 3, 3, "f");
        same(d, "kd", "size");
    }
    if (!ks.is_none()) {
        sp = strided(ks, "ks", 3, 3, "f");
        same(sp, "ks", "size");
    }
    const Window dw = window_arg(data_window, "data_window", p.shape[1], p.shape[0]);
    const Window disp = window_arg(display_window, "display_window", 0, 0);
    py::gil_scoped_release release;
    auto g = std::make_shared<GBuffer>(int(p.shape[1]), int(p.shape[0]), !material.is_none(), !mask.is_none());
    g->origin_x = dw.x;
    g->origin_y = dw.y;
    g->display = disp;
    fill_planes(p, *g, g->px, g->py, g->pz);
    fill_planes(n, *g, g->nx, g->ny, g->nz);
    if (!material.is_none()) fill_material(m, *g);
    if (!mask.is_none()) fill_mask(k, *g, g->coverage, "mask");
    if (!alpha.is_none()) {
        g->add_alpha();
        fill_mask(a, *g, g->alpha, "alpha");
    }
    if (!kd.is_none()) {
        g->add_kd();
        fill_planes(d, *g, g->kd_r, g->kd_g, g->kd_b);
    }
    if (!ks.is_none()) {
        g->add_ks();
        fill_planes(sp, *g, g->ks_r, g->ks_g, g->ks_b);
    }
    return g;
}

/// An H x W x 3 float32 copy of three planes.
py::array planes_to_array(const GBuffer& g, const AlignedVector<float>& a, const AlignedVector<float>& b,
                          const AlignedVector<float>& c) {
    py::array_t<float> out({py::ssize_t(g.height), py::ssize_t(g.width), py::ssize_t(3)});
    float* o = out.mutable_data();
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        o[3 * i] = a[i];
        o[3 * i + 1] = b[i];
        o[3 * i + 2] = c[i];
    }
    return std::move(out);
}

template <class T>
py::object plane_to_array(const GBuffer& g, const AlignedVector<T>& plane) {
    if (plane.empty()) return py::none();
    py::array_t<T> out({py::ssize_t(g.height), py::ssize_t(g.width)});
    std::copy(plane.begin(), plane.begin() + std::ptrdiff_t(g.pixel_count()), out.mutable_data());
    return std::move(out);
}

/// GBuffer: the arrays in, read-only copies out.
void bind_gbuffer_class(py::module_& m) {
    py::class_<GBuffer, std::shared_ptr<GBuffer>>(m, "GBuffer", R"doc(
The per-pixel input of deferred shading: positions P and normals N (H x W x 3, float32
or float64, any strides), optional material indices (H x W, any integer dtype) and a
mask (H x W: 0 = background, > 0 = shaded), or instead an alpha (H x W coverage, with
kd and ks premultiplied by it as a renderer's pixel filter leaves them, P as stored:
shading unpremultiplies the colours and returns an H x W x 4 premultiplied RGBA image;
docs/model.md section 9), and per-pixel colours kd and ks (H x W x 3, replacing the material's). A
pixel whose normal is (0, 0, 0) is background too. The arrays are read in place and written once into the engine's padded
structure-of-arrays planes (the one copy: the layouts differ); the GBuffer is immutable
and shading it copies nothing more. float16 or non-native byte orders are cast by numpy
first (one more copy). max_pixels (default 2^26, read_gbuffer's) bounds H x W before
anything is allocated.)doc")
        .def(py::init(&gbuffer_from_arrays), py::arg("P"), py::arg("N"), py::arg("material") = py::none(),
             py::arg("mask") = py::none(), py::arg("alpha") = py::none(), py::arg("kd") = py::none(),
             py::arg("ks") = py::none(), py::kw_only(), py::arg("max_pixels") = GBufferReadOptions::kDefaultMaxPixels,
             py::arg("data_window") = py::none(),
             py::arg("display_window") = py::none())
        .def_property_readonly("data_window", [](const GBuffer& g) { return window_tuple(g.data_window()); },
                               "(x, y, width, height): where the pixels lie in the frame")
        .def_property_readonly("display_window", [](const GBuffer& g) { return window_tuple(g.display_window()); },
                               "(x, y, width, height): the frame (the data window unless set)")
        .def_property_readonly("width", [](const GBuffer& g) { return g.width; })
        .def_property_readonly("height", [](const GBuffer& g) { return g.height; })
        .def_property_readonly("shape", [](const GBuffer& g) { return py::make_tuple(g.height, g.width); })
        .def_property_readonly("P", [](const GBuffer& g) { return planes_to_array(g, g.px, g.py, g.pz); },
                               "H x W x 3 float32 copy of the positions")
        .def_property_readonly("N", [](const GBuffer& g) { return planes_to_array(g, g.nx, g.ny, g.nz); },
                               "H x W x 3 float32 copy of the normals")
        .def_property_readonly("material", [](const GBuffer& g) { return plane_to_array(g, g.material); },
                               "H x W uint32 copy of the material indices, or None")
        .def_property_readonly("mask", [](const GBuffer& g) { return plane_to_array(g, g.coverage); },
                               "H x W float32 copy of the mask (coverage), or None")
        .def_property_readonly("alpha", [](const GBuffer& g) { return plane_to_array(g, g.alpha); },
                               "H x W float32 copy of the alpha, or None")
        .def_property_readonly("kd", [](const GBuffer& g) -> py::object {
            if (!g.has_kd()) return py::none();
            return planes_to_array(g, g.kd_r, g.kd_g, g.kd_b);
        }, "H x W x 3 float32 copy of the per-pixel kd, or None")
        .def_property_readonly("ks", [](const GBuffer& g) -> py::object {
            if (!g.has_ks()) return py::none();
            return planes_to_array(g, g.ks_r, g.ks_g, g.ks_b);
        }, "H x W x 3 float32 copy of the per-pixel ks, or None")
        .def("__repr__", [](const GBuffer& g) {
            return "<clshade.GBuffer " + std::to_string(g.width) + " x " + std::to_string(g.height) +
                   (g.material.empty() ? "" : ", material") + (g.coverage.empty() ? "" : ", mask") + (g.alpha.empty() ? "" : ", alpha") +
                   (g.has_kd() ? ", kd" : "") + (g.has_ks() ? ", ks" : "") + ">";
        });
}

/// EncodedGBuffer: a GBuffer in a precision mode's storage format.
void bind_encoded_gbuffer(py::module_& m) {
    py::class_<EncodedGBuffer>(m, "EncodedGBuffer", R"doc(
A GBuffer converted once into a precision mode's storage format (half planes,
octahedral normals, or a float copy), its material indices checked and NaN/Inf pixels
found: for relighting one G-buffer under many scenes, Engine.shade then converts,
scans and copies nothing per frame. `origin`: half positions are stored relative to it;
pass the eye of the scenes it will be shaded with.)doc")
        .def(py::init([](const GBuffer& g, const py::object& precision, const py::object& origin) {
                 const Precision p = precision_from(precision);
                 dvec3 o(0.0);
                 if (!origin.is_none()) {
                     auto v = origin.cast<std::vector<double>>();
                     if (v.size() != 3) throw ValidationError("origin", "must have 3 components");
                     o = dvec3(v[0], v[1], v[2]);
                 }
                 py::gil_scoped_release release;
                 return EncodedGBuffer(g, p, o);
             }),
             py::arg("gbuffer"), py::arg("precision") = "precise", py::arg("origin") = py::none())
        .def_property_readonly("width", &EncodedGBuffer::width)
        .def_property_readonly("height", &EncodedGBuffer::height)
        .def_property_readonly("shape", [](const EncodedGBuffer& e) { return py::make_tuple(e.height(), e.width()); })
        .def_property_readonly("precision", [](const EncodedGBuffer& e) { return to_string(e.precision()); })
        .def_property_readonly("origin", [](const EncodedGBuffer& e) {
            return py::make_tuple(e.origin().x, e.origin().y, e.origin().z);
        })
        .def_property_readonly("invalid_pixels", &EncodedGBuffer::invalid_pixels,
                               "lit pixels with NaN/Inf input (shading rejects them unless mask_invalid=True)")
        .def("__repr__", [](const EncodedGBuffer& e) {
            return "<clshade.EncodedGBuffer " + std::to_string(e.width()) + " x " + std::to_string(e.height()) +
                   ", " + to_string(e.precision()) + ">";
        });
}

} // namespace

void bind_gbuffer(py::module_& m) {
    bind_gbuffer_class(m);
    bind_encoded_gbuffer(m);
}

} // namespace clshade::py_binding
