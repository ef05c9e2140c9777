// The lecture's figures (see clshade/figures.hpp): small scenes, one per panel, rendered
// with render() and composited into one PNG per figure.
#include <clshade/figures.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <clshade/camera.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/scene.hpp>
#include <clshade/shapes.hpp>

namespace clshade {

namespace {

// --- Layout ----------------------------------------------------------------------

constexpr int kBorder = 4;                       // pixels between and around panels
constexpr int kQuickPanel = 96;
const dvec3 kBorderColor{0.18, 0.18, 0.2};
const dvec3 kBandColor{0.0, 0.0, 0.0};
const dvec3 kTextColor{1.0, 1.0, 1.0};
const dvec3 kBackground{0.045, 0.05, 0.06};      // panel background (scene.background)

int label_scale(const PanelRect& panel) { return std::max(1, panel.width / 128); }
int band_height(const FigureOptions& o, const PanelRect& panel) {
    return o.labels ? 7 * label_scale(panel) + 6 * label_scale(panel) : 0;
}

// --- A 5x7 pixel font: upper case, digits and a little punctuation ----------------

struct Glyph {
    char c;
    std::array<std::uint8_t, 7> rows; // bit 4 = leftmost column
};

constexpr Glyph kFont[] = {
    {'A', {0x0E, 0x11, 0x11, 0x11, 0x1F, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
    {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}}, {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}}, {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}}, {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
};

const Glyph* find_glyph(char c) {
    const char u = char(std::toupper(static_cast<unsigned char>(c)));
    for (const Glyph& g : kFont)
        if (g.c == u) return &g;
    return nullptr; // space and anything unknown: blank
}

void fill(Image& img, int x0, int y0, int w, int h, const dvec3& c) {
    for (int y = std::max(0, y0); y < std::min(img.height, y0 + h); ++y)
        for (int x = std::max(0, x0); x < std::min(img.width, x0 + w); ++x) {
            float* p = img.at(x, y);
            p[0] = float(c.x);
            p[1] = float(c.y);
            p[2] = float(c.z);
        }
}

/// Draws `text` centred in the box, clipped to as many characters as fit.
void draw_text(Image& img, const std::string& text, int box_x, int box_y, int box_w, int box_h,
               int scale) {
    const int advance = 6 * scale;
    const std::size_t fit = std::size_t(std::max(0, (box_w - 2 * scale) / advance));
    const std::string t = text.substr(0, std::min(text.size(), fit));
    const int text_w = int(t.size()) * advance - scale;
    int x = box_x + std::max(0, (box_w - text_w) / 2);
    const int y = box_y + std::max(0, (box_h - 7 * scale) / 2);
    for (char c : t) {
        if (const Glyph* g = find_glyph(c))
            for (int r = 0; r < 7; ++r)
                for (int col = 0; col < 5; ++col)
                    if (g->rows[std::size_t(r)] & (0x10 >> col))
                        fill(img, x + col * scale, y + r * scale, scale, scale, kTextColor);
        x += advance;
    }
}

// --- Scene building blocks -----------------------------------------------------------

struct Ctx {
    Engine& engine;
    const FigureOptions& options;
    int width, height;
    bool quick;
};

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

std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
}

// --- The figures -------------------------------------------------------------------

const double kAzimuths1[] = {0, 60, 120, 180, 240, 300};
const double kAmbients[] = {0, 0.1, 0.2, 0.4, 0.6, 0.8};
const double kAzimuths3[] = {-75, -45, -15, 15, 45, 75};
const double kShininess[] = {1, 5, 10, 50, 100, 500};
const double kDistances[] = {1.5, 2, 3, 4, 6, 8};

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

using FigureFn = std::vector<Image> (*)(const Ctx&);

struct Entry {
    FigureInfo info;
    FigureFn fn;
};

std::vector<std::string> labels(const std::string& prefix, const double* values, std::size_t n,
                                const std::string& suffix = "") {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(prefix + fmt(values[i]) + suffix);
    return out;
}

const std::vector<Entry>& entries() {
    static const std::vector<Entry> list = [] {
        std::vector<Entry> e;
        auto add = [&e](std::string file, std::string title, std::string desc, std::vector<std::string> panels,
                        FigureFn fn) {
            FigureInfo i;
            i.file = std::move(file);
            i.title = std::move(title);
            i.description = std::move(desc);
            i.columns = int(panels.size());
            i.rows = 1;
            i.panels = std::move(panels);
            e.push_back({std::move(i), fn});
        };
        add("fig1_light_directions.png", "Diffuse reflection: the light's direction",
            "A purely diffuse sphere (kd = 0.8, no ambient, no specular) lit by one white directional "
            "light 30 degrees above the horizon, arriving from azimuth 0 (the viewer's side), 60, 120, "
            "180 (behind), 240 and 300 degrees. Only the hemisphere with n.L > 0 is lit; the rest is black.",
            {"FRONT", "FRONT-RIGHT", "BACK-RIGHT", "BACK", "BACK-LEFT", "FRONT-LEFT"}, fig1);
        add("fig2_ambient.png", "Ambient + diffuse",
            "The same diffuse sphere (ka = kd, orange) under one directional light from the upper left, "
            "with a growing ambient intensity Ia: the unlit side rises from black, the contrast and the "
            "sense of shape fall.",
            labels("IA=", kAmbients, 6), fig2);
        add("fig3a_specular_light_motion.png", "Phong specular: a moving light",
            "A glossy blue sphere (kd = 0.45 blue, ks = 0.55 white, s = 50) with a directional light "
            "swinging from the left (-75 degrees) to the right (+75): the highlight follows at about half "
            "the light's angle, where the mirror direction R meets the eye.",
            labels("AZ ", kAzimuths3, 6), fig3a);
        add("fig3b_shininess.png", "Phong specular: the shininess exponent",
            "The same sphere and light, shininess s = 1, 5, 10, 50, 100, 500: max(R.V,0)^s narrows "
            "from a broad sheen to a small sharp highlight.",
            labels("S=", kShininess, 6), fig3b);
        add("fig4_frequencies.png", "Shading frequency: flat, Gouraud, Phong",
            "One low-polygon sphere (uv_sphere(1, 12, 8), 168 triangles) with the highlight centred on "
            "a vertex: flat shades each facet once at its centroid (visible facets), "
            "Gouraud shades the vertices and blends the colours (the highlight becomes a star spread "
            "over the triangles around that vertex, Mach bands along the edges), Phong interpolates "
            "the normals and shades every pixel (a round highlight; only the silhouette is polygonal).",
            {"FLAT", "GOURAUD", "PHONG"}, fig4);
        add("fig4b_gouraud_artifacts.png", "Gouraud's artifacts",
            "Left pair: a shiny (s = 200) low-polygon sphere with the light placed so that the mirror "
            "direction reaches the eye in the middle of a triangle: Gouraud, which evaluates only the "
            "vertices, misses the highlight; Phong shows it. Right three: one big two-triangle floor just "
            "in front of the camera, a red point light beyond its far edge and a blue one behind its "
            "near edge, so the far vertices are red and the near ones (below the screen) blue: "
            "screen-space Gouraud blends linearly on the screen and stays red almost to the bottom; "
            "perspective-correct Gouraud blends linearly along the floor, purple at its middle (the "
            "screen centre); Phong shading shows the true per-pixel fall-off, which neither "
            "interpolation reproduces exactly.",
            {"GOURAUD", "PHONG", "SCREEN-SPACE", "PERSP.-CORRECT", "PHONG"}, fig4b);
        add("fig5_light_types.png", "Light types",
            "A red plastic sphere over a grey floor, one light per panel: ambient only (never "
            "shadowed), directional (a sharp, stretched shadow), point (1/d^2; a hard shadow that grows "
            "with the light's nearness), spot with a soft edge (inner 16, outer 28 degrees, exponent 1; "
            "the shadow inside its pool) and a 1.6 x 1.6 rectangular area light (k x k samples, each "
            "with its own visibility: a soft shadow).",
            {"AMBIENT", "DIRECTIONAL", "POINT", "SPOT", "AREA"}, fig5);
        add("fig5b_attenuation.png", "Distance attenuation",
            "The same scene lit by a point light (intensity 2.5, att = 1/d^2) moved away from the "
            "sphere's centre along one direction: d = 1.5, 2, 3, 4, 6, 8. The light falls off with the "
            "square of the distance, and its pool on the floor widens and fades.",
            labels("D=", kDistances, 6), fig5b);
        add("fig5c_colored_lights.png", "Coloured lights",
            "A white sphere on a white floor seen from above, lit by a red, a green and a blue point "
            "light, one at a time and then all three: where the pools overlap the colours add "
            "(yellow, cyan, magenta, white), and each light makes its own coloured highlight. The lights "
            "sit at the sphere's height, so each casts a long shadow across the floor; with all three on, "
            "each shadow is lit by the other two lights and takes their mixed colour.",
            {"RED", "GREEN", "BLUE", "RED+GREEN+BLUE"}, fig5c);
        add("fig5d_fog.png", "Atmospheric attenuation (fog)",
            "A row of spheres receding in depth on a floor: no fog, linear fog (start 2, end 22), "
            "exponential (density 0.1) and squared exponential (density 0.07), all fading towards the "
            "background colour. exp fogs the near spheres already; exp2 keeps them clear and "
            "closes in faster.",
            {"NO FOG", "LINEAR", "EXP", "EXP2"}, fig5d);
        add("fig5e_soft_shadows.png", "Hard and soft shadows",
            "The same sphere under three lights of equal power centred at one point: a point light "
            "casts a hard shadow (each floor point sees the light or not); a small 0.3 x 0.3 area light "
            "a narrow penumbra; a large 1.8 x 1.8 one a wide penumbra around a small umbra (area lights "
            "as 8 x 8 samples, each with its own visibility: the penumbra is 64 overlapping hard "
            "shadows).",
            {"POINT", "SMALL AREA", "LARGE AREA"}, fig5e);
        return e;
    }();
    return list;
}

void check_options(const FigureOptions& o) {
    if (o.quick) return;
    if (o.width < 16 || o.width > 4096)
        throw ValidationError("figures.width", "must be in [16, 4096], got " + std::to_string(o.width));
    if (o.height < 16 || o.height > 4096)
        throw ValidationError("figures.height", "must be in [16, 4096], got " + std::to_string(o.height));
}

const Entry& entry_for(const FigureInfo& info) {
    for (const Entry& e : entries())
        if (e.info.file == info.file) return e;
    throw ValidationError("figures.file", "unknown figure '" + info.file + "'");
}

} // namespace

const std::vector<FigureInfo>& figure_catalog() {
    static const std::vector<FigureInfo> list = [] {
        std::vector<FigureInfo> out;
        for (const Entry& e : entries()) out.push_back(e.info);
        return out;
    }();
    return list;
}

const FigureInfo& figure_info(const std::string& file) {
    for (const FigureInfo& i : figure_catalog())
        if (i.file == file || i.file == file + ".png") return i;
    throw ValidationError("figures.file", "unknown figure '" + file + "'");
}

PanelRect figure_panel_size(const FigureOptions& options) {
    check_options(options);
    PanelRect r;
    r.width = options.quick ? kQuickPanel : options.width;
    r.height = options.quick ? kQuickPanel : options.height;
    return r;
}

PanelRect figure_panel(const FigureInfo& info, const FigureOptions& options, int index) {
    if (index < 0 || index >= info.columns * info.rows)
        throw ValidationError("figures.panel", "index " + std::to_string(index) + " out of range");
    PanelRect r = figure_panel_size(options);
    const int band = band_height(options, r);
    r.x = kBorder + (index % info.columns) * (r.width + kBorder);
    r.y = kBorder + (index / info.columns) * (r.height + band + kBorder);
    return r;
}

PanelRect figure_image_size(const FigureInfo& info, const FigureOptions& options) {
    const PanelRect p = figure_panel_size(options);
    const int band = band_height(options, p);
    PanelRect r;
    r.width = kBorder + info.columns * (p.width + kBorder);
    r.height = kBorder + info.rows * (p.height + band + kBorder);
    return r;
}

Image render_figure(Engine& engine, const FigureInfo& info, const FigureOptions& options) {
    const Entry& e = entry_for(info);
    const PanelRect p = figure_panel_size(options);
    const Ctx ctx{engine, options, p.width, p.height, options.quick};
    const std::vector<Image> panels = e.fn(ctx);
    if (int(panels.size()) != info.columns * info.rows)
        throw Error("figure " + info.file + ": " + std::to_string(panels.size()) + " panels rendered, " +
                    std::to_string(info.columns * info.rows) + " expected");
    const PanelRect size = figure_image_size(info, options);
    Image img(size.width, size.height);
    fill(img, 0, 0, img.width, img.height, kBorderColor);
    const int band = band_height(options, p);
    for (std::size_t i = 0; i < panels.size(); ++i) {
        const PanelRect r = figure_panel(info, options, int(i));
        for (int y = 0; y < r.height; ++y)
            for (int x = 0; x < r.width; ++x) {
                const float* src = panels[i].at(x, y);
                float* dst = img.at(r.x + x, r.y + y);
                dst[0] = src[0];
                dst[1] = src[1];
                dst[2] = src[2];
            }
        if (band > 0) {
            fill(img, r.x, r.y + r.height, r.width, band, kBandColor);
            if (i < info.panels.size())
                draw_text(img, info.panels[i], r.x, r.y + r.height, r.width, band, label_scale(r));
        }
    }
    return img;
}

std::vector<std::string> write_figures(Engine& engine, const std::string& out_dir,
                                       const FigureOptions& options) {
    check_options(options);
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw IoError(out_dir + ": cannot create directory: " + ec.message());
    std::vector<std::string> written;
    for (const FigureInfo& info : figure_catalog()) {
        const std::string path = (fs::path(out_dir) / info.file).string();
        write_image(path, render_figure(engine, info, options));
        written.push_back(path);
    }
    if (options.readme) {
        const std::string path = (fs::path(out_dir) / "README.md").string();
        const std::string tmp = path + ".tmp";
        {
            std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
            f << figures_readme();
            f.close();
            if (!f) {
                fs::remove(tmp, ec);
                throw IoError(path + ": cannot write");
            }
        }
        fs::rename(tmp, path, ec);
        if (ec) {
            fs::remove(tmp, ec);
            throw IoError(path + ": cannot rename into place");
        }
        written.push_back(path);
    }
    return written;
}

std::string figures_readme() {
    std::ostringstream o;
    o << "# The lecture's figures\n\n"
         "Written by `clshade::write_figures` (clshade/figures.hpp). Every figure is one PNG, its "
         "panels left to right, each labelled underneath. Phong shading (per pixel) unless a "
         "panel says otherwise; the meshes cast shadows (exact visibility, docs/model.md section 7).\n";
    for (const FigureInfo& i : figure_catalog()) {
        o << "\n## " << i.file << ": " << i.title << "\n\n![" << i.title << "](" << i.file << ")\n\n"
          << i.description << "\n\nPanels:";
        for (std::size_t k = 0; k < i.panels.size(); ++k) o << (k ? ", " : " ") << "`" << i.panels[k] << "`";
        o << ".\n";
    }
    return o.str();
}

} // namespace clshade
