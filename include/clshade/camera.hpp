// clshade/camera.hpp - perspective and orthographic cameras.
#pragma once
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

namespace clshade {

struct Camera {
    enum class Projection { Perspective, Orthographic };
    Projection projection = Projection::Perspective;
    glm::dvec3 position{0, 0, 3};
    glm::dvec3 target{0, 0, 0};
    glm::dvec3 up{0, 1, 0};
    double fov_y = 45.0;        ///< perspective: vertical field of view, degrees, (0, 180)
    double ortho_height = 2.0;  ///< orthographic: world-space height of the view
    double near_plane = 0.05;   ///< > 0
    double far_plane = 1000.0;  ///< > near_plane

    /// View matrix (right-handed, looking down -z).
    glm::dmat4 viewFromWorld() const;
    /// Projection to OpenGL-style clip space for the given width/height aspect.
    glm::dmat4 clipFromView(double aspect) const;
    glm::dmat4 clipFromWorld(double aspect) const { return clipFromView(aspect) * viewFromWorld(); }
};

} // namespace clshade
