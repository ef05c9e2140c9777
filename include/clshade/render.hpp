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

/// RenderOptions::samples' default: 3 x 3 per pixel, clean edges at 960 x 540 in a
/// fraction of a second (docs/picture.md).
inline constexpr int kDefaultRenderSamples = 3;
inline constexpr int kMaxRenderSamples = 16;
/// The largest width or height `clshade render` and Python's RenderScene take.
inline constexpr int kMaxRenderSize = 16384;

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
    /// Anti-aliasing: samples per pixel edge, n x n per pixel on a regular grid, in
    /// [1, 16]. Phong: the G-buffer is resolved from the n x n supersampled frame with
    /// coverage (RasterFrame::resolve_gbuffer: box-filtered normals, positions and
    /// materials from the sample nearest the pixel centre) and shaded once per pixel by
    /// the coverage path; Gouraud and flat: the interpolated colours of every sample
    /// averaged. 1: one sample at the pixel centre, no alpha (the G-buffer as before).
    int samples = kDefaultRenderSamples;
    /// Phong: positions on the meshes' curved patches (RasterOptions::terminator_offset),
    /// so coarse smooth meshes do not shadow themselves near the terminator.
    bool terminator_offset = true;
    /// Phong with samples > 1: true composites the edges over the scene's background
    /// (an opaque RGB image, what PNG and the figures want); false returns the
    /// premultiplied RGBA image (Image::alpha). Overrides shade.alpha.
    bool opaque = true;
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
