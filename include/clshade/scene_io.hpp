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
#include <functional>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// Meshes built from scene files' "obj" and "shape" entries, kept by what made them
/// (the resolved OBJ path or the shape and its parameters, with the transform): the
/// scenes of a shot that name the same mesh share one build, an OBJ file read once.
/// Not thread-safe.
class MeshCache {
public:
    /// The mesh kept under `key`, else build() kept under it.
    std::shared_ptr<const Mesh> get(const std::string& key, const std::function<Mesh()>& build);
    std::size_t built() const { return built_; }   ///< meshes built (OBJ files read, shapes made)
    std::size_t reused() const { return reused_; } ///< entries that found theirs kept
    /// Every OBJ file the scenes read with this cache name (as resolved): the files an
    /// output must not replace.
    const std::set<std::string>& obj_files() const { return obj_files_; }
    void note_obj_file(const std::string& path) { obj_files_.insert(path); }

private:
    std::map<std::string, std::shared_ptr<const Mesh>> meshes_;
    std::set<std::string> obj_files_;
    std::size_t built_ = 0, reused_ = 0;
};

/// How to read a scene file.
struct SceneReadOptions {
    /// Default of max_file_bytes: 64 MiB, about 1.2 million point lights. Parsing
    /// takes about 17 times the file's size in memory (the JSON tree), ~1.1 GB here.
    static constexpr std::uint64_t kDefaultMaxFileBytes = std::uint64_t(64) << 20;
    /// A larger file is an IoError before it is read.
    std::uint64_t max_file_bytes = kDefaultMaxFileBytes;
    /// The frame number a run of `#` in an "obj" path stands for, zero-padded to the
    /// run's length ("7": "proxy/set.####.obj" is "proxy/set.0007.obj"); empty: a `#`
    /// in an "obj" path is a plain character.
    std::string frame;
    /// Meshes already built, shared by the scenes read with it (null: none kept).
    std::shared_ptr<MeshCache> meshes;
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

/// The scenes of a shot: frame k's scene file is `pattern` with its run of `#` replaced
/// by frame_numbers[k], zero-padded to the run's length (as `clshade shade -o` does);
/// without a `#` every frame takes `pattern`. Each distinct file is read once; its
/// "obj" paths with a `#` take the frame's number (SceneReadOptions::frame), so such a
/// file gives a scene per frame, one without gives one scene for all its frames. Meshes
/// are built once per distinct mesh (options.meshes, or a cache of its own). Every
/// frame's file is checked to exist before any is parsed: a missing one is an IoError
/// naming the file and the frame.
struct ShotScenes {
    std::vector<Scene> scenes;         ///< the distinct scenes
    std::vector<std::size_t> of_frame; ///< frame k's scene: scenes[of_frame[k]]
    std::vector<std::string> files;    ///< frame k's scene file
    std::size_t files_read = 0;        ///< scene files read (once each)
    std::size_t meshes_built = 0, meshes_reused = 0;
};
ShotScenes load_shot_scenes(const std::string& pattern, const std::vector<std::string>& frame_numbers,
                            const SceneReadOptions& options = {});
/// Whether `path` holds a `#` (a frame pattern).
bool is_frame_pattern(const std::string& path);
/// `path` with its last run of `#` replaced by `frame` zero-padded to the run's length.
std::string frame_path(const std::string& path, const std::string& frame);

/// Field-by-field equality of two scenes (round-trip tests); NaN equals nothing.
bool scenes_equal(const Scene& a, const Scene& b);

} // namespace clshade
