// Checking an OpenEXR file's headers before OpenEXR reads them: declared sizes that
// the file cannot hold, tiles and chunk tables beyond the data, windows beyond limits.
#pragma once
#include <cstdint>
#include <string>

#include "io/oiio_util.hpp"

namespace clshade::detail {

/// OpenEXR 3.1 allocates what a header declares before it reads it: an attribute's
/// value of any declared size, and a chunk offset table of 8 bytes per chunk of the
/// declared data window. So a file of a few hundred bytes can make it allocate
/// gigabytes. Walks the headers first (magic, version, then per attribute: name\0
/// type\0 int32 size, value) and rejects (IoError) a declared size larger than what is
/// left of the file, offset tables larger than what follows the headers, tiles larger
/// than both 2^22 pixels and the data window, and (with `limits`) a data window beyond
/// them. Not OpenEXR (by its magic): nothing to check; malformed headers are left to
/// OpenEXR's own errors.
void check_exr_header_sizes(const std::string& path, std::uintmax_t file_size, const SizeLimits* limits);

} // namespace clshade::detail
