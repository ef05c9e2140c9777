// clshade/image.hpp - linear HDR float RGB image and its 8-bit sRGB display form.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <clshade/aligned.hpp>
#include <clshade/window.hpp>

namespace clshade {

/// What shading does with a G-buffer's alpha (docs/model.md section 9).
enum class AlphaOutput : std::uint8_t {
    /// rgb = c I (background 0) and Image::alpha = c: an RGBA image, premultiplied.
    Premultiplied,
    /// rgb = c I + (1 - c) background, no Image::alpha: an RGB image, composited over
    /// the scene's background colour.
    Composite,
};
const char* to_string(AlphaOutput a) noexcept;

/// Linear float RGB, interleaved, row-major, y down. `rgb` holds
/// 3 * padded_pixels(width*height) floats.
struct Image {
    int width = 0;
    int height = 0;
    AlignedVector<float> rgb;
    /// Coverage per pixel (padded_pixels(width*height) floats), already multiplied into
    /// `rgb` (premultiplied, docs/model.md "Coverage"); empty: the image has no alpha.
    AlignedVector<float> alpha;
    /// The data window's origin: pixel (0, 0) of `rgb` is pixel (origin_x, origin_y)
    /// of the frame.
    int origin_x = 0;
    int origin_y = 0;
    /// The frame (display window); empty: the data window itself.
    Window display;

    Window data_window() const { return {origin_x, origin_y, width, height}; }
    Window display_window() const { return display.empty() ? data_window() : display; }

    Image() = default;
    Image(int width, int height);
    std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
    float* at(int x, int y) { return &rgb[3 * (std::size_t(y) * std::size_t(width) + std::size_t(x))]; }
    const float* at(int x, int y) const { return &rgb[3 * (std::size_t(y) * std::size_t(width) + std::size_t(x))]; }
};

/// The sRGB curve of `linear` clamped to [0, 1] (NaN: 0), before any rounding.
double srgb_encode(float linear);
/// docs/model.md's display form: clamp to [0,1], sRGB encode, round to 8 bits.
std::uint8_t srgb_encode8(float linear);
/// Interleaved 8-bit sRGB, 3 * width * height bytes, no padding.
std::vector<std::uint8_t> to_srgb8(const Image& image);

} // namespace clshade
