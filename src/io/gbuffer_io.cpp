// G-buffer files: OpenEXR with docs/formats.md's channel names, read and written with OIIO.
#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Imath/half.h>

#include "io/half_range.hpp"
#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

namespace {

using OIIO::TypeDesc;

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

bool ends_with(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The channels, part by part in a multi-part file ("part 0 'Position': ViewLayer.Position.X, ...;
/// part 1 ..."), up to 24 names a part.
std::string list_channels(const std::vector<Channel>& channels) {
    int parts = 0;
    for (const Channel& c : channels) parts = std::max(parts, c.part + 1);
    std::string s;
    for (int p = 0; p < parts; ++p) {
        std::string part;
        std::size_t k = 0, in_part = 0;
        for (const Channel& c : channels) {
            if (c.part != p) continue;
            ++in_part;
            if (k++ < 24) part += (k > 1 ? ", " : "") + c.name;
        }
        if (in_part > 24) part += ", ... (" + std::to_string(in_part) + " in all)";
        if (parts > 1) {
            std::string name;
            for (const Channel& c : channels)
                if (c.part == p) name = c.part_name;
            part = "part " + std::to_string(p) + " '" + name + "': " + (part.empty() ? "none" : part);
        }
        s += (s.empty() ? "" : "; ") + part;
    }
    return s.empty() ? "none" : s;
}

/// A channel's name in a multi-part file, with the part's name standing for a missing
/// layer or pass prefix: a name with two or more dots (`ViewLayer.Position.X`) or one
/// starting with the part's name is kept; `X` in part `ViewLayer.Position` and
/// `Position.X` in part `ViewLayer` become `ViewLayer.Position.X`, as does `Position.X`
/// in part `ViewLayer.Position` (the pass given twice).
std::string qualified_name(const std::string& part, const std::string& name) {
    if (part.empty() || name.rfind(part + ".", 0) == 0) return name;
    if (std::count(name.begin(), name.end(), '.') >= 2) return name;
    const std::size_t dot = name.find('.');
    if (dot != std::string::npos) {
        const std::string pass = name.substr(0, dot);
        if (part == pass) return name; // the part is the pass: nothing is missing
        if (ends_with(part, "." + pass)) return part.substr(0, part.size() - pass.size()) + name;
    }
    return part + "." + name;
}

/// `prefix` as a layer name for messages: "ViewLayer." -> "ViewLayer", "" -> "(none)".
std::string layer_name(const std::string& prefix) {
    return prefix.empty() ? "(no layer)" : prefix.substr(0, prefix.size() - 1);
}

/// Finds a G-buffer's passes among the channels of every part. A pass is a vector
/// `<layer>P.X/Y/Z` (or x/y/z, R/G/B, r/g/b) or Blender's `<layer>Position.X/Y/Z`,
/// where the layer prefix is empty or ends with '.'. Throws FileValidationError naming
/// the missing channel when a vector is only partly present (and no complete one is),
/// and listing the layers when more than one holds a complete vector.
class ChannelFinder {
public:
    ChannelFinder(std::string file, std::vector<Channel> channels)
        : file_(std::move(file)), channels_(std::move(channels)) {}

    const std::vector<Channel>& channels() const { return channels_; }

    /// The channel of that name; two parts holding it is an error (which of them is the
    /// G-buffer's cannot be told).
    Channel named(const std::string& name) const {
        Channel found;
        for (const Channel& c : channels_) {
            if (c.name != name) continue;
            if (found)
                throw FileValidationError(file_, name,
                                          "in parts " + std::to_string(found.part) + " and " + std::to_string(c.part) +
                                              " (a channel name given twice: which is the G-buffer's is ambiguous)");
            found = c;
        }
        return found;
    }

    /// A vector pass with its layer prefix.
    struct Vector {
        std::string layer;
        std::array<Channel, 3> ch;
    };

    /// Every complete `pass` vector (short name "P", Blender name "Position"), one per
    /// layer; throws for a partial one when there is no complete one.
    std::vector<Vector> vectors(const std::string& short_name, const std::string& blender_name,
                                const char* what) const {
        static const char* const kSets[][3] = {{"X", "Y", "Z"}, {"x", "y", "z"}, {"R", "G", "B"}, {"r", "g", "b"}};
        struct Form {
            std::string pass;
            const char* const* comp;
        };
        std::vector<Form> forms;
        for (const auto& set : kSets) forms.push_back({short_name, set});
        forms.push_back({blender_name, kSets[0]});

        std::vector<Vector> complete;
        std::optional<std::string> first_missing;
        for (const Form& form : forms)
            for (const Channel& c : channels_)
                for (int k = 0; k < 3; ++k) {
                    const std::string tail = form.pass + "." + form.comp[k];
                    if (!(c.name == tail || ends_with(c.name, "." + tail))) continue;
                    const std::string layer = c.name.substr(0, c.name.size() - tail.size());
                    if (std::any_of(complete.begin(), complete.end(), [&](const Vector& v) { return v.layer == layer; }))
                        continue;
                    Vector v{layer, {}};
                    for (int j = 0; j < 3; ++j) v.ch[j] = named(layer + form.pass + "." + form.comp[j]);
                    if (v.ch[0] && v.ch[1] && v.ch[2]) complete.push_back(v);
                    else if (!first_missing)
                        for (int j = 0; j < 3 && !first_missing; ++j)
                            if (!v.ch[j]) first_missing = layer + form.pass + "." + form.comp[j];
                }
        if (complete.empty() && first_missing)
            throw FileValidationError(file_, *first_missing,
                                      std::string("missing ") + what + " channel (the file has " +
                                          list_channels(channels_) + ")");
        return complete;
    }

    /// The one vector to use: in `prefer_layer` if there is one there, else the only one;
    /// std::nullopt when there is none. `required_layer`: the user's choice (with its
    /// '.'), an error when no vector is in it.
    std::optional<Vector> choose(const std::vector<Vector>& found, const std::optional<std::string>& prefer_layer,
                                 const char* what, const std::string& required_layer = "") const {
        auto listing = [&] {
            std::string list;
            for (const Vector& v : found)
                list += (list.empty() ? "" : "; ") + layer_name(v.layer) + " (" + v.ch[0].name + ", " +
                        v.ch[1].name + ", " + v.ch[2].name + ")";
            return list;
        };
        if (!required_layer.empty()) {
            for (const Vector& v : found)
                if (v.layer == required_layer) return v;
            if (found.empty()) return std::nullopt;
            throw FileValidationError(file_, required_layer.substr(0, required_layer.size() - 1),
                                      std::string("no ") + what + " in this layer; the layers holding one: " +
                                          listing());
        }
        if (found.empty()) return std::nullopt;
        if (prefer_layer)
            for (const Vector& v : found)
                if (v.layer == *prefer_layer) return v;
        if (found.size() == 1) return found[0];
        throw FileValidationError(file_, found[1].ch[0].name,
                                  "ambiguous " + std::string(what) + ": " + std::to_string(found.size()) +
                                      " layers hold one: " + listing() +
                                      " (pick one with --layer NAME, GBufferReadOptions::layer)");
    }

    /// A colour pass `<layer><pass>.R/G/B` for the first of `passes` present (in the
    /// layer, then without one); all three channels or none (a partial one throws).
    std::optional<std::array<Channel, 3>> colour(std::initializer_list<const char*> passes,
                                                 const std::string& layer, const char* what) const {
        static const char* const kComp[3] = {"R", "G", "B"};
        for (const std::string& prefix : {layer, std::string()}) {
            for (const char* pass : passes) {
                std::array<Channel, 3> ch;
                int have = 0;
                for (int k = 0; k < 3; ++k)
                    if ((ch[std::size_t(k)] = named(prefix + pass + "." + kComp[k]))) ++have;
                if (have == 3) return ch;
                if (have > 0)
                    for (int k = 0; k < 3; ++k)
                        if (!ch[std::size_t(k)])
                            throw FileValidationError(file_, prefix + pass + "." + kComp[k],
                                                      std::string("missing ") + what + " channel (the file has " +
                                                          list_channels(channels_) + ")");
            }
            if (layer.empty()) break;
        }
        return std::nullopt;
    }

    std::array<Channel, 3> required(const std::string& short_name, const std::string& blender_name,
                                    const char* what, const std::optional<std::string>& prefer_layer,
                                    std::string* layer = nullptr, const std::string& required_layer = "") const {
        if (auto v = choose(vectors(short_name, blender_name, what), prefer_layer, what, required_layer)) {
            if (layer) *layer = v->layer;
            return v->ch;
        }
        const std::string& p = short_name;
        throw FileValidationError(file_, p + ".X",
                                  std::string("missing ") + what + " channels (looked for " + p + ".X/Y/Z, " + p +
                                      ".x/y/z, " + p + ".R/G/B and Blender's *." + blender_name +
                                      ".X/Y/Z; the file has " + list_channels(channels_) + ")");
    }

    /// The first of `names` in `layer`, else without a layer, else (`blender_pass`,
    /// "IndexMA") the first `*.<pass>.X`. Layered names (`Combined.A`) are only
    /// looked for in the layer.
    Channel first_of(std::initializer_list<const char*> names, const char* blender_pass,
                     const std::string& layer) const {
        for (const std::string& prefix : {layer, std::string()})
            for (const char* n : names) {
                if (prefix.empty() && !layer.empty() && std::strchr(n, '.') != nullptr) continue;
                if (Channel c = named(prefix + n)) return c;
            }
        if (blender_pass) {
            const std::string tail = std::string(blender_pass) + ".X";
            if (Channel c = named(layer + tail)) return c;
            for (const Channel& c : channels_)
                if (c.name == tail || ends_with(c.name, "." + tail)) return c;
        }
        return {};
    }

private:
    std::string file_;
    std::vector<Channel> channels_;
};

std::string describe_nonfinite(float v) {
    return std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf");
}

std::string format_value(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

/// Reads rows [y0, y1) of the data window (y0 a multiple of the tile height in a
/// tiled file), channels [begin, end) of part `subimage`, as `type` into `dst`
/// (interleaved).
void read_rows(OIIO::ImageInput& in, const std::string& path, const OIIO::ImageSpec& spec, int subimage, int y0,
               int y1, int begin, int end, TypeDesc type, void* dst) {
    const bool ok = spec.tile_width > 0
                        ? in.read_tiles(subimage, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                        spec.z + 1, begin, end, type, dst)
                        : in.read_scanlines(subimage, 0, spec.y + y0, spec.y + y1, spec.z, begin, end, type, dst);
    if (!ok) throw IoError(path + ": truncated or corrupt OpenEXR file: " + detail::one_line(in.geterror()));
}

/// Decodes the part's first and last rows (their chunks; a truncated file loses the
/// last written first, the last rows or, in decreasing line order, the first) of one
/// channel into a small buffer: a file cut short fails here, before the frame's
/// buffers are allocated.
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

} // namespace

GBuffer read_gbuffer_exr(const std::string& path, const GBufferReadOptions& options,
                         GBufferReadReport* report, std::shared_ptr<const InputChannels>* kept) {
    const detail::SizeLimits limits{options.max_side, options.max_pixels};
    auto in = detail::open_image(path, "openexr", &limits);

    // The channels of every part; in a multi-part file each name is qualified by its
    // part's name where that stands for a missing layer or pass (qualified_name).
    std::vector<OIIO::ImageSpec> parts;
    for (int s = 0; in->seek_subimage(s, 0); ++s) parts.push_back(in->spec());
    if (parts.empty()) throw IoError(path + ": no image in the file");
    std::vector<Channel> all;
    for (int s = 0; s < int(parts.size()); ++s) {
        const OIIO::ImageSpec& si = parts[std::size_t(s)];
        const std::string part = parts.size() > 1 ? si.get_string_attribute("oiio:subimagename") : "";
        for (int c = 0; c < si.nchannels; ++c)
            all.push_back(Channel{s, c, qualified_name(part, si.channelnames[std::size_t(c)]), part});
    }

    const ChannelFinder finder(path, all);
    std::string layer;
    const std::string wanted = options.layer.empty() ? "" : options.layer + ".";
    const std::array<Channel, 3> P = finder.required("P", "Position", "position", std::nullopt, &layer, wanted);
    const std::array<Channel, 3> N = finder.required("N", "Normal", "normal", layer, nullptr, wanted);
    const Channel material = finder.first_of({"material"}, "IndexMA", layer);
    const Channel mask = finder.first_of({"mask"}, nullptr, layer);
    const Channel alpha = finder.first_of({"Combined.A", "A", "alpha"}, nullptr, layer);
    const std::optional<std::array<Channel, 3>> kd = finder.colour({"DiffCol", "kd"}, layer, "diffuse colour");
    const std::optional<std::array<Channel, 3>> ks = finder.colour({"GlossCol", "ks"}, layer, "specular colour");

    // Every channel used, with its role.
    struct Use {
        const char* role;
        Channel ch;
    };
    std::vector<Use> uses;
    static const char* const kP[3] = {"position.x", "position.y", "position.z"};
    static const char* const kN[3] = {"normal.x", "normal.y", "normal.z"};
    static const char* const kKd[3] = {"kd.r", "kd.g", "kd.b"};
    static const char* const kKs[3] = {"ks.r", "ks.g", "ks.b"};
    for (int c = 0; c < 3; ++c) uses.push_back({kP[c], P[std::size_t(c)]});
    for (int c = 0; c < 3; ++c) uses.push_back({kN[c], N[std::size_t(c)]});
    if (material) uses.push_back({"material", material});
    if (mask) uses.push_back({"mask", mask});
    if (alpha) uses.push_back({"alpha", alpha});
    if (kd) for (int c = 0; c < 3; ++c) uses.push_back({kKd[c], (*kd)[std::size_t(c)]});
    if (ks) for (int c = 0; c < 3; ++c) uses.push_back({kKs[c], (*ks)[std::size_t(c)]});

    // Every part the passes come from: one data window, no deep data, within the limits.
    std::vector<int> used;
    for (const Use& u : uses)
        if (std::find(used.begin(), used.end(), u.ch.part) == used.end()) used.push_back(u.ch.part);
    const OIIO::ImageSpec& spec = parts[std::size_t(P[0].part)];
    for (int part : used) {
        const OIIO::ImageSpec& si = parts[std::size_t(part)];
        if (si.deep) throw IoError(path + ": deep OpenEXR files are not G-buffers");
        if (si.width <= 0 || si.height <= 0 || si.depth > 1)
            throw IoError(path + ": unsupported image size " + std::to_string(si.width) + " x " +
                          std::to_string(si.height));
        if (si.width != spec.width || si.height != spec.height || si.x != spec.x || si.y != spec.y)
            throw IoError(path + ": the parts holding the G-buffer differ in their data windows (" +
                          std::to_string(spec.width) + " x " + std::to_string(spec.height) + " at (" +
                          std::to_string(spec.x) + ", " + std::to_string(spec.y) + ") and " +
                          std::to_string(si.width) + " x " + std::to_string(si.height) + " at (" +
                          std::to_string(si.x) + ", " + std::to_string(si.y) + "))");
    }
    detail::check_size_limits(path, spec.width, spec.height, limits); // files OpenEXR's header walk missed
    for (int part : used)
        for (const Use& u : uses)
            if (u.ch.part == part) {
                probe_end_chunks(*in, path, part, parts[std::size_t(part)], u.ch.index);
                break;
            }
    const int extra = (alpha ? 1 : 0) + (kd ? 3 : 0) + (ks ? 3 : 0);
    // Keeping every channel: every part as stored, within the limits in all.
    std::size_t kept_bytes = 0;
    if (kept) {
        std::uint64_t total = 0;
        for (std::size_t s = 0; s < parts.size(); ++s) {
            const OIIO::ImageSpec& si = parts[s];
            if (si.deep) throw IoError(path + ": part " + std::to_string(s) + " is a deep image (not kept)");
            total += std::uint64_t(si.width) * std::uint64_t(si.height);
            kept_bytes += si.image_bytes(true);
        }
        if (options.max_pixels && total > options.max_pixels)
            throw IoError(path + ": the parts hold " + std::to_string(total) + " pixels in all, above the limit of " +
                          std::to_string(options.max_pixels));
    }
    if (options.before_allocate)
        options.before_allocate(spec.width, spec.height,
                                gbuffer_bytes(spec.width, spec.height, bool(material), bool(mask), extra) + kept_bytes);

    const int w = spec.width, h = spec.height;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    GBuffer g(w, h, bool(material), bool(mask));
    if (alpha) g.add_alpha();
    if (kd) g.add_kd();
    if (ks) g.add_ks();
    // Where the pixels lie: the data window's origin, and the display window.
    g.origin_x = spec.x;
    g.origin_y = spec.y;
    g.display = Window{spec.full_x, spec.full_y, spec.full_width, spec.full_height};
    float* const soa[] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()};

    // The channels that go into the planes (read below, one decode per part and strip).
    struct Target {
        int part;
        int channel;
        float* dst;
    };
    std::vector<Target> targets;
    for (int c = 0; c < 3; ++c) targets.push_back({P[c].part, P[c].index, soa[c]});
    for (int c = 0; c < 3; ++c) targets.push_back({N[c].part, N[c].index, soa[3 + c]});
    if (mask) targets.push_back({mask.part, mask.index, g.coverage.data()});
    if (alpha) targets.push_back({alpha.part, alpha.index, g.alpha.data()});
    float* const kd_dst[3] = {g.kd_r.data(), g.kd_g.data(), g.kd_b.data()};
    float* const ks_dst[3] = {g.ks_r.data(), g.ks_g.data(), g.ks_b.data()};
    for (int c = 0; c < 3; ++c) {
        if (kd) targets.push_back({(*kd)[std::size_t(c)].part, (*kd)[std::size_t(c)].index, kd_dst[c]});
        if (ks) targets.push_back({(*ks)[std::size_t(c)].part, (*ks)[std::size_t(c)].index, ks_dst[c]});
    }
    auto format_of = [&](const Channel& c) { return parts[std::size_t(c.part)].channelformat(c.index); };
    // Positions and normals are real numbers: an integer channel would be read
    // normalised to [0, 1] (uint 1000 as 2.3e-7), a silently wrong geometry (issue 28).
    for (const auto* set : {&P, &N})
        for (const Channel& c : *set) {
            const TypeDesc t = format_of(c);
            if (t.basetype != TypeDesc::HALF && t.basetype != TypeDesc::FLOAT && t.basetype != TypeDesc::DOUBLE)
                throw IoError(path + ": " + std::string(parts[std::size_t(c.part)].channel_name(c.index)) + ": is " + t.c_str() +
                              "; position and normal channels must be half or float");
        }
    const TypeDesc material_type = material ? format_of(material) : TypeDesc();
    const bool material_is_uint = material && (material_type.basetype == TypeDesc::UINT32 ||
                                               material_type.basetype == TypeDesc::INT32 ||
                                               material_type.basetype == TypeDesc::UINT16 ||
                                               material_type.basetype == TypeDesc::UINT8);
    std::vector<float> material_float;
    if (material && !material_is_uint) {
        material_float.resize(padded_pixels(n), 0.0f);
        targets.push_back({material.part, material.index, material_float.data()});
    }
    std::sort(targets.begin(), targets.end(), [](const Target& a, const Target& b) {
        return a.part != b.part ? a.part < b.part : a.channel < b.channel;
    });
    // In strips of rows: the decoding buffers stay small whatever the image size
    // (whole-image reads took another G-buffer's worth, twice, while reading), a strip
    // holds a few chunks for OpenEXR's threads to decode in parallel, and it is short,
    // since a batch's kernel waits for the strip under way (between_strips). Always whole chunks: a chunk cut by a
    // strip would be decompressed once per strip.
    auto strip_of = [](const OIIO::ImageSpec& si) {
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
    };
    auto between_strips = [&] {
        if (options.between_strips) options.between_strips();
    };
    constexpr std::size_t kBlock = 8192; // pixels: 8192 x 20 channels of float = 640 KB
    // Part p's channels [c0, c1) decoded once a strip, as stored (OpenEXR decompresses a
    // chunk's every channel whatever is asked: a read per run of channels decoded the
    // file once per run), into `whole` (the kept part) or one strip buffer; the
    // G-buffer's channels are taken from each strip while it is in cache.
    detail::ByteBuffer strip_buffer;
    auto read_part = [&](int p, int c0, int c1, unsigned char* whole) {
        const OIIO::ImageSpec& si = parts[std::size_t(p)];
        std::vector<std::size_t> at(std::size_t(c1 - c0) + 1, 0); // byte offset of each channel in a pixel
        for (int c = c0; c < c1; ++c)
            at[std::size_t(c - c0) + 1] = at[std::size_t(c - c0)] + si.channelformat(c).size();
        const std::size_t px_bytes = at.back(), row_bytes = px_bytes * std::size_t(si.width);
        const int strip = strip_of(si);
        for (int y0 = 0; y0 < si.height; y0 += strip) {
            between_strips();
            const int y1 = std::min(si.height, y0 + strip);
            unsigned char* rows = whole ? whole + std::size_t(y0) * row_bytes : nullptr;
            if (!rows) {
                strip_buffer.resize(row_bytes * std::size_t(y1 - y0));
                rows = strip_buffer.data();
            }
            read_rows(*in, path, si, p, y0, y1, c0, c1, TypeDesc::UNKNOWN, rows);
            const std::size_t rows_n = std::size_t(si.width) * std::size_t(y1 - y0);
            const std::size_t offset = std::size_t(si.width) * std::size_t(y0);
            // Pixels [b0, b1) of the strip, one channel, into its plane.
            auto take = [&](int channel, TypeDesc to, void* dst, std::size_t b0, std::size_t b1) {
                const TypeDesc from = si.channelformat(channel);
                const unsigned char* src = rows + at[std::size_t(channel - c0)] + b0 * px_bytes;
                if (to == TypeDesc::FLOAT && from == TypeDesc::HALF) {
                    float* d = static_cast<float*>(dst) + offset;
                    for (std::size_t i = b0; i < b1; ++i, src += px_bytes) {
                        Imath::half v;
                        std::memcpy(&v, src, sizeof v);
                        d[i] = float(v);
                    }
                } else if (from.size() == 4 && (to == from)) { // float to float, uint to uint
                    auto* d = static_cast<unsigned char*>(dst) + offset * 4;
                    for (std::size_t i = b0; i < b1; ++i, src += px_bytes) std::memcpy(d + 4 * i, src, 4);
                } else { // any other pairing, one value at a time
                    auto* d = static_cast<unsigned char*>(dst) + offset * to.size();
                    for (std::size_t i = b0; i < b1; ++i, src += px_bytes)
                        OIIO::convert_pixel_values(from, src, to, d + i * to.size(), 1);
                }
            };
            // A block of pixels at a time, every channel taken while it is in cache.
            for (std::size_t b0 = 0; b0 < rows_n; b0 += kBlock) {
                const std::size_t b1 = std::min(rows_n, b0 + kBlock);
                for (const Target& t : targets)
                    if (t.part == p) take(t.channel, TypeDesc::FLOAT, t.dst, b0, b1);
                if (material_is_uint && material.part == p)
                    take(material.index, TypeDesc::UINT32, g.material.data(), b0, b1);
            }
        }
    };
    if (!kept) {
        // Each part that holds a channel used, over the span of the channels used.
        for (int p = 0; p < int(parts.size()); ++p) {
            int c0 = parts[std::size_t(p)].nchannels, c1 = 0;
            auto use = [&](int c) { c0 = std::min(c0, c), c1 = std::max(c1, c + 1); };
            for (const Target& t : targets)
                if (t.part == p) use(t.channel);
            if (material_is_uint && material.part == p) use(material.index);
            if (c0 < c1) read_part(p, c0, c1, nullptr);
        }
    } else {
        // Every part decoded whole, as stored (kept for the output).
        auto data = std::make_shared<InputChannels::Data>();
        data->path = path;
        for (int p = 0; p < int(parts.size()); ++p) {
            InputChannels::Data::Part part;
            part.spec = parts[std::size_t(p)];
            part.pixels.resize(part.spec.image_bytes(true));
            read_part(p, 0, part.spec.nchannels, part.pixels.data());
            data->parts.push_back(std::move(part));
        }
        *kept = std::make_shared<const InputChannels>(std::move(data));
    }
    strip_buffer = detail::ByteBuffer();
    in->close();

    // Check every pixel that is not background, in scanline order.
    GBufferReadReport local;
    GBufferReadReport& rep = report ? *report : local;
    rep = GBufferReadReport{};
    for (const Channel& c : P) rep.channels.push_back(c.name);
    for (const Channel& c : N) rep.channels.push_back(c.name);
    rep.channels.push_back(material.name);
    rep.channels.push_back(mask.name);
    rep.channels.push_back(alpha.name);
    rep.layer = layer_name(layer) == "(no layer)" ? "" : layer_name(layer);
    rep.parts = int(parts.size());
    rep.header = detail::input_header(parts[std::size_t(P[0].part)]);
    for (const Use& u : uses) {
        const TypeDesc t = format_of(u.ch);
        rep.taken.push_back({u.role, u.ch.name, u.ch.part,
                             t.basetype == TypeDesc::HALF ? "half" : t.basetype == TypeDesc::FLOAT ? "float" : "uint"});
    }
    for (int c = 0; c < 3; ++c)
        rep.half = rep.half || format_of(P[c]).basetype == TypeDesc::HALF ||
                   format_of(N[c]).basetype == TypeDesc::HALF;

    // Data channels that a lossy codec quantised (docs/model.md section 9): a warning.
    for (int p : used) {
        const OIIO::ImageSpec& si = parts[std::size_t(p)];
        std::string codec = si.get_string_attribute("compression", "none");
        codec = codec.substr(0, codec.find(':'));
        const bool dwa = codec == "dwaa" || codec == "dwab", b44 = codec == "b44" || codec == "b44a";
        if (!dwa && !b44) continue;
        GBufferLossyChannels lossy{codec, p, {}};
        for (const Use& u : uses) {
            const std::string role = u.role;
            if (u.ch.part != p || role == "material" || role == "mask" || role == "alpha") continue;
            const TypeDesc t = format_of(u.ch);
            const std::string& name = si.channelnames[std::size_t(u.ch.index)];
            std::string last = name.substr(name.rfind('.') == std::string::npos ? 0 : name.rfind('.') + 1);
            for (char& ch : last) ch = char(std::toupper(static_cast<unsigned char>(ch)));
            const bool quantised =
                dwa ? (last == "R" || last == "G" || last == "B" || last == "Y") &&
                          (t.basetype == TypeDesc::HALF || t.basetype == TypeDesc::FLOAT)
                    : t.basetype == TypeDesc::HALF;
            if (quantised) lossy.channels.push_back(u.ch.name);
        }
        if (!lossy.channels.empty()) rep.lossy.push_back(std::move(lossy));
    }

    const float* const colour[6] = {g.kd_r.data(), g.kd_g.data(), g.kd_b.data(),
                                    g.ks_r.data(), g.ks_g.data(), g.ks_b.data()};
    const Channel* colour_ch[6] = {};
    for (int c = 0; c < 3; ++c) {
        if (kd) colour_ch[c] = &(*kd)[std::size_t(c)];
        if (ks) colour_ch[3 + c] = &(*ks)[std::size_t(c)];
    }
    const std::size_t material_count = options.material_count;
    std::optional<GBufferIssue> first;
    std::size_t bad = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            std::optional<GBufferIssue> issue;
            auto flag = [&](const std::string& channel, std::string what) {
                if (!issue) issue = GBufferIssue{x, y, channel, std::move(what)};
            };
            if (alpha) { // alpha decides background (docs/model.md section 9)
                const float a = g.alpha[i];
                if (!std::isfinite(a)) flag(alpha.name, describe_nonfinite(a));
                else if (!(a > 0.0f)) continue; // background: its values are ignored
            }
            if (mask && !issue) {
                const float m = g.coverage[i];
                if (!std::isfinite(m)) flag(mask.name, describe_nonfinite(m));
                else if (!(m > 0.0f)) continue;
            }
            if (!issue && g.nx[i] == 0.0f && g.ny[i] == 0.0f && g.nz[i] == 0.0f) continue;
            for (int c = 0; c < 6 && !issue; ++c) {
                const float v = soa[c][i];
                if (!std::isfinite(v)) flag(c < 3 ? P[c].name : N[c - 3].name, describe_nonfinite(v));
            }
            for (int c = 0; c < 6 && !issue; ++c)
                if (colour_ch[c] && !std::isfinite(colour[c][i]))
                    flag(colour_ch[c]->name, describe_nonfinite(colour[c][i]));
                else if (colour_ch[c] && colour[c][i] < 0.0f) // a lossy codec's rounding, say
                    flag(colour_ch[c]->name, "negative (" + format_value(colour[c][i]) + ")");
            if (material && !issue) {
                if (material_is_uint) {
                    const std::uint32_t m = g.material[i];
                    if (material_count && m >= material_count)
                        flag(material.name, "index " + std::to_string(m) + " out of range [0, " +
                                                std::to_string(material_count) + ")");
                } else {
                    const float m = material_float[i];
                    if (!std::isfinite(m)) flag(material.name, describe_nonfinite(m));
                    // 4294967296.0f, not 4294967295.0f: that literal rounds up to 2^32,
                    // which would pass and then not fit a uint32 (undefined).
                    else if (m != std::floor(m) || m < 0.0f || m >= 4294967296.0f)
                        flag(material.name, format_value(m) + " is not a material index (a non-negative integer)");
                    else if (material_count && double(m) >= double(material_count))
                        flag(material.name, "index " + format_value(m) + " out of range [0, " +
                                                std::to_string(material_count) + ")");
                    else
                        g.material[i] = static_cast<std::uint32_t>(m);
                }
            }
            if (!issue) continue;
            ++bad;
            if (!first) first = *issue;
            if (options.lenient) {
                if (rep.issues.size() < GBufferReadReport::kMaxIssues) rep.issues.push_back(*issue);
                for (float* a : soa) a[i] = 0.0f;
                if (mask) g.coverage[i] = 0.0f;
                if (alpha) g.alpha[i] = 0.0f;
                if (material) g.material[i] = 0;
            }
        }
    rep.bad_pixels = bad;
    if (first && !options.lenient) {
        std::string what = first->what + " at pixel (" + std::to_string(first->x) + ", " +
                           std::to_string(first->y) + ")";
        if (bad > 1) what += " (first of " + std::to_string(bad) + " bad pixels in scanline order)";
        throw FileValidationError(path, first->channel, what);
    }
    // Positions as the renderer wrote them (one sample, or filtered) made the points to shade.
    if (alpha) {
        // DWAA/DWAB quantise `*.Y` but not `*.X`, `*.Z`: an unwritten position (0, 0, 0)
        // comes back as (0, y, 0) with a small y. Such pixels are unwritten again.
        auto quantised = [&](const Channel& c) {
            for (const GBufferLossyChannels& l : rep.lossy)
                if (std::find(l.channels.begin(), l.channels.end(), c.name) != l.channels.end()) return true;
            return false;
        };
        if (options.positions == Positions::Stored && quantised(P[1]) && !quantised(P[0]) && !quantised(P[2]))
            for (std::size_t i = 0; i < n; ++i)
                if (g.px[i] == 0.0f && g.pz[i] == 0.0f && !g.is_background(i) && g.coverage_at(i) < 1.0f)
                    g.py[i] = 0.0f;
        rep.positions = options.positions;
        rep.repair = resolve_positions(g, options.positions);
    }
    return g;
}

std::string GBufferLossyChannels::warning(const std::string& file) const {
    std::string list;
    for (const std::string& c : channels) list += (list.empty() ? "" : ", ") + c;
    return file + ": " + list + (channels.size() == 1 ? " comes" : " come") + " through the lossy " + codec +
           " codec (part " + std::to_string(part) + "), which quantises " +
           (channels.size() == 1 ? "it" : "them") +
           " (errors of 1e-2 in positions and normals are common); write data passes with a lossless codec "
           "(zip, piz) to relight them exactly";
}

std::size_t gbuffer_bytes(int width, int height, bool with_material, bool with_coverage, int extra_planes) {
    if (width <= 0 || height <= 0) return 0;
    const std::size_t arrays =
        6 + (with_material ? 1 : 0) + (with_coverage ? 1 : 0) + std::size_t(std::max(extra_planes, 0));
    return padded_pixels(std::size_t(width) * std::size_t(height)) * arrays * sizeof(float);
}

void write_gbuffer_exr(const std::string& path, const GBuffer& g, const GBufferWriteOptions& options) {
    const std::size_t n = g.pixel_count();
    if (g.width <= 0 || g.height <= 0 || g.px.size() < n || g.py.size() < n || g.pz.size() < n ||
        g.nx.size() < n || g.ny.size() < n || g.nz.size() < n ||
        (!g.material.empty() && g.material.size() < n) || (!g.coverage.empty() && g.coverage.size() < n) ||
        (g.has_alpha() && g.alpha.size() < n) || (g.has_kd() && (g.kd_g.size() < n || g.kd_b.size() < n || g.kd_r.size() < n)) ||
        (g.has_ks() && (g.ks_g.size() < n || g.ks_b.size() < n || g.ks_r.size() < n)))
        throw ValidationError("gbuffer", "cannot write an empty or inconsistent G-buffer (" +
                                             std::to_string(g.width) + " x " + std::to_string(g.height) +
                                             ") to " + path);
    if (options.half) detail::check_half_range(g);
    const TypeDesc pn = options.half ? TypeDesc::HALF : TypeDesc::FLOAT;
    OIIO::ImageSpec spec(g.width, g.height, 0, TypeDesc::FLOAT);
    spec.channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
    spec.channelformats.assign(6, pn);
    if (!g.material.empty()) {
        spec.channelnames.push_back("material");
        spec.channelformats.push_back(TypeDesc::UINT32);
    }
    if (!g.coverage.empty()) {
        spec.channelnames.push_back("mask");
        spec.channelformats.push_back(TypeDesc::FLOAT);
    }
    // Alpha and the colour passes (float), as the reader names them.
    std::vector<const AlignedVector<float>*> extra;
    auto add = [&](const char* name, const AlignedVector<float>& a) {
        spec.channelnames.push_back(name);
        spec.channelformats.push_back(TypeDesc::FLOAT);
        extra.push_back(&a);
    };
    if (g.has_alpha()) add("A", g.alpha);
    if (g.has_kd()) add("kd.R", g.kd_r), add("kd.G", g.kd_g), add("kd.B", g.kd_b);
    if (g.has_ks()) add("ks.R", g.ks_r), add("ks.G", g.ks_g), add("ks.B", g.ks_b);
    spec.nchannels = int(spec.channelnames.size());
    spec.alpha_channel = -1;
    // The windows: the data window at the G-buffer's origin, and its display window.
    spec.x = g.origin_x;
    spec.y = g.origin_y;
    const Window dw = g.display_window();
    spec.full_x = dw.x;
    spec.full_y = dw.y;
    spec.full_width = dw.width;
    spec.full_height = dw.height;
    spec.attribute("compression", "zip");

    // The native layout: per pixel, each channel in its own format.
    const std::size_t pixel_bytes = spec.pixel_bytes(true);
    std::vector<unsigned char> data(pixel_bytes * n);
    const float* const soa[] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()};
    for (std::size_t i = 0; i < n; ++i) {
        unsigned char* p = data.data() + i * pixel_bytes;
        for (const float* a : soa) {
            if (options.half) {
                const Imath::half hv(a[i]);
                std::memcpy(p, &hv, sizeof hv);
                p += sizeof hv;
            } else {
                std::memcpy(p, &a[i], sizeof(float));
                p += sizeof(float);
            }
        }
        if (!g.material.empty()) {
            std::memcpy(p, &g.material[i], sizeof(std::uint32_t));
            p += sizeof(std::uint32_t);
        }
        if (!g.coverage.empty()) {
            std::memcpy(p, &g.coverage[i], sizeof(float));
            p += sizeof(float);
        }
        for (const AlignedVector<float>* a : extra) {
            std::memcpy(p, &(*a)[i], sizeof(float));
            p += sizeof(float);
        }
    }
    detail::write_image_atomic(path, spec, TypeDesc::UNKNOWN, data.data());
}

} // namespace clshade
