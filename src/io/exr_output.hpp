// Writing the result and its layers to an OpenEXR file: alone (with the input's header
// attributes), or beside every channel of the input, kept as stored.
#pragma once
#include <string>

#include <clshade/image.hpp>
#include <clshade/output.hpp>

namespace clshade::detail {

/// The result R, G, B (A) and o.layers, float or half (o.half), in one part with the
/// result's windows. Half layers go to a half file as they are.
void write_exr_plain(const std::string& path, const Image& image, const OutputOptions& o);
/// The same beside o.keep's channels (OutputOptions::keep).
void write_exr_kept(const std::string& path, const Image& image, const OutputOptions& o);

} // namespace clshade::detail
