// The ShadeOptions of the option keywords (options.hpp).
#include "options.hpp"

#include <cmath>

#include <clshade/error.hpp>

namespace clshade::py_binding {

/// frame_id= as ShadeOptions::frame_id: any int of 0 .. 2^64 - 1.
std::uint64_t frame_id_from(const py::object& v) {
    if (!py::isinstance<py::int_>(v) || py::isinstance<py::bool_>(v))
        throw py::type_error("frame_id: expected an int (0 .. 2^64 - 1)");
    const unsigned long long id = PyLong_AsUnsignedLongLong(v.ptr());
    if (id == static_cast<unsigned long long>(-1) && PyErr_Occurred()) {
        PyErr_Clear();
        throw ValidationError("frame_id", "is " + py::str(v).cast<std::string>() + "; expected 0 to 2^64 - 1");
    }
    return id;
}

/// The ShadeOptions the keywords name; `encoded` (may be null) supplies the default
/// precision.
ShadeOptions shade_options(const OptionArgs& a, const EncodedGBuffer* encoded) {
    ShadeOptions o;
    if (encoded) o.precision = encoded->precision();
    if (!a.precision.is_none()) o.precision = precision_from(a.precision);
    o.kernel = parse_kernel_kind(a.kernel);
    o.cull = a.cull;
    o.cull_threshold = a.cull_threshold;
    if (!(o.cull_threshold >= 0 && std::isfinite(o.cull_threshold)))
        throw ValidationError("cull_threshold", "must be finite and >= 0 (0: off), got " +
                                                    py::str(py::float_(a.cull_threshold)).cast<std::string>());
    o.mask_invalid = a.mask_invalid;
    o.cull_stats = a.cull_stats;
    o.shadows = parse_shadow_mode(a.shadows);
    o.shadow_stride = a.shadow_stride;
    o.frame_id = frame_id_from(a.frame_id);
    o.alpha = parse_alpha_output(a.alpha);
    return o;
}

} // namespace clshade::py_binding
