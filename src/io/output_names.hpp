// How an output names its channels: the result's and each layer's group (layer or
// pass) under a LayerModel, beside kept input channels or not.
#pragma once
#include <clshade/output.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace clshade::detail {

constexpr std::size_t kMaxPassName = 63; // Blender drops a pass whose name is longer

LayerModel model_of(const OutputOptions& o);
Compression codec_of(const OutputOptions& o);
/// The result's pass (view-layer model) or layer (flat model).
std::string result_name(const OutputOptions& o);
/// What a channel name is before its last dot: its layer as Nuke and OpenImageIO see it
/// (`ViewLayer.Position` for `ViewLayer.Position.X`), "" for a name without a dot.
std::string group_of(const std::string& name);
/// The first `most` of `v`, comma-separated, and how many there are in all.
std::string joined(const std::vector<std::string>& v, std::size_t most = 8);
/// The view layer the result's passes go into beside kept channels: the one given, or
/// the one layer of the kept input that holds a position (`<view>.Position.X`, `<view>.P.X`).
std::string view_layer_of(const OutputOptions& o);
/// The groups (what is before the channel's last dot) the result and each layer are
/// written as: [0] the result ("" for R G B A), then one per layer.
std::vector<std::string> output_groups(const OutputOptions& o, const std::vector<std::string>& layers, bool kept);
/// Channel names from output_groups: the result's R, G, B (A), then each layer's R, G, B.
std::vector<std::string> names_of_groups(const std::vector<std::string>& groups, bool alpha);
std::vector<std::string> layer_names_of(const OutputOptions& o);

} // namespace clshade::detail
