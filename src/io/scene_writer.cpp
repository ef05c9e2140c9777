// Scene files, the other way: a Scene as docs/formats.md's JSON (scene_to_json), and
// the comparison that a round trip through it keeps (scenes_equal).
#include <clshade/scene_io.hpp>

#include <cstddef>
#include <string>

#include <glm/vector_relational.hpp>
#include <nlohmann/json.hpp>

namespace clshade {

namespace {

using ojson = nlohmann::ordered_json;

ojson to_j(const dvec3& v) { return ojson::array({v.x, v.y, v.z}); }

ojson light_to_json(const Light& l) {
    ojson j;
    j["type"] = to_string(l.type);
    if (!l.name.empty()) j["name"] = l.name;
    auto positional = [&] {
        const Attenuation& a = l.attenuation;
        if (!(a == Attenuation{})) j["attenuation"] = ojson::array({a.kc, a.kl, a.kq});
        if (l.radius != 0.0) j["radius"] = l.radius;
        if (l.range) j["range"] = *l.range;
    };
    switch (l.type) {
    case LightType::Ambient: break;
    case LightType::Directional: j["direction"] = to_j(l.direction); break;
    case LightType::Point:
        j["position"] = to_j(l.position);
        positional();
        break;
    case LightType::Spot:
        j["position"] = to_j(l.position);
        j["direction"] = to_j(l.direction);
        j["outer_angle"] = l.outer_angle;
        if (l.inner_angle != l.outer_angle) j["inner_angle"] = l.inner_angle;
        if (l.exponent != 0.0) j["exponent"] = l.exponent;
        positional();
        break;
    case LightType::Area:
        j["center"] = to_j(l.position);
        j["u"] = to_j(l.u);
        j["v"] = to_j(l.v);
        if (l.samples != 4) j["samples"] = l.samples;
        positional();
        break;
    }
    j["color"] = to_j(l.color);
    if (!l.shadows) j["shadows"] = false;
    return j;
}

} // namespace

std::string scene_to_json(const Scene& s, int indent) {
    ojson j;
    j["eye"] = to_j(s.eye);
    j["specular"] = to_string(s.specular);
    if (s.shadow_bias != 0.0) j["shadow_bias"] = s.shadow_bias;
    if (s.ambient != dvec3(0.0)) j["ambient"] = to_j(s.ambient);
    if (s.background != dvec3(0.0)) j["background"] = to_j(s.background);
    j["lights"] = ojson::array();
    for (const Light& l : s.lights) j["lights"].push_back(light_to_json(l));
    j["materials"] = ojson::array();
    for (const Material& m : s.materials) {
        // A preset's ka follows a per-pixel kd (DiffCol): written as the preset, so that
        // it reads back the same (an explicit ka stays as given).
        const bool plastic = m.ks == dvec3(1.0), metal = m.ks == m.kd;
        const bool unit = glm::all(glm::greaterThanEqual(m.kd, dvec3(0.0))) && glm::all(glm::lessThanEqual(m.kd, dvec3(1.0)));
        if (m.ka_follows_kd && m.ka == m.kd && (plastic || metal) && unit)
            j["materials"].push_back(ojson{{"preset", plastic ? "plastic" : "metal"}, {"color", to_j(m.kd)},
                                           {"shininess", m.shininess}});
        else
            j["materials"].push_back(ojson{{"ka", to_j(m.ka)}, {"kd", to_j(m.kd)},
                                           {"ks", to_j(m.ks)}, {"shininess", m.shininess}});
    }
    if (s.fog.mode != FogMode::None) {
        ojson f;
        f["mode"] = to_string(s.fog.mode);
        if (s.fog.mode == FogMode::Linear) {
            f["start"] = s.fog.start;
            f["end"] = s.fog.end;
        } else {
            f["density"] = s.fog.density;
        }
        f["color"] = to_j(s.fog.color);
        j["fog"] = f;
    }
    return j.dump(indent);
}

namespace {

bool same_light(const Light& a, const Light& b) {
    if (a.type != b.type || a.color != b.color || a.shadows != b.shadows || a.name != b.name) return false;
    auto positional = [&] {
        return a.attenuation == b.attenuation && a.radius == b.radius && a.range == b.range;
    };
    switch (a.type) {
    case LightType::Ambient: return true;
    case LightType::Directional: return a.direction == b.direction;
    case LightType::Point: return a.position == b.position && positional();
    case LightType::Spot:
        return a.position == b.position && a.direction == b.direction &&
               a.outer_angle == b.outer_angle && a.inner_angle == b.inner_angle &&
               a.exponent == b.exponent && positional();
    case LightType::Area:
        return a.position == b.position && a.u == b.u && a.v == b.v && a.samples == b.samples &&
               positional();
    }
    return false;
}

bool same_fog(const Fog& a, const Fog& b) {
    if (a.mode != b.mode) return false;
    switch (a.mode) {
    case FogMode::None: return true;
    case FogMode::Linear: return a.start == b.start && a.end == b.end && a.color == b.color;
    default: return a.density == b.density && a.color == b.color;
    }
}

} // namespace

bool scenes_equal(const Scene& a, const Scene& b) {
    if (a.eye != b.eye || a.specular != b.specular || a.ambient != b.ambient ||
        a.background != b.background || !same_fog(a.fog, b.fog) || a.shadow_bias != b.shadow_bias ||
        a.lights.size() != b.lights.size() || a.materials.size() != b.materials.size() ||
        a.occluders.size() != b.occluders.size())
        return false;
    for (std::size_t i = 0; i < a.occluders.size(); ++i)
        if (a.occluders[i].positions != b.occluders[i].positions || a.occluders[i].indices != b.occluders[i].indices)
            return false;
    for (std::size_t i = 0; i < a.lights.size(); ++i)
        if (!same_light(a.lights[i], b.lights[i])) return false;
    for (std::size_t i = 0; i < a.materials.size(); ++i) {
        const Material &x = a.materials[i], &y = b.materials[i];
        if (x.ka != y.ka || x.kd != y.kd || x.ks != y.ks || x.shininess != y.shininess ||
            x.ka_follows_kd != y.ka_follows_kd)
            return false;
    }
    return true;
}

} // namespace clshade
