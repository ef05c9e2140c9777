// clshade/gbuffer.hpp - the per-pixel input of deferred shading.
#pragma once
#include <cstddef>
#include <cstdint>

#include <clshade/aligned.hpp>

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

    GBuffer() = default;
    /// Allocates all arrays (zero: background), material and coverage included
    /// when asked for.
    GBuffer(int width, int height, bool with_material = true, bool with_coverage = false);

    std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
    std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(width) + std::size_t(x); }
    bool is_background(std::size_t i) const;
    std::uint32_t material_at(std::size_t i) const { return material.empty() ? 0u : material[i]; }
};

} // namespace clshade
