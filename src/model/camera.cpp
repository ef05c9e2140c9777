// Camera matrices (see clshade/camera.hpp): right-handed view space looking down -z,
// OpenGL clip space (x, y, z in [-w, w]; z = -w at the near plane, +w at the far one).
#include <clshade/camera.hpp>

#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/trigonometric.hpp>

#include <clshade/error.hpp>
#include <clshade/raster.hpp>

namespace clshade {
namespace {

bool finite(const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

void validate(const Camera& c) {
    if (!finite(c.position)) throw ValidationError("camera.position", "must be finite");
    if (!finite(c.target)) throw ValidationError("camera.target", "must be finite");
    if (!finite(c.up)) throw ValidationError("camera.up", "must be finite");
    const glm::dvec3 forward = c.target - c.position;
    if (!(glm::length(forward) > 0.0))
        throw ValidationError("camera.target", "must differ from camera.position");
    if (!(glm::length(glm::cross(glm::normalize(forward), c.up)) > 1e-12))
        throw ValidationError("camera.up", "must be non-zero and not parallel to the view direction");
    if (!(c.near_plane > 0.0) || !std::isfinite(c.near_plane))
        throw ValidationError("camera.near", "must be finite and > 0, got " + std::to_string(c.near_plane));
    if (!(c.far_plane > c.near_plane) || !std::isfinite(c.far_plane))
        throw ValidationError("camera.far", "must be finite and > near, got " + std::to_string(c.far_plane));
    if (c.projection == Camera::Projection::Perspective) {
        if (!(c.fov_y > 0.0 && c.fov_y < 180.0))
            throw ValidationError("camera.fov_y", "must be in (0, 180) degrees, got " + std::to_string(c.fov_y));
    } else if (!(c.ortho_height > 0.0) || !std::isfinite(c.ortho_height)) {
        throw ValidationError("camera.ortho_height", "must be finite and > 0, got " +
                                                         std::to_string(c.ortho_height));
    }
}

glm::dmat4 Camera::viewFromWorld() const {
    return glm::lookAtRH(position, target, up);
}

glm::dmat4 Camera::clipFromView(double aspect) const {
    if (projection == Projection::Perspective)
        return glm::perspectiveRH_NO(glm::radians(fov_y), aspect, near_plane, far_plane);
    const double half_h = ortho_height / 2, half_w = half_h * aspect;
    return glm::orthoRH_NO(-half_w, half_w, -half_h, half_h, near_plane, far_plane);
}

} // namespace clshade
