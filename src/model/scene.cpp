#include <clshade/direction.hpp>
#include <clshade/error.hpp>

#include "model/format.hpp"
#include <clshade/scene.hpp>

#include <cmath>
#include <sstream>

#include <algorithm>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

namespace clshade {

const char* to_string(LightType t) noexcept {
    switch (t) {
    case LightType::Ambient: return "ambient";
    case LightType::Directional: return "directional";
    case LightType::Point: return "point";
    case LightType::Spot: return "spot";
    case LightType::Area: return "area";
    }
    return "?";
}

const char* to_string(FogMode m) noexcept {
    switch (m) {
    case FogMode::None: return "none";
    case FogMode::Linear: return "linear";
    case FogMode::Exp: return "exp";
    case FogMode::Exp2: return "exp2";
    }
    return "?";
}

const char* to_string(SpecularModel m) noexcept {
    return m == SpecularModel::Phong ? "phong" : "blinn-phong";
}

Light Light::ambient(dvec3 color) {
    Light l;
    l.type = LightType::Ambient;
    l.color = color;
    return l;
}

Light Light::directional(dvec3 direction, dvec3 color) {
    Light l;
    l.type = LightType::Directional;
    l.direction = direction;
    l.color = color;
    return l;
}

Light Light::point(dvec3 position, dvec3 color, Attenuation att) {
    Light l;
    l.type = LightType::Point;
    l.position = position;
    l.color = color;
    l.attenuation = att;
    return l;
}

Light Light::spot(dvec3 position, dvec3 direction, dvec3 color, double outer_deg,
                  double inner_deg, double exponent, Attenuation att) {
    Light l = point(position, color, att);
    l.type = LightType::Spot;
    l.direction = direction;
    l.outer_angle = outer_deg;
    l.inner_angle = inner_deg;
    l.exponent = exponent;
    return l;
}

Light Light::area(dvec3 center, dvec3 u, dvec3 v, dvec3 color, int samples, Attenuation att) {
    Light l = point(center, color, att);
    l.type = LightType::Area;
    l.u = u;
    l.v = v;
    l.samples = samples;
    return l;
}

Material Material::plastic(dvec3 color, double shininess) {
    return Material{color, color, dvec3(1.0), shininess, true};
}

Material Material::metal(dvec3 color, double shininess) {
    return Material{color, color, color, shininess, true};
}

bool Scene::shadowed(std::size_t i) const {
    const Light& l = lights.at(i);
    if (l.type == LightType::Ambient || !l.shadows) return false;
    for (const Mesh& m : occluders)
        if (m.triangle_count() > 0) return true;
    return false;
}

dvec3 Scene::total_ambient() const {
    dvec3 sum = ambient;
    for (const Light& l : lights)
        if (l.type == LightType::Ambient) sum += l.color;
    return sum;
}

namespace {

template <class T>
std::string fmt(const T& x) { return detail::format_value(x); }

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw ValidationError(path, what);
}

void finite(const std::string& path, double x) {
    if (!std::isfinite(x)) fail(path, "must be finite, got " + fmt(x));
}

void finite(const std::string& path, const dvec3& v) {
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(v[i])) fail(path, "must be finite, got " + fmt(v));
}

/// The largest |component| of a point the engine can shade with: it subtracts points in
/// float (E - P, S - P, relative to the frame origin), so a point beyond float range
/// has no float form, and one near it none for its difference from a G-buffer position.
/// 1e38 leaves room for G-buffer positions up to 2.4e38 (docs/model.md section 11).
constexpr double kMaxCoordinate = 1e38;

void position(const std::string& path, const dvec3& v) {
    finite(path, v);
    for (int i = 0; i < 3; ++i)
        if (std::fabs(v[i]) > kMaxCoordinate)
            fail(path, "must be within +-1e38 per coordinate (the engine subtracts points in float), got " + fmt(v));
}

void enumerated(const std::string& path, int value, int last) {
    if (value < 0 || value > last) fail(path, "is " + std::to_string(value) + ", not one of the enumeration's values");
}

void nonneg_color(const std::string& path, const dvec3& c) {
    finite(path, c);
    if (c.x < 0 || c.y < 0 || c.z < 0) fail(path, "colour must be >= 0, got " + fmt(c));
}

void unit_color(const std::string& path, const dvec3& c) {
    finite(path, c);
    for (int i = 0; i < 3; ++i)
        if (c[i] < 0 || c[i] > 1) fail(path, "must be in [0, 1] per channel, got " + fmt(c));
}

void nonzero_dir(const std::string& path, const dvec3& d) {
    finite(path, d);
    if (d.x == 0 && d.y == 0 && d.z == 0) fail(path, "direction must be non-zero, got " + fmt(d));
}

void validate_attenuation(const std::string& p, const Light& l) {
    const Attenuation& a = l.attenuation;
    finite(p + ".attenuation", dvec3(a.kc, a.kl, a.kq));
    if (a.kc < 0 || a.kl < 0 || a.kq < 0)
        fail(p + ".attenuation", "coefficients must be >= 0, got " + fmt(dvec3(a.kc, a.kl, a.kq)));
    if (a.kc == 0 && a.kl == 0 && a.kq == 0)
        fail(p + ".attenuation", "coefficients must not all be zero, got [0, 0, 0]");
    finite(p + ".radius", l.radius);
    if (l.radius < 0) fail(p + ".radius", "must be >= 0, got " + fmt(l.radius));
    if (l.range) {
        finite(p + ".range", *l.range);
        if (!(*l.range > 0)) fail(p + ".range", "must be > 0, got " + fmt(*l.range));
    }
}

/// Shadow rays are cast in float relative to the occluders' bounding-box centre, and
/// Embree takes ray origins within about 1.8e18 of it: the box must lie within 1e18 of
/// its centre (docs/model.md section 7).
void validate_occluder_extent(const Scene& s) {
    dvec3 lo(INFINITY), hi(-INFINITY);
    for (const Mesh& m : s.occluders)
        for (const auto& p : m.positions) {
            lo = glm::min(lo, dvec3(p));
            hi = glm::max(hi, dvec3(p));
        }
    if (!(lo.x <= hi.x)) return;
    const dvec3 half = 0.5 * (hi - lo);
    const double reach = std::max({half.x, half.y, half.z});
    if (reach > 1e18)
        fail("occluders", "their bounding box reaches " + fmt(reach) +
                              " from its centre; shadow rays are cast in float within 1e18 of it "
                              "(occluders far apart: shade them in separate scenes, or scale the scene)");
}

} // namespace

std::string light_name(const Scene& scene, std::size_t index) {
    const std::string& n = scene.lights.at(index).name;
    return n.empty() ? std::to_string(index) : n;
}

std::optional<std::size_t> find_light(const Scene& scene, const std::string& name) {
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
        if (light_name(scene, i) == name) return i;
    return std::nullopt;
}

namespace {

/// Each light's "name" (given ones): the characters of a layer name, and unique among
/// the lights' names and indices.
void validate_light_names(const Scene& s) {
    for (std::size_t i = 0; i < s.lights.size(); ++i) {
        const std::string& n = s.lights[i].name;
        const std::string p = "lights[" + std::to_string(i) + "].name";
        if (n.empty()) continue;
        if (n.size() > 64 || n.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
                                 std::string::npos)
            fail(p, "must be 1 to 64 letters, digits, '_' or '-' (it names a layer light.<name>), got \"" +
                        n.substr(0, 80) + "\"");
        for (std::size_t k = 0; k < s.lights.size(); ++k)
            if (k != i && light_name(s, k) == n)
                fail(p, "\"" + n + "\" is also the name of lights[" + std::to_string(k) + "]" +
                            (s.lights[k].name.empty() ? " (its index)" : ""));
    }
}

/// A spot light's cone: angles in degrees, 0 < inner <= outer <= 180, exponent >= 0.
void validate_spot_cone(const std::string& p, const Light& l) {
    nonzero_dir(p + ".direction", l.direction);
    finite(p + ".outer_angle", l.outer_angle);
    finite(p + ".inner_angle", l.inner_angle);
    finite(p + ".exponent", l.exponent);
    if (!(l.outer_angle > 0 && l.outer_angle <= 180))
        fail(p + ".outer_angle", "must be in (0, 180] degrees, got " + fmt(l.outer_angle));
    if (l.inner_angle < 0)
        fail(p + ".inner_angle", "must be >= 0 degrees, got " + fmt(l.inner_angle));
    if (l.inner_angle > l.outer_angle)
        fail(p + ".inner_angle", "must not exceed outer_angle " + fmt(l.outer_angle) +
                                     ", got " + fmt(l.inner_angle));
    if (l.exponent < 0) fail(p + ".exponent", "must be >= 0, got " + fmt(l.exponent));
}

/// A rectangular area light: finite corners and edges, 1 to 64 samples per side, an area.
void validate_area(const std::string& p, const Light& l) {
    position(p + ".center", l.position);
    position(p + ".u", l.u);
    position(p + ".v", l.v);
    validate_attenuation(p, l);
    if (l.samples < 1) fail(p + ".samples", "must be >= 1, got " + std::to_string(l.samples));
    if (l.samples > 64) fail(p + ".samples", "must be <= 64, got " + std::to_string(l.samples));
    // u x v of the edges each scaled to unit size: tiny edges (1e-200) are
    // still an emitter with a normal; only parallel or zero edges are not.
    if (unit_normal(l.u, l.v) == dvec3(0.0))
        fail(p + ".u", "area light has zero area (u x v = 0): u = " + fmt(l.u) + ", v = " + fmt(l.v));
}

/// lights[i] as `p`: its type's fields.
void validate_light(const std::string& p, const Light& l) {
    enumerated(p + ".type", int(l.type), int(LightType::Area));
    nonneg_color(p + ".color", l.color);
    switch (l.type) {
    case LightType::Ambient: break;
    case LightType::Directional: nonzero_dir(p + ".direction", l.direction); break;
    case LightType::Spot:
        validate_spot_cone(p, l);
        [[fallthrough]];
    case LightType::Point:
        position(p + ".position", l.position);
        validate_attenuation(p, l);
        break;
    case LightType::Area: validate_area(p, l); break;
    }
}

/// Each occluder: whole triangles, indices within its vertices, finite vertices.
void validate_occluders(const Scene& s) {
    for (std::size_t i = 0; i < s.occluders.size(); ++i) {
        const Mesh& m = s.occluders[i];
        const std::string p = "occluders[" + std::to_string(i) + "]";
        if (m.indices.size() % 3 != 0)
            fail(p + ".indices", "must hold 3 per triangle, got " + std::to_string(m.indices.size()));
        for (std::size_t k = 0; k < m.indices.size(); ++k)
            if (m.indices[k] >= m.positions.size())
                fail(p + ".indices", "vertex index " + std::to_string(m.indices[k]) + " out of range (" +
                                         std::to_string(m.positions.size()) + " vertices)");
        for (std::size_t k = 0; k < m.positions.size(); ++k)
            finite(p + ".positions[" + std::to_string(k) + "]", dvec3(m.positions[k]));
    }
    validate_occluder_extent(s);
}

/// At least one material; reflectances in [0, 1], shininess >= 0.
void validate_materials(const Scene& s) {
    if (s.materials.empty()) fail("materials", "at least one material is needed");
    for (std::size_t i = 0; i < s.materials.size(); ++i) {
        const Material& m = s.materials[i];
        const std::string p = "materials[" + std::to_string(i) + "]";
        unit_color(p + ".ka", m.ka);
        unit_color(p + ".kd", m.kd);
        unit_color(p + ".ks", m.ks);
        finite(p + ".shininess", m.shininess);
        if (m.shininess < 0) fail(p + ".shininess", "must be >= 0, got " + fmt(m.shininess));
    }
}

/// The fog's fields for its mode (its mode itself: validate).
void validate_fog(const Fog& f) {
    if (f.mode == FogMode::None) return;
    nonneg_color("fog.color", f.color);
    if (f.mode == FogMode::Linear) {
        finite("fog.start", f.start);
        finite("fog.end", f.end);
        if (f.start > f.end)
            fail("fog.start", "must not exceed fog.end " + fmt(f.end) + ", got " + fmt(f.start));
    } else {
        finite("fog.density", f.density);
        if (f.density < 0) fail("fog.density", "must be >= 0, got " + fmt(f.density));
    }
}

} // namespace

// The checks run in this order (the first failure is the message): eye and shadow bias,
// light names, colours and enumerations, each light, the occluders, the materials, fog.
void validate(const Scene& s) {
    position("eye", s.eye);
    finite("shadow_bias", s.shadow_bias);
    if (s.shadow_bias < 0) fail("shadow_bias", "must be 0 (the default offset) or a positive distance, got " + fmt(s.shadow_bias));
    validate_light_names(s);
    nonneg_color("ambient", s.ambient);
    nonneg_color("background", s.background);
    // A Scene built in code can hold any value of an enum's underlying type.
    enumerated("specular", int(s.specular), int(SpecularModel::BlinnPhong));
    enumerated("fog.mode", int(s.fog.mode), int(FogMode::Exp2));
    for (std::size_t i = 0; i < s.lights.size(); ++i)
        validate_light("lights[" + std::to_string(i) + "]", s.lights[i]);
    validate_occluders(s);
    validate_materials(s);
    validate_fog(s.fog);
}

} // namespace clshade
