#include <clshade/image.hpp>

#include <algorithm>
#include <cmath>

namespace clshade {

const char* to_string(AlphaOutput a) noexcept {
    return a == AlphaOutput::Composite ? "composite" : "premultiplied";
}

Image::Image(int w, int h) : width(w), height(h), rgb(3 * padded_pixels(pixel_count()), 0.0f) {}

double srgb_encode(float linear) {
    double c = std::clamp(double(linear), 0.0, 1.0);
    if (!(c == c)) c = 0.0;
    return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

std::uint8_t srgb_encode8(float linear) { return std::uint8_t(std::lround(srgb_encode(linear) * 255.0)); }

std::vector<std::uint8_t> to_srgb8(const Image& image) {
    // A 4096-entry table over [0,1] would be faster but not exact at the rounding
    // boundaries; display conversion is not on the shading path.
    const std::size_t n = 3 * image.pixel_count();
    std::vector<std::uint8_t> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = srgb_encode8(image.rgb[i]);
    return out;
}

} // namespace clshade
