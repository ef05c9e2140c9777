// Scene files: docs/formats.md's JSON to clshade::Scene / RenderScene and back.
//
// Parsing is in two passes: the form (keys, types, required fields; every message
// names the JSON path and the value) while building the Scene, then clshade::validate
// for the value ranges, its messages prefixed with the file name.
//
// This file holds the entry points. The parts: scene_json_text.cpp (the JSON text),
// scene_object.cpp (typed access to one object), scene_lighting_io.cpp (lights,
// materials, fog), render_scene_io.cpp (camera, size, meshes, the document),
// shot_io.cpp (frame patterns, shared meshes, shots), all sharing the private
// scene_io_detail.hpp; and scene_writer.cpp (the way back).
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include <string>
#include <utility>

#include "io/scene_io_detail.hpp"

namespace clshade {

FileValidationError::FileValidationError(std::string file, std::string path, std::string message)
    : ValidationError(path, message), file_(std::move(file)), message_(std::move(message)) {
    full_ = file_;
    if (!path.empty()) full_ += (full_.empty() ? "" : ": ") + path;
    full_ += (full_.empty() ? "" : ": ") + message_;
}

// --- Public entry points ----------------------------------------------------------

Scene parse_scene(const std::string& text, const std::string& source_name, const std::string& base_dir) {
    detail::Context ctx{source_name, base_dir};
    return detail::parse_document(ctx, text, /*build_meshes=*/false).scene;
}

Scene load_scene(const std::string& path, const SceneReadOptions& options) {
    return detail::parse_scene_file(detail::read_text_file(path, options.max_file_bytes), path, options, nullptr);
}

RenderScene parse_render_scene(const std::string& text, const std::string& source_name,
                               const std::string& base_dir) {
    detail::Context ctx{source_name, base_dir};
    return detail::parse_document(ctx, text, /*build_meshes=*/true);
}

RenderScene load_render_scene(const std::string& path, const SceneReadOptions& options) {
    detail::Context ctx = detail::file_context(path, options);
    return detail::parse_document(ctx, detail::read_text_file(path, options.max_file_bytes), /*build_meshes=*/true);
}

} // namespace clshade
