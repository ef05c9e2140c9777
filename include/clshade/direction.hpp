// clshade/direction.hpp - unit vectors from directions of any non-zero magnitude.
//
// glm::normalize(v) squares the components: a direction such as [0, 0, -1e-320]
// (denormal) or [1e-200, 0, 0] squares to 0 and normalises to NaN, and one near 1e200
// overflows to Inf. Scaling by the largest component first keeps every non-zero,
// finite direction: its largest component becomes +-1, the rest cannot overflow, and
// a squared length of at least 1 cannot underflow. The engine's packing, the
// reference and the scene checks all use these, so they agree on what is "non-zero".
#pragma once
#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace clshade {

/// `v` scaled so that its largest |component| is 1; (0,0,0) for a zero or non-finite v.
inline glm::dvec3 scaled_to_unit_max(const glm::dvec3& v) {
    const double m = std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
    if (!(m > 0) || !std::isfinite(m)) return glm::dvec3(0.0);
    return v / m; // exact for a power of two; otherwise within an ulp, as good as normalize
}

/// The unit vector along `v`, for any finite v != 0 however small or large;
/// (0,0,0) for a zero or non-finite v (validate() rejects those first).
inline glm::dvec3 unit_direction(const glm::dvec3& v) {
    // Ordinary magnitudes: exactly glm::normalize (so results do not move by an ulp).
    const double len2 = glm::dot(v, v);
    if (len2 > 1e-290 && len2 < 1e290) return glm::normalize(v);
    const glm::dvec3 s = scaled_to_unit_max(v);
    if (s == glm::dvec3(0.0)) return s;
    return s / std::sqrt(glm::dot(s, s));
}

/// The unit normal of the parallelogram spanned by `u` and `w` (an area light's edges):
/// unit_direction(u x w), with each edge scaled first so that tiny or huge edges do
/// not underflow or overflow the cross product. (0,0,0) when u and w are parallel or
/// either is zero.
inline glm::dvec3 unit_normal(const glm::dvec3& u, const glm::dvec3& w) {
    const glm::dvec3 c = glm::cross(u, w);
    const double len2 = glm::dot(c, c);
    if (len2 > 1e-290 && len2 < 1e290) return glm::normalize(c);
    return unit_direction(glm::cross(scaled_to_unit_max(u), scaled_to_unit_max(w)));
}

} // namespace clshade
