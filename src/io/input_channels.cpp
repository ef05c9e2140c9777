// The input channels and header attributes an output keeps (output.hpp): read
// natively, to be written again bit for bit.
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "io/image_formats.hpp"
#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

using OIIO::TypeDesc;

namespace {

Window display_window_of(const OIIO::ImageSpec& s) { return {s.full_x, s.full_y, s.full_width, s.full_height}; }

/// Attributes that describe the file rather than the picture: its codec, part, tiles,
/// line order, views, chunk table, and what OpenImageIO itself derives (`oiio:*`).
bool derived_attribute(const std::string& name) {
    static const char* const kDerived[] = {
        "compression", "name", "type", "view", "multiView", "tiles", "lineOrder", "chunkCount", "version",
        "openexr:chunkCount", "openexr:version", "openexr:lineOrder", "openexr:levelmode", "openexr:roundingmode",
        "openexr:dwaCompressionLevel", "openexr:compressionlevel", "planarconfig"};
    if (name.rfind("oiio:", 0) == 0) return true;
    for (const char* d : kDerived)
        if (name == d) return true;
    return false;
}

} // namespace

const std::string& InputChannels::path() const { return d_->path; }
int InputChannels::parts() const { return int(d_->parts.size()); }
std::vector<std::string> InputChannels::channel_names() const {
    std::vector<std::string> v;
    for (const Data::Part& p : d_->parts) v.insert(v.end(), p.spec.channelnames.begin(), p.spec.channelnames.end());
    return v;
}
Window InputChannels::data_window(int part) const { return detail::data_window_of(d_->parts.at(std::size_t(part)).spec); }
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
            throw IoError(path + ": the data windows (" + detail::window_text(detail::data_window_of(sp)) +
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

namespace detail {
std::shared_ptr<const InputHeader> input_header(const OIIO::ImageSpec& spec) {
    auto d = std::make_shared<InputHeader::Data>();
    for (const OIIO::ParamValue& p : spec.extra_attribs)
        if (!derived_attribute(p.name().string())) d->attributes.push_back(p);
    return std::make_shared<const InputHeader>(std::move(d));
}
} // namespace detail

std::vector<std::string> InputHeader::names() const {
    std::vector<std::string> v;
    for (const OIIO::ParamValue& p : d_->attributes) v.push_back(p.name().string());
    return v;
}

std::shared_ptr<const InputHeader> read_input_header(const std::string& path, int part) {
    auto in = detail::open_image(path, "openexr");
    if (part < 0 || !in->seek_subimage(part, 0))
        throw IoError(path + ": no part " + std::to_string(part) + " to take the header attributes from");
    return detail::input_header(in->spec());
}

} // namespace clshade
