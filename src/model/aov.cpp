// Split outputs (output.hpp's AovRequest): layer names and validation.
#include <clshade/error.hpp>
#include <clshade/output.hpp>
#include <clshade/scene.hpp>

#include <algorithm>

namespace clshade {

std::vector<std::string> aov_layer_names(const Scene& scene, const AovRequest& r) {
    std::vector<std::string> names;
    if (r.ambient) names.push_back("ambient");
    if (r.diffuse) names.push_back("diffuse");
    if (r.specular) names.push_back("specular");
    for (std::size_t i : r.lights) names.push_back("light." + light_name(scene, i));
    return names;
}

void validate(const AovRequest& r, const Scene& scene) {
    for (std::size_t k = 0; k < r.lights.size(); ++k) {
        const std::string field = "aovs.lights[" + std::to_string(k) + "]";
        const std::size_t i = r.lights[k];
        if (i >= scene.lights.size())
            throw ValidationError(field, "light " + std::to_string(i) + " is out of range: the scene has " +
                                             std::to_string(scene.lights.size()) + " lights");
        if (scene.lights[i].type == LightType::Ambient)
            throw ValidationError(field, "light " + light_name(scene, i) +
                                             " is ambient: its part is the ambient layer");
        if (std::find(r.lights.begin(), r.lights.begin() + std::ptrdiff_t(k), i) != r.lights.begin() + std::ptrdiff_t(k))
            throw ValidationError(field, "light " + light_name(scene, i) + " is asked for twice");
    }
}

} // namespace clshade
