// Internal: numbers and vectors as they appear in error messages ("[0, -1, 0]").
#pragma once
#include <sstream>
#include <string>

#include <glm/vec3.hpp>

namespace clshade::detail {

/// Nine significant digits: enough to tell the offending value, short enough to read.
inline std::string format_value(double x) {
    std::ostringstream os;
    os.precision(9);
    os << x;
    return os.str();
}

inline std::string format_value(const glm::dvec3& v) {
    return "[" + format_value(v.x) + ", " + format_value(v.y) + ", " + format_value(v.z) + "]";
}

} // namespace clshade::detail
