#include <clshade/defaults.hpp>
#include <clshade/shapes.hpp>

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace clshade {

GBuffer ray_cast_gbuffer(const AnalyticScene& shapes, const Camera& cam, int width, int height) {
    GBuffer g(width, height, true, true);
    const glm::dvec3 fwd = glm::normalize(cam.target - cam.position);
    const glm::dvec3 right = glm::normalize(glm::cross(fwd, cam.up));
    const glm::dvec3 up = glm::cross(right, fwd);
    const double aspect = double(width) / double(height);
    const double pi = 3.14159265358979323846;
    const double th = std::tan(cam.fov_y * pi / 360.0);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            // Pixel centre in normalised device coordinates, y up.
            const double sx = ((x + 0.5) / width) * 2 - 1, sy = 1 - ((y + 0.5) / height) * 2;
            glm::dvec3 origin, dir;
            if (cam.projection == Camera::Projection::Perspective) {
                origin = cam.position;
                dir = glm::normalize(fwd + right * (sx * th * aspect) + up * (sy * th));
            } else {
                const double hh = cam.ortho_height / 2;
                origin = cam.position + right * (sx * hh * aspect) + up * (sy * hh);
                dir = fwd;
            }
            double best = std::numeric_limits<double>::infinity();
            glm::dvec3 P{0.0}, N{0.0};
            std::uint32_t mat = 0;
            for (const AnalyticSphere& s : shapes.spheres) {
                // |o + t d - c|^2 = r^2, d unit: t^2 + 2 b t + c = 0.
                const glm::dvec3 oc = origin - s.center;
                const double b = glm::dot(oc, dir), c = glm::dot(oc, oc) - s.radius * s.radius;
                const double disc = b * b - c;
                if (disc < 0) continue;
                const double sq = std::sqrt(disc);
                // The numerically stable root pair (no cancellation in -b - sq).
                const double q = b > 0 ? -(b + sq) : -b + sq;
                const double t0 = std::min(q, c / q), t1 = std::max(q, c / q);
                const double t = t0 > cam.near_plane ? t0 : t1;
                if (t > cam.near_plane && t < best) {
                    best = t;
                    P = origin + t * dir;
                    N = (P - s.center) / s.radius;
                    mat = s.material;
                }
            }
            if (shapes.has_plane && dir.y != 0) {
                const double t = (shapes.plane_y - origin.y) / dir.y;
                const glm::dvec3 H = origin + t * dir;
                if (t > cam.near_plane && t < best && std::fabs(H.x) <= shapes.plane_half_size &&
                    std::fabs(H.z) <= shapes.plane_half_size) {
                    best = t;
                    P = H;
                    N = {0, origin.y > shapes.plane_y ? 1 : -1, 0};
                    mat = shapes.plane_material;
                }
            }
            if (!std::isfinite(best)) continue;
            const std::size_t i = g.index(x, y);
            g.px[i] = float(P.x); g.py[i] = float(P.y); g.pz[i] = float(P.z);
            g.nx[i] = float(N.x); g.ny[i] = float(N.y); g.nz[i] = float(N.z);
            g.material[i] = mat;
            g.coverage[i] = 1.0f;
        }
    return g;
}

namespace {

Mesh sphere_mesh(const AnalyticSphere& s) {
    Mesh m = uv_sphere(s.radius, 64, 32);
    Transform t;
    t.translate = s.center;
    apply_transform(m, t.worldFromObject());
    m.material = s.material;
    return m;
}

} // namespace

Scene default_scene() {
    Scene s;
    s.eye = {0, 1.2, 5.5};
    s.ambient = {0.04, 0.04, 0.05};
    s.background = {0.02, 0.02, 0.03};
    s.lights = {
        Light::ambient({0.02, 0.02, 0.02}),
        Light::directional({-0.4, -1.0, -0.6}, {0.35, 0.33, 0.3}),
        Light::point({2.2, 1.5, 1.8}, {3.0, 1.6, 0.8}),
        Light::spot({-1.5, 3.2, 1.5}, {0.45, -1.0, -0.45}, {14, 14, 18}, 28, 18, 2),
        Light::area({0.6, 2.8, -0.8}, {1.2, 0, 0}, {0, 0, 0.8}, {5, 6, 8}, 4),
    };
    s.lights[2].range = 6.0;
    s.lights[2].attenuation = {0.2, 0.1, 0.6};
    s.materials = {
        Material{{0.3, 0.3, 0.3}, {0.55, 0.55, 0.55}, {0.1, 0.1, 0.1}, 8},   // floor
        Material::plastic({0.8, 0.15, 0.12}, 64),                            // red plastic
        Material::metal({0.95, 0.7, 0.3}, 200),                              // gold
        Material{{0.1, 0.2, 0.5}, {0.15, 0.3, 0.8}, {0.5, 0.5, 0.5}, 1000},  // glossy blue
    };
    s.fog = Fog{FogMode::Exp2, 0, 1, 0.06, {0.25, 0.27, 0.32}};
    // The spheres cast shadows (as the meshes render() draws: the analytic spheres'
    // points lie on or just outside these inscribed meshes, never inside).
    for (const AnalyticSphere& sp : default_shapes().spheres) s.occluders.push_back(sphere_mesh(sp));
    return s;
}

AnalyticScene default_shapes() {
    AnalyticScene a;
    a.spheres = {{{-1.3, 0.0, 0.0}, 1.0, 1}, {{0.9, -0.35, 0.6}, 0.65, 2}, {{0.6, -0.6, -1.6}, 0.4, 3}};
    a.has_plane = true;
    a.plane_y = -1.0;
    a.plane_half_size = 6.0;
    a.plane_material = 0;
    return a;
}

Camera default_camera() {
    Camera c;
    c.position = {0, 1.2, 5.5};
    c.target = {0, -0.3, 0};
    c.fov_y = 40;
    return c;
}

RenderScene default_render_scene(int width, int height) {
    RenderScene r;
    r.scene = default_scene();
    r.scene.occluders.clear(); // render() makes its meshes the occluders
    r.camera = default_camera();
    r.scene.eye = r.camera.position;
    r.width = width;
    r.height = height;
    const AnalyticScene a = default_shapes();
    for (const AnalyticSphere& s : a.spheres) r.meshes.push_back(sphere_mesh(s));
    Mesh floor = plane(2 * a.plane_half_size, 2 * a.plane_half_size, 8);
    Transform t;
    t.translate = {0, a.plane_y, 0};
    apply_transform(floor, t.worldFromObject());
    floor.material = a.plane_material;
    r.meshes.push_back(std::move(floor));
    return r;
}

} // namespace clshade
