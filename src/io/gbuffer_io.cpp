// G-buffer files: OpenEXR with docs/formats.md's channel names, read and written with OIIO.
#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Imath/half.h>

#include "io/oiio_util.hpp"

namespace clshade {

namespace {

using OIIO::TypeDesc;

/// A channel of the file: its index and name.
struct Channel {
    int index = -1;
    std::string name;
    explicit operator bool() const { return index >= 0; }
};

bool ends_with(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string list_channels(const std::vector<std::string>& names) {
    std::string s;
    for (std::size_t i = 0; i < names.size() && i < 24; ++i) s += (i ? ", " : "") + names[i];
    if (names.size() > 24) s += ", ... (" + std::to_string(names.size()) + " in all)";
    return s.empty() ? "none" : s;
}

/// Finds a vector's three channels: `<layer>.X/Y/Z` (or x/y/z, R/G/B, r/g/b), else a
/// Blender pass `<view layer>.<pass>.X/Y/Z`. Throws (FileValidationError naming the
/// missing channel) when a vector is partly present or absent.
class ChannelFinder {
public:
    ChannelFinder(std::string file, const std::vector<std::string>& names)
        : file_(std::move(file)), names_(names) {}

    int index(const std::string& name) const {
        for (std::size_t i = 0; i < names_.size(); ++i)
            if (names_[i] == name) return int(i);
        return -1;
    }

    /// std::nullopt when nothing of the vector is present (the caller decides);
    /// throws when some but not all components are.
    std::optional<std::array<Channel, 3>> vector(const std::string& layer, const std::string& pass,
                                                 const char* what) const {
        static const char* const kSets[][3] = {{"X", "Y", "Z"}, {"x", "y", "z"}, {"R", "G", "B"}, {"r", "g", "b"}};
        for (const auto& set : kSets) {
            std::array<Channel, 3> ch;
            int found = 0;
            for (int c = 0; c < 3; ++c) {
                ch[c].name = layer + "." + set[c];
                ch[c].index = index(ch[c].name);
                found += ch[c].index >= 0;
            }
            if (found == 3) return ch;
            if (found > 0)
                for (int c = 0; c < 3; ++c)
                    if (ch[c].index < 0)
                        throw FileValidationError(file_, ch[c].name,
                                                  std::string("missing ") + what + " channel (the file has " +
                                                      list_channels(names_) + ")");
        }
        // Blender: "<ViewLayer>.<pass>.X" (any prefix), or "<pass>.X" alone.
        std::vector<std::string> prefixes;
        for (const std::string& n : names_) {
            const std::string tail = pass + ".X";
            if (n == tail || ends_with(n, "." + tail)) prefixes.push_back(n.substr(0, n.size() - 1));
        }
        if (prefixes.empty()) return std::nullopt;
        if (prefixes.size() > 1)
            throw FileValidationError(file_, prefixes[1] + "X",
                                      std::string("ambiguous ") + what + ": both " + prefixes[0] + "X and " +
                                          prefixes[1] + "X are present");
        std::array<Channel, 3> ch;
        const char* xyz[] = {"X", "Y", "Z"};
        for (int c = 0; c < 3; ++c) {
            ch[c].name = prefixes[0] + xyz[c];
            ch[c].index = index(ch[c].name);
            if (ch[c].index < 0)
                throw FileValidationError(file_, ch[c].name,
                                          std::string("missing ") + what + " channel (the file has " +
                                              list_channels(names_) + ")");
        }
        return ch;
    }

    std::array<Channel, 3> required_vector(const std::string& layer, const std::string& pass,
                                           const char* what) const {
        if (auto v = vector(layer, pass, what)) return *v;
        throw FileValidationError(file_, layer + ".X",
                                  std::string("missing ") + what + " channels (looked for " + layer + ".X/Y/Z, " +
                                      layer + ".x/y/z, " + layer + ".R/G/B and Blender's *." + pass +
                                      ".X/Y/Z; the file has " + list_channels(names_) + ")");
    }

    Channel first_of(std::initializer_list<const char*> candidates, const char* blender_pass) const {
        for (const char* c : candidates)
            if (int i = index(c); i >= 0) return Channel{i, c};
        if (blender_pass)
            for (std::size_t i = 0; i < names_.size(); ++i)
                if (ends_with(names_[i], std::string(".") + blender_pass + ".X"))
                    return Channel{int(i), names_[i]};
        return {};
    }

private:
    std::string file_;
    const std::vector<std::string>& names_;
};

std::string describe_nonfinite(float v) {
    return std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf");
}

std::string format_value(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

/// Reads channels [begin, end) as `type` into `dst` (interleaved).
void read_channels(OIIO::ImageInput& in, const std::string& path, int subimage, int begin, int end,
                   TypeDesc type, void* dst) {
    if (!in.read_image(subimage, 0, begin, end, type, dst))
        throw IoError(path + ": truncated or corrupt OpenEXR file: " + detail::one_line(in.geterror()));
}

} // namespace

GBuffer read_gbuffer_exr(const std::string& path, const GBufferReadOptions& options,
                         GBufferReadReport* report) {
    auto in = detail::open_image(path, "openexr");

    // The first part (subimage) that has a position; Blender multilayer files are one part.
    int subimage = 0;
    OIIO::ImageSpec spec = in->spec();
    for (int s = 0; in->seek_subimage(s, 0); ++s) {
        const OIIO::ImageSpec& si = in->spec();
        bool has_position = true; // partly present counts: reported below
        try {
            has_position = ChannelFinder(path, si.channelnames).vector("P", "Position", "position").has_value();
        } catch (const FileValidationError&) {
        }
        if (has_position) {
            subimage = s, spec = si;
            break;
        }
    }
    if (!in->seek_subimage(subimage, 0)) throw IoError(path + ": cannot seek to part " + std::to_string(subimage));
    if (spec.deep) throw IoError(path + ": deep OpenEXR files are not G-buffers");
    if (spec.width <= 0 || spec.height <= 0 || spec.depth > 1)
        throw IoError(path + ": unsupported image size " + std::to_string(spec.width) + " x " +
                      std::to_string(spec.height));

    const ChannelFinder finder(path, spec.channelnames);
    const std::array<Channel, 3> P = finder.required_vector("P", "Position", "position");
    const std::array<Channel, 3> N = finder.required_vector("N", "Normal", "normal");
    const Channel material = finder.first_of({"material"}, "IndexMA");
    const Channel coverage = finder.first_of({"mask", "A"}, nullptr);

    const int w = spec.width, h = spec.height;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    GBuffer g(w, h, bool(material), bool(coverage));
    float* const soa[] = {g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()};

    // The float channels, read in runs of adjacent channels (one decompression pass each).
    struct Target {
        int channel;
        float* dst;
    };
    std::vector<Target> targets;
    for (int c = 0; c < 3; ++c) targets.push_back({P[c].index, soa[c]});
    for (int c = 0; c < 3; ++c) targets.push_back({N[c].index, soa[3 + c]});
    if (coverage) targets.push_back({coverage.index, g.coverage.data()});
    const TypeDesc material_type = material ? spec.channelformat(material.index) : TypeDesc();
    const bool material_is_uint = material && (material_type.basetype == TypeDesc::UINT32 ||
                                               material_type.basetype == TypeDesc::INT32 ||
                                               material_type.basetype == TypeDesc::UINT16 ||
                                               material_type.basetype == TypeDesc::UINT8);
    std::vector<float> material_float;
    if (material && !material_is_uint) {
        material_float.resize(padded_pixels(n), 0.0f);
        targets.push_back({material.index, material_float.data()});
    }
    std::sort(targets.begin(), targets.end(), [](const Target& a, const Target& b) { return a.channel < b.channel; });
    std::vector<float> run;
    for (std::size_t t = 0; t < targets.size();) {
        std::size_t u = t + 1;
        while (u < targets.size() && targets[u].channel - targets[u - 1].channel <= 2) ++u;
        const int begin = targets[t].channel, end = targets[u - 1].channel + 1, k = end - begin;
        run.resize(n * std::size_t(k));
        read_channels(*in, path, subimage, begin, end, TypeDesc::FLOAT, run.data());
        for (std::size_t q = t; q < u; ++q) {
            float* dst = targets[q].dst;
            const float* src = run.data() + (targets[q].channel - begin);
            for (std::size_t i = 0; i < n; ++i) dst[i] = src[i * std::size_t(k)];
        }
        t = u;
    }
    if (material_is_uint)
        read_channels(*in, path, subimage, material.index, material.index + 1, TypeDesc::UINT32,
                      g.material.data());
    in->close();

    // Check every pixel that is not background, in scanline order.
    GBufferReadReport local;
    GBufferReadReport& rep = report ? *report : local;
    rep = GBufferReadReport{};
    for (const Channel& c : P) rep.channels.push_back(c.name);
    for (const Channel& c : N) rep.channels.push_back(c.name);
    rep.channels.push_back(material.name);
    rep.channels.push_back(coverage.name);
    for (int c = 0; c < 3; ++c)
        rep.half = rep.half || spec.channelformat(P[c].index).basetype == TypeDesc::HALF ||
                   spec.channelformat(N[c].index).basetype == TypeDesc::HALF;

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
            if (coverage) {
                const float m = g.coverage[i];
                if (!std::isfinite(m)) flag(coverage.name, describe_nonfinite(m));
                else if (!(m > 0.0f)) continue; // background: its values are ignored
            }
            if (!issue && g.nx[i] == 0.0f && g.ny[i] == 0.0f && g.nz[i] == 0.0f) continue;
            for (int c = 0; c < 6 && !issue; ++c) {
                const float v = soa[c][i];
                if (!std::isfinite(v)) flag(c < 3 ? P[c].name : N[c - 3].name, describe_nonfinite(v));
            }
            if (material && !issue) {
                if (material_is_uint) {
                    const std::uint32_t m = g.material[i];
                    if (material_count && m >= material_count)
                        flag(material.name, "index " + std::to_string(m) + " out of range [0, " +
                                                std::to_string(material_count) + ")");
                } else {
                    const float m = material_float[i];
                    if (!std::isfinite(m)) flag(material.name, describe_nonfinite(m));
                    else if (m != std::floor(m) || m < 0.0f || m > 4294967295.0f)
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
                if (coverage) g.coverage[i] = 0.0f;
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
    return g;
}

void write_gbuffer_exr(const std::string& path, const GBuffer& g, const GBufferWriteOptions& options) {
    const std::size_t n = g.pixel_count();
    if (g.width <= 0 || g.height <= 0 || g.px.size() < n || g.py.size() < n || g.pz.size() < n ||
        g.nx.size() < n || g.ny.size() < n || g.nz.size() < n ||
        (!g.material.empty() && g.material.size() < n) || (!g.coverage.empty() && g.coverage.size() < n))
        throw ValidationError("gbuffer", "cannot write an empty or inconsistent G-buffer (" +
                                             std::to_string(g.width) + " x " + std::to_string(g.height) +
                                             ") to " + path);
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
    spec.nchannels = int(spec.channelnames.size());
    spec.alpha_channel = -1;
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
        if (!g.coverage.empty()) std::memcpy(p, &g.coverage[i], sizeof(float));
    }
    detail::write_image_atomic(path, spec, TypeDesc::UNKNOWN, data.data());
}

} // namespace clshade
