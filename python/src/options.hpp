// The shade options every shading call of the module takes as keywords (engine.cpp,
// render.cpp): OptionArgs, CLSHADE_PY_OPTION_PARAMS, option_args() and shade_options()
// bind each ShadeOptions field.
#pragma once
#include <string>
#include <tuple>
#include <utility>

#include "bindings.hpp"


namespace clshade::py_binding {

/// The shade options every shading call takes as keywords (shade, shade_layers,
/// prepare, shade_vertices, shade_facets, render): one parameter each in
/// CLSHADE_PY_OPTION_PARAMS, one py::arg with its default in option_args(), one line in
/// shade_options(). A new ShadeOptions field is bound in those three places.
struct OptionArgs {
    py::object precision;
    std::string kernel;
    bool cull;
    double cull_threshold;
    bool mask_invalid;
    bool cull_stats;
    std::string shadows;
    int shadow_stride;
    py::object frame_id; ///< an int of 0 .. 2^64 - 1
    std::string alpha;
};
#define CLSHADE_PY_OPTION_PARAMS                                                                                 \
    const py::object &precision, const std::string &kernel, bool cull, double cull_threshold, bool mask_invalid, \
        bool cull_stats, const std::string &shadows, int shadow_stride, const py::object &frame_id, const std::string &alpha
#define CLSHADE_PY_OPTION_VALUES                                                                               \
    OptionArgs {                                                                                               \
        precision, kernel, cull, cull_threshold, mask_invalid, cull_stats, shadows, shadow_stride, frame_id, alpha \
    }

inline auto option_args() {
    return std::make_tuple(py::arg("precision") = py::none(), py::arg("kernel") = "specialised",
                           py::arg("cull") = true, py::arg("cull_threshold") = 0.0, py::arg("mask_invalid") = false,
                           py::arg("cull_stats") = false, py::arg("shadows") = "exact", py::arg("shadow_stride") = 16,
                           py::arg("frame_id") = 0, py::arg("alpha") = "premultiplied");
}

/// The ShadeOptions the keywords name; `encoded` (may be null) supplies the default
/// precision.
ShadeOptions shade_options(const OptionArgs& a, const EncodedGBuffer* encoded);

/// Defines `name` on `cls` with the arguments `head` (positional), the option keywords
/// and `tail` (more keywords), then `extra` (the docstring).
template <class Cls, class F, class Head, class Tail, class... Extra>
void def_with_options(Cls& cls, const char* name, F&& f, Head head, Tail tail, const Extra&... extra) {
    std::apply([&](auto&&... a) { cls.def(name, std::forward<F>(f), a..., extra...); },
               std::tuple_cat(head, std::make_tuple(py::kw_only()), option_args(), tail));
}

} // namespace clshade::py_binding
