// Build tiers: the general program (KernelKind::Generic, the tier that shades while a
// specialised program builds) gives the specialised program's image bit for bit, for
// every feature set, math mode, alpha mode and split-output variant it serves.
#include <catch2/catch.hpp>

#include <clshade/shapes.hpp>

#include <cstring>
#include <thread>

#include "feature_scene.hpp"
#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

/// The values of two float arrays that differ as bits (NaN against NaN included).
std::size_t differing_bits(const float* a, const float* b, std::size_t n) {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < n; ++i) differ += std::memcmp(a + i, b + i, sizeof(float)) != 0;
    return differ;
}

/// A frame's image, alpha and layers; the differing values of two of them.
struct Frame {
    Image image;
    std::vector<Layer> layers;
    ShadeStats stats;
};

std::size_t differing(const Frame& a, const Frame& b) {
    std::size_t differ = a.image.rgb.size() == b.image.rgb.size() ? 0 : 1;
    differ += differing_bits(a.image.rgb.data(), b.image.rgb.data(), std::min(a.image.rgb.size(), b.image.rgb.size()));
    differ += a.image.alpha.size() == b.image.alpha.size() ? 0 : 1;
    differ += differing_bits(a.image.alpha.data(), b.image.alpha.data(),
                             std::min(a.image.alpha.size(), b.image.alpha.size()));
    differ += a.layers.size() == b.layers.size() ? 0 : 1;
    for (std::size_t k = 0; k < std::min(a.layers.size(), b.layers.size()); ++k) {
        const Layer &la = a.layers[k], &lb = b.layers[k];
        differ += la.format == lb.format && la.half_rgb.size() == lb.half_rgb.size() ? 0 : 1;
        differ += differing_bits(la.image.rgb.data(), lb.image.rgb.data(), std::min(la.image.rgb.size(), lb.image.rgb.size()));
        for (std::size_t i = 0; i < std::min(la.half_rgb.size(), lb.half_rgb.size()); ++i)
            differ += la.half_rgb[i] != lb.half_rgb[i];
    }
    return differ;
}

/// One random variant beyond feature_scene's mask: everything the general tier serves.
struct Variant {
    unsigned scene_mask = 0;
    Precision precision = Precision::Precise;
    bool shadows = false, fractional_shininess = false, coverage = false;
    int alpha = 0; ///< 0 none, 1 premultiplied, 2 composite
    bool kd = false, ks = false;
    int aovs = 0; ///< 0 none, 1 ambient, diffuse and specular, 2 those and every light
    bool aov_half = false;
    std::string describe() const {
        std::ostringstream o;
        o << "scene mask " << scene_mask << ", " << to_string(precision) << ", shadows " << shadows
          << ", fractional shininess " << fractional_shininess << ", coverage " << coverage << ", alpha " << alpha
          << ", kd " << kd << ", ks " << ks << ", aovs " << aovs << ", half layers " << aov_half;
        return o.str();
    }
};

Variant random_variant(std::mt19937& rng) {
    Variant v;
    v.scene_mask = unsigned(rng()) & 2047u;
    v.precision = Precision(rng() % 4);
    v.shadows = rng() % 3 == 0;
    v.fractional_shininess = rng() % 3 == 0;
    v.coverage = rng() % 2 == 0;
    v.alpha = int(rng() % 4 == 0 ? 1 + rng() % 2 : 0);
    v.kd = v.alpha > 0 && rng() % 2 == 0;
    v.ks = v.alpha > 0 && rng() % 2 == 0;
    v.aovs = int(rng() % 3);
    v.aov_half = v.aovs > 0 && rng() % 2 == 0;
    return v;
}

Frame shade_variant(Engine& e, const GBuffer& g, const Scene& s, const Variant& v, KernelKind kind) {
    ShadeOptions o;
    o.kernel = kind;
    o.precision = v.precision;
    o.alpha = v.alpha == 2 ? AlphaOutput::Composite : AlphaOutput::Premultiplied;
    if (v.aovs > 0) {
        o.aovs.ambient = o.aovs.diffuse = o.aovs.specular = true;
        o.aovs.half = v.aov_half;
    }
    if (v.aovs > 1)
        for (std::size_t i = 0; i < s.lights.size(); ++i)
            if (s.lights[i].type != LightType::Ambient) o.aovs.lights.push_back(i);
    Frame f;
    f.stats = e.shade(g, s, f.image, f.layers, o);
    return f;
}

GBuffer variant_gbuffer(const Variant& v, std::uint32_t seed, std::uint32_t n_materials) {
    GBuffer g = random_gbuffer(seed, 45, 23, n_materials, v.coverage);
    if (v.alpha == 0) return g;
    g.add_alpha();
    if (v.kd) g.add_kd();
    if (v.ks) g.add_ks();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        const float r = u(rng);
        const float c = r < 0.15f ? 0.0f : r < 0.6f ? 1.0f : u(rng);
        g.alpha[i] = c;
        for (auto* a : {&g.nx, &g.ny, &g.nz}) (*a)[i] *= c;
        if (v.kd) g.kd_r[i] = c * u(rng), g.kd_g[i] = c * u(rng), g.kd_b[i] = c * u(rng);
        if (v.ks) g.ks_r[i] = c * u(rng), g.ks_g[i] = c * u(rng), g.ks_b[i] = c * u(rng);
    }
    return g;
}

/// An engine without build tiers (fixtures.hpp): every frame by the program its options ask for.
Engine& blocking_engine() { return engine(); }

} // namespace

TEST_CASE("the general program gives the specialised program's bits for every feature set", "[tiers]") {
    Engine& e = blocking_engine();
    std::mt19937 rng(30);
    for (int trial = 0; trial < 24; ++trial) {
        const Variant v = random_variant(rng);
        Scene s = feature_scene(v.scene_mask, std::uint32_t(trial));
        if (v.fractional_shininess) s.materials[0].shininess = 20.5;
        if (v.shadows) s.occluders = {cube(0.6)};
        const GBuffer g = variant_gbuffer(v, std::uint32_t(trial), std::uint32_t(s.materials.size()));
        const Frame spec = shade_variant(e, g, s, v, KernelKind::Specialised);
        const Frame gen = shade_variant(e, g, s, v, KernelKind::Generic);
        INFO("trial " << trial << ": " << v.describe() << "\nspecialised:\n"
                      << spec.stats.build_options << "\ngeneral:\n" << gen.stats.build_options);
        CHECK(spec.stats.tier == ProgramTier::Specialised);
        CHECK(gen.stats.tier == ProgramTier::General);
        CHECK(differing(spec, gen) == 0);
    }
}

TEST_CASE("a structural change is shaded at once by the general program, then by the specialised one", "[tiers]") {
    Engine e; // tiered, the default
    Scene base = feature_scene(32u | 2u, 5); // point lights, specular
    Scene changed = base;
    changed.lights.push_back(Light::spot({0.2, 0.1, 2.5}, {0, 0, -1}, {6, 6, 6}, 35, 20, 2));
    changed.fog = Fog{FogMode::Exp, 1.0, 8.0, 0.2, {0.4, 0.4, 0.5}};
    const GBuffer g = random_gbuffer(3, 40, 20, 1);
    Image img;
    const ShadeStats first = e.shade(g, base, img);
    CHECK(first.tier == ProgramTier::Specialised); // nothing built yet: the specialised program is built now
    e.wait_for_builds();                            // and the general one behind it
    CHECK(e.cache_stats().background_builds == 1);

    Image general, specialised, want;
    const ShadeStats at_once = e.shade(g, changed, general);
    CHECK(at_once.tier == ProgramTier::General);
    CHECK(at_once.build_ms == 0);
    CHECK(at_once.cache_hit);
    CHECK_THAT(at_once.build_options, Catch::Matchers::Contains("#define SPEC_INT -1"));
    e.wait_for_builds();
    const ShadeStats later = e.shade(g, changed, specialised);
    CHECK(later.tier == ProgramTier::Specialised);
    CHECK_THAT(later.build_options, Catch::Matchers::Contains("#define N_SPOT 1"));
    blocking_engine().shade(g, changed, want);
    CHECK(differing_bits(general.rgb.data(), want.rgb.data(), want.rgb.size()) == 0);
    CHECK(differing_bits(specialised.rgb.data(), want.rgb.data(), want.rgb.size()) == 0);

    // prepare() builds the specialised program whatever is built.
    Scene third = changed;
    third.lights.push_back(Light::directional({0, -1, -1}, {0.3, 0.3, 0.3}));
    const ShadeStats prepared = e.prepare(g, third);
    CHECK(prepared.tier == ProgramTier::Specialised);
    CHECK_THAT(prepared.build_options, Catch::Matchers::Contains("#define N_DIR 1"));
    CHECK(e.shade(g, third, img).tier == ProgramTier::Specialised);
}

TEST_CASE("threads sharing a tiered engine get the blocking engine's images", "[tiers]") {
    Engine e;
    const GBuffer g = random_gbuffer(9, 40, 20, 1);
    std::vector<Scene> scenes;
    for (unsigned mask : {32u | 2u, 32u | 64u | 2u, 16u | 512u, 128u | 4u | 2u}) scenes.push_back(feature_scene(mask, mask));
    std::vector<Image> want(scenes.size());
    for (std::size_t k = 0; k < scenes.size(); ++k) blocking_engine().shade(g, scenes[k], want[k]);
    e.shade(g, scenes[0], want.emplace_back()); // a built configuration: the general program queued
    std::vector<std::size_t> differ(scenes.size() * 3, 0);
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < differ.size(); ++t)
        threads.emplace_back([&, t] {
            const std::size_t k = t % scenes.size();
            Image img;
            e.shade(g, scenes[k], img);
            differ[t] = differing_bits(img.rgb.data(), want[k].rgb.data(), want[k].rgb.size());
        });
    for (std::thread& th : threads) th.join();
    for (std::size_t t = 0; t < differ.size(); ++t) CHECK(differ[t] == 0);
    // Destroyed with a build in the background: it is joined.
    Engine quick;
    quick.shade(g, scenes[1], want[0]);
}
