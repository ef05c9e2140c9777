// Private to the I/O sources: OpenImageIO at the boundary, its bool/geterror()
// results turned into exceptions.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace clshade::detail {

/// Size limits of an image, checked on an OpenEXR file's headers before OpenImageIO
/// opens it (OpenEXR allocates its line and tile buffers for the declared data window
/// while the file is opened).
struct SizeLimits {
    int max_side = 0;             ///< pixels a side; 0: no limit
    std::uint64_t max_pixels = 0; ///< pixels in all; 0: no limit
};

/// "<path>: image size W x H (N pixels) is above the limit of ..." as an IoError when
/// width x height is beyond `limits`.
void check_size_limits(const std::string& path, std::int64_t width, std::int64_t height, const SizeLimits& limits);

/// Opens `path` for reading; IoError "<path>: <what>" for a missing file, a directory,
/// or a file no OIIO plugin reads. `expected_format` (OIIO's format name, "openexr"),
/// when given, must match: a PNG named .exr is "not an OpenEXR file". With `limits`, an
/// OpenEXR part whose data window is beyond them is an IoError before OpenImageIO opens
/// the file.
std::unique_ptr<OIIO::ImageInput> open_image(const std::string& path,
                                             const char* expected_format = nullptr,
                                             const SizeLimits* limits = nullptr);

/// Writes one image with OIIO, atomically: a temporary file next to `path`
/// (same extension), renamed over `path` once complete; removed on any failure, so an
/// existing `path` is untouched. IoError names `path`. `format` as in
/// ImageOutput::write_image (TypeUnknown: `data` in the spec's native per-channel layout).
void write_image_atomic(const std::string& path, const OIIO::ImageSpec& spec,
                        OIIO::TypeDesc format, const void* data);

/// The same for several images: one subimage (OpenEXR part) per spec, each written
/// with ImageOutput::write_image(formats[i], data[i]).
void write_parts_atomic(const std::string& path, const std::vector<OIIO::ImageSpec>& specs,
                        const std::vector<OIIO::TypeDesc>& formats, const std::vector<const void*>& data);

/// An OIIO error message on one line ("unknown error" when empty).
std::string one_line(std::string message);

/// The file name's extension, lower case, with its dot ("out.EXR" -> ".exr").
std::string lower_extension(const std::string& path);

} // namespace clshade::detail
