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

#include <Imath/half.h>

#include "io/image_formats.hpp"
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

constexpr std::size_t kMaxPassName = 63; // Blender drops a pass whose name is longer

LayerModel model_of(const OutputOptions& o) { return o.layer_model.value_or(LayerModel::ViewLayer); }
Compression codec_of(const OutputOptions& o) { return o.compression.value_or(Compression::Zip); }

/// The result's pass (view-layer model) or layer (flat model).
std::string result_name(const OutputOptions& o) {
    if (!o.layer_name.empty()) return o.layer_name;
    return model_of(o) == LayerModel::ViewLayer ? "Relit" : "relit";
}

/// A layer's pass in the view-layer model, after the result's name and '_':
/// "light.key" -> "key", "diffuse" -> "diffuse", any other dot -> '_'.
std::string pass_of(const std::string& layer) {
    std::string p = layer.rfind("light.", 0) == 0 && layer.size() > 6 ? layer.substr(6) : layer;
    std::replace(p.begin(), p.end(), '.', '_');
    return p;
}

/// What a channel name is before its last dot: its layer as Nuke and OpenImageIO see it
/// (`ViewLayer.Position` for `ViewLayer.Position.X`), "" for a name without a dot.
std::string group_of(const std::string& name) {
    const std::size_t dot = name.rfind('.');
    return dot == std::string::npos ? "" : name.substr(0, dot);
}

std::string joined(const std::vector<std::string>& v, std::size_t most = 8) {
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < most; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > most) s += ", ... (" + std::to_string(v.size()) + " in all)";
    return s;
}

/// The view layer the result's passes go into beside kept channels: the one given, or
/// the one layer of the kept input that holds a position (`<view>.Position.X`, `<view>.P.X`).
std::string view_layer_of(const OutputOptions& o) {
    if (o.view_layer) return *o.view_layer;
    if (!o.keep) return "";
    std::vector<std::string> found;
    for (const std::string& name : o.keep->channel_names()) {
        const std::string g = group_of(name);
        const std::size_t dot = g.rfind('.');
        const std::string pass = dot == std::string::npos ? g : g.substr(dot + 1);
        if (pass != "Position" && pass != "P") continue;
        const std::string layer = dot == std::string::npos ? "" : g.substr(0, dot);
        if (std::find(found.begin(), found.end(), layer) == found.end()) found.push_back(layer);
    }
    if (found.size() > 1) {
        for (std::string& l : found) l = l.empty() ? "(no layer)" : l;
        throw ValidationError("view_layer", o.keep->path() + " holds a position in " + std::to_string(found.size()) +
                                                " layers (" + joined(found) +
                                                "): name the view layer the result belongs to (view_layer)");
    }
    return found.empty() ? "" : found[0];
}

/// The groups (what is before the channel's last dot) the result and each layer are
/// written as: [0] the result ("" for R G B A), then one per layer.
std::vector<std::string> output_groups(const OutputOptions& o, const std::vector<std::string>& layers, bool kept) {
    std::vector<std::string> g;
    if (model_of(o) == LayerModel::ViewLayer) {
        const std::string view = kept ? view_layer_of(o) : "";
        const std::string v = view.empty() ? "" : view + ".", base = result_name(o);
        g.push_back(kept ? v + base : "");
        for (const std::string& l : layers) g.push_back(v + base + "_" + pass_of(l));
    } else {
        g.push_back(kept ? result_name(o) : "");
        for (const std::string& l : layers) g.push_back(l);
    }
    return g;
}

/// Channel names from output_groups: the result's R, G, B (A), then each layer's R, G, B.
std::vector<std::string> names_of_groups(const std::vector<std::string>& groups, bool alpha) {
    std::vector<std::string> names;
    const std::string p = groups[0].empty() ? "" : groups[0] + ".";
    for (const char* c : {"R", "G", "B"}) names.push_back(p + c);
    if (alpha) names.push_back(p + "A");
    for (std::size_t k = 1; k < groups.size(); ++k)
        for (const char* c : {"R", "G", "B"}) names.push_back(groups[k] + "." + c);
    return names;
}

std::vector<std::string> layer_names_of(const OutputOptions& o) {
    std::vector<std::string> v;
    for (const Layer& l : o.layers) v.push_back(l.name);
    return v;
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
    const std::vector<std::string> names =
        names_of_groups(output_groups(o, layer_names_of(o), false), !image.alpha.empty());
    const TypeDesc type = o.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    OIIO::ImageSpec spec(image.width, image.height, int(names.size()), type);
    if (o.header) // the input's header attributes first: what follows is this file's own
        for (const OIIO::ParamValue& p : o.header->data().attributes) spec.extra_attribs.add_or_replace(p);
    spec.channelnames = names;
    spec.alpha_channel = image.alpha.empty() ? -1 : 3;
    spec.x = image.origin_x;
    spec.y = image.origin_y;
    const Window d = image.display_window();
    spec.full_x = d.x, spec.full_y = d.y, spec.full_width = d.width, spec.full_height = d.height;
    spec.attribute("compression", to_string(codec_of(o)));
    if (names.size() == 3 && !o.half) { // as shaded: no copy
        detail::write_image_atomic(path, spec, TypeDesc::FLOAT, image.rgb.data());
        return;
    }
    const detail::ByteBuffer buf = o.half ? interleave_result<Imath::half>(image, o, names.size())
                                                  : interleave_result<float>(image, o, names.size());
    detail::write_image_atomic(path, spec, type, buf.data());
}

/// Whether `codec` keeps every channel of `spec` bit for bit.
bool keeps_every_bit(Compression codec, const OIIO::ImageSpec& spec) {
    for (const TypeDesc& f : channel_formats(spec))
        if (!is_lossless(codec, f.basetype == TypeDesc::HALF)) return false;
    return true;
}

void write_exr_kept(const std::string& path, const Image& image, const OutputOptions& o) {
    const InputChannels::Data& in = o.keep->data();
    // The part the result lines up with: the only one, or the first of the image's size.
    std::size_t target = in.parts.size();
    for (std::size_t p = 0; p < in.parts.size() && target == in.parts.size(); ++p)
        if (in.parts[p].spec.width == image.width && in.parts[p].spec.height == image.height) target = p;
    if (target == in.parts.size() || (in.parts.size() == 1 && target != 0))
        throw ValidationError("keep", path + ": the result is " + std::to_string(image.width) + " x " +
                                          std::to_string(image.height) + " but the data window of " + in.path +
                                          " is " + detail::window_text(detail::data_window_of(in.parts[0].spec)));
    const Compression codec = codec_of(o);
    const std::vector<std::string> groups = output_groups(o, layer_names_of(o), true);
    const std::vector<std::string> names = names_of_groups(groups, !image.alpha.empty());
    const TypeDesc type = o.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    const std::size_t npix = image.pixel_count(), res_bytes = names.size() * type.size();
    // Kept channels are not re-encoded lossily unless asked: a part the codec would
    // change is written with zip, and the result goes to a part of its own.
    std::vector<Compression> kept_codec;
    for (const InputChannels::Data::Part& part : in.parts)
        kept_codec.push_back(o.lossy_data || keeps_every_bit(codec, part.spec) ? codec : Compression::Zip);

    if (in.parts.size() == 1 && kept_codec[0] == codec) { // one part: the input's channels, then the result's
        const InputChannels::Data::Part& part = in.parts[0];
        OIIO::ImageSpec spec = part.spec;
        prepare_kept_spec(spec, codec);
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

    // Several parts: every one as it was, and one more for the result, named after its
    // layer (`ViewLayer.Relit`, `relit`), with the target part's windows and header
    // attributes. A single-part input's part is named after its view layer ("input"
    // without one).
    const std::string result_part = groups[0];
    std::vector<OIIO::ImageSpec> specs;
    std::vector<TypeDesc> formats;
    std::vector<const void*> data;
    for (std::size_t p = 0; p < in.parts.size(); ++p) {
        specs.push_back(in.parts[p].spec);
        OIIO::ImageSpec& s = specs.back();
        prepare_kept_spec(s, kept_codec[p]);
        std::string name = s.get_string_attribute("oiio:subimagename");
        if (name.empty() && in.parts.size() == 1) {
            const std::string view = view_layer_of(o);
            name = view.empty() || view == result_part ? "input" : view;
            s.attribute("oiio:subimagename", name);
            s.attribute("name", name);
        }
        if (name == result_part)
            throw ValidationError("layer_name", path + ": " + in.path + " already has a part named '" + result_part +
                                                    "' (choose another --layer-name)");
        formats.push_back(TypeDesc::UNKNOWN);
        data.push_back(in.parts[p].pixels.data());
    }
    OIIO::ImageSpec spec = in.parts[target].spec; // windows and attributes
    prepare_kept_spec(spec, codec);
    spec.nchannels = int(names.size());
    spec.channelnames = names;
    spec.channelformats.clear();
    spec.set_format(type);
    spec.alpha_channel = image.alpha.empty() ? -1 : 3;
    spec.z_channel = -1;
    spec.tile_width = spec.tile_height = spec.tile_depth = 0;
    spec.erase_attribute("openexr:levelmode");
    spec.erase_attribute("openexr:roundingmode");
    spec.attribute("oiio:subimagename", result_part);
    spec.attribute("name", result_part);
    const detail::ByteBuffer buf =
        o.half ? interleave_result<Imath::half>(image, o, names.size()) : interleave_result<float>(image, o, names.size());
    specs.push_back(spec);
    formats.push_back(type);
    data.push_back(buf.data());
    detail::write_parts_atomic(path, specs, formats, data);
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
    check_image(path, image, "image");
    validate(options, path);
    check_layer_images(path, image, options);
    if (detail::lower_extension(path) == ".exr") {
        if (options.keep) write_exr_kept(path, image, options);
        else write_exr_plain(path, image, options);
    } else {
        detail::write_display(path, image, options);
    }
}

} // namespace clshade
