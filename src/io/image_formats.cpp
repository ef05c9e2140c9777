// Display-referred image files: the PNG writer, and read_image / read_image8 (io.hpp).
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "io/image_formats.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

using OIIO::TypeDesc;

namespace detail {

std::string window_text(const Window& w) {
    return std::to_string(w.width) + " x " + std::to_string(w.height) + " at (" + std::to_string(w.x) + ", " +
           std::to_string(w.y) + ")";
}

void write_png(const std::string& path, const Image& image, const OutputOptions& o) {
    const Window d = image.display_window(), w = image.data_window();
    if (d.width > GBufferReadOptions::kDefaultMaxSide || d.height > GBufferReadOptions::kDefaultMaxSide)
        throw ValidationError("display", path + ": a display window of " + window_text(d) +
                                             " is larger than a PNG preview may be (16384 a side)");
    const bool alpha = !image.alpha.empty();
    const int nch = alpha ? 4 : 3;
    const float scale = float(std::exp2(o.exposure));
    std::vector<std::uint8_t> bytes(std::size_t(d.width) * std::size_t(d.height) * std::size_t(nch), 0);
    // Pixels outside the data window stay 0: transparent with alpha, black without.
    const int x0 = std::max(d.x, w.x), x1 = std::min(d.x + d.width, w.x + w.width);
    const int y0 = std::max(d.y, w.y), y1 = std::min(d.y + d.height, w.y + w.height);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const std::size_t i = std::size_t(y - w.y) * std::size_t(w.width) + std::size_t(x - w.x);
            std::uint8_t* dst = &bytes[(std::size_t(y - d.y) * std::size_t(d.width) + std::size_t(x - d.x)) * std::size_t(nch)];
            float k = scale;
            if (alpha) { // PNG stores straight alpha: unpremultiply before the encode
                const float a = image.alpha[i];
                k = a > 0 ? scale / a : 0.0f;
                dst[3] = std::uint8_t(std::lround(std::clamp(a == a ? a : 0.0f, 0.0f, 1.0f) * 255.0f));
            }
            for (int c = 0; c < 3; ++c) dst[c] = srgb_encode8(image.rgb[3 * i + std::size_t(c)] * k);
        }
    OIIO::ImageSpec spec(d.width, d.height, nch, TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    // The bytes are straight already: OIIO must not unpremultiply them again.
    if (alpha) spec.attribute("oiio:UnassociatedAlpha", 1);
    detail::write_image_atomic(path, spec, TypeDesc::UINT8, bytes.data());
}

} // namespace detail

namespace {

/// The indices of R, G, B (by name, else the first channels; grey replicated).
void rgb_channels(const OIIO::ImageSpec& spec, int idx[3]) {
    int r = spec.channelindex("R"), g = spec.channelindex("G"), b = spec.channelindex("B");
    if (r >= 0 && g >= 0 && b >= 0) {
        idx[0] = r, idx[1] = g, idx[2] = b;
        return;
    }
    for (int c = 0; c < 3; ++c) idx[c] = spec.nchannels >= 3 ? c : 0;
}

double srgb_decode(double s) {
    return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

} // namespace

Image read_image(const std::string& path) {
    auto in = detail::open_image(path);
    const OIIO::ImageSpec spec = in->spec();
    std::vector<float> pixels(std::size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()))
        throw IoError(path + ": truncated or corrupt image: " + detail::one_line(in->geterror()));
    const bool encoded = !spec.format.is_floating_point();
    Image img(spec.width, spec.height);
    int idx[3];
    rgb_channels(spec, idx);
    for (std::size_t i = 0; i < img.pixel_count(); ++i)
        for (int c = 0; c < 3; ++c) {
            float v = pixels[i * spec.nchannels + idx[c]];
            img.rgb[3 * i + c] = encoded ? float(srgb_decode(v)) : v;
        }
    return img;
}

std::vector<std::uint8_t> read_image8(const std::string& path, int& width, int& height) {
    auto in = detail::open_image(path);
    const OIIO::ImageSpec spec = in->spec();
    if (spec.format != OIIO::TypeDesc::UINT8)
        throw IoError(path + ": not an 8-bit image (" + std::string(spec.format.c_str()) + ")");
    std::vector<std::uint8_t> pixels(std::size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data()))
        throw IoError(path + ": truncated or corrupt image: " + detail::one_line(in->geterror()));
    width = spec.width;
    height = spec.height;
    int idx[3];
    rgb_channels(spec, idx);
    std::vector<std::uint8_t> rgb(std::size_t(width) * height * 3);
    for (std::size_t i = 0; i < std::size_t(width) * height; ++i)
        for (int c = 0; c < 3; ++c) rgb[3 * i + c] = pixels[i * spec.nchannels + idx[c]];
    return rgb;
}

} // namespace clshade
