// clshade/defaults.hpp - the built-in default scene and analytic G-buffers.
//
// The analytic G-buffers are ray-cast exactly (in double) rather than rasterized:
// they are the ground truth the rasterizer is checked against, and a G-buffer that
// needs no mesh code.
#pragma once
#include <vector>

#include <clshade/camera.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/render.hpp>
#include <clshade/scene.hpp>

namespace clshade {

struct AnalyticSphere {
    glm::dvec3 center{0.0};
    double radius = 1.0;
    std::uint32_t material = 0;
};

/// Spheres over an optional ground plane y = plane_y (material plane_material), seen by
/// `camera` at width x height. Nearest hit per pixel centre; world-space position and
/// unit normal; background pixels have coverage 0 and a zero normal.
struct AnalyticScene {
    std::vector<AnalyticSphere> spheres;
    bool has_plane = false;
    double plane_y = -1.0;
    double plane_half_size = 1e30; ///< the plane is the square |x|,|z| <= this
    std::uint32_t plane_material = 0;
};
GBuffer ray_cast_gbuffer(const AnalyticScene& shapes, const Camera& camera, int width, int height);

/// The built-in default scene: three spheres on a plane lit by every light type
/// (ambient, directional, ranged point, soft spot with exponent, 4x4 area light) with
/// plastic and metal materials and a light exp2 fog; the spheres (as 64 x 32 UV-sphere
/// meshes) are its occluders, so every light but the ambient casts their shadows.
Scene default_scene();
AnalyticScene default_shapes();
Camera default_camera();

/// The same scene as meshes for the rasterizer path (render.hpp), at width x height.
RenderScene default_render_scene(int width = 960, int height = 540);

} // namespace clshade
