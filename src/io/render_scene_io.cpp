// Scene files, the render part: camera, image size and meshes (scene_io.hpp's header
// comment documents the keys), and the document as a whole.
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>
#include <clshade/shapes.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "model/format.hpp"
#include "io/scene_io_detail.hpp"

namespace clshade::detail {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

template <class T>
std::string fmt(const T& x) { return detail::format_value(x); }

void require_finite(const Context& ctx, const std::string& path, const dvec3& v) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        ctx.fail(path, "must be finite, got " + fmt(v));
}

Camera parse_camera(const Context& ctx, const json& j, const std::optional<dvec3>& eye) {
    Object o(ctx, j, "camera",
             {"position", "target", "up", "projection", "fov", "height", "near", "far"});
    Camera c;
    if (o.has("position")) c.position = o.vec3("position");
    else if (eye) c.position = *eye;
    c.target = o.vec3("target", c.target);
    c.up = o.vec3("up", c.up);
    c.projection = o.choice("projection", {"perspective", "orthographic"}, "perspective") == "perspective"
                       ? Camera::Projection::Perspective
                       : Camera::Projection::Orthographic;
    c.fov_y = o.number("fov", c.fov_y);
    c.ortho_height = o.number("height", c.ortho_height);
    c.near_plane = o.number("near", c.near_plane);
    c.far_plane = o.number("far", c.far_plane);

    require_finite(ctx, "camera.position", c.position);
    require_finite(ctx, "camera.target", c.target);
    require_finite(ctx, "camera.up", c.up);
    const dvec3 view = c.target - c.position;
    if (!(glm::length(view) > 0))
        ctx.fail("camera.target", "must differ from camera.position " + fmt(c.position) +
                                      ", got " + fmt(c.target));
    if (!(glm::length(c.up) > 0)) ctx.fail("camera.up", "must be non-zero, got " + fmt(c.up));
    if (!(glm::length(glm::cross(glm::normalize(view), glm::normalize(c.up))) > 1e-9))
        ctx.fail("camera.up", "must not be parallel to the view direction " + fmt(view) +
                                  ", got " + fmt(c.up));
    if (!(c.fov_y > 0 && c.fov_y < 180))
        ctx.fail("camera.fov", "must be in (0, 180) degrees, got " + fmt(c.fov_y));
    if (!(c.ortho_height > 0 && std::isfinite(c.ortho_height)))
        ctx.fail("camera.height", "must be > 0, got " + fmt(c.ortho_height));
    if (!(c.near_plane > 0 && std::isfinite(c.near_plane)))
        ctx.fail("camera.near", "must be > 0, got " + fmt(c.near_plane));
    if (!(c.far_plane > c.near_plane && std::isfinite(c.far_plane)))
        ctx.fail("camera.far", "must exceed camera.near " + fmt(c.near_plane) + ", got " +
                                   fmt(c.far_plane));
    return c;
}

int parse_size(const Context& ctx, const Object& top, const std::string& key, int fallback) {
    long long v = top.integer(key, fallback);
    if (v < 1 || v > 16384)
        ctx.fail(key, "must be in [1, 16384] pixels, got " + std::to_string(v));
    return static_cast<int>(v);
}

Transform parse_transform(const Context& ctx, const json& j, const std::string& path) {
    Object o(ctx, j, path, {"translate", "rotate", "axis", "angle", "scale"});
    Transform t;
    t.translate = o.vec3("translate", t.translate);
    t.euler_degrees = o.vec3("rotate", t.euler_degrees);
    t.axis = o.vec3("axis", t.axis);
    t.angle_degrees = o.number("angle", t.angle_degrees);
    if (const json* s = o.find("scale"))
        t.scale = s->is_number() ? dvec3(o.number("scale")) : o.vec3("scale");
    require_finite(ctx, o.sub("translate"), t.translate);
    require_finite(ctx, o.sub("rotate"), t.euler_degrees);
    require_finite(ctx, o.sub("axis"), t.axis);
    if (o.has("angle") && !(glm::length(t.axis) > 0))
        ctx.fail(o.sub("axis"), "must be non-zero, got " + fmt(t.axis));
    if (!std::isfinite(t.angle_degrees)) ctx.fail(o.sub("angle"), "must be finite, got " + fmt(t.angle_degrees));
    require_finite(ctx, o.sub("scale"), t.scale);
    if (t.scale.x == 0 || t.scale.y == 0 || t.scale.z == 0)
        ctx.fail(o.sub("scale"), "must be non-zero on every axis, got " + fmt(t.scale));
    return t;
}

struct ShapeKind {
    const char* name;
    std::vector<std::string> parameters;
};

const std::vector<ShapeKind>& shape_kinds() {
    static const std::vector<ShapeKind> kinds{
        {"sphere", {"radius", "segments", "rings"}},
        {"uvsphere", {"radius", "segments", "rings"}},
        {"icosphere", {"radius", "subdivisions"}},
        {"plane", {"size_x", "size_z", "divisions"}},
        {"cube", {"size"}},
        {"torus", {"major_radius", "minor_radius", "segments", "sides"}},
        {"cylinder", {"radius", "height", "segments", "capped"}},
    };
    return kinds;
}

/// Builds one built-in shape with the file's parameters over shapes.hpp's defaults.
Mesh build_shape(const std::string& shape, const Object& o) {
    auto num = [&](const char* key, double fallback) { return o.number(key, fallback); };
    auto count = [&](const char* key, int fallback) { return static_cast<int>(o.integer(key, fallback)); };
    if (shape == "sphere" || shape == "uvsphere")
        return uv_sphere(num("radius", 1.0), count("segments", 32), count("rings", 16));
    if (shape == "icosphere") return icosphere(num("radius", 1.0), count("subdivisions", 3));
    if (shape == "plane") return plane(num("size_x", 2.0), num("size_z", 2.0), count("divisions", 1));
    if (shape == "cube") return cube(num("size", 2.0));
    if (shape == "torus")
        return torus(num("major_radius", 1.0), num("minor_radius", 0.25), count("segments", 48),
                     count("sides", 24));
    return cylinder(num("radius", 1.0), num("height", 2.0), count("segments", 32),
                    o.boolean("capped", true));
}

/// Form-checks every parameter (types), whether or not the mesh is built.
void check_shape_parameters(const Object& o, const ShapeKind& kind) {
    for (const std::string& p : kind.parameters) {
        if (!o.has(p)) continue;
        if (p == "capped") o.boolean(p, true);
        else if (p == "radius" || p == "size" || p == "size_x" || p == "size_z" || p == "height" ||
                 p == "major_radius" || p == "minor_radius")
            o.number(p);
        else
            o.integer(p);
    }
}

/// Whether every vertex of `m` is finite as the float it is stored in (a parameter of
/// 1e300, or a transform of 1e39, gives Inf: rejected with the scene, by its key).
bool float_finite(const Mesh& m) {
    for (const glm::vec3& p : m.positions)
        if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) return false;
    return true;
}

/// The numeric shape parameter with the largest magnitude (the one that overflowed).
std::string largest_parameter(const Object& o, const ShapeKind& kind) {
    std::string best = kind.parameters.front();
    double big = -1;
    for (const std::string& p : kind.parameters)
        if (const json* v = o.find(p); v && v->is_number() && std::fabs(v->get<double>()) > big)
            big = std::fabs(v->get<double>()), best = p;
    return best;
}

std::string beyond_float(const Object& o, const std::string& key) {
    const json* v = o.find(key);
    return "makes vertices beyond float range (meshes are float), got " + (v ? show(*v) : std::string("?"));
}

/// The transform key that takes a mesh beyond float range: a translate beyond it, else
/// the scale.
std::string transform_key(const Transform& t) {
    for (int i = 0; i < 3; ++i)
        if (!(std::fabs(t.translate[i]) < 1e38)) return "translate";
    return "scale";
}

/// meshes[i] at `path`: the keys it may have (a "shape" and its parameters, or an
/// "obj" path) into `allowed`; its shape (null: an OBJ file).
const ShapeKind* mesh_kind(const Context& ctx, const json& j, const std::string& path,
                           std::vector<std::string>& allowed) {
    if (!j.is_object())
        ctx.fail(path, "must be an object {\"shape\": ...} or {\"obj\": ...}, got " + show(j));
    const bool is_obj = j.contains("obj");
    if (is_obj && j.contains("shape"))
        ctx.fail(Context::sub(path, "obj"), "a mesh is either a \"shape\" or an \"obj\" file, not both");
    const ShapeKind* kind = nullptr;
    if (is_obj) {
        allowed.push_back("obj");
    } else {
        std::vector<std::string> names;
        for (const ShapeKind& k : shape_kinds()) names.push_back(k.name);
        auto it = j.find("shape");
        if (it == j.end())
            ctx.fail(path, "missing \"shape\" (" + quoted_list(names) + ") or \"obj\" (a file path)");
        const std::string shape = checked_choice(ctx, *it, Context::sub(path, "shape"), names);
        for (const ShapeKind& k : shape_kinds())
            if (shape == k.name) kind = &k;
        allowed.push_back("shape");
        allowed.insert(allowed.end(), kind->parameters.begin(), kind->parameters.end());
    }
    return kind;
}

/// The mesh of `o` (at `path`, JSON `j`): its shape built (`kind`) or its OBJ file
/// (`obj_path`) loaded, then transformed; once for every scene of a shot that names the
/// same file or shape. Errors name the key.
Mesh build_mesh(const Context& ctx, const Object& o, const json& j, const std::string& path, const ShapeKind* kind,
                const std::string& obj_path, const Transform& transform) {
    const bool is_obj = kind == nullptr;
    Mesh mesh;
    try {
        std::string file; // an OBJ file: its path, a `#` run taking the frame
        if (is_obj) {
            fs::path p(frame_obj_path(ctx, obj_path));
            if (p.is_relative()) p = fs::path(ctx.base_dir) / p;
            file = p.string();
            if (ctx.meshes) ctx.meshes->note_obj_file(file);
        }
        // Built once for every scene that names the same file or shape (a shot).
        mesh = cached_mesh(ctx, file + "\n" + j.dump(), [&] {
            Mesh m = is_obj ? load_obj(file) : build_shape(kind->name, o);
            if (!is_obj && !float_finite(m))
                ctx.fail(o.sub(largest_parameter(o, *kind)), beyond_float(o, largest_parameter(o, *kind)));
            apply_transform(m, transform.worldFromObject());
            if (!float_finite(m)) {
                // The mesh fits float; its transform takes it out.
                const std::string key = transform_key(transform);
                ctx.fail(o.sub("transform") + "." + key,
                         "takes the mesh beyond float range (its vertices are float), got " +
                             show(o.required("transform").contains(key) ? o.required("transform")[key] : json(key)));
            }
            return m;
        });
    } catch (const FileValidationError&) {
        throw;
    } catch (const ValidationError& e) {
        // shapes.hpp names its arguments "uv_sphere.segments": name the file's key.
        std::string what = e.what();
        const std::string& p = e.path();
        if (!p.empty() && what.compare(0, p.size() + 2, p + ": ") == 0) what = what.substr(p.size() + 2);
        std::string key = p.substr(p.rfind('.') == std::string::npos ? 0 : p.rfind('.') + 1);
        bool known = kind && std::find(kind->parameters.begin(), kind->parameters.end(), key) !=
                                 kind->parameters.end();
        ctx.fail(known ? o.sub(key) : (p.empty() ? path : path + " (" + p + ")"), what);
    } catch (const IoError& e) {
        throw IoError(ctx.file + ": " + o.sub("obj") + ": " + e.what());
    }
    return mesh;
}

std::vector<Mesh> parse_meshes(const Context& ctx, const json& meshes, std::size_t material_count,
                               bool build, const char* list_key = "meshes") {
    std::vector<Mesh> out;
    for (std::size_t i = 0; i < meshes.size(); ++i) {
        const std::string path = Context::index(list_key, i);
        const json& j = meshes[i];
        std::vector<std::string> allowed{"material", "transform"};
        const ShapeKind* kind = mesh_kind(ctx, j, path, allowed);
        const bool is_obj = kind == nullptr;
        Object o(ctx, j, path, allowed);

        const long long material = o.integer("material", 0);
        if (material < 0 || static_cast<std::size_t>(material) >= material_count)
            ctx.fail(o.sub("material"), "index " + std::to_string(material) +
                                            " out of range, the scene has " +
                                            std::to_string(material_count) + " materials");
        Transform transform;
        if (o.has("transform")) transform = parse_transform(ctx, o.required("transform"), o.sub("transform"));
        std::string obj_path;
        if (is_obj) {
            obj_path = o.string("obj");
            if (obj_path.empty()) ctx.fail(o.sub("obj"), "must be a file path, got \"\"");
        } else {
            check_shape_parameters(o, *kind);
        }
        if (!build) continue;

        Mesh mesh = build_mesh(ctx, o, j, path, kind, obj_path, transform);
        mesh.material = static_cast<std::uint32_t>(material);
        mesh.triangle_material.clear();
        out.push_back(std::move(mesh));
    }
    return out;
}

} // namespace

RenderScene parse_document(const Context& ctx, const std::string& text, bool build_meshes) {
    const json j = parse_json(text, ctx);
    Object top(ctx, j, "", top_level_keys());
    RenderScene rs;
    rs.scene = parse_lighting(ctx, top);

    std::optional<dvec3> eye;
    if (top.has("eye")) eye = rs.scene.eye;
    if (top.has("camera")) {
        rs.camera = parse_camera(ctx, top.required("camera"), eye);
        if (eye && *eye != rs.camera.position)
            ctx.fail("eye", "must equal camera.position " + fmt(rs.camera.position) +
                                " (shading and projection share one eye), got " + fmt(*eye));
        rs.scene.eye = rs.camera.position;
    } else if (eye) {
        rs.camera.position = *eye;
    } else {
        top.required("eye"); // throws: no eye and no camera
    }
    rs.width = parse_size(ctx, top, "width", rs.width);
    rs.height = parse_size(ctx, top, "height", rs.height);

    validate_in_file(ctx, rs.scene);

    if (top.has("meshes"))
        rs.meshes = parse_meshes(ctx, top.array("meshes"), rs.scene.materials.size(), build_meshes);
    // Occluders are always built: shading a G-buffer needs them.
    if (top.has("occluders")) {
        rs.scene.occluders = parse_meshes(ctx, top.array("occluders"), rs.scene.materials.size(), true, "occluders");
        validate_in_file(ctx, rs.scene); // the occluders' extent (validate)
    }
    return rs;
}

} // namespace clshade::detail
