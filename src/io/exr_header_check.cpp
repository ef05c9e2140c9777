// Checking an OpenEXR file's headers before OpenEXR reads them (exr_header_check.hpp).
#include "io/exr_header_check.hpp"

#include <clshade/error.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <vector>

namespace clshade::detail {

namespace {

std::string printable(const std::string& s) { // bytes a terminal shows, at most 64
    std::string out;
    for (char c : s.substr(0, 64)) out.push_back(c >= 0x20 && c < 0x7f ? c : '?');
    return out + (s.size() > 64 ? "..." : "");
}

std::uint32_t le32(const unsigned char* p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

/// What one part's header declares that the checks need.
struct PartHeader {
    std::int64_t width = -1, height = -1, chunk_count = -1, tile_x = 0, tile_y = 0;
    int compression = -1;
};

/// The headers of a file read in order. Each read returns false where the file is not
/// what OpenEXR reads (left to its own errors).
class HeaderWalk {
public:
    HeaderWalk(const std::string& path, std::uintmax_t file_size)
        : path_(path), size_(file_size), f_(path, std::ios::binary) {}

    /// The magic and version; false: unreadable, or not OpenEXR.
    bool start() {
        unsigned char head[8];
        if (!f_ || !f_.read(reinterpret_cast<char*>(head), 8)) return false;
        if (!(head[0] == 0x76 && head[1] == 0x2f && head[2] == 0x31 && head[3] == 0x01)) return false;
        const std::uint32_t version = le32(head + 4);
        multipart_ = (version & 0x1000u) != 0;
        deep_ = (version & 0x800u) != 0;
        return true;
    }
    bool multipart() const { return multipart_; }
    bool deep() const { return deep_; }
    std::istream& stream() { return f_; }
    /// Bytes of the file after the current position.
    std::uintmax_t left() {
        const std::streamoff pos = f_.tellg();
        return pos < 0 || std::uintmax_t(pos) > size_ ? 0 : size_ - std::uintmax_t(pos);
    }

    /// The attributes of one header, ended by an empty name, into `h`.
    bool read_header(PartHeader& h) {
        std::string name, type;
        for (;;) {
            if (!read_string(name)) return false;
            if (name.empty()) return true;
            unsigned char sz[4];
            if (!read_string(type) || !f_.read(reinterpret_cast<char*>(sz), 4)) return false;
            if (!read_attribute(name, type, std::int32_t(le32(sz)), h)) return false;
        }
    }

private:
    bool read_string(std::string& out) { // null-terminated, at most 255 characters
        out.clear();
        for (int c; (c = f_.get()) != EOF;) {
            if (c == 0) return true;
            if (out.size() >= 255) return false;
            out.push_back(char(c));
        }
        return false;
    }

    /// One attribute's value of `size` bytes (declared), past it; what `h` needs kept.
    bool read_attribute(const std::string& name, const std::string& type, std::int32_t size, PartHeader& h) {
        const std::uintmax_t left = this->left();
        if (size < 0 || std::uintmax_t(size) > left)
            throw IoError(path_ + ": OpenEXR header attribute '" + printable(name) + "' (" + printable(type) +
                          ") declares " + std::to_string(size) + " bytes, but only " + std::to_string(left) +
                          " are left in the file (a truncated or corrupt header)");
        // OpenEXR reads a value of a known fixed-size type by its content, whatever
        // its declared size says, and goes on from there: so does this walk.
        static const std::map<std::string, int> fixed = {
            {"box2i", 16}, {"box2f", 16}, {"chromaticities", 32}, {"compression", 1}, {"double", 8},
            {"envmap", 1}, {"float", 4}, {"int", 4}, {"keycode", 28}, {"lineOrder", 1}, {"m33f", 36},
            {"m33d", 72}, {"m44f", 64}, {"m44d", 128}, {"rational", 8}, {"tiledesc", 9}, {"timecode", 8},
            {"v2i", 8}, {"v2f", 8}, {"v2d", 16}, {"v3i", 12}, {"v3f", 12}, {"v3d", 24}, {"deepImageState", 1}};
        if (const auto it = fixed.find(type); it != fixed.end() && it->second != size) {
            if (name == "compression" && type == "compression") {
                const int c = f_.get();
                if (c == EOF) return false;
                h.compression = c;
            } else {
                f_.seekg(it->second, std::ios::cur);
            }
            return bool(f_);
        }
        if (type == "chlist") { // read by its content too
            std::string channel;
            while (read_string(channel) && !channel.empty()) f_.seekg(16, std::ios::cur);
            return bool(f_); // OpenEXR reports what is wrong
        }
        std::vector<unsigned char> v;
        if ((name == "dataWindow" && type == "box2i" && size == 16) || (name == "compression" && size == 1) ||
            (name == "tiles" && type == "tiledesc" && size == 9) || (name == "chunkCount" && size == 4)) {
            v.resize(std::size_t(size));
            if (!f_.read(reinterpret_cast<char*>(v.data()), size)) return false;
        } else {
            f_.seekg(size, std::ios::cur);
        }
        keep(name, v, h);
        return true;
    }

    static void keep(const std::string& name, const std::vector<unsigned char>& v, PartHeader& h) {
        if (name == "dataWindow" && v.size() == 16) {
            const auto box = [&](int i) { return std::int64_t(std::int32_t(le32(v.data() + 4 * i))); };
            h.width = box(2) - box(0) + 1;
            h.height = box(3) - box(1) + 1;
        } else if (name == "compression" && v.size() == 1) {
            h.compression = v[0];
        } else if (name == "tiles" && v.size() == 9) {
            h.tile_x = le32(v.data());
            h.tile_y = le32(v.data() + 4);
        } else if (name == "chunkCount" && v.size() == 4) {
            h.chunk_count = std::int32_t(le32(v.data()));
        }
    }

    const std::string& path_;
    std::uintmax_t size_;
    std::ifstream f_;
    bool multipart_ = false, deep_ = false;
};

/// Checks one part's window and tiles; returns the fewest chunks its window can have
/// (level 0 of a tiled file; the declared count where there is one), 0 or less unknown.
double check_part(const std::string& path, const PartHeader& h, const SizeLimits* limits, bool deep) {
    if (limits && h.width > 0 && h.height > 0) check_size_limits(path, h.width, h.height, *limits);
    // Readers allocate whole tiles: a tile larger than 2^22 pixels (real files use
    // 32..4096 a side) that is also larger than the data window is a corrupt header.
    // (Products in double: sides up to 2^32 overflow 64-bit integers.)
    const double kMaxTilePixels = double(1 << 22);
    const double window_pixels = h.width > 0 && h.height > 0 ? double(h.width) * double(h.height) : 0.0;
    if (h.tile_x > 0 && h.tile_y > 0 && double(h.tile_x) * double(h.tile_y) > std::max(kMaxTilePixels, window_pixels))
        throw IoError(path + ": the OpenEXR header declares tiles of " + std::to_string(h.tile_x) + " x " +
                      std::to_string(h.tile_y) + " pixels for a data window of " + std::to_string(h.width) + " x " +
                      std::to_string(h.height) + " (a corrupt header)");
    double chunks = double(h.chunk_count);
    if (h.chunk_count < 0 && h.width > 0 && h.height > 0 && !deep) {
        if (h.tile_x > 0 && h.tile_y > 0) {
            chunks = double((h.width + h.tile_x - 1) / h.tile_x) * double((h.height + h.tile_y - 1) / h.tile_y);
        } else {
            static const int lines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256}; // per compression
            const int per = h.compression >= 0 && h.compression < 10 ? lines[h.compression] : 256;
            chunks = double((h.height + per - 1) / per);
        }
    }
    return chunks;
}

} // namespace

void check_exr_header_sizes(const std::string& path, std::uintmax_t file_size, const SizeLimits* limits) {
    HeaderWalk walk(path, file_size);
    if (!walk.start()) return; // opening fails later with the proper message, or not OpenEXR
    double table_bytes = 0; // every part's chunk offset table (in double: no overflow)
    for (int part = 0; part < 1 << 16; ++part) {
        PartHeader h;
        if (!walk.read_header(h)) return;
        const double chunks = check_part(path, h, limits, walk.deep());
        if (chunks > 0) table_bytes += chunks * 8.0;
        if (!walk.multipart()) break;
        const int next = walk.stream().peek(); // multi-part: another header, or an empty one ending the list
        if (next == EOF) return;
        if (next == 0) {
            walk.stream().get();
            break;
        }
    }
    const std::uintmax_t left = walk.left();
    if (table_bytes > double(left))
        throw IoError(path + ": the OpenEXR header declares " +
                      std::to_string(std::uintmax_t(std::min(table_bytes / 8, 1e19))) + " chunks (an offset table of " +
                      std::to_string(std::uintmax_t(std::min(table_bytes, 1e19))) + " bytes), but only " +
                      std::to_string(left) + " bytes follow the header (a truncated file or a corrupt data window)");
}

} // namespace clshade::detail
