// The G-buffer's channels in an OpenEXR file: which channel of which part plays which
// role (docs/formats.md's names, Blender's passes, layers and parts).
#pragma once
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace clshade::detail {

/// A channel of the file: its part (subimage), index in that part, and name. In a
/// multi-part file the name is qualified by the part's name ("gbuffer.P.X" for P.X in
/// part "gbuffer") unless it already starts with it: the part stands for the layer.
struct Channel {
    int part = -1;
    int index = -1;
    std::string name;
    std::string part_name; ///< multi-part files: the part's name
    explicit operator bool() const { return index >= 0; }
};

/// A channel taken, with its role ("position.x", "material", "kd.r", ...).
struct ChannelUse {
    const char* role;
    Channel ch;
};

/// The channels a G-buffer is read from.
struct GBufferChannels {
    std::array<Channel, 3> P, N;
    Channel material, mask, alpha; ///< each may be absent
    std::optional<std::array<Channel, 3>> kd, ks;
    std::string layer;             ///< the layer prefix with its '.', "" for none
    std::vector<ChannelUse> uses;  ///< every channel taken: P, N, then the optional ones
    std::vector<int> used_parts;   ///< the parts they come from, in order of first use
};

/// `prefix` as a layer name for messages: "ViewLayer." -> "ViewLayer", "" -> "(no layer)".
std::string layer_name(const std::string& prefix);

/// The channels of every part of a file (`parts`: its subimages' specs); in a multi-part
/// file each name is qualified by its part's name where that stands for a missing
/// layer or pass.
std::vector<Channel> file_channels(const std::vector<OIIO::ImageSpec>& parts);

/// Finds the G-buffer's channels among `all` (file_channels) of `path`, in the layer
/// `layer` ("" for: the only one holding a position). FileValidationError naming the
/// channel for a missing or partial pass, listing the layers where the choice is
/// ambiguous or `layer` holds none.
GBufferChannels find_gbuffer_channels(const std::string& path, std::vector<Channel> all, const std::string& layer);

} // namespace clshade::detail
