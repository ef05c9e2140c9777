// clshade/gbuffer.hpp - the per-pixel input of deferred shading.
#pragma once
#include <cstddef>
#include <cstdint>

#include <clshade/aligned.hpp>
#include <clshade/window.hpp>

namespace clshade {

/// Structure-of-arrays G-buffer, row-major, pixel (x, y) at index y*width + x, y down.
/// Arrays hold padded_pixels(width*height) entries; the padding is background.
/// A pixel is background when `coverage` is present and <= 0 there, or when its
/// normal is exactly (0,0,0). Background values are ignored (renderers write Inf).
struct GBuffer {
    int width = 0;
    int height = 0;
    AlignedVector<float> px, py, pz; ///< world-space position P
    AlignedVector<float> nx, ny, nz; ///< normal N, any non-zero length
    AlignedVector<std::uint32_t> material; ///< index into Scene::materials; empty = all 0
    AlignedVector<float> coverage;   ///< empty = no mask; 0 = background, > 0 = shaded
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
    std::uint32_t material_at(std::size_t i) const { return material.empty() ? 0u : material[i]; }
    Window data_window() const { return {origin_x, origin_y, width, height}; }
    Window display_window() const { return display.empty() ? data_window() : display; }
};

} // namespace clshade
