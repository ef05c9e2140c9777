// Display-referred image files (PNG, TIFF, JPEG, DPX, ...): the formats, their options
// and writer; read_image / read_image8 (io.hpp).
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "io/color.hpp"
#include "io/image_formats.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

using OIIO::TypeDesc;

namespace detail {

std::string window_text(const Window& w) {
    return std::to_string(w.width) + " x " + std::to_string(w.height) + " at (" + std::to_string(w.x) + ", " +
           std::to_string(w.y) + ")";
}

namespace {

/// Every format clshade knows how to write, by OpenImageIO's name; output_formats()
/// keeps those this OpenImageIO writes.
std::vector<OutputFormat> known_formats() {
    return {
        {"openexr", {".exr"}, {}, false, true, true},
        {"png", {".png"}, {8, 16}, false, false, true},
        {"tiff", {".tif", ".tiff"}, {8, 16}, false, true, true},
        {"jpeg", {".jpg", ".jpeg"}, {8}, true, false, false},
        {"dpx", {".dpx"}, {10, 8, 12, 16}, false, false, true},
        {"targa", {".tga"}, {8}, false, false, true},
        {"bmp", {".bmp"}, {8}, false, false, false},
        {"pnm", {".ppm"}, {8, 16}, false, false, false},
        {"webp", {".webp"}, {8}, true, false, true},
    };
}

const char* const kTiffCodecs[] = {"none", "lzw", "zip", "packbits"};

std::string joined_ints(const std::vector<int>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? (i + 1 == v.size() ? " or " : ", ") : "") + std::to_string(v[i]);
    return s;
}

int bits_of(const OutputOptions& o, const OutputFormat& f) { return o.bits ? o.bits : f.bits.at(0); }

/// The image's colour in the display window, unpremultiplied where the format stores
/// straight alpha and scaled by 2^exposure (3 floats a pixel), its alpha coded at
/// `maxcode`; pixels outside the data window 0.
struct DisplayPixels {
    std::vector<float> rgb;
    std::vector<std::uint16_t> alpha;
};

DisplayPixels display_pixels(const Image& image, const OutputOptions& o, bool straight_alpha, float maxcode) {
    const Window d = image.display_window(), w = image.data_window();
    const bool alpha = straight_alpha && !image.alpha.empty();
    const float scale = float(std::exp2(o.exposure));
    DisplayPixels p;
    p.rgb.assign(std::size_t(d.width) * std::size_t(d.height) * 3, 0.0f);
    if (alpha) p.alpha.assign(std::size_t(d.width) * std::size_t(d.height), 0);
    const int x0 = std::max(d.x, w.x), x1 = std::min(d.x + d.width, w.x + w.width);
    const int y0 = std::max(d.y, w.y), y1 = std::min(d.y + d.height, w.y + w.height);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const std::size_t i = std::size_t(y - w.y) * std::size_t(w.width) + std::size_t(x - w.x);
            const std::size_t j = std::size_t(y - d.y) * std::size_t(d.width) + std::size_t(x - d.x);
            float k = scale;
            if (alpha) { // straight alpha: unpremultiply before the encode
                const float a = image.alpha[i];
                k = a > 0 ? scale / a : 0.0f;
                p.alpha[j] = std::uint16_t(std::lround(std::clamp(a == a ? a : 0.0f, 0.0f, 1.0f) * maxcode));
            }
            for (int c = 0; c < 3; ++c) p.rgb[3 * j + std::size_t(c)] = image.rgb[3 * i + std::size_t(c)] * k;
        }
    return p;
}

/// Display values (sRGB-encoded, or through `transform`) rounded to `maxcode`, as
/// samples of type T (uint8, or float code / maxcode for OpenImageIO to store at the
/// file's bit depth), nch a pixel.
template <class T>
std::vector<T> coded(DisplayPixels& p, const DisplayTransform* transform, int nch, double maxcode) {
    const std::size_t npix = p.rgb.size() / 3;
    if (transform) transform->apply(p.rgb.data(), npix);
    std::vector<T> out(npix * std::size_t(nch));
    auto put = [&](std::size_t at, long code) {
        if constexpr (std::is_same_v<T, std::uint8_t>) out[at] = std::uint8_t(code);
        else out[at] = float(double(code) / maxcode);
    };
    for (std::size_t j = 0; j < npix; ++j) {
        for (int c = 0; c < 3; ++c) {
            const float v = p.rgb[3 * j + std::size_t(c)];
            long code;
            if (!transform && maxcode == 255.0) code = srgb_encode8(v); // docs/model.md's display form
            else if (!transform) code = std::lround(srgb_encode(v) * maxcode);
            else code = v == v ? std::lround(std::clamp(double(v), 0.0, 1.0) * maxcode) : 0;
            put(j * std::size_t(nch) + std::size_t(c), code);
        }
        if (nch == 4) put(j * 4 + 3, p.alpha[j]);
    }
    return out;
}

} // namespace

void validate_display(const OutputOptions& o, const std::string& path, const OutputFormat& f,
                      const std::vector<std::string>& layer_names, bool keeps) {
    const std::string why = "a " + f.name + " file holds one display-referred RGB" + (f.alpha ? "(A)" : "") + " image";
    if (keeps) throw ValidationError("output", path + ": --keep-channels needs an .exr output (" + why + ")");
    if (!layer_names.empty())
        throw ValidationError("output", path + ": --aov needs an .exr output (" + why + ": layers and kept channels need .exr)");
    if (o.half) throw ValidationError("half", path + ": --half needs an .exr output (" + why + ")");
    if (o.compression)
        throw ValidationError("compression", path + ": --compression needs an .exr output (or .tif, with a TIFF "
                                                    "codec; a " + f.name + " file has no codec to choose)");
    if (o.layer_model) throw ValidationError("layer_model", path + ": --layer-model needs an .exr output (" + why + ")");
    if (!o.layer_name.empty())
        throw ValidationError("layer_name", path + ": --layer-name needs an .exr output (" + why + ")");
    if (o.lossy_data) throw ValidationError("lossy_data", path + ": --lossy-data needs an .exr output (" + why + ")");
    if (o.bits && std::find(f.bits.begin(), f.bits.end(), o.bits) == f.bits.end())
        throw ValidationError("bits", path + ": --bits " + std::to_string(o.bits) + ": a " + f.name + " output takes " +
                                          joined_ints(f.bits) + " bits per channel" +
                                          (f.name == "tiff" || f.name == "png" ? " (float: write .exr)" : ""));
    if (o.quality && !f.quality)
        throw ValidationError("quality", path + ": --quality applies to .jpg (and .webp) outputs only (a " + f.name +
                                             " file is not lossy)");
    if (o.quality < 0 || o.quality > 100)
        throw ValidationError("quality", path + ": --quality must be 1 to 100, got " + std::to_string(o.quality));
    if (!o.tiff_compression.empty()) {
        if (f.name != "tiff")
            throw ValidationError("compression", path + ": --compression " + o.tiff_compression +
                                                     " needs a .tif or .exr output (a " + f.name +
                                                     " file has no codec to choose)");
        if (std::find(std::begin(kTiffCodecs), std::end(kTiffCodecs), o.tiff_compression) == std::end(kTiffCodecs))
            throw ValidationError("compression", path + ": unknown TIFF compression '" + o.tiff_compression +
                                                     "' (expected one of none, lzw, zip, packbits)");
    }
    display_transform(o, path); // the OpenColorIO config and names, checked whole
}

void write_display(const std::string& path, const Image& image, const OutputOptions& o) {
    const OutputFormat* f = output_format_of(path);
    if (!f || f->bits.empty()) throw ValidationError("output", path + ": not a display output format");
    const Window d = image.display_window();
    if (d.width > GBufferReadOptions::kDefaultMaxSide || d.height > GBufferReadOptions::kDefaultMaxSide)
        throw ValidationError("display", path + ": a display window of " + window_text(d) +
                                             " is larger than a display output may be (16384 a side)");
    const std::shared_ptr<const DisplayTransform> transform = display_transform(o, path);
    const int bits = bits_of(o, *f);
    const double maxcode = std::exp2(bits) - 1;
    const bool alpha = f->alpha && !image.alpha.empty();
    const int nch = alpha ? 4 : 3;
    DisplayPixels pixels = display_pixels(image, o, f->alpha, float(maxcode));
    OIIO::ImageSpec spec(d.width, d.height, nch, bits == 8 ? TypeDesc::UINT8 : TypeDesc::UINT16);
    if (bits != 8 && bits != 16) spec.attribute("oiio:BitsPerSample", bits);
    if (transform) spec.attribute("ImageDescription", transform->description());
    else spec.attribute("oiio:ColorSpace", "sRGB");
    // The samples are straight already: OIIO must not unpremultiply them again.
    if (alpha) spec.attribute("oiio:UnassociatedAlpha", 1);
    if (f->name == "tiff") spec.attribute("compression", o.tiff_compression.empty() ? "zip" : o.tiff_compression);
    if (f->quality) spec.attribute("compression", f->name + ":" + std::to_string(o.quality ? o.quality : 95));
    if (bits == 8) {
        const std::vector<std::uint8_t> bytes = coded<std::uint8_t>(pixels, transform.get(), nch, maxcode);
        write_image_atomic(path, spec, TypeDesc::UINT8, bytes.data());
    } else {
        const std::vector<float> values = coded<float>(pixels, transform.get(), nch, maxcode);
        write_image_atomic(path, spec, TypeDesc::FLOAT, values.data());
    }
}

} // namespace detail

const std::vector<OutputFormat>& output_formats() {
    static const std::vector<OutputFormat> formats = [] {
        const std::string have = "," + std::string(OIIO::get_string_attribute("output_format_list")) + ",";
        std::vector<OutputFormat> v;
        for (OutputFormat& f : detail::known_formats())
            if (have.find("," + f.name + ",") != std::string::npos) v.push_back(std::move(f));
        return v;
    }();
    return formats;
}

const OutputFormat* output_format_of(const std::string& path) {
    const std::string ext = detail::lower_extension(path);
    for (const OutputFormat& f : output_formats())
        if (std::find(f.extensions.begin(), f.extensions.end(), ext) != f.extensions.end()) return &f;
    return nullptr;
}

std::string output_extension_list(bool display_only) {
    std::string s;
    for (const OutputFormat& f : output_formats())
        for (const std::string& e : f.extensions)
            if (!display_only || !f.bits.empty()) s += (s.empty() ? "" : ", ") + e;
    return s;
}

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
