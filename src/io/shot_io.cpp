// Scene files of a shot: frame patterns (`#` runs), the meshes its scenes share
// (MeshCache), the shot keys ("shadow_bias") and load_shot_scenes.
#include <clshade/error.hpp>
#include <clshade/scene_io.hpp>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "io/scene_io_detail.hpp"

namespace clshade {

namespace fs = std::filesystem;

namespace {

/// The last run of `#` in `path`: [begin, end); none: begin = npos.
std::pair<std::size_t, std::size_t> hash_run(const std::string& path) {
    const std::size_t last = path.rfind('#');
    if (last == std::string::npos) return {last, last};
    const std::size_t before = path.find_last_not_of('#', last);
    return {before == std::string::npos ? 0 : before + 1, last + 1};
}

} // namespace

bool is_frame_pattern(const std::string& path) { return path.find('#') != std::string::npos; }

std::string frame_path(const std::string& path, const std::string& frame) {
    const auto [b, e] = hash_run(path);
    if (b == std::string::npos) return path;
    const std::size_t width = e - b;
    const std::string number = frame.size() >= width ? frame : std::string(width - frame.size(), '0') + frame;
    return path.substr(0, b) + number + path.substr(e);
}

std::shared_ptr<const Mesh> MeshCache::get(const std::string& key, const std::function<Mesh()>& build) {
    auto it = meshes_.find(key);
    if (it != meshes_.end()) {
        ++reused_;
        return it->second;
    }
    auto mesh = std::make_shared<const Mesh>(build());
    ++built_;
    meshes_.emplace(key, mesh);
    return mesh;
}

namespace detail {

std::string frame_obj_path(const Context& ctx, const std::string& path) {
    if (ctx.frame.empty() || !is_frame_pattern(path)) return path;
    ctx.frame_used = true;
    return frame_path(path, ctx.frame);
}

Mesh cached_mesh(const Context& ctx, const std::string& key, const std::function<Mesh()>& build) {
    if (!ctx.meshes) return build();
    return *ctx.meshes->get(key, build);
}

void parse_shot_keys(const Context& ctx, const Object& top, Scene& scene) {
    if (!top.has("shadow_bias")) return;
    const double b = top.number("shadow_bias");
    // A distance in the scene's units: positive and finite (absent: the default offset).
    if (!(b > 0) || !std::isfinite(b) || b > 1e30)
        ctx.fail("shadow_bias", "must be a positive distance (at most 1e30; leave it out for the default "
                                "1e-4 (1 + max |P|)), got " + show(top.required("shadow_bias")));
    scene.shadow_bias = b;
}

Context file_context(const std::string& path, const SceneReadOptions& options) {
    const std::string base = fs::path(path).parent_path().string();
    Context ctx{path, base.empty() ? "." : base};
    ctx.frame = options.frame;
    ctx.meshes = options.meshes.get();
    return ctx;
}

Scene parse_scene_file(const std::string& text, const std::string& path, const SceneReadOptions& options,
                       bool* frame_used) {
    const Context ctx = file_context(path, options);
    Scene scene = parse_document(ctx, text, /*build_meshes=*/false).scene;
    if (frame_used) *frame_used = ctx.frame_used;
    return scene;
}

} // namespace detail

ShotScenes load_shot_scenes(const std::string& pattern, const std::vector<std::string>& frame_numbers,
                            const SceneReadOptions& options) {
    ShotScenes shot;
    const bool per_frame = is_frame_pattern(pattern);
    for (std::size_t k = 0; k < frame_numbers.size(); ++k) {
        if (per_frame && frame_numbers[k].empty())
            throw ValidationError("scene", pattern + ": frame " + std::to_string(k) +
                                               " has no frame number for the pattern's #");
        shot.files.push_back(per_frame ? frame_path(pattern, frame_numbers[k]) : pattern);
    }
    // Every frame's file before any is parsed: a shot with a hole fails at once.
    for (std::size_t k = 0; per_frame && k < shot.files.size(); ++k) {
        std::error_code ec;
        if (!fs::exists(shot.files[k], ec))
            throw IoError(shot.files[k] + ": no such file (the scene of frame " + frame_numbers[k] + ", " + pattern + ")");
    }
    SceneReadOptions o = options;
    if (!o.meshes) o.meshes = std::make_shared<MeshCache>();
    const std::size_t built0 = o.meshes->built(), reused0 = o.meshes->reused();
    struct File {
        std::string text;
        bool per_frame = false;       ///< its obj paths take the frame number
        std::size_t scene = 0;        ///< without: its one scene
        std::map<std::string, std::size_t> by_frame; ///< with: the scene of each frame number
    };
    std::map<std::string, File> files;
    for (std::size_t k = 0; k < shot.files.size(); ++k) {
        const std::string& path = shot.files[k];
        o.frame = frame_numbers.empty() ? std::string() : frame_numbers[k];
        auto it = files.find(path);
        if (it == files.end()) {
            File f;
            f.text = detail::read_text_file(path, o.max_file_bytes);
            ++shot.files_read;
            shot.scenes.push_back(detail::parse_scene_file(f.text, path, o, &f.per_frame));
            f.scene = shot.scenes.size() - 1;
            if (f.per_frame) f.by_frame[o.frame] = f.scene;
            it = files.emplace(path, std::move(f)).first;
        } else if (it->second.per_frame) {
            File& f = it->second;
            auto at = f.by_frame.find(o.frame);
            if (at == f.by_frame.end()) {
                shot.scenes.push_back(detail::parse_scene_file(f.text, path, o, nullptr));
                at = f.by_frame.emplace(o.frame, shot.scenes.size() - 1).first;
            }
            shot.of_frame.push_back(at->second);
            continue;
        }
        shot.of_frame.push_back(it->second.per_frame ? it->second.by_frame.at(o.frame) : it->second.scene);
    }
    shot.meshes_built = o.meshes->built() - built0;
    shot.meshes_reused = o.meshes->reused() - reused0;
    return shot;
}

} // namespace clshade
