// Private to the scene file readers (src/io/scene_*.cpp, shot_io.cpp and
// render_scene_io.cpp): typed, path-naming access to the scene JSON.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <clshade/render.hpp>
#include <clshade/scene.hpp>
#include <clshade/scene_io.hpp>

namespace clshade::detail {

/// Where the JSON came from: the file name for messages, the directory for OBJ paths.
struct Context {
    std::string file;
    std::string base_dir;
    std::string frame;            ///< SceneReadOptions::frame
    MeshCache* meshes = nullptr;  ///< SceneReadOptions::meshes
    mutable bool frame_used = false; ///< an "obj" path took the frame number

    /// Throws FileValidationError(file, path, message).
    [[noreturn]] void fail(const std::string& path, const std::string& message) const;
    static std::string sub(const std::string& path, const std::string& key);
    static std::string index(const std::string& path, std::size_t i);
};

/// One JSON object at `path`; the constructor rejects a non-object and any key not in
/// `allowed`. Accessors throw with the key's path and the value on a wrong type or a
/// missing required key.
class Object {
public:
    Object(const Context& ctx, const nlohmann::json& j, std::string path,
           std::vector<std::string> allowed);

    bool has(const std::string& key) const { return find(key) != nullptr; }
    const nlohmann::json* find(const std::string& key) const;
    const nlohmann::json& required(const std::string& key) const;
    std::string sub(const std::string& key) const { return Context::sub(path_, key); }
    const std::string& path() const { return path_; }

    double number(const std::string& key) const;
    double number(const std::string& key, double fallback) const;
    std::optional<double> optional_number(const std::string& key) const;
    long long integer(const std::string& key) const;
    long long integer(const std::string& key, long long fallback) const;
    bool boolean(const std::string& key, bool fallback) const;
    dvec3 vec3(const std::string& key) const;
    dvec3 vec3(const std::string& key, const dvec3& fallback) const;
    std::string string(const std::string& key) const;
    std::string choice(const std::string& key, const std::vector<std::string>& names) const;
    std::string choice(const std::string& key, const std::vector<std::string>& names,
                       const std::string& fallback) const;
    const nlohmann::json& array(const std::string& key) const;

    double number_of(const nlohmann::json& v, const std::string& path) const;
    long long integer_of(const nlohmann::json& v, const std::string& path) const;
    dvec3 vec3_of(const nlohmann::json& v, const std::string& path) const;

private:
    const Context& ctx_;
    const nlohmann::json& j_;
    std::string path_;
    std::vector<std::string> allowed_;
};

/// A JSON value as it would appear in the file, shortened for a message.
std::string show(const nlohmann::json& j);
/// "null", or the kind and the value: `got null`, `got a string "x"` (not "null null").
std::string got(const nlohmann::json& j);

std::string quoted_list(const std::vector<std::string>& names);
/// `v` must be a string among `names`.
std::string checked_choice(const Context& ctx, const nlohmann::json& v, const std::string& path,
                           const std::vector<std::string>& names);

/// Parses JSON text; syntax errors (a NaN token included), duplicate keys and
/// out-of-range numbers become FileValidationError with line and column.
nlohmann::json parse_json(const std::string& text, const Context& ctx);
/// A regular file's whole text; IoError for anything else (a device, a FIFO) and for
/// a file above `max_bytes`.
std::string read_text_file(const std::string& path, std::uint64_t max_bytes);
/// `text` cut to about `max_chars` bytes for a message, saying how long it was.
std::string shorten(const std::string& text, std::size_t max_chars = 64);

/// An "obj" path with its run of `#` replaced by ctx.frame (none: as it is).
std::string frame_obj_path(const Context& ctx, const std::string& path);
/// The mesh kept in ctx.meshes under `key`, else build()'s (kept there).
Mesh cached_mesh(const Context& ctx, const std::string& key, const std::function<Mesh()>& build);
/// The context of a scene file read with `options` (its directory for OBJ paths).
Context file_context(const std::string& path, const SceneReadOptions& options);
/// A scene file's text parsed as load_scene does; `frame_used` (may be null): whether an
/// "obj" path took options.frame.
Scene parse_scene_file(const std::string& text, const std::string& path, const SceneReadOptions& options,
                       bool* frame_used);
/// The shot keys of a scene file's top level ("shadow_bias") into `scene`.
void parse_shot_keys(const Context& ctx, const Object& top, Scene& scene);

/// The keys a scene file's top level may have.
const std::vector<std::string>& top_level_keys();
/// docs/formats.md's lighting keys of the top-level object (everything but eye handling).
Scene parse_lighting(const Context& ctx, const Object& top);
/// clshade::validate, its messages prefixed with the file name.
void validate_in_file(const Context& ctx, const Scene& scene);

/// The whole document. Meshes and camera are always checked for form; with
/// `build_meshes` the shapes are built and OBJ files loaded (render scenes).
RenderScene parse_document(const Context& ctx, const std::string& text, bool build_meshes);

} // namespace clshade::detail
