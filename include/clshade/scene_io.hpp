// clshade/scene_io.hpp - scene files (JSON, docs/formats.md) to and from clshade::Scene.
//
// Every error is a FileValidationError (io.hpp) whose what() names the file, the JSON
// path and the value: "scene.json: lights[2].inner_angle: must not exceed outer_angle
// 30, got 40"; a JSON syntax error names the line and column
// ("scene.json:3:14: invalid JSON: ..."). A file that cannot be read is an IoError.
//
// Besides the lighting keys a scene file may describe what to rasterize
// (`clshade render`):
//
//   "width": 640, "height": 480,                      // pixels, default 640 x 480
//   "camera": {"position": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0],
//              "projection": "perspective",          // or "orthographic"
//              "fov": 45,                             // perspective: vertical, degrees
//              "height": 2,                           // orthographic: view height
//              "near": 0.05, "far": 1000},
//   "meshes": [
//     {"shape": "sphere", "radius": 1, "segments": 64, "rings": 32, "material": 0,
//      "transform": {"translate": [0, 0, 0], "rotate": [0, 45, 0], "scale": 1}},
//     {"obj": "models/bunny.obj", "material": 1}      // relative to the scene file
//   ]
//   "occluders": [ ... ]  // meshes in the same form: what casts shadows onto a G-buffer
//                          // that `shade` reads (in `render` the meshes cast them too)
// Every light but ambient may set "shadows": false (default true).
//
// Shapes and their parameters (shapes.hpp; defaults there):
//   sphere | uvsphere: radius, segments, rings
//   icosphere:         radius, subdivisions
//   plane:             size_x, size_z, divisions               (in y = 0, facing +y)
//   cube:              size
//   torus:             major_radius, minor_radius, segments, sides
//   cylinder:          radius, height, segments, capped (true/false)
// `material` (default 0) indexes `materials`. `transform` (Transform in shapes.hpp):
// `translate` [x, y, z]; `rotate` Euler degrees [x, y, z] applied about x, then y,
// then z; `axis` [x, y, z] and `angle` (degrees), applied after `rotate`; `scale` a
// number or [x, y, z]. `eye` is required unless the camera gives it: `eye` and
// `camera.position` default to each other and must agree when both are given.
#pragma once
#include <cstdint>
#include <string>

#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// Limits on reading a scene file.
struct SceneReadOptions {
    /// Default of max_file_bytes: 64 MiB, about 1.2 million point lights. Parsing
    /// takes about 17 times the file's size in memory (the JSON tree), ~1.1 GB here.
    static constexpr std::uint64_t kDefaultMaxFileBytes = std::uint64_t(64) << 20;
    /// A larger file is an IoError before it is read.
    std::uint64_t max_file_bytes = kDefaultMaxFileBytes;
};

/// Reads and parses a scene file (lighting and `occluders`, built in world space with
/// OBJ paths relative to the file's directory; `meshes`/`camera` are checked for form
/// but not built). The result has passed clshade::validate. Only a regular file
/// is read (a FIFO or a device such as /dev/zero is an IoError), up to the size limit.
Scene load_scene(const std::string& path, const SceneReadOptions& options = {});

/// Parses scene JSON text; `source_name` is the file name used in messages; relative
/// OBJ paths of `occluders` are resolved against `base_dir`.
Scene parse_scene(const std::string& text, const std::string& source_name = "<scene>",
                  const std::string& base_dir = ".");

/// Reads a scene file with its meshes (built and transformed to world space, OBJ paths
/// relative to the file's directory), camera and image size.
RenderScene load_render_scene(const std::string& path, const SceneReadOptions& options = {});

/// As load_render_scene, from text; relative OBJ paths are resolved against `base_dir`.
RenderScene parse_render_scene(const std::string& text, const std::string& source_name,
                               const std::string& base_dir = ".");

/// The scene as docs/formats.md JSON (parse_scene gives back an equal scene, except for
/// `occluders`: built meshes are not written back). Optional keys at
/// their defaults are omitted; numbers are written with round-trip precision.
std::string scene_to_json(const Scene& scene, int indent = 2);

/// Field-by-field equality of two scenes (round-trip tests); NaN equals nothing.
bool scenes_equal(const Scene& a, const Scene& b);

} // namespace clshade
