// The panels of the lecture's figures: small scenes rendered with render(), one image
// a panel (figures.cpp composites them).
#include "figure_parts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <clshade/camera.hpp>
#include <clshade/render.hpp>
#include <clshade/shapes.hpp>

namespace clshade::figure_parts {

std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
}

namespace {

const dvec3 kBackground{0.045, 0.05, 0.06};      // panel background (scene.background)

// --- Scene building blocks -----------------------------------------------------------


Mesh sphere(const Ctx& c, double radius, dvec3 center, std::uint32_t material = 0) {
    Mesh m = c.quick ? uv_sphere(radius, 40, 20) : uv_sphere(radius, 96, 48);
    Transform t;
    t.translate = center;
    apply_transform(m, t.worldFromObject());
    m.material = material;
    return m;
}

Mesh floor_plane(double size, double y, std::uint32_t material, int divisions = 1) {
    Mesh m = plane(size, size, divisions);
    Transform t;
    t.translate = {0, y, 0};
    apply_transform(m, t.worldFromObject());
    m.material = material;
    return m;
}

Camera look(dvec3 position, dvec3 target, double fov_y) {
    Camera cam;
    cam.position = position;
    cam.target = target;
    cam.fov_y = fov_y;
    cam.near_plane = 0.05;
    cam.far_plane = 200.0;
    return cam;
}

/// The camera most figures share: a unit sphere at the origin filling ~70% of the height.
Camera sphere_camera() { return look({0, 0, 4.2}, {0, 0, 0}, 38); }

Scene base_scene() {
    Scene s;
    s.background = kBackground;
    s.ambient = dvec3(0.0);
    s.lights.clear();
    return s;
}

/// Light arriving from azimuth `az` (degrees, from the viewer's side +z towards +x)
/// and elevation `el` above the horizon: the direction it travels.
dvec3 travel_from(double az, double el) {
    const double a = glm::radians(az), e = glm::radians(el);
    return -dvec3(std::sin(a) * std::cos(e), std::sin(e), std::cos(a) * std::cos(e));
}

Image draw(const Ctx& c, Scene scene, std::vector<Mesh> meshes, const Camera& cam,
           ShadingFrequency freq = ShadingFrequency::Phong, bool perspective_colors = false) {
    RenderScene r;
    scene.eye = cam.position;
    r.scene = std::move(scene);
    r.meshes = std::move(meshes);
    r.camera = cam;
    r.width = c.width;
    r.height = c.height;
    RenderOptions ro;
    ro.frequency = freq;
    ro.perspective_correct_colors = perspective_colors;
    ro.shade = c.options.shade;
    return render(c.engine, r, ro);
}

} // namespace

// --- The figures -------------------------------------------------------------------


std::vector<Image> fig1(const Ctx& c) {
    std::vector<Image> out;
    for (double az : kAzimuths1) {
        Scene s = base_scene();
        s.materials = {Material{dvec3(0.0), dvec3(0.8), dvec3(0.0), 1}};
        s.lights = {Light::directional(travel_from(az, 30), dvec3(1.0))};
        out.push_back(draw(c, s, {sphere(c, 1, {0, 0, 0})}, sphere_camera()));
    }
    return out;
}

std::vector<Image> fig2(const Ctx& c) {
    std::vector<Image> out;
    const dvec3 color{0.7, 0.42, 0.22};
    for (double ia : kAmbients) {
        Scene s = base_scene();
        s.materials = {Material{color, color, dvec3(0.0), 1}};
        s.lights = {Light::ambient(dvec3(ia)), Light::directional(travel_from(-50, 35), dvec3(0.75))};
        out.push_back(draw(c, s, {sphere(c, 1, {0, 0, 0})}, sphere_camera()));
    }
    return out;
}

Material glossy_blue() { return Material{{0.1, 0.18, 0.45}, {0.1, 0.18, 0.45}, dvec3(0.55), 50}; }

std::vector<Image> fig3a(const Ctx& c) {
    std::vector<Image> out;
    for (double az : kAzimuths3) {
        Scene s = base_scene();
        s.materials = {glossy_blue()};
        s.lights = {Light::ambient(dvec3(0.1)), Light::directional(travel_from(az, 20), dvec3(1.0))};
        out.push_back(draw(c, s, {sphere(c, 1, {0, 0, 0})}, sphere_camera()));
    }
    return out;
}

std::vector<Image> fig3b(const Ctx& c) {
    std::vector<Image> out;
    for (double sh : kShininess) {
        Scene s = base_scene();
        Material m = glossy_blue();
        m.shininess = sh;
        s.materials = {m};
        s.lights = {Light::ambient(dvec3(0.1)), Light::directional(travel_from(-30, 30), dvec3(1.0))};
        out.push_back(draw(c, s, {sphere(c, 1, {0, 0, 0})}, sphere_camera()));
    }
    return out;
}

/// The direction a directional light must travel so that its mirror direction reaches
/// `eye` from the point `p` with normal `n`: the highlight's centre sits at `p`.
dvec3 highlight_at(dvec3 p, dvec3 n, dvec3 eye) {
    n = glm::normalize(n);
    const dvec3 v = glm::normalize(eye - p);
    return -(2.0 * glm::dot(n, v) * n - v); // minus the light's direction seen from p
}

/// Of a sphere mesh centred at the origin: the centroid of the triangle nearest the
/// direction `toward` (with Phong shading, the interpolated normal there points along
/// the centroid, so a highlight placed there lies as far from every vertex as can be).
dvec3 facet_centroid_toward(const Mesh& mesh, dvec3 toward) {
    toward = glm::normalize(toward);
    double best = -2;
    dvec3 centroid(0.0);
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
        dvec3 p(0.0);
        for (int k = 0; k < 3; ++k) p += dvec3(mesh.positions[mesh.indices[3 * t + std::size_t(k)]]);
        p /= 3.0;
        const double d = glm::dot(glm::normalize(p), toward);
        if (d > best) {
            best = d;
            centroid = p;
        }
    }
    return centroid;
}

/// Of a sphere mesh centred at the origin: the vertex nearest the direction `toward`.
dvec3 vertex_toward(const Mesh& mesh, dvec3 toward) {
    toward = glm::normalize(toward);
    double best = -2;
    dvec3 vertex(0.0);
    for (const glm::vec3& q : mesh.positions) {
        const double d = glm::dot(glm::normalize(dvec3(q)), toward);
        if (d > best) {
            best = d;
            vertex = dvec3(q);
        }
    }
    return vertex;
}

std::vector<Image> fig4(const Ctx& c) {
    std::vector<Image> out;
    const Mesh low = uv_sphere(1, 12, 8);
    const Camera cam = sphere_camera();
    // The highlight centred on a vertex, so that Gouraud shows its classic star.
    const dvec3 v = vertex_toward(low, {0.0, 0.4, 1.0});
    Scene s = base_scene();
    s.materials = {Material{{0.2, 0.45, 0.25}, {0.2, 0.45, 0.25}, dvec3(0.5), 20}};
    s.lights = {Light::ambient(dvec3(0.15)), Light::directional(highlight_at(v, v, cam.position), dvec3(1.0))};
    for (ShadingFrequency f : {ShadingFrequency::Flat, ShadingFrequency::Gouraud, ShadingFrequency::Phong})
        out.push_back(draw(c, s, {low}, cam, f));
    return out;
}

std::vector<Image> fig4b(const Ctx& c) {
    std::vector<Image> out;
    // A highlight between vertices.
    const Mesh low = uv_sphere(1, 12, 8);
    const Camera cam = sphere_camera();
    const dvec3 mid = facet_centroid_toward(low, {-0.35, 0.3, 1.0});
    Scene s = base_scene();
    s.materials = {Material{{0.35, 0.08, 0.06}, {0.35, 0.08, 0.06}, dvec3(0.8), 200}};
    s.lights = {Light::ambient(dvec3(0.2)),
                Light::directional(highlight_at(mid, mid, cam.position), dvec3(1.0))};
    out.push_back(draw(c, s, {low}, cam, ShadingFrequency::Gouraud));
    out.push_back(draw(c, s, {low}, cam, ShadingFrequency::Phong));
    // A big two-triangle floor right in front of the camera, red light beyond its far
    // edge, blue light behind its near edge: the vertices far away are red, the near
    // ones (below the screen) blue. Screen-space interpolation puts the half-way purple
    // half-way between the projected vertices, near the bottom of the screen;
    // perspective-correct puts it half-way along the floor (z = -1, the screen centre).
    Scene p = base_scene();
    p.materials = {Material{dvec3(0.8), dvec3(0.8), dvec3(0.0), 1}};
    p.lights = {Light::ambient(dvec3(0.02)), Light::point({0, 2, -14}, {300, 0, 0}),
                Light::point({0, 2, 14}, {0, 0, 500})};
    Mesh quad = plane(10, 10, 1);
    Transform t;
    t.translate = {0, 0, -1};
    apply_transform(quad, t.worldFromObject());
    const Camera pc = look({0, 1.2, 5.0}, {0, 0, -1}, 60);
    out.push_back(draw(c, p, {quad}, pc, ShadingFrequency::Gouraud, false));
    out.push_back(draw(c, p, {quad}, pc, ShadingFrequency::Gouraud, true));
    out.push_back(draw(c, p, {quad}, pc, ShadingFrequency::Phong));
    return out;
}

/// A sphere over a floor for the light figures; materials 0 (sphere), 1 (floor).
std::vector<Mesh> stage(const Ctx& c) {
    return {sphere(c, 0.7, {0, 0, 0}, 0), floor_plane(8, -0.7, 1)};
}
Camera stage_camera() { return look({0, 1.3, 4.2}, {0, -0.25, 0}, 40); }
Scene stage_scene() {
    Scene s = base_scene();
    s.materials = {Material::plastic({0.75, 0.2, 0.15}, 40),
                   Material{dvec3(0.55), dvec3(0.55), dvec3(0.08), 8}};
    s.ambient = dvec3(0.04);
    return s;
}

std::vector<Image> fig5(const Ctx& c) {
    std::vector<Image> out;
    std::vector<Light> lights = {
        Light::ambient(dvec3(0.35)),
        Light::directional(travel_from(-35, 45), dvec3(0.9)),
        Light::point({-1.1, 1.3, 1.0}, dvec3(3.5)),
        Light::spot({-0.6, 2.6, 1.0}, glm::normalize(dvec3(0.6, -2.9, -1.0)), dvec3(9.0), 28, 16, 1),
        Light::area({-0.6, 2.0, 0.6}, {1.6, 0, 0}, {0, 0, 1.6}, dvec3(6.0), c.quick ? 3 : 6),
    };
    for (const Light& l : lights) {
        Scene s = stage_scene();
        s.lights = {l};
        out.push_back(draw(c, s, stage(c), stage_camera()));
    }
    return out;
}

/// One sphere's shadow under a point light and under a small and a large area light,
/// all centred at the same place with the same power.
std::vector<Image> fig5e(const Ctx& c) {
    std::vector<Image> out;
    const dvec3 at{-0.5, 2.2, 0.5};
    const int k = c.quick ? 4 : 8;
    const std::vector<Light> lights = {
        Light::point(at, dvec3(5.0)),
        Light::area(at, {0.3, 0, 0}, {0, 0, 0.3}, dvec3(5.0), k),
        Light::area(at, {1.8, 0, 0}, {0, 0, 1.8}, dvec3(5.0), k),
    };
    for (const Light& l : lights) {
        Scene s = stage_scene();
        s.lights = {l};
        out.push_back(draw(c, s, stage(c), stage_camera()));
    }
    return out;
}

std::vector<Image> fig5b(const Ctx& c) {
    std::vector<Image> out;
    const dvec3 dir = glm::normalize(dvec3(-0.5, 0.8, 0.6));
    for (double d : kDistances) {
        Scene s = stage_scene();
        s.lights = {Light::point(d * dir, dvec3(2.5))};
        out.push_back(draw(c, s, stage(c), stage_camera()));
    }
    return out;
}

std::vector<Image> fig5c(const Ctx& c) {
    std::vector<Image> out;
    const dvec3 colors[3] = {{0.6, 0, 0}, {0, 0.6, 0}, {0, 0, 0.6}};
    std::vector<Light> all;
    for (int i = 0; i < 3; ++i) {
        const double a = glm::radians(90.0 + 120.0 * i);
        all.push_back(Light::point({0.75 * std::cos(a), 0.0, -0.75 * std::sin(a)}, colors[i]));
    }
    Scene base = base_scene();
    base.materials = {Material::plastic(dvec3(0.8), 60), Material{dvec3(0.8), dvec3(0.8), dvec3(0.05), 8}};
    const std::vector<Mesh> meshes = {sphere(c, 0.25, {0, -0.25, 0}, 0), floor_plane(8, -0.5, 1)};
    const Camera cam = look({0, 3.0, 1.4}, {0, -0.5, 0}, 45);
    for (int i = 0; i < 4; ++i) {
        Scene s = base;
        if (i < 3) s.lights = {all[std::size_t(i)]};
        else s.lights = all;
        out.push_back(draw(c, s, meshes, cam));
    }
    return out;
}

std::vector<Image> fig5d(const Ctx& c) {
    std::vector<Image> out;
    Scene base = base_scene();
    const dvec3 fog_color{0.55, 0.6, 0.68};
    base.background = fog_color;
    base.materials = {Material::plastic({0.8, 0.25, 0.15}, 40), Material{dvec3(0.5), dvec3(0.5), dvec3(0.05), 8}};
    base.lights = {Light::ambient(dvec3(0.15)), Light::directional(travel_from(-40, 40), dvec3(0.9))};
    std::vector<Mesh> meshes;
    for (int i = 0; i < 6; ++i) meshes.push_back(sphere(c, 0.6, {-0.9 + 0.45 * i, 0, 0.6 - 3.2 * i}, 0));
    meshes.push_back(floor_plane(80, -0.6, 1));
    const Camera cam = look({0, 1.0, 4.5}, {0, -0.3, -4}, 45);
    const Fog fogs[4] = {Fog{}, Fog{FogMode::Linear, 2, 22, 0, fog_color},
                         Fog{FogMode::Exp, 0, 1, 0.1, fog_color}, Fog{FogMode::Exp2, 0, 1, 0.07, fog_color}};
    for (const Fog& f : fogs) {
        Scene s = base;
        s.fog = f;
        out.push_back(draw(c, s, meshes, cam));
    }
    return out;
}

} // namespace clshade::figure_parts
