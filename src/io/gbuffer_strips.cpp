// Decoding a G-buffer's parts in strips of rows (gbuffer_strips.hpp).
#include "io/gbuffer_strips.hpp"

#include <clshade/error.hpp>

#include <algorithm>
#include <cstring>

#include <Imath/half.h>

#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"

namespace clshade::detail {

using OIIO::TypeDesc;

void read_rows(OIIO::ImageInput& in, const std::string& path, const OIIO::ImageSpec& spec, int subimage, int y0,
               int y1, int begin, int end, TypeDesc type, void* dst) {
    const bool ok = spec.tile_width > 0
                        ? in.read_tiles(subimage, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                        spec.z + 1, begin, end, type, dst)
                        : in.read_scanlines(subimage, 0, spec.y + y0, spec.y + y1, spec.z, begin, end, type, dst);
    if (!ok) throw IoError(path + ": truncated or corrupt OpenEXR file: " + one_line(in.geterror()));
}

void probe_end_chunks(OIIO::ImageInput& in, const std::string& path, int subimage, const OIIO::ImageSpec& spec,
                      int channel) {
    std::vector<float> buf;
    auto rows = [&](int y0, int y1) { // [y0, y1) of the data window, chunk-aligned for tiles
        buf.resize(std::size_t(spec.width) * std::size_t(y1 - y0));
        read_rows(in, path, spec, subimage, y0, y1, channel, channel + 1, TypeDesc::FLOAT, buf.data());
    };
    const int h = spec.height;
    const int th = spec.tile_width > 0 ? std::max(spec.tile_height, 1) : 1;
    rows(((h - 1) / th) * th, h);
    rows(0, std::min(th, h));
}

namespace {

/// The rows of a strip: the decoding buffers stay small whatever the image size, a
/// strip holds a few chunks for OpenEXR's threads to decode in parallel, and it is
/// short, since a batch's kernel waits for the strip under way (between_strips).
/// Always whole chunks: a chunk cut by a strip would be decompressed once per strip.
int strip_rows(const OIIO::ImageSpec& si) {
    constexpr int kRows = 64;
    int chunk = 1;
    if (si.tile_width > 0) {
        chunk = std::max(si.tile_height, 1);
    } else {
        std::string c = si.get_string_attribute("compression", "none");
        c = c.substr(0, c.find(':')); // "dwaa:45": the codec and its level
        if (c == "zip" || c == "pxr24") chunk = 16;
        else if (c == "piz" || c == "b44" || c == "b44a" || c == "dwaa") chunk = 32;
        else if (c == "dwab") chunk = 256;
    }
    return chunk * std::max(1, kRows / chunk);
}

/// A part under way: its layout and the rows decoded so far.
struct Cursor {
    const PartRead* read = nullptr;
    const OIIO::ImageSpec* spec = nullptr;
    std::vector<std::size_t> at; ///< byte offset of each channel [c0, c1) in a pixel, and the pixel's size
    int strip = 0;
    int y = 0;               ///< rows decoded
    std::size_t filled = 0;  ///< pixels whose planes are filled
    std::size_t px_bytes() const { return at.back(); }
    std::size_t row_bytes() const { return px_bytes() * std::size_t(spec->width); }
};

Cursor cursor_of(const OIIO::ImageSpec& si, const PartRead& r) {
    Cursor c;
    c.read = &r;
    c.spec = &si;
    c.at.assign(std::size_t(r.c1 - r.c0) + 1, 0);
    for (int ch = r.c0; ch < r.c1; ++ch)
        c.at[std::size_t(ch - r.c0) + 1] = c.at[std::size_t(ch - r.c0)] + si.channelformat(ch).size();
    c.strip = strip_rows(si);
    return c;
}

/// Pixels [b0, b1) of a decoded strip (`rows`, whose first pixel is pixel `offset` of
/// the image), one channel, into its plane.
void take(const Cursor& c, const unsigned char* rows, std::size_t offset, const PlaneTarget& t, std::size_t b0,
          std::size_t b1) {
    const TypeDesc from = c.spec->channelformat(t.channel), to = t.to;
    const std::size_t px_bytes = c.px_bytes();
    const unsigned char* src = rows + c.at[std::size_t(t.channel - c.read->c0)] + b0 * px_bytes;
    if (to == TypeDesc::FLOAT && from == TypeDesc::HALF) {
        float* d = static_cast<float*>(t.dst) + offset;
        for (std::size_t i = b0; i < b1; ++i, src += px_bytes) {
            Imath::half v;
            std::memcpy(&v, src, sizeof v);
            d[i] = float(v);
        }
    } else if (from.size() == 4 && (to == from)) { // float to float, uint to uint
        auto* d = static_cast<unsigned char*>(t.dst) + offset * 4;
        for (std::size_t i = b0; i < b1; ++i, src += px_bytes) std::memcpy(d + 4 * i, src, 4);
    } else { // any other pairing, one value at a time
        auto* d = static_cast<unsigned char*>(t.dst) + offset * to.size();
        for (std::size_t i = b0; i < b1; ++i, src += px_bytes)
            OIIO::convert_pixel_values(from, src, to, d + i * to.size(), 1);
    }
}

/// The part with the fewest rows decoded (the first such), null when all are done.
Cursor* next_part(std::vector<Cursor>& cursors) {
    Cursor* next = nullptr;
    for (Cursor& c : cursors)
        if (c.y < c.spec->height && (!next || c.y < next->y)) next = &c;
    return next;
}

/// Pixels every gating part has filled.
std::size_t filled_by_all(const std::vector<Cursor>& cursors) {
    std::size_t front = ~std::size_t(0);
    for (const Cursor& c : cursors)
        if (c.read->gates) front = std::min(front, c.filled);
    return front;
}

} // namespace

void decode_strips(OIIO::ImageInput& in, const std::string& path, const std::vector<OIIO::ImageSpec>& parts,
                   const std::vector<PartRead>& reads, const std::vector<PlaneTarget>& targets,
                   const std::function<void()>& between_strips,
                   const std::function<void(std::size_t, std::size_t)>& ready) {
    constexpr std::size_t kBlock = 8192; // pixels: 8192 x 20 channels of float = 640 KB
    std::vector<Cursor> cursors;
    for (const PartRead& r : reads) cursors.push_back(cursor_of(parts[std::size_t(r.part)], r));
    ByteBuffer strip_buffer;
    std::size_t handed = 0;
    // Part by part in row order, each strip decoded once as stored (OpenEXR
    // decompresses a chunk's every channel whatever is asked), its planes taken a
    // block at a time while the block is in cache, and handed on at once.
    while (Cursor* c = next_part(cursors)) {
        if (between_strips) between_strips();
        const OIIO::ImageSpec& si = *c->spec;
        const int y0 = c->y, y1 = std::min(si.height, y0 + c->strip);
        unsigned char* rows = c->read->whole ? c->read->whole + std::size_t(y0) * c->row_bytes() : nullptr;
        if (!rows) {
            strip_buffer.resize(c->row_bytes() * std::size_t(y1 - y0));
            rows = strip_buffer.data();
        }
        read_rows(in, path, si, c->read->part, y0, y1, c->read->c0, c->read->c1, TypeDesc::UNKNOWN, rows);
        const std::size_t rows_n = std::size_t(si.width) * std::size_t(y1 - y0);
        const std::size_t offset = std::size_t(si.width) * std::size_t(y0);
        for (std::size_t b0 = 0; b0 < rows_n; b0 += kBlock) {
            const std::size_t b1 = std::min(rows_n, b0 + kBlock);
            for (const PlaneTarget& t : targets)
                if (t.part == c->read->part) take(*c, rows, offset, t, b0, b1);
            if (!c->read->gates) continue;
            c->filled = offset + b1;
            const std::size_t front = filled_by_all(cursors);
            if (front > handed) ready(handed, front), handed = front;
        }
        c->y = y1;
    }
}

} // namespace clshade::detail
