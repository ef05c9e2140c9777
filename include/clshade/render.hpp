// clshade/render.hpp - whole scenes (meshes + camera + lights) at a shading frequency.
#pragma once
#include <vector>

#include <clshade/camera.hpp>
#include <clshade/engine.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/mesh.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// A scene to rasterize: the lighting, world-space meshes, a camera and the image size.
struct RenderScene {
    Scene scene;
    std::vector<Mesh> meshes; ///< world space (apply transforms before, see shapes.hpp)
    Camera camera;
    int width = 640;
    int height = 480;
};

enum class ShadingFrequency { Flat, Gouraud, Phong };
const char* to_string(ShadingFrequency f) noexcept;
ShadingFrequency parse_shading_frequency(const std::string& name); ///< "flat", "gouraud", "phong"

struct RenderOptions {
    ShadingFrequency frequency = ShadingFrequency::Phong;
    bool perspective_correct_colors = false; ///< Gouraud: interpolate colours perspective-correct
    bool cull_backfaces = false;
    /// The meshes are occluders (docs/model.md section 7): they shadow every light that
    /// has shadows on, besides the scene's own `occluders`.
    bool mesh_shadows = true;
    ShadeOptions shade;
};

/// Rasterizes and shades. Phong: G-buffer then the deferred kernel; Gouraud: per-vertex
/// kernel, colours interpolated; Flat: per-facet kernel at centroids. When `gbuffer_out`
/// is given it receives the G-buffer the rasterizer built (all frequencies). `stats`, if
/// given, receives the shading statistics (Gouraud and flat: kernel_ms, build_ms and
/// invalid_pixels summed over the meshes, cache_hit if every mesh hit, the rest from the last).
Image render(Engine& engine, const RenderScene& scene, const RenderOptions& options = {},
             GBuffer* gbuffer_out = nullptr, ShadeStats* stats = nullptr);

} // namespace clshade
