// clshade/gbuffer.hpp - the per-pixel input of deferred shading.
#pragma once
#include <cstddef>
#include <cstdint>

#include <clshade/aligned.hpp>
#include <clshade/window.hpp>

namespace clshade {

/// Structure-of-arrays G-buffer, row-major, pixel (x, y) at index y*width + x, y down.
/// Arrays hold padded_pixels(width*height) entries; the padding is background.
/// A pixel is background when `alpha` is present and not > 0 there, when `coverage`
/// (a mask) is present and <= 0 there, or when its normal is exactly (0,0,0).
/// Background values are ignored (renderers write Inf, lossy codecs leave noise).
struct GBuffer {
    int width = 0;
    int height = 0;
    AlignedVector<float> px, py, pz; ///< world-space position P
    AlignedVector<float> nx, ny, nz; ///< normal N, any non-zero length
    AlignedVector<std::uint32_t> material; ///< index into Scene::materials; empty = all 0
    AlignedVector<float> coverage;   ///< a mask; empty = no mask; 0 = background, > 0 = shaded in full
    /// Alpha: the pixel's coverage c (docs/model.md section 9); empty = none. Where
    /// 0 < c < 1 the position and colour passes are premultiplied by c (a renderer's
    /// pixel filter): shading divides them by c and multiplies the result by c. Values
    /// above 1 count as 1; c <= 0 (or NaN) is background.
    AlignedVector<float> alpha;
    /// Per-pixel diffuse and specular colours (kd, ks; premultiplied by alpha where
    /// there is alpha); each triple empty = the indexed material's. ka follows a
    /// per-pixel kd where the material says so (Material::ka_follows_kd).
    AlignedVector<float> kd_r, kd_g, kd_b;
    AlignedVector<float> ks_r, ks_g, ks_b;
    /// Where the pixels lie in the frame, as Image's (the reader keeps the file's data
    /// and display windows; shading carries them to the image).
    int origin_x = 0;
    int origin_y = 0;
    Window display; ///< empty: the data window itself

    GBuffer() = default;
    /// Allocates all arrays (zero: background), material and coverage included
    /// when asked for.
    GBuffer(int width, int height, bool with_material = true, bool with_coverage = false);

    std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
    std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(width) + std::size_t(x); }
    bool is_background(std::size_t i) const;
    bool has_alpha() const { return !alpha.empty(); }
    bool has_kd() const { return !kd_r.empty(); }
    bool has_ks() const { return !ks_r.empty(); }
    /// The coverage c of pixel i: min(alpha, 1) (1 without alpha).
    float coverage_at(std::size_t i) const { return alpha.empty() ? 1.0f : (alpha[i] < 1.0f ? alpha[i] : 1.0f); }
    /// Allocates the alpha plane (0: background) and, when asked, the colour planes (0).
    void add_alpha();
    void add_kd();
    void add_ks();
    std::uint32_t material_at(std::size_t i) const { return material.empty() ? 0u : material[i]; }
    Window data_window() const { return {origin_x, origin_y, width, height}; }
    Window display_window() const { return display.empty() ? data_window() : display; }
};

} // namespace clshade
