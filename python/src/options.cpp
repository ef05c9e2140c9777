// The ShadeOptions of the option keywords (options.hpp).
#include "options.hpp"

#include <cmath>

#include <clshade/error.hpp>

namespace clshade::py_binding {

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
    if (a.frame_id < 0) throw ValidationError("frame_id", "is " + std::to_string(a.frame_id) + "; expected 0 or more");
    o.frame_id = std::uint64_t(a.frame_id);
    o.alpha = parse_alpha_output(a.alpha);
    return o;
}

} // namespace clshade::py_binding
