// clshade/gbuffer.hpp - the per-pixel input of deferred shading.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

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
    /// 0 < c < 1 the colour passes and the normal are premultiplied by c (a renderer's
    /// pixel filter averages them): shading divides the colours by c (the normal's
    /// direction is unchanged) and multiplies the result by c. Positions are not
    /// premultiplied: they are shaded as they are (resolve_positions makes a renderer's
    /// unwritten or filtered positions so). Values above 1 count as 1; c <= 0 (or NaN)
    /// is background.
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

/// How a renderer wrote the positions of a G-buffer with alpha (docs/model.md section 9).
enum class Positions {
    /// From one sample of the pixel, unfiltered (Cycles, Arnold, RenderMan, V-Ray): taken
    /// as stored; a covered edge pixel whose sample missed holds exactly (0, 0, 0).
    Stored,
    /// Filtered like the colour passes, so premultiplied by the coverage: divided by it.
    Filtered,
};

/// What resolve_positions did.
struct PositionRepair {
    std::size_t estimated = 0; ///< covered pixels without a position, given a neighbour's
    std::size_t left_out = 0;  ///< covered pixels without a position nor a neighbour with one: background
};

/// Makes the positions of a G-buffer with alpha the points to shade (a G-buffer
/// without alpha is left as it is). Stored: a pixel that is not background, with
/// coverage below 1 and a position of exactly (0, 0, 0) (its first sample missed the
/// surface that later samples hit) takes the position of the neighbour whose normal is
/// closest to its own, among the pixels of its 3 x 3 window that are not background and
/// have a position of their own (else of its 5 x 5 window); with none, it is left out:
/// its normal is set to zero, so it is background, and its alpha is kept. Filtered:
/// every covered pixel's position is divided by its coverage min(alpha, 1) (in double,
/// saturated to float's range). read_gbuffer_exr calls it (GBufferReadOptions::positions).
PositionRepair resolve_positions(GBuffer& g, Positions positions = Positions::Stored);

/// "stored", "filtered"; parse_positions throws ValidationError("positions", ...) for
/// anything else.
const char* to_string(Positions p);
Positions parse_positions(const std::string& name);

} // namespace clshade
