// How an output names its channels (output_names.hpp).
#include "io/output_names.hpp"

#include <clshade/error.hpp>

#include <algorithm>

namespace clshade::detail {

namespace {

/// A layer's pass in the view-layer model, after the result's name and '_':
/// "light.key" -> "key", "diffuse" -> "diffuse", any other dot -> '_'.
std::string pass_of(const std::string& layer) {
    std::string p = layer.rfind("light.", 0) == 0 && layer.size() > 6 ? layer.substr(6) : layer;
    std::replace(p.begin(), p.end(), '.', '_');
    return p;
}

} // namespace

LayerModel model_of(const OutputOptions& o) { return o.layer_model.value_or(LayerModel::ViewLayer); }
Compression codec_of(const OutputOptions& o) { return o.compression.value_or(Compression::Zip); }

std::string result_name(const OutputOptions& o) {
    if (!o.layer_name.empty()) return o.layer_name;
    return model_of(o) == LayerModel::ViewLayer ? "Relit" : "relit";
}

std::string group_of(const std::string& name) {
    const std::size_t dot = name.rfind('.');
    return dot == std::string::npos ? "" : name.substr(0, dot);
}

std::string joined(const std::vector<std::string>& v, std::size_t most) {
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < most; ++i) s += (i ? ", " : "") + v[i];
    if (v.size() > most) s += ", ... (" + std::to_string(v.size()) + " in all)";
    return s;
}

std::string view_layer_of(const OutputOptions& o) {
    if (o.view_layer) return *o.view_layer;
    if (!o.keep) return "";
    std::vector<std::string> found;
    for (const std::string& name : o.keep->channel_names()) {
        const std::string g = group_of(name);
        const std::size_t dot = g.rfind('.');
        const std::string pass = dot == std::string::npos ? g : g.substr(dot + 1);
        if (pass != "Position" && pass != "P") continue;
        const std::string layer = dot == std::string::npos ? "" : g.substr(0, dot);
        if (std::find(found.begin(), found.end(), layer) == found.end()) found.push_back(layer);
    }
    if (found.size() > 1) {
        for (std::string& l : found) l = l.empty() ? "(no layer)" : l;
        throw ValidationError("view_layer", o.keep->path() + " holds a position in " + std::to_string(found.size()) +
                                                " layers (" + joined(found) +
                                                "): name the view layer the result belongs to (view_layer)");
    }
    return found.empty() ? "" : found[0];
}

std::vector<std::string> output_groups(const OutputOptions& o, const std::vector<std::string>& layers, bool kept) {
    std::vector<std::string> g;
    if (model_of(o) == LayerModel::ViewLayer) {
        const std::string view = kept ? view_layer_of(o) : "";
        const std::string v = view.empty() ? "" : view + ".", base = result_name(o);
        g.push_back(kept ? v + base : "");
        for (const std::string& l : layers) g.push_back(v + base + "_" + pass_of(l));
    } else {
        g.push_back(kept ? result_name(o) : "");
        for (const std::string& l : layers) g.push_back(l);
    }
    return g;
}

std::vector<std::string> names_of_groups(const std::vector<std::string>& groups, bool alpha) {
    std::vector<std::string> names;
    const std::string p = groups[0].empty() ? "" : groups[0] + ".";
    for (const char* c : {"R", "G", "B"}) names.push_back(p + c);
    if (alpha) names.push_back(p + "A");
    for (std::size_t k = 1; k < groups.size(); ++k)
        for (const char* c : {"R", "G", "B"}) names.push_back(groups[k] + "." + c);
    return names;
}

std::vector<std::string> layer_names_of(const OutputOptions& o) {
    std::vector<std::string> v;
    for (const Layer& l : o.layers) v.push_back(l.name);
    return v;
}


} // namespace clshade::detail
