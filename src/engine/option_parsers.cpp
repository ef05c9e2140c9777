// The option parsers the CLI and Python share (engine.hpp, beside parse_precision):
// kernel kinds, alpha modes and split-output requests.
#include <algorithm>
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>

namespace clshade {

const char* to_string(KernelKind k) noexcept { return k == KernelKind::Generic ? "generic" : "specialised"; }
const char* to_string(ProgramTier t) noexcept { return t == ProgramTier::General ? "general" : "specialised"; }

KernelKind parse_kernel_kind(const std::string& name) {
    if (name == "specialised" || name == "specialized") return KernelKind::Specialised;
    if (name == "generic") return KernelKind::Generic;
    throw ValidationError("kernel", "must be \"specialised\" or \"generic\", got \"" + name + "\"");
}

AlphaOutput parse_alpha_output(const std::string& name) {
    if (name == "premultiplied") return AlphaOutput::Premultiplied;
    if (name == "composite") return AlphaOutput::Composite;
    throw ValidationError("alpha", "must be \"premultiplied\" or \"composite\", got \"" + name + "\"");
}

std::vector<std::string> split_list(const std::string& text) {
    std::vector<std::string> out;
    std::size_t at = 0;
    while (at <= text.size()) {
        const std::size_t comma = std::min(text.find(',', at), text.size());
        std::string item = text.substr(at, comma - at);
        while (!item.empty() && item.back() == ' ') item.pop_back();
        while (!item.empty() && item.front() == ' ') item.erase(0, 1);
        if (!item.empty()) out.push_back(item);
        at = comma + 1;
    }
    return out;
}

namespace {

/// The light `name` designates: its name, else a decimal index.
std::size_t light_named(const Scene& scene, const std::string& name, const std::string& field,
                        const std::string& scene_name) {
    if (const std::optional<std::size_t> i = find_light(scene, name)) return *i;
    const bool digits = !name.empty() && name.size() <= 9 && name.find_first_not_of("0123456789") == std::string::npos;
    if (!digits) throw ValidationError(field, scene_name + " has no light named \"" + name + "\"");
    const std::size_t i = std::stoul(name);
    if (i >= scene.lights.size())
        throw ValidationError(field, "light index " + name + " is out of range (" + scene_name + " has " +
                                         std::to_string(scene.lights.size()) + " light(s))");
    return i;
}

} // namespace

AovRequest parse_aov_request(const std::vector<std::string>& items, const std::vector<std::string>* lights,
                             const Scene& scene, const std::string& scene_name) {
    AovRequest r;
    auto add = [&](const std::string& name, const std::string& field) {
        const std::size_t i = light_named(scene, name, field, scene_name);
        if (scene.lights[i].type == LightType::Ambient)
            throw ValidationError(field, "light \"" + name + "\" is ambient (its part is the ambient layer)");
        if (std::find(r.lights.begin(), r.lights.end(), i) == r.lights.end()) r.lights.push_back(i);
    };
    bool all = false;
    for (std::size_t k = 0; k < items.size(); ++k) {
        const std::string& item = items[k];
        const std::string field = "aov[" + std::to_string(k) + "]";
        if (item == "ambient") r.ambient = true;
        else if (item == "diffuse") r.diffuse = true;
        else if (item == "specular") r.specular = true;
        else if (item == "lights") all = true;
        else if (item.rfind("light.", 0) == 0) add(item.substr(6), field);
        else
            throw ValidationError(field, "unknown split output \"" + item +
                                             "\" (expected ambient, diffuse, specular, lights or light.<name>)");
    }
    if (lights && !all) throw ValidationError("aov_lights", "needs \"lights\" among the split outputs");
    if (all && lights && !lights->empty())
        for (std::size_t k = 0; k < lights->size(); ++k) add((*lights)[k], "aov_lights[" + std::to_string(k) + "]");
    else if (all)
        for (std::size_t i = 0; i < scene.lights.size(); ++i)
            if (scene.lights[i].type != LightType::Ambient && std::find(r.lights.begin(), r.lights.end(), i) == r.lights.end())
                r.lights.push_back(i);
    return r;
}

} // namespace clshade
