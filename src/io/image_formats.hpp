// Private to the I/O sources: the display-referred image formats (PNG, TIFF, JPEG,
// DPX, ...), their options and writer.
#pragma once
#include <string>
#include <vector>

#include <clshade/image.hpp>
#include <clshade/output.hpp>

namespace clshade::detail {

/// "W x H at (X, Y)".
std::string window_text(const Window& w);

/// The display output of `image` in the format of `path`'s extension (formats.md
/// section 4, "Images"): sRGB-encoded, or through the OpenColorIO view of `o`.
void write_display(const std::string& path, const Image& image, const OutputOptions& o);

/// validate(OutputOptions, ...) for a display format `f`: the EXR-only options are
/// errors, bits / quality / compression as `f` takes them, the OpenColorIO options
/// checked against their config.
void validate_display(const OutputOptions& o, const std::string& path, const OutputFormat& f,
                      const std::vector<std::string>& layer_names, bool keeps);

} // namespace clshade::detail
