// clshade/scene.hpp - lights, materials, fog: the inputs of docs/model.md's equation.
//
// Units are arbitrary but consistent; colours are linear RGB; angles in degrees.
// Positions are doubles: a float copy of a point at 1e6 is off by up to 0.03, so the
// engine subtracts camera-relative in extended precision (see engine.hpp).
#pragma once
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <clshade/mesh.hpp>

namespace clshade {

using dvec3 = glm::dvec3;

enum class LightType : std::uint8_t { Ambient, Directional, Point, Spot, Area };
const char* to_string(LightType t) noexcept;

/// Distance attenuation att(d) = window(d) / (kc + kl*de + kq*de^2), de = max(d, radius).
struct Attenuation {
    double kc = 0.0; ///< constant term, >= 0
    double kl = 0.0; ///< linear term, >= 0
    double kq = 1.0; ///< quadratic term, >= 0; not all three zero
    bool operator==(const Attenuation& o) const { return kc == o.kc && kl == o.kl && kq == o.kq; }
};

/// One light. Which fields apply depends on `type` (see docs/model.md's table); the
/// factory functions set the ones that matter.
struct Light {
    LightType type = LightType::Point;
    dvec3 color{1.0};         ///< intensity per channel, >= 0 (area: along its normal, whole emitter)
    dvec3 position{0.0};      ///< point/spot: S; area: centre C
    dvec3 direction{0, -1, 0};///< directional: the way light travels; spot: cone axis. Non-zero.
    Attenuation attenuation;  ///< point, spot, area samples
    double radius = 0.0;      ///< >= 0: distances below it count as the radius
    std::optional<double> range; ///< > 0: smooth window reaching exactly 0 at `range`
    double outer_angle = 180.0;  ///< spot: cone half-angle in degrees, (0, 180]
    double inner_angle = 180.0;  ///< spot: full-intensity half-angle, [0, outer]; = outer: hard edge
    double exponent = 0.0;       ///< spot: max(c,0)^exponent fall-off, >= 0
    dvec3 u{1, 0, 0};         ///< area: full edge vector U
    dvec3 v{0, 0, 1};         ///< area: full edge vector W; emitter normal normalize(U x W)
    int samples = 4;          ///< area: samples per edge (k x k in all), >= 1
    /// Names the light's split-output layer (`light.<name>`); empty: its index in
    /// Scene::lights. Unique in a scene; letters, digits, '_' and '-' only.
    std::string name;
    /// Whether the scene's occluders shadow this light (docs/model.md section 7); ambient
    /// light is never shadowed.
    bool shadows = true;

    static Light ambient(dvec3 color);
    static Light directional(dvec3 direction, dvec3 color);
    static Light point(dvec3 position, dvec3 color, Attenuation att = {});
    static Light spot(dvec3 position, dvec3 direction, dvec3 color, double outer_deg,
                      double inner_deg, double exponent = 0.0, Attenuation att = {});
    static Light area(dvec3 center, dvec3 u, dvec3 v, dvec3 color, int samples = 4,
                      Attenuation att = {});
};

/// A spot light's cone as cosines (docs/model.md section 5), computed in one place for
/// the engine's light records and the scalar reference. `hard`: inner = outer angle, a
/// hard edge (1 where c > cos_outer, the boundary itself outside).
struct SpotCone {
    double cos_outer = 1, cos_inner = 1;
    bool hard = true;
};
inline SpotCone spot_cone(const Light& spot) {
    const double rad = 3.14159265358979323846 / 180.0;
    return {std::cos(spot.outer_angle * rad), std::cos(spot.inner_angle * rad),
            !(spot.inner_angle < spot.outer_angle)};
}

/// Phong material: ka, kd, ks each in [0,1] per channel, shininess s >= 0.
struct Material {
    dvec3 ka{0.1};
    dvec3 kd{0.7};
    dvec3 ks{0.3};
    double shininess = 32.0;
    /// Where the G-buffer has a per-pixel diffuse colour (docs/model.md section 10): true
    /// (the presets) makes ka follow that per-pixel kd; false keeps this ka. Without a
    /// colour pass it changes nothing.
    bool ka_follows_kd = false;

    /// ka = kd = color, ks = white: the highlight takes the light's colour.
    static Material plastic(dvec3 color, double shininess);
    /// ka = kd = ks = color: the highlight takes the material's colour.
    static Material metal(dvec3 color, double shininess);
};

enum class FogMode : std::uint8_t { None, Linear, Exp, Exp2 };
const char* to_string(FogMode m) noexcept;

/// Atmospheric attenuation by viewer distance z = |E - P|: final = f*I + (1-f)*color.
struct Fog {
    FogMode mode = FogMode::None;
    double start = 0.0;   ///< linear: f = 1 before it
    double end = 1.0;     ///< linear: f = 0 after it; start <= end
    double density = 0.0; ///< exp, exp2: >= 0
    dvec3 color{0.0};     ///< far colour, >= 0
};

enum class SpecularModel : std::uint8_t { Phong, BlinnPhong };
const char* to_string(SpecularModel m) noexcept;

/// Everything the illumination equation needs besides the per-pixel G-buffer.
struct Scene {
    dvec3 eye{0, 0, 3};
    SpecularModel specular = SpecularModel::Phong;
    dvec3 ambient{0.0};      ///< added to every ambient light's colour
    dvec3 background{0.0};   ///< colour of pixels with no surface; not fogged
    std::vector<Light> lights;
    std::vector<Material> materials{Material{}};
    Fog fog;
    /// Triangle meshes that cast shadows (docs/model.md section 7), in the world space of
    /// the positions shaded: opaque and two-sided, normals and materials unused. Empty:
    /// nothing is shadowed.
    std::vector<Mesh> occluders;
    /// The self-intersection offset of shadow rays (docs/model.md section 7), a distance
    /// along the ray from the shaded point: > 0 replaces the default 1e-4 (1 + max |P_i|),
    /// e.g. where occluder proxies only approximate the rendered surfaces; 0: the default.
    double shadow_bias = 0.0;

    /// Whether light `i` is shadowed: it is not ambient, has shadows on, and the scene
    /// has an occluder triangle.
    bool shadowed(std::size_t i) const;

    /// Ia: top-level ambient plus every ambient light.
    dvec3 total_ambient() const;
};

/// A light's name: Light::name, or its index when that is empty.
std::string light_name(const Scene& scene, std::size_t index);
/// The light called `name` (light_name), if any.
std::optional<std::size_t> find_light(const Scene& scene, const std::string& name);

/// Throws ValidationError naming the field (`lights[2].inner_angle`) and the value
/// for anything outside docs/model.md's ranges, NaN or Inf included.
void validate(const Scene& scene);

} // namespace clshade
