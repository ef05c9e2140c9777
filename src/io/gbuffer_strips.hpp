// Decoding a G-buffer's parts in strips of rows: each strip decoded once, as stored,
// its channels taken into the planes while it is in cache, and handed on (validation)
// as soon as every part that holds a plane has decoded it.
#pragma once
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace clshade::detail {

/// Reads rows [y0, y1) of the data window (y0 a multiple of the tile height in a
/// tiled file), channels [begin, end) of part `subimage`, as `type` into `dst`
/// (interleaved). IoError for a truncated or corrupt file.
void read_rows(OIIO::ImageInput& in, const std::string& path, const OIIO::ImageSpec& spec, int subimage, int y0,
               int y1, int begin, int end, OIIO::TypeDesc type, void* dst);

/// Decodes one channel of the part's first and last rows (their chunks; a truncated
/// file loses the last written first, the last rows or, in decreasing line order, the
/// first) into a small buffer: a file cut short fails here, before the frame's buffers
/// are allocated.
void probe_end_chunks(OIIO::ImageInput& in, const std::string& path, int subimage, const OIIO::ImageSpec& spec,
                      int channel);

/// One plane to fill: channel `channel` of part `part`, converted to `to` (FLOAT or
/// UINT32), one value a pixel of the data window into `dst`.
struct PlaneTarget {
    int part;
    int channel;
    OIIO::TypeDesc to;
    void* dst;
};

/// One part to decode: its channels [c0, c1), into `whole` (the part kept, as stored:
/// image_bytes(true)) or, when null, a strip buffer. `gates`: the part holds a plane.
struct PartRead {
    int part;
    int c0, c1;
    unsigned char* whole = nullptr;
    bool gates = true;
};

/// Decodes `reads` strip by strip, the parts interleaved in row order, filling
/// `targets` (sorted by part and channel). `between_strips` is called before each
/// strip; `ready(i0, i1)` with each run of pixels [i0, i1) (row-major indices, in
/// order, every pixel once) as soon as every gating part has filled its planes there.
void decode_strips(OIIO::ImageInput& in, const std::string& path, const std::vector<OIIO::ImageSpec>& parts,
                   const std::vector<PartRead>& reads, const std::vector<PlaneTarget>& targets,
                   const std::function<void()>& between_strips,
                   const std::function<void(std::size_t, std::size_t)>& ready);

} // namespace clshade::detail
