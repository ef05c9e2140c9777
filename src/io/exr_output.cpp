// Writing the result and its layers to an OpenEXR file (exr_output.hpp).
#include "io/exr_output.hpp"

#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <cstring>
#include <vector>

#include <Imath/half.h>

#include "io/image_formats.hpp"
#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"
#include "io/output_names.hpp"

namespace clshade::detail {

using OIIO::TypeDesc;

namespace {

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

/// A layer's sample `at` (an index into its interleaved RGB) as T: a half layer's bits
/// as they are for half, its exact float otherwise; a float layer's value converted.
template <class T>
T layer_sample(const Layer& l, std::size_t at) {
    if (!l.is_half()) return T(l.image.rgb[at]);
    Imath::half h;
    h.setBits(l.half_rgb[at]);
    return T(h);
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
        for (int c = 0; c < 3; ++c) v[c] = layer_sample<T>(l, 3 * i + std::size_t(c));
        std::memcpy(dst + bytes, v, 3 * sizeof(T));
        bytes += 3 * sizeof(T);
    }
    return bytes;
}

/// The result channels of every pixel, interleaved, `half` or float.
template <class T>
ByteBuffer interleave_result(const Image& image, const OutputOptions& o, std::size_t nch) {
    const std::size_t npix = image.pixel_count();
    ByteBuffer buf(npix * nch * sizeof(T));
    for (std::size_t i = 0; i < npix; ++i) put_result<T>(buf.data() + i * nch * sizeof(T), image, o, i);
    return buf;
}

ByteBuffer interleave_result(const Image& image, const OutputOptions& o, std::size_t nch) {
    return o.half ? interleave_result<Imath::half>(image, o, nch) : interleave_result<float>(image, o, nch);
}

/// Whether `codec` keeps every channel of `spec` bit for bit.
bool keeps_every_bit(Compression codec, const OIIO::ImageSpec& spec) {
    for (const TypeDesc& f : channel_formats(spec))
        if (!is_lossless(codec, f.basetype == TypeDesc::HALF)) return false;
    return true;
}

/// The kept part the result lines up with: the only one, or the first of the image's size.
std::size_t target_part(const std::string& path, const Image& image, const InputChannels::Data& in) {
    std::size_t target = in.parts.size();
    for (std::size_t p = 0; p < in.parts.size() && target == in.parts.size(); ++p)
        if (in.parts[p].spec.width == image.width && in.parts[p].spec.height == image.height) target = p;
    if (target == in.parts.size() || (in.parts.size() == 1 && target != 0))
        throw ValidationError("keep", path + ": the result is " + std::to_string(image.width) + " x " +
                                          std::to_string(image.height) + " but the data window of " + in.path +
                                          " is " + window_text(data_window_of(in.parts[0].spec)));
    return target;
}

/// One part: the input's channels, then the result's (`names`), pixel by pixel.
void write_kept_one_part(const std::string& path, const Image& image, const OutputOptions& o,
                         const std::vector<std::string>& names) {
    const InputChannels::Data::Part& part = o.keep->data().parts[0];
    const TypeDesc type = o.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    OIIO::ImageSpec spec = part.spec;
    prepare_kept_spec(spec, codec_of(o));
    std::vector<TypeDesc> formats = channel_formats(spec);
    for (const std::string& n : names) {
        spec.channelnames.push_back(n);
        formats.push_back(type);
    }
    spec.nchannels = int(spec.channelnames.size());
    spec.channelformats = formats;
    const std::size_t npix = image.pixel_count(), in_bytes = part.spec.pixel_bytes(true);
    const std::size_t px_bytes = in_bytes + names.size() * type.size();
    ByteBuffer buf(npix * px_bytes);
    for (std::size_t i = 0; i < npix; ++i) {
        unsigned char* dst = buf.data() + i * px_bytes;
        std::memcpy(dst, part.pixels.data() + i * in_bytes, in_bytes);
        if (o.half) put_result<Imath::half>(dst + in_bytes, image, o, i);
        else put_result<float>(dst + in_bytes, image, o, i);
    }
    write_image_atomic(path, spec, TypeDesc::UNKNOWN, buf.data());
}

/// The result's own part, named `name` (its group), with the target part's windows and
/// header attributes.
OIIO::ImageSpec result_part_spec(const OIIO::ImageSpec& target, const OutputOptions& o, const Image& image,
                                 const std::vector<std::string>& names, const std::string& name) {
    OIIO::ImageSpec spec = target; // windows and attributes
    prepare_kept_spec(spec, codec_of(o));
    spec.nchannels = int(names.size());
    spec.channelnames = names;
    spec.channelformats.clear();
    spec.set_format(o.half ? TypeDesc::HALF : TypeDesc::FLOAT);
    spec.alpha_channel = image.alpha.empty() ? -1 : 3;
    spec.z_channel = -1;
    spec.tile_width = spec.tile_height = spec.tile_depth = 0;
    spec.erase_attribute("openexr:levelmode");
    spec.erase_attribute("openexr:roundingmode");
    spec.attribute("oiio:subimagename", name);
    spec.attribute("name", name);
    return spec;
}

/// Several parts: every one as it was (its codec `kept_codec[p]`), and one more for the
/// result, named after its layer (`ViewLayer.Relit`, `relit`). A single-part input's
/// part is named after its view layer ("input" without one).
void write_kept_parts(const std::string& path, const Image& image, const OutputOptions& o,
                      const std::vector<std::string>& groups, const std::vector<Compression>& kept_codec,
                      std::size_t target) {
    const InputChannels::Data& in = o.keep->data();
    const std::string& result_part = groups[0];
    const std::vector<std::string> names = names_of_groups(groups, !image.alpha.empty());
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
    const ByteBuffer buf = interleave_result(image, o, names.size());
    specs.push_back(result_part_spec(in.parts[target].spec, o, image, names, result_part));
    formats.push_back(o.half ? TypeDesc::HALF : TypeDesc::FLOAT);
    data.push_back(buf.data());
    write_parts_atomic(path, specs, formats, data);
}

} // namespace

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
        write_image_atomic(path, spec, TypeDesc::FLOAT, image.rgb.data());
        return;
    }
    const ByteBuffer buf = interleave_result(image, o, names.size());
    write_image_atomic(path, spec, type, buf.data());
}

void write_exr_kept(const std::string& path, const Image& image, const OutputOptions& o) {
    const InputChannels::Data& in = o.keep->data();
    const std::size_t target = target_part(path, image, in);
    const Compression codec = codec_of(o);
    const std::vector<std::string> groups = output_groups(o, layer_names_of(o), true);
    // Kept channels are not re-encoded lossily unless asked: a part the codec would
    // change is written with zip, and the result goes to a part of its own.
    std::vector<Compression> kept_codec;
    for (const InputChannels::Data::Part& part : in.parts)
        kept_codec.push_back(o.lossy_data || keeps_every_bit(codec, part.spec) ? codec : Compression::Zip);
    if (in.parts.size() == 1 && kept_codec[0] == codec)
        return write_kept_one_part(path, image, o, names_of_groups(groups, !image.alpha.empty()));
    write_kept_parts(path, image, o, groups, kept_codec, target);
}

} // namespace clshade::detail
