// A scene with a chosen subset of features (test_specialise.cpp, test_tiers.cpp).
#pragma once
#include <cstdint>
#include <random>

#include <clshade/scene.hpp>

namespace clshade::test {

/// A scene with a chosen subset of features, from bits of `mask`.
inline Scene feature_scene(unsigned mask, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    Scene s;
    s.eye = {0.1, 0.2, 4};
    s.ambient = {0.05, 0.05, 0.05};
    s.background = {0.1, 0.0, 0.2};
    s.specular = (mask & 1u) ? SpecularModel::BlinnPhong : SpecularModel::Phong;
    const bool specular = mask & 2u, general_att = mask & 4u, ranged = mask & 8u;
    const int n_dir = (mask & 16u) ? 2 : 0, n_point = (mask & 32u) ? 3 : 0;
    const int n_spot = (mask & 64u) ? 2 : 0, n_area = (mask & 128u) ? 1 : 0;
    const FogMode fog = FogMode((mask >> 8) & 3u);
    const bool per_pixel_material = mask & 1024u;
    for (int j = 0; j < n_dir; ++j) s.lights.push_back(Light::directional({u(rng) - 0.5, u(rng) - 0.5, -1}, {0.5, 0.4, 0.3}));
    auto att = [&] { return general_att ? Attenuation{0.3, 0.2, 0.5} : Attenuation{}; };
    for (int j = 0; j < n_point; ++j) {
        Light l = Light::point({4 * u(rng) - 2, 4 * u(rng) - 2, 1.5}, {3, 2, 1}, att());
        if (general_att) l.radius = 0.2;
        if (ranged) l.range = 2.0 + u(rng);
        s.lights.push_back(l);
    }
    for (int j = 0; j < n_spot; ++j) {
        Light l = Light::spot({2 * u(rng) - 1, 2 * u(rng) - 1, 2.5}, {0, 0, -1}, {6, 6, 6}, 35,
                              j == 0 ? 35 : 20, j == 0 ? 0 : 2, att());
        if (ranged) l.range = 3.0;
        s.lights.push_back(l);
    }
    for (int j = 0; j < n_area; ++j) s.lights.push_back(Light::area({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, 3, att()));
    s.materials = {Material{{0.2, 0.2, 0.2}, {0.6, 0.5, 0.4}, specular ? dvec3(0.4) : dvec3(0.0), 20}};
    if (per_pixel_material) s.materials.push_back(Material{{0.1, 0.3, 0.1}, {0.3, 0.7, 0.2}, specular ? dvec3(0.6) : dvec3(0.0), 7.5});
    if (fog != FogMode::None) s.fog = Fog{fog, 1.0, 8.0, 0.2, {0.4, 0.4, 0.5}};
    return s;
}

} // namespace clshade::test
