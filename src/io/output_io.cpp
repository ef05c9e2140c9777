// Output files: write_image with an OutputOptions (output.hpp), the codecs, and the
// input channels an output keeps (read natively, written again bit for bit).
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include <Imath/half.h>

#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

using OIIO::TypeDesc;

namespace {

const char* const kCompressionNames[] = {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"};

std::string compression_list() {
    std::string s;
    for (const char* n : kCompressionNames) s += (s.empty() ? "" : ", ") + std::string(n);
    return s;
}

Window data_window_of(const OIIO::ImageSpec& s) { return {s.x, s.y, s.width, s.height}; }
Window display_window_of(const OIIO::ImageSpec& s) { return {s.full_x, s.full_y, s.full_width, s.full_height}; }

std::string window_text(const Window& w) {
    return std::to_string(w.width) + " x " + std::to_string(w.height) + " at (" + std::to_string(w.x) + ", " +
           std::to_string(w.y) + ")";
}

/// The per-channel formats of a spec, filled in when all channels share spec.format.
std::vector<TypeDesc> channel_formats(const OIIO::ImageSpec& s) {
    std::vector<TypeDesc> f(s.channelformats.begin(), s.channelformats.end());
    if (int(f.size()) != s.nchannels) f.assign(std::size_t(s.nchannels), s.format);
    return f;
}

/// A kept part's header as it is written again: every attribute but the codec (the
/// user's) and those the reader derives from the file itself.
void prepare_kept_spec(OIIO::ImageSpec& s, Compression c) {
    for (const char* derived : {"oiio:subimages", "openexr:chunkCount", "openexr:version"}) s.erase_attribute(derived);
    s.attribute("compression", to_string(c));
}

void check_image(const std::string& path, const Image& image, const char* what) {
    if (image.width <= 0 || image.height <= 0 || image.rgb.size() < 3 * image.pixel_count())
        throw ValidationError(what, "cannot write an empty or inconsistent image (" + std::to_string(image.width) +
                                        " x " + std::to_string(image.height) + ") to " + path);
    if (!image.alpha.empty() && image.alpha.size() < image.pixel_count())
        throw ValidationError(what, "alpha holds " + std::to_string(image.alpha.size()) + " values for " +
                                        std::to_string(image.pixel_count()) + " pixels (writing " + path + ")");
}

/// The names of the result's channels and its layers' in the order they are
/// interleaved: prefix R, G, B, (A), then each layer's R, G, B.
std::vector<std::string> result_channel_names(const Image& image, const OutputOptions& o, const std::string& prefix) {
    std::vector<std::string> names = {prefix + "R", prefix + "G", prefix + "B"};
    if (!image.alpha.empty()) names.push_back(prefix + "A");
    for (const Layer& l : o.layers)
        for (const char* c : {"R", "G", "B"}) names.push_back(l.name + "." + c);
    return names;
}

void check_layers(const std::string& path, const Image& image, const OutputOptions& o) {
    std::set<std::string> seen;
    for (std::size_t i = 0; i < o.layers.size(); ++i) {
        const Layer& l = o.layers[i];
        const std::string field = "layers[" + std::to_string(i) + "]";
        if (l.name.empty() || l.name.find_first_of(" \t\n") != std::string::npos)
            throw ValidationError(field, "layer name '" + l.name + "' must be non-empty, without spaces (writing " +
                                             path + ")");
        if (!seen.insert(l.name).second || l.name == o.layer_name)
            throw ValidationError(field, "layer name '" + l.name + "' is used twice (writing " + path + ")");
        check_image(path, l.image, field.c_str());
        if (l.image.width != image.width || l.image.height != image.height)
            throw ValidationError(field, "layer '" + l.name + "' is " + std::to_string(l.image.width) + " x " +
                                             std::to_string(l.image.height) + ", the image " +
                                             std::to_string(image.width) + " x " + std::to_string(image.height));
    }
}

/// Writes pixel i's result samples (R, G, B, A, layers) as `half` or float at dst;
/// returns the bytes written.
template <class T>
std::size_t put_result(unsigned char* dst, const Image& image, const OutputOptions& o, std::size_t i) {
    T v[4];
    for (int c = 0; c < 3; ++c) v[c] = T(image.rgb[3 * i + std::size_t(c)]);
    std::size_t n = 3;
    if (!image.alpha.empty()) v[n++] = T(image.alpha[i]);
    std::memcpy(dst, v, n * sizeof(T));
    std::size_t bytes = n * sizeof(T);
    for (const Layer& l : o.layers) {
        for (int c = 0; c < 3; ++c) v[c] = T(l.image.rgb[3 * i + std::size_t(c)]);
        std::memcpy(dst + bytes, v, 3 * sizeof(T));
        bytes += 3 * sizeof(T);
    }
    return bytes;
}

/// The result channels of every pixel, interleaved, `half` or float.
template <class T>
detail::ByteBuffer interleave_result(const Image& image, const OutputOptions& o, std::size_t nch) {
    const std::size_t npix = image.pixel_count();
    detail::ByteBuffer buf(npix * nch * sizeof(T));
    for (std::size_t i = 0; i < npix; ++i) put_result<T>(buf.data() + i * nch * sizeof(T), image, o, i);
    return buf;
}

void write_exr_plain(const std::string& path, const Image& image, const OutputOptions& o) {
    const std::vector<std::string> names = result_channel_names(image, o, "");
    const TypeDesc type = o.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    OIIO::ImageSpec spec(image.width, image.height, int(names.size()), type);
    spec.channelnames = names;
    spec.alpha_channel = image.alpha.empty() ? -1 : 3;
    spec.x = image.origin_x;
    spec.y = image.origin_y;
    const Window d = image.display_window();
    spec.full_x = d.x, spec.full_y = d.y, spec.full_width = d.width, spec.full_height = d.height;
    spec.attribute("compression", to_string(o.compression));
    if (names.size() == 3 && !o.half) { // as shaded: no copy
        detail::write_image_atomic(path, spec, TypeDesc::FLOAT, image.rgb.data());
        return;
    }
    const detail::ByteBuffer buf = o.half ? interleave_result<Imath::half>(image, o, names.size())
                                                  : interleave_result<float>(image, o, names.size());
    detail::write_image_atomic(path, spec, type, buf.data());
}

void write_exr_kept(const std::string& path, const Image& image, const OutputOptions& o) {
    const InputChannels::Data& in = o.keep->data();
    if (o.layer_name.empty() || o.layer_name.find_first_of(". \t\n") != std::string::npos)
        throw ValidationError("layer_name", "'" + o.layer_name + "' must be non-empty, without dots or spaces");
    // The part the result lines up with: the only one, or the first of the image's size.
    std::size_t target = in.parts.size();
    for (std::size_t p = 0; p < in.parts.size() && target == in.parts.size(); ++p)
        if (in.parts[p].spec.width == image.width && in.parts[p].spec.height == image.height) target = p;
    if (target == in.parts.size() || (in.parts.size() == 1 && target != 0))
        throw ValidationError("keep", path + ": the result is " + std::to_string(image.width) + " x " +
                                          std::to_string(image.height) + " but the data window of " + in.path +
                                          " is " + window_text(data_window_of(in.parts[0].spec)));
    const std::string prefix = o.layer_name + ".";
    const std::vector<std::string> names = result_channel_names(image, o, prefix);
    const TypeDesc type = o.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    const std::size_t npix = image.pixel_count(), res_bytes = names.size() * type.size();
    for (const InputChannels::Data::Part& part : in.parts)
        for (const std::string& c : part.spec.channelnames)
            for (const std::string& n : names)
                if (c == n)
                    throw ValidationError("layer_name", path + ": channel " + n + " is already in " + in.path +
                                                            " (choose another layer name)");

    if (in.parts.size() == 1) { // one part: the input's channels, then the result's
        const InputChannels::Data::Part& part = in.parts[0];
        OIIO::ImageSpec spec = part.spec;
        prepare_kept_spec(spec, o.compression);
        std::vector<TypeDesc> formats = channel_formats(spec);
        for (const std::string& n : names) {
            spec.channelnames.push_back(n);
            formats.push_back(type);
        }
        spec.nchannels = int(spec.channelnames.size());
        spec.channelformats = formats;
        const std::size_t in_bytes = part.spec.pixel_bytes(true), px_bytes = in_bytes + res_bytes;
        detail::ByteBuffer buf(npix * px_bytes);
        for (std::size_t i = 0; i < npix; ++i) {
            unsigned char* dst = buf.data() + i * px_bytes;
            std::memcpy(dst, part.pixels.data() + i * in_bytes, in_bytes);
            if (o.half) put_result<Imath::half>(dst + in_bytes, image, o, i);
            else put_result<float>(dst + in_bytes, image, o, i);
        }
        detail::write_image_atomic(path, spec, TypeDesc::UNKNOWN, buf.data());
        return;
    }

    // Several parts: every one as it was, and one more, named after the layer, with the
    // target part's windows and header attributes.
    std::vector<OIIO::ImageSpec> specs;
    std::vector<TypeDesc> formats;
    std::vector<const void*> data;
    for (const InputChannels::Data::Part& part : in.parts) {
        specs.push_back(part.spec);
        prepare_kept_spec(specs.back(), o.compression);
        if (specs.back().get_string_attribute("oiio:subimagename") == o.layer_name)
            throw ValidationError("layer_name", path + ": " + in.path + " already has a part named '" +
                                                    o.layer_name + "' (choose another layer name)");
        formats.push_back(TypeDesc::UNKNOWN);
        data.push_back(part.pixels.data());
    }
    OIIO::ImageSpec spec = in.parts[target].spec; // windows and attributes
    prepare_kept_spec(spec, o.compression);
    spec.nchannels = int(names.size());
    spec.channelnames = names;
    spec.channelformats.clear();
    spec.set_format(type);
    spec.alpha_channel = image.alpha.empty() ? -1 : 3;
    spec.z_channel = -1;
    spec.tile_width = spec.tile_height = spec.tile_depth = 0;
    spec.erase_attribute("openexr:levelmode");
    spec.erase_attribute("openexr:roundingmode");
    spec.attribute("oiio:subimagename", o.layer_name);
    spec.attribute("name", o.layer_name);
    const detail::ByteBuffer buf =
        o.half ? interleave_result<Imath::half>(image, o, names.size()) : interleave_result<float>(image, o, names.size());
    specs.push_back(spec);
    formats.push_back(type);
    data.push_back(buf.data());
    detail::write_parts_atomic(path, specs, formats, data);
}

void write_png(const std::string& path, const Image& image, const OutputOptions& o) {
    if (!o.layers.empty() || o.keep)
        throw ValidationError("output", path + ": a PNG holds one RGB(A) image: layers and kept channels need .exr");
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

} // namespace

const char* to_string(Compression c) noexcept {
    const int i = int(c);
    return i >= 0 && i < int(std::size(kCompressionNames)) ? kCompressionNames[i] : "?";
}

std::vector<Compression> all_compressions() {
    std::vector<Compression> v;
    for (int i = 0; i < int(std::size(kCompressionNames)); ++i) v.push_back(Compression(i));
    return v;
}

Compression parse_compression(const std::string& name) {
    for (Compression c : all_compressions())
        if (name == to_string(c)) return c;
    throw ValidationError("compression", "unknown OpenEXR compression '" + name + "' (expected one of " +
                                             compression_list() + ")");
}

bool is_lossless(Compression c, bool half) noexcept {
    switch (c) {
    case Compression::None: case Compression::Rle: case Compression::Zips: case Compression::Zip:
    case Compression::Piz: return true;
    case Compression::Pxr24: return half;          // float rounds to 24 bits
    case Compression::B44: case Compression::B44a: return !half; // float is stored as is
    case Compression::Dwaa: case Compression::Dwab: return false;
    }
    return false;
}

const std::string& InputChannels::path() const { return d_->path; }
int InputChannels::parts() const { return int(d_->parts.size()); }
std::vector<std::string> InputChannels::channel_names() const {
    std::vector<std::string> v;
    for (const Data::Part& p : d_->parts) v.insert(v.end(), p.spec.channelnames.begin(), p.spec.channelnames.end());
    return v;
}
Window InputChannels::data_window(int part) const { return data_window_of(d_->parts.at(std::size_t(part)).spec); }
Window InputChannels::display_window(int part) const {
    return display_window_of(d_->parts.at(std::size_t(part)).spec);
}

std::shared_ptr<const InputChannels> read_input_channels(const std::string& path) {
    auto in = detail::open_image(path, "openexr");
    auto d = std::make_shared<InputChannels::Data>();
    d->path = path;
    std::uint64_t total = 0;
    for (int s = 0; in->seek_subimage(s, 0); ++s) {
        InputChannels::Data::Part part;
        part.spec = in->spec();
        const OIIO::ImageSpec& sp = part.spec;
        if (sp.deep) throw IoError(path + ": part " + std::to_string(s) + " is a deep image (not kept)");
        total += std::uint64_t(sp.width) * std::uint64_t(sp.height);
        if (sp.width > GBufferReadOptions::kDefaultMaxSide || sp.height > GBufferReadOptions::kDefaultMaxSide ||
            total > GBufferReadOptions::kDefaultMaxPixels)
            throw IoError(path + ": the data windows (" + window_text(data_window_of(sp)) +
                          " in part " + std::to_string(s) + ") are above the limit of 16384 pixels a side and " +
                          std::to_string(GBufferReadOptions::kDefaultMaxPixels) + " pixels in all");
        part.pixels.resize(sp.image_bytes(true));
        if (!in->read_image(s, 0, 0, sp.nchannels, TypeDesc::UNKNOWN, part.pixels.data()))
            throw IoError(path + ": truncated or corrupt image: " + detail::one_line(in->geterror()));
        d->parts.push_back(std::move(part));
    }
    if (d->parts.empty()) throw IoError(path + ": no image in the file");
    return std::make_shared<const InputChannels>(std::move(d));
}

void write_image(const std::string& path, const Image& image, const OutputOptions& options) {
    check_image(path, image, "image");
    check_layers(path, image, options);
    const std::string ext = detail::lower_extension(path);
    if (ext == ".exr") {
        if (options.keep) write_exr_kept(path, image, options);
        else write_exr_plain(path, image, options);
    } else if (ext == ".png") {
        write_png(path, image, options);
    } else {
        throw ValidationError("output", path + ": unsupported image format \"" + ext +
                                            "\" (use .exr for linear float or .png for sRGB 8-bit)");
    }
}

} // namespace clshade
