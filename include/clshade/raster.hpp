// clshade/raster.hpp - the deterministic host rasterizer behind every shading frequency.
//
// Pipeline: world-space triangles -> clip space (Camera::clipFromWorld) -> clipping in
// homogeneous clip space against the near and far planes and a guard band (triangles
// crossing a plane are cut, never dropped) -> snapping to 1/256 pixel -> coverage by
// exact 64-bit integer edge functions with the top-left fill rule -> depth test.
//
// Conventions: pixel (x, y) has its centre at (x + 0.5, y + 0.5), y down (row 0 is the
// top of the image); pixel arrays are row-major, index y*width + x, padded as in
// aligned.hpp. A triangle is front-facing when its vertices are counter-clockwise on
// screen (Mesh's winding). Shared edges are covered exactly once: a watertight mesh
// has no cracks and no double hits.
//
// Attributes are interpolated with the exact perspective-correct barycentrics of the
// original (unclipped, unsnapped) triangle at the pixel centre, so the world position
// written for a pixel is the intersection of the pixel-centre ray with the triangle's
// plane. The classic screen-space (affine) Gouraud interpolation uses the snapped
// clipped triangle instead, as fixed-function hardware did.
//
// Depth test: strictly nearer wins, so of two coincident surfaces the one submitted
// first stays. Results are bit-identical for every thread count.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include <clshade/aligned.hpp>
#include <clshade/camera.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/mesh.hpp>

namespace clshade {

/// Throws ValidationError ("camera.fov_y", ...) for a camera outside its documented
/// ranges: non-finite vectors, target == position, up parallel to the view direction,
/// near <= 0, far <= near, fov_y outside (0, 180), ortho_height <= 0.
/// (Implemented with the matrices in camera.cpp; would belong in camera.hpp.)
void validate(const Camera& camera);

/// The largest width and height the rasterizer accepts (fixed-point range).
inline constexpr int kMaxRasterSize = 32768;

/// Triangle id of a pixel that no triangle covers.
inline constexpr std::uint32_t kNoTriangle = 0xFFFFFFFFu;

struct RasterOptions {
    /// Drop back faces (clockwise on screen) instead of rasterizing them.
    bool cull_backfaces = false;
    /// Worker threads including the caller; 0: one per hardware thread for images of
    /// 256x256 pixels and more, else 1. The result does not depend on it.
    int threads = 0;
    /// G-buffer positions on the triangle's curved patch (terminator_point) instead of
    /// its plane, so that a coarse smooth mesh does not shadow itself where its
    /// interpolated normal still faces the light (the shadow terminator). Only for
    /// meshes with vertex normals; normals, coverage and materials are unchanged.
    bool terminator_offset = false;
};

/// Hanika's shadow-terminator point ("Hacking the Shadow Terminator", Ray Tracing Gems
/// II, 2021): P = sum b_i v_i on a triangle with vertices v_i and vertex normals n_i
/// (any non-zero length) lifted onto the curved patch,
/// p' = P + sum_i b_i max(0, (v_i - P) . n_i / |n_i|) n_i / |n_i|.
/// A zero or non-finite normal gives P.
glm::dvec3 terminator_point(const glm::dvec3& P, const std::array<double, 3>& b,
                            const std::array<glm::dvec3, 3>& v, const std::array<glm::dvec3, 3>& normals);

enum class ColorInterpolation {
    ScreenSpace,        ///< affine in screen space: classic Gouraud (perspective-"wrong")
    PerspectiveCorrect, ///< barycentrics / w, like every other attribute
};

/// One rasterized frame: the visible triangle at every pixel (a visibility buffer),
/// from which G-buffers and colour images are resolved. Rasterize once, resolve any
/// number of times.
///
/// The frame refers to `meshes` (it does not copy them): they must outlive the frame
/// and stay unchanged while it is used.
class RasterFrame {
public:
    /// Throws ValidationError for an invalid camera, a size outside
    /// [1, kMaxRasterSize], or a mesh with out-of-range indices or a normals array
    /// that is neither empty nor one per position.
    RasterFrame(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height,
                const RasterOptions& options = {});
    ~RasterFrame();
    RasterFrame(RasterFrame&&) noexcept;
    RasterFrame& operator=(RasterFrame&&) noexcept;
    RasterFrame(const RasterFrame&) = delete;
    RasterFrame& operator=(const RasterFrame&) = delete;

    int width() const;
    int height() const;

    /// Per pixel (padded_pixels(width*height) entries): the visible triangle as a global
    /// index over all meshes in order (mesh 0's triangles first, then mesh 1's, ...),
    /// kNoTriangle for background and padding.
    const AlignedVector<std::uint32_t>& triangle_ids() const;
    /// First global triangle index of each mesh (size meshes.size() + 1).
    const std::vector<std::uint32_t>& mesh_triangle_offsets() const;
    /// Number of pixels some triangle covers.
    std::size_t covered_pixels() const;

    /// G-buffer with material and coverage: world-space position and interpolated
    /// normal (not renormalised; the facet normal where the mesh has no normals or they
    /// cancel), the triangle's material, coverage 1. Background: coverage 0, normal
    /// exactly 0, position +Inf, material 0.
    GBuffer gbuffer() const;

    /// The G-buffer of a frame rasterized at `samples` times the image size per edge
    /// (an n x n supersampled frame; width and height multiples of n), resolved with a
    /// box filter into (width / n) x (height / n) pixels with alpha (docs/model.md,
    /// coverage): alpha = the covered fraction of the n^2 samples; the normal the mean
    /// of the samples' unit normals, background samples counting as zero (premultiplied
    /// by alpha); position and material unfiltered, from one sample: the covered sample
    /// nearest the pixel centre (ties in scanline order; with odd n the centre sample is
    /// the pixel centre). Positions are never divided by alpha. Uncovered pixels: alpha
    /// 0, normal 0, position +Inf, material 0. No coverage mask plane.
    GBuffer resolve_gbuffer(int samples) const;

    /// Gouraud: `colors[m]` holds 3 floats (linear RGB) per vertex of mesh m, as
    /// Engine::shade_vertices returns; interpolated (as a convex combination) at every
    /// covered pixel. Other pixels get `background`. Throws ValidationError on a size
    /// mismatch.
    Image vertex_colors(const std::vector<std::vector<float>>& colors, ColorInterpolation mode,
                        const glm::dvec3& background) const;

    /// Flat: `colors[m]` holds 3 floats per triangle of mesh m, as Engine::shade_facets
    /// returns; each covered pixel gets its triangle's colour, others `background`.
    Image facet_colors(const std::vector<std::vector<float>>& colors,
                       const glm::dvec3& background) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// One-call forms of RasterFrame. `triangle_ids`, when given, receives
/// RasterFrame::triangle_ids().
GBuffer rasterize_gbuffer(const std::vector<Mesh>& meshes, const Camera& camera, int width,
                          int height, const RasterOptions& options = {},
                          AlignedVector<std::uint32_t>* triangle_ids = nullptr);
Image rasterize_vertex_colors(const std::vector<Mesh>& meshes,
                              const std::vector<std::vector<float>>& vertex_colors,
                              const Camera& camera, int width, int height,
                              ColorInterpolation mode, const glm::dvec3& background,
                              const RasterOptions& options = {});
Image rasterize_facet_colors(const std::vector<Mesh>& meshes,
                             const std::vector<std::vector<float>>& triangle_colors,
                             const Camera& camera, int width, int height,
                             const glm::dvec3& background, const RasterOptions& options = {});

/// Diagnostic for the fill rule: how many triangles cover each pixel centre, with no
/// depth test (padded_pixels(width*height) entries, padding 0). A closed convex mesh
/// gives 2 inside its silhouette (1 with back-face culling) and 0 outside.
AlignedVector<std::uint32_t> fragment_counts(const std::vector<Mesh>& meshes,
                                             const Camera& camera, int width, int height,
                                             const RasterOptions& options = {});

} // namespace clshade
