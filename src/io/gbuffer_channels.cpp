// The G-buffer's channels in an OpenEXR file (gbuffer_channels.hpp).
#include "io/gbuffer_channels.hpp"

#include <clshade/io.hpp>

#include <algorithm>
#include <cstring>
#include <initializer_list>

namespace clshade::detail {

namespace {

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

} // namespace

std::string layer_name(const std::string& prefix) {
    return prefix.empty() ? "(no layer)" : prefix.substr(0, prefix.size() - 1);
}

std::vector<Channel> file_channels(const std::vector<OIIO::ImageSpec>& parts) {
    std::vector<Channel> all;
    for (int s = 0; s < int(parts.size()); ++s) {
        const OIIO::ImageSpec& si = parts[std::size_t(s)];
        const std::string part = parts.size() > 1 ? si.get_string_attribute("oiio:subimagename") : "";
        for (int c = 0; c < si.nchannels; ++c)
            all.push_back(Channel{s, c, qualified_name(part, si.channelnames[std::size_t(c)]), part});
    }
    return all;
}

GBufferChannels find_gbuffer_channels(const std::string& path, std::vector<Channel> all, const std::string& layer) {
    const ChannelFinder finder(path, std::move(all));
    GBufferChannels g;
    const std::string wanted = layer.empty() ? "" : layer + ".";
    g.P = finder.required("P", "Position", "position", std::nullopt, &g.layer, wanted);
    g.N = finder.required("N", "Normal", "normal", g.layer, nullptr, wanted);
    g.material = finder.first_of({"material"}, "IndexMA", g.layer);
    g.mask = finder.first_of({"mask"}, nullptr, g.layer);
    g.alpha = finder.first_of({"Combined.A", "A", "alpha"}, nullptr, g.layer);
    g.kd = finder.colour({"DiffCol", "kd"}, g.layer, "diffuse colour");
    g.ks = finder.colour({"GlossCol", "ks"}, g.layer, "specular colour");

    static const char* const kP[3] = {"position.x", "position.y", "position.z"};
    static const char* const kN[3] = {"normal.x", "normal.y", "normal.z"};
    static const char* const kKd[3] = {"kd.r", "kd.g", "kd.b"};
    static const char* const kKs[3] = {"ks.r", "ks.g", "ks.b"};
    for (int c = 0; c < 3; ++c) g.uses.push_back({kP[c], g.P[std::size_t(c)]});
    for (int c = 0; c < 3; ++c) g.uses.push_back({kN[c], g.N[std::size_t(c)]});
    if (g.material) g.uses.push_back({"material", g.material});
    if (g.mask) g.uses.push_back({"mask", g.mask});
    if (g.alpha) g.uses.push_back({"alpha", g.alpha});
    if (g.kd) for (int c = 0; c < 3; ++c) g.uses.push_back({kKd[c], (*g.kd)[std::size_t(c)]});
    if (g.ks) for (int c = 0; c < 3; ++c) g.uses.push_back({kKs[c], (*g.ks)[std::size_t(c)]});
    for (const ChannelUse& u : g.uses)
        if (std::find(g.used_parts.begin(), g.used_parts.end(), u.ch.part) == g.used_parts.end())
            g.used_parts.push_back(u.ch.part);
    return g;
}

} // namespace clshade::detail
