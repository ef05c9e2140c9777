// Output files: write_image with an OutputOptions (output.hpp), the codecs, and the
// input channels an output keeps (read natively, written again bit for bit).
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "io/exr_output.hpp"
#include "io/image_formats.hpp"
#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"
#include "io/output_names.hpp"

namespace clshade {

using detail::group_of;
using detail::joined;
using detail::kMaxPassName;
using detail::layer_names_of;
using detail::model_of;
using detail::names_of_groups;
using detail::output_groups;
using detail::result_name;

namespace {

const char* const kCompressionNames[] = {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"};

std::string compression_list() {
    std::string s;
    for (const char* n : kCompressionNames) s += (s.empty() ? "" : ", ") + std::string(n);
    return s;
}



/// `samples`: the image's RGB values (a half layer's halves; else image.rgb's).
void check_image(const std::string& path, const Image& image, const char* what, std::size_t samples) {
    if (image.width <= 0 || image.height <= 0 || samples < 3 * image.pixel_count())
        throw ValidationError(what, "cannot write an empty or inconsistent image (" + std::to_string(image.width) +
                                        " x " + std::to_string(image.height) + ") to " + path);
    if (!image.alpha.empty() && image.alpha.size() < image.pixel_count())
        throw ValidationError(what, "alpha holds " + std::to_string(image.alpha.size()) + " values for " +
                                        std::to_string(image.pixel_count()) + " pixels (writing " + path + ")");
}

std::string stops_text(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

/// A kept input's channels that lie in `group` (Nuke's layer of theirs is `group`).
std::vector<std::string> channels_in_group(const InputChannels& in, const std::string& group) {
    std::vector<std::string> v;
    for (const std::string& n : in.channel_names())
        if (group_of(n) == group) v.push_back(n);
    return v;
}

/// An EXR holds the linear values as shaded: the display outputs' options are errors.
void check_no_display_options(const OutputOptions& o, const std::string& path) {
    const std::string why = " applies to display outputs only (" + output_extension_list(true) +
                            "; an EXR holds the linear values as shaded: scale and view them in the compositor)";
    if (o.exposure != 0)
        throw ValidationError("exposure", path + ": --exposure" + why + "; got " + stops_text(o.exposure));
    const std::pair<const std::string*, const char*> named[] = {
        {&o.ocio_config, "ocio_config"}, {&o.display, "display"}, {&o.view, "view"}, {&o.look, "look"},
        {&o.input_space, "input_space"}, {&o.tiff_compression, "compression"}};
    for (const auto& [value, field] : named)
        if (!value->empty()) {
            std::string flag = std::string("--") + field;
            std::replace(flag.begin(), flag.end(), '_', '-');
            throw ValidationError(field, path + ": " + flag + " " + *value + why);
        }
    if (o.bits) throw ValidationError("bits", path + ": --bits" + why + " (EXR: float, or --half)");
    if (o.quality) throw ValidationError("quality", path + ": --quality" + why);
}

void check_layer_images(const std::string& path, const Image& image, const OutputOptions& o) {
    for (std::size_t i = 0; i < o.layers.size(); ++i) {
        const Layer& l = o.layers[i];
        const std::string field = "layers[" + std::to_string(i) + "]";
        check_image(path, l.image, field.c_str(), l.is_half() ? l.half_rgb.size() : l.image.rgb.size());
        if (l.image.width != image.width || l.image.height != image.height)
            throw ValidationError(field, "layer '" + l.name + "' is " + std::to_string(l.image.width) + " x " +
                                             std::to_string(l.image.height) + ", the image " +
                                             std::to_string(image.width) + " x " + std::to_string(image.height));
    }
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

const char* to_string(LayerModel m) noexcept { return m == LayerModel::Flat ? "flat" : "view-layer"; }

LayerModel parse_layer_model(const std::string& name) {
    if (name == "view-layer") return LayerModel::ViewLayer;
    if (name == "flat") return LayerModel::Flat;
    throw ValidationError("layer_model", "unknown layer model '" + name + "' (expected view-layer or flat)");
}

std::vector<std::string> output_channel_names(const OutputOptions& options, bool alpha,
                                              const std::vector<std::string>& layer_names) {
    return names_of_groups(output_groups(options, layer_names, bool(options.keep)), alpha);
}

void validate(const OutputOptions& o, const std::string& path, const std::vector<std::string>& layer_names,
              bool keeps_channels) {
    const OutputFormat* format = output_format_of(path);
    if (!format)
        throw ValidationError("output", path + ": unsupported image format \"" + detail::lower_extension(path) +
                                            "\" (use .exr for linear float, or a display format: " +
                                            output_extension_list(true) + ")");
    if (!std::isfinite(o.exposure) || std::fabs(o.exposure) > 64)
        throw ValidationError("exposure", "must be a number of stops in [-64, 64], got " + stops_text(o.exposure) +
                                              " (writing " + path + ")");
    // An option that applies to the other format only is an error, never ignored.
    const bool keeps = keeps_channels || o.keep;
    if (!format->bits.empty()) return detail::validate_display(o, path, *format, layer_names, keeps);
    check_no_display_options(o, path);
    if (o.lossy_data && !keeps)
        throw ValidationError("lossy_data", path + ": --lossy-data needs --keep-channels (it lets a lossy codec "
                                                   "re-encode the kept channels)");
    const bool view_layer = model_of(o) == LayerModel::ViewLayer;
    if (!o.layer_name.empty()) {
        const bool ok = o.layer_name.size() <= kMaxPassName &&
                        o.layer_name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") ==
                            std::string::npos;
        if (!ok)
            throw ValidationError("layer_name", "'" + o.layer_name + "' must be 1 to 63 letters, digits, '_' or '-' "
                                                "(writing " + path + ")");
        if (!keeps && (!view_layer || layer_names.empty()))
            throw ValidationError("layer_name", path + ": --layer-name '" + o.layer_name + "' names nothing: it is the "
                                                "result's layer with --keep-channels" +
                                                (view_layer ? " and the prefix of the split outputs' passes (--aov)" : ""));
    }
    for (std::size_t i = 0; i < layer_names.size(); ++i)
        if (layer_names[i].empty() || layer_names[i].find_first_of(" \t\n") != std::string::npos)
            throw ValidationError("layers[" + std::to_string(i) + "]", "layer name '" + layer_names[i] +
                                                                       "' must be non-empty, without spaces (writing " +
                                                                       path + ")");
    // Every output a layer of its own (what Blender and Nuke tell apart), each a valid
    // Blender pass name.
    const std::vector<std::string> groups = output_groups(o, layer_names, keeps);
    auto field = [&](std::size_t k) { return k == 0 ? std::string("layer_name") : "layers[" + std::to_string(k - 1) + "]"; };
    auto what = [&](std::size_t k) {
        return k == 0 ? "the result (--layer-name " + result_name(o) + ")" : "split output '" + layer_names[k - 1] + "'";
    };
    for (std::size_t k = 0; k < groups.size(); ++k) {
        for (std::size_t j = 0; j < k; ++j)
            if (groups[j] == groups[k])
                throw ValidationError(field(j == 0 ? 0 : k), path + ": " + what(k) + " and " + what(j) +
                                                                 " would both be written as layer " + groups[k] +
                                                                 " (choose another --layer-name, or rename the light)");
        const std::string pass = groups[k].substr(groups[k].rfind('.') + 1);
        if (view_layer && pass.size() > kMaxPassName)
            throw ValidationError(field(k), path + ": " + what(k) + " would be pass " + pass + " (" +
                                                std::to_string(pass.size()) +
                                                " characters): Blender drops a pass name longer than 63 (choose a "
                                                "shorter --layer-name, or rename the light)");
    }
    // Beside kept channels: no output in a layer the input has (`--layer-name P` would
    // merge the result into P.X P.Y P.Z).
    if (o.keep)
        for (std::size_t k = 0; k < groups.size(); ++k) {
            const std::vector<std::string> taken = channels_in_group(*o.keep, groups[k]);
            if (!taken.empty())
                throw ValidationError(field(k), path + ": " + what(k) + " would be written as layer " + groups[k] +
                                                    ", which " + o.keep->path() + " has already (" + joined(taken) +
                                                    "): choose another --layer-name");
        }
}

void validate(const OutputOptions& options, const std::string& path) {
    validate(options, path, layer_names_of(options), bool(options.keep));
}

void write_image(const std::string& path, const Image& image, const OutputOptions& options) {
    check_image(path, image, "image", image.rgb.size());
    validate(options, path);
    check_layer_images(path, image, options);
    if (detail::lower_extension(path) == ".exr") {
        if (options.keep) detail::write_exr_kept(path, image, options);
        else detail::write_exr_plain(path, image, options);
    } else {
        detail::write_display(path, image, options);
    }
}

} // namespace clshade
