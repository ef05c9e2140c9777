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

#include "io/gbuffer_channels.hpp"
#include "io/gbuffer_strips.hpp"
#include "io/gbuffer_validate.hpp"
#include "io/half_range.hpp"
#include "io/input_channels_data.hpp"
#include "io/oiio_util.hpp"

namespace clshade {

namespace {

using OIIO::TypeDesc;
using detail::Channel;
using detail::GBufferChannels;

std::vector<OIIO::ImageSpec> part_specs(OIIO::ImageInput& in, const std::string& path) {
    std::vector<OIIO::ImageSpec> parts;
    for (int s = 0; in.seek_subimage(s, 0); ++s) parts.push_back(in.spec());
    if (parts.empty()) throw IoError(path + ": no image in the file");
    return parts;
}

/// Every part the passes come from: one data window, no deep data. Returns the spec of
/// the part holding the position.
const OIIO::ImageSpec& check_parts(const std::string& path, const std::vector<OIIO::ImageSpec>& parts,
                                   const GBufferChannels& ch) {
    const OIIO::ImageSpec& spec = parts[std::size_t(ch.P[0].part)];
    for (int part : ch.used_parts) {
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
    return spec;
}

/// Keeping every channel: every part as stored, within the limits in all. Returns
/// their bytes.
std::size_t kept_bytes(const std::string& path, const std::vector<OIIO::ImageSpec>& parts,
                       const GBufferReadOptions& options) {
    std::uint64_t total = 0;
    std::size_t bytes = 0;
    for (std::size_t s = 0; s < parts.size(); ++s) {
        const OIIO::ImageSpec& si = parts[s];
        if (si.deep) throw IoError(path + ": part " + std::to_string(s) + " is a deep image (not kept)");
        total += std::uint64_t(si.width) * std::uint64_t(si.height);
        bytes += si.image_bytes(true);
    }
    if (options.max_pixels && total > options.max_pixels)
        throw IoError(path + ": the parts hold " + std::to_string(total) + " pixels in all, above the limit of " +
                      std::to_string(options.max_pixels));
    return bytes;
}

/// The G-buffer's planes for these channels, with the data window's origin and the
/// display window of `spec`.
GBuffer allocate(const OIIO::ImageSpec& spec, const GBufferChannels& ch) {
    GBuffer g(spec.width, spec.height, bool(ch.material), bool(ch.mask));
    if (ch.alpha) g.add_alpha();
    if (ch.kd) g.add_kd();
    if (ch.ks) g.add_ks();
    g.origin_x = spec.x;
    g.origin_y = spec.y;
    g.display = Window{spec.full_x, spec.full_y, spec.full_width, spec.full_height};
    return g;
}

TypeDesc format_of(const std::vector<OIIO::ImageSpec>& parts, const Channel& c) {
    return parts[std::size_t(c.part)].channelformat(c.index);
}

/// Positions and normals are real numbers: an integer channel would be read
/// normalised to [0, 1] (uint 1000 as 2.3e-7), a silently wrong geometry.
void check_real_channels(const std::string& path, const std::vector<OIIO::ImageSpec>& parts,
                         const GBufferChannels& ch) {
    for (const auto* set : {&ch.P, &ch.N})
        for (const Channel& c : *set) {
            const TypeDesc t = format_of(parts, c);
            if (t.basetype != TypeDesc::HALF && t.basetype != TypeDesc::FLOAT && t.basetype != TypeDesc::DOUBLE)
                throw IoError(path + ": " + std::string(parts[std::size_t(c.part)].channel_name(c.index)) +
                              ": is " + t.c_str() + "; position and normal channels must be half or float");
        }
}

bool is_integer(TypeDesc t) {
    return t.basetype == TypeDesc::UINT32 || t.basetype == TypeDesc::INT32 || t.basetype == TypeDesc::UINT16 ||
           t.basetype == TypeDesc::UINT8;
}

/// The planes each channel goes into, sorted by part and channel. A float material
/// channel goes into `material_float` (resized here), checked and converted later.
std::vector<detail::PlaneTarget> plane_targets(GBuffer& g, const GBufferChannels& ch,
                                               const std::vector<OIIO::ImageSpec>& parts,
                                               std::vector<float>& material_float) {
    std::vector<detail::PlaneTarget> t;
    auto add = [&](const Channel& c, void* dst, TypeDesc to = TypeDesc::FLOAT) {
        t.push_back({c.part, c.index, to, dst});
    };
    float* const soa[] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()};
    for (int c = 0; c < 3; ++c) add(ch.P[std::size_t(c)], soa[c]);
    for (int c = 0; c < 3; ++c) add(ch.N[std::size_t(c)], soa[3 + c]);
    if (ch.mask) add(ch.mask, g.coverage.data());
    if (ch.alpha) add(ch.alpha, g.alpha.data());
    float* const kd_dst[3] = {g.kd_r.data(), g.kd_g.data(), g.kd_b.data()};
    float* const ks_dst[3] = {g.ks_r.data(), g.ks_g.data(), g.ks_b.data()};
    for (int c = 0; c < 3; ++c) {
        if (ch.kd) add((*ch.kd)[std::size_t(c)], kd_dst[c]);
        if (ch.ks) add((*ch.ks)[std::size_t(c)], ks_dst[c]);
    }
    if (ch.material && is_integer(format_of(parts, ch.material))) {
        add(ch.material, g.material.data(), TypeDesc::UINT32);
    } else if (ch.material) {
        material_float.resize(padded_pixels(g.pixel_count()), 0.0f);
        add(ch.material, material_float.data());
    }
    std::sort(t.begin(), t.end(), [](const detail::PlaneTarget& a, const detail::PlaneTarget& b) {
        return a.part != b.part ? a.part < b.part : a.channel < b.channel;
    });
    return t;
}

/// Without `kept`: each part that holds a plane, over the span of its channels taken.
/// With it: every part whole, as stored, into `kept` (the planes still taken).
std::vector<detail::PartRead> part_reads(const std::vector<OIIO::ImageSpec>& parts,
                                         const std::vector<detail::PlaneTarget>& targets,
                                         InputChannels::Data* kept) {
    std::vector<detail::PartRead> reads;
    if (kept) kept->parts.reserve(parts.size()); // the pixels' addresses stay put
    for (int p = 0; p < int(parts.size()); ++p) {
        int c0 = parts[std::size_t(p)].nchannels, c1 = 0;
        for (const detail::PlaneTarget& t : targets)
            if (t.part == p) c0 = std::min(c0, t.channel), c1 = std::max(c1, t.channel + 1);
        const bool gates = c0 < c1;
        if (!kept) {
            if (gates) reads.push_back({p, c0, c1, nullptr, true});
            continue;
        }
        InputChannels::Data::Part part;
        part.spec = parts[std::size_t(p)];
        part.pixels.resize(part.spec.image_bytes(true));
        kept->parts.push_back(std::move(part));
        reads.push_back({p, 0, parts[std::size_t(p)].nchannels, kept->parts.back().pixels.data(), gates});
    }
    return reads;
}

const char* type_name(TypeDesc t) {
    return t.basetype == TypeDesc::HALF ? "half" : t.basetype == TypeDesc::FLOAT ? "float" : "uint";
}

/// What was read: the channels and their roles, the layer, the header.
void describe_read(GBufferReadReport& rep, const std::vector<OIIO::ImageSpec>& parts, const GBufferChannels& ch) {
    rep = GBufferReadReport{};
    for (const Channel& c : ch.P) rep.channels.push_back(c.name);
    for (const Channel& c : ch.N) rep.channels.push_back(c.name);
    rep.channels.push_back(ch.material.name);
    rep.channels.push_back(ch.mask.name);
    rep.channels.push_back(ch.alpha.name);
    rep.layer = detail::layer_name(ch.layer) == "(no layer)" ? "" : detail::layer_name(ch.layer);
    rep.parts = int(parts.size());
    rep.header = detail::input_header(parts[std::size_t(ch.P[0].part)]);
    for (const detail::ChannelUse& u : ch.uses)
        rep.taken.push_back({u.role, u.ch.name, u.ch.part, type_name(format_of(parts, u.ch))});
    for (int c = 0; c < 3; ++c)
        rep.half = rep.half || format_of(parts, ch.P[std::size_t(c)]).basetype == TypeDesc::HALF ||
                   format_of(parts, ch.N[std::size_t(c)]).basetype == TypeDesc::HALF;
}

/// Data channels that a lossy codec quantised (docs/model.md section 9): a warning.
std::vector<GBufferLossyChannels> lossy_channels(const std::vector<OIIO::ImageSpec>& parts,
                                                 const GBufferChannels& ch) {
    std::vector<GBufferLossyChannels> out;
    for (int p : ch.used_parts) {
        const OIIO::ImageSpec& si = parts[std::size_t(p)];
        std::string codec = si.get_string_attribute("compression", "none");
        codec = codec.substr(0, codec.find(':'));
        const bool dwa = codec == "dwaa" || codec == "dwab", b44 = codec == "b44" || codec == "b44a";
        if (!dwa && !b44) continue;
        GBufferLossyChannels lossy{codec, p, {}};
        for (const detail::ChannelUse& u : ch.uses) {
            const std::string role = u.role;
            if (u.ch.part != p || role == "material" || role == "mask" || role == "alpha") continue;
            const TypeDesc t = format_of(parts, u.ch);
            const std::string& name = si.channelnames[std::size_t(u.ch.index)];
            std::string last = name.substr(name.rfind('.') == std::string::npos ? 0 : name.rfind('.') + 1);
            for (char& c : last) c = char(std::toupper(static_cast<unsigned char>(c)));
            const bool quantised =
                dwa ? (last == "R" || last == "G" || last == "B" || last == "Y") &&
                          (t.basetype == TypeDesc::HALF || t.basetype == TypeDesc::FLOAT)
                    : t.basetype == TypeDesc::HALF;
            if (quantised) lossy.channels.push_back(u.ch.name);
        }
        if (!lossy.channels.empty()) out.push_back(std::move(lossy));
    }
    return out;
}

/// With alpha: the positions as the renderer wrote them (one sample, or filtered)
/// made into the points to shade (resolve_positions).
void resolve_read_positions(GBuffer& g, const GBufferChannels& ch, const GBufferReadOptions& options,
                            GBufferReadReport& rep) {
    if (!ch.alpha) return;
    // DWAA/DWAB quantise `*.Y` but not `*.X`, `*.Z`: an unwritten position (0, 0, 0)
    // comes back as (0, y, 0) with a small y. Such pixels are unwritten again.
    auto quantised = [&](const Channel& c) {
        for (const GBufferLossyChannels& l : rep.lossy)
            if (std::find(l.channels.begin(), l.channels.end(), c.name) != l.channels.end()) return true;
        return false;
    };
    if (options.positions == Positions::Stored && quantised(ch.P[1]) && !quantised(ch.P[0]) &&
        !quantised(ch.P[2]))
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            if (g.px[i] == 0.0f && g.pz[i] == 0.0f && !g.is_background(i) && g.coverage_at(i) < 1.0f)
                g.py[i] = 0.0f;
    rep.positions = options.positions;
    rep.repair = resolve_positions(g, options.positions);
}

} // namespace

GBuffer read_gbuffer_exr(const std::string& path, const GBufferReadOptions& options,
                         GBufferReadReport* report, std::shared_ptr<const InputChannels>* kept) {
    const detail::SizeLimits limits{options.max_side, options.max_pixels};
    auto in = detail::open_image(path, "openexr", &limits);
    const std::vector<OIIO::ImageSpec> parts = part_specs(*in, path);
    const GBufferChannels ch = detail::find_gbuffer_channels(path, detail::file_channels(parts), options.layer);
    const OIIO::ImageSpec& spec = check_parts(path, parts, ch);
    detail::check_size_limits(path, spec.width, spec.height, limits); // files OpenEXR's header walk missed
    for (int part : ch.used_parts)
        for (const detail::ChannelUse& u : ch.uses)
            if (u.ch.part == part) {
                detail::probe_end_chunks(*in, path, part, parts[std::size_t(part)], u.ch.index);
                break;
            }
    const std::size_t kept_size = kept ? kept_bytes(path, parts, options) : 0;
    const int extra = (ch.alpha ? 1 : 0) + (ch.kd ? 3 : 0) + (ch.ks ? 3 : 0);
    if (options.before_allocate)
        options.before_allocate(spec.width, spec.height,
                                gbuffer_bytes(spec.width, spec.height, bool(ch.material), bool(ch.mask), extra) +
                                    kept_size);

    GBuffer g = allocate(spec, ch);
    check_real_channels(path, parts, ch);
    std::vector<float> material_float;
    const std::vector<detail::PlaneTarget> targets = plane_targets(g, ch, parts, material_float);
    std::shared_ptr<InputChannels::Data> data;
    if (kept) data = std::make_shared<InputChannels::Data>(), data->path = path;
    // One pass: each strip checked while it is in cache, as soon as it is decoded.
    detail::PixelValidator validator(g, ch, material_float.empty() ? nullptr : material_float.data(), options);
    detail::decode_strips(*in, path, parts, part_reads(parts, targets, data.get()), targets, options.between_strips,
                          [&](std::size_t i0, std::size_t i1) { validator.check(i0, i1); });
    in->close();
    if (kept) *kept = std::make_shared<const InputChannels>(std::move(data));

    GBufferReadReport local;
    GBufferReadReport& rep = report ? *report : local;
    describe_read(rep, parts, ch);
    rep.lossy = lossy_channels(parts, ch);
    validator.finish(path, rep);
    resolve_read_positions(g, ch, options, rep);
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
