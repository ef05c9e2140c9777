// Scene files: the lighting keys of the top-level object (docs/formats.md): lights,
// materials, fog, the specular model, ambient and background; and clshade::validate's
// messages prefixed with the file name.
#include <clshade/error.hpp>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/scene_io_detail.hpp"

namespace clshade::detail {

using json = nlohmann::json;

namespace {

Attenuation parse_attenuation(const Object& o) {
    Attenuation a;
    if (o.has("attenuation")) {
        dvec3 k = o.vec3("attenuation");
        a.kc = k.x, a.kl = k.y, a.kq = k.z;
    }
    return a;
}

void parse_point_like(const Object& o, Light& l) {
    l.shadows = o.boolean("shadows", true);
    l.attenuation = parse_attenuation(o);
    l.radius = o.number("radius", 0.0);
    l.range = o.optional_number("range");
}

/// A light's "name": absent is its index; given, 1 to 64 characters (clshade::validate
/// checks the characters; an empty string would silently mean the index).
std::string light_name_of(const Context& ctx, const Object& o) {
    if (!o.has("name")) return {};
    std::string name = o.string("name");
    if (name.empty())
        ctx.fail(o.sub("name"), "must be 1 to 64 letters, digits, '_' or '-' (leave the key out to name the "
                                "light by its index), got \"\"");
    return name;
}

Light parse_light(const Context& ctx, const json& j, const std::string& path) {
    // The type decides which keys are allowed: read it before checking the keys.
    if (!j.is_object())
        ctx.fail(path, std::string("must be an object {\"type\": ...}, got ") + got(j));
    const std::vector<std::string> types{"ambient", "directional", "point", "spot", "area"};
    auto it = j.find("type");
    if (it == j.end())
        ctx.fail(path, "missing required key \"type\" (" + quoted_list(types) + ")");
    const std::string type = checked_choice(ctx, *it, Context::sub(path, "type"), types);
    Light l;
    if (type == "ambient") {
        Object o(ctx, j, path, {"type", "color"});
        l = Light::ambient(o.vec3("color"));
    } else if (type == "directional") {
        Object o(ctx, j, path, {"type", "color", "direction", "shadows", "name"});
        l = Light::directional(o.vec3("direction"), o.vec3("color"));
        l.shadows = o.boolean("shadows", true);
        l.name = light_name_of(ctx, o);
    } else if (type == "point") {
        Object o(ctx, j, path, {"type", "color", "position", "attenuation", "radius", "range", "shadows", "name"});
        l = Light::point(o.vec3("position"), o.vec3("color"));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    } else if (type == "spot") {
        Object o(ctx, j, path, {"type", "color", "position", "direction", "outer_angle",
                                "inner_angle", "exponent", "attenuation", "radius", "range", "shadows", "name"});
        double outer = o.number("outer_angle");
        l = Light::spot(o.vec3("position"), o.vec3("direction"), o.vec3("color"), outer,
                        o.number("inner_angle", outer), o.number("exponent", 0.0));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    } else {
        Object o(ctx, j, path, {"type", "color", "center", "u", "v", "samples", "attenuation",
                                "radius", "range", "shadows", "name"});
        l = Light::area(o.vec3("center"), o.vec3("u"), o.vec3("v"), o.vec3("color"),
                        static_cast<int>(o.integer("samples", 4)));
        parse_point_like(o, l);
        l.name = light_name_of(ctx, o);
    }
    return l;
}

Material parse_material(const Context& ctx, const json& j, const std::string& path) {
    Object o(ctx, j, path, {"preset", "color", "shininess", "ka", "kd", "ks"});
    if (o.has("preset")) {
        std::string preset = o.choice("preset", {"plastic", "metal"});
        for (const char* k : {"ka", "kd", "ks"})
            if (o.has(k))
                ctx.fail(o.sub(k), "not allowed with \"preset\" (a preset material takes "
                                   "\"color\" and \"shininess\"), got " + show(*o.find(k)));
        dvec3 color = o.vec3("color");
        for (int c = 0; c < 3; ++c)
            if (!(color[c] >= 0 && color[c] <= 1))
                ctx.fail(o.sub("color"), "must be in [0, 1] per channel, got " + show(*o.find("color")));
        double s = o.number("shininess");
        return preset == "plastic" ? Material::plastic(color, s) : Material::metal(color, s);
    }
    if (o.has("color"))
        ctx.fail(o.sub("color"), "needs \"preset\" (\"plastic\" or \"metal\"); without one give "
                                 "\"ka\", \"kd\", \"ks\" and \"shininess\"");
    Material m;
    m.ka = o.vec3("ka");
    m.kd = o.vec3("kd");
    m.ks = o.vec3("ks");
    m.shininess = o.number("shininess");
    return m;
}

Fog parse_fog(const Context& ctx, const json& j) {
    Object o(ctx, j, "fog", {"mode", "start", "end", "density", "color"});
    std::string mode = o.choice("mode", {"none", "linear", "exp", "exp2"});
    Fog f;
    if (mode == "none") return f;
    f.color = o.vec3("color");
    if (mode == "linear") {
        f.mode = FogMode::Linear;
        f.start = o.number("start");
        f.end = o.number("end");
        f.density = o.number("density", f.density); // allowed, unused
    } else {
        f.mode = mode == "exp" ? FogMode::Exp : FogMode::Exp2;
        f.density = o.number("density");
        f.start = o.number("start", f.start); // allowed, unused
        f.end = o.number("end", f.end);
    }
    return f;
}

} // namespace

const std::vector<std::string>& top_level_keys() {
    static const std::vector<std::string> keys{"eye", "specular", "ambient", "background",
                                               "lights", "materials", "fog", "meshes", "occluders",
                                               "camera", "width", "height", "shadow_bias"};
    return keys;
}

Scene parse_lighting(const Context& ctx, const Object& top) {
    Scene s;
    // `eye` may come from the camera (render scenes): checked in parse_document.
    if (top.has("eye")) s.eye = top.vec3("eye");
    std::string spec = top.choice("specular", {"phong", "blinn-phong"}, "phong");
    s.specular = spec == "phong" ? SpecularModel::Phong : SpecularModel::BlinnPhong;
    s.ambient = top.vec3("ambient", dvec3(0.0));
    s.background = top.vec3("background", dvec3(0.0));

    const json& lights = top.array("lights");
    s.lights.clear();
    s.lights.reserve(lights.size());
    for (std::size_t i = 0; i < lights.size(); ++i)
        s.lights.push_back(parse_light(ctx, lights[i], Context::index("lights", i)));

    const json& materials = top.array("materials");
    if (materials.empty()) ctx.fail("materials", "at least one material is needed, got []");
    s.materials.clear();
    for (std::size_t i = 0; i < materials.size(); ++i)
        s.materials.push_back(parse_material(ctx, materials[i], Context::index("materials", i)));

    if (top.has("fog")) s.fog = parse_fog(ctx, top.required("fog"));
    parse_shot_keys(ctx, top, s);
    return s;
}

void validate_in_file(const Context& ctx, const Scene& scene) {
    try {
        validate(scene);
    } catch (const FileValidationError&) {
        throw;
    } catch (const ValidationError& e) {
        std::string what = e.what();
        const std::string prefix = e.path() + ": ";
        if (!e.path().empty() && what.compare(0, prefix.size(), prefix) == 0)
            what = what.substr(prefix.size());
        ctx.fail(e.path(), what);
    }
}

} // namespace clshade::detail
