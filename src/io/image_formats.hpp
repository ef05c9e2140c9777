// Private to the I/O sources: the display-referred image formats (PNG today), their
// writer and the 8-bit and float image readers.
#pragma once
#include <string>

#include <clshade/image.hpp>
#include <clshade/output.hpp>

namespace clshade::detail {

/// "W x H at (X, Y)".
std::string window_text(const Window& w);

/// The PNG output of `image` (formats.md section 4, "Images").
void write_png(const std::string& path, const Image& image, const OutputOptions& o);

} // namespace clshade::detail
