// Split outputs (AOVs): each layer against the scalar reference split the same way,
// their sum against the beauty, a light's layer against a scene of that light alone,
// and no AOV code in a program that asks for none.
#include <catch2/catch.hpp>

#include <clshade/clshade.hpp>
#include <clshade/output.hpp>
#include <clshade/reference.hpp>
#include <clshade/shapes.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include <Imath/half.h>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

AovRequest everything(const Scene& s) {
    AovRequest r;
    r.ambient = r.diffuse = r.specular = true;
    for (std::size_t i = 0; i < s.lights.size(); ++i)
        if (s.lights[i].type != LightType::Ambient) r.lights.push_back(i);
    return r;
}

/// A moderate scene of every light type (smooth enough for every precision mode).
Scene aov_scene() {
    Scene s;
    s.eye = {0.2, 0.1, 4.0};
    s.ambient = {0.08, 0.06, 0.05};
    s.lights.push_back(Light::directional({-0.3, -1, -0.6}, {0.6, 0.55, 0.5}));
    s.lights.back().name = "sun";
    s.lights.push_back(Light::point({1.5, 1.5, 2.0}, {3, 2.5, 2}, {0.2, 0.1, 0.3}));
    s.lights.back().name = "key";
    s.lights.push_back(Light::spot({-1.5, 1.0, 2.5}, {0.5, -0.3, -1}, {4, 4, 5}, 40, 25, 1.0, {0.1, 0.0, 0.4}));
    s.lights.push_back(Light::area({0, 2.5, 1}, {0.6, 0, 0}, {0, 0, -0.6}, {5, 5, 5}, 2));
    s.lights.back().name = "rim";
    s.lights.push_back(Light::ambient({0.02, 0.02, 0.03}));
    s.materials = {Material{{0.2, 0.2, 0.2}, {0.7, 0.5, 0.3}, {0.4, 0.4, 0.4}, 24},
                   Material::metal({0.9, 0.7, 0.3}, 60)};
    return s;
}

/// The same without the area light: every per-light layer is one light record, so the
/// kernel stores each from the light loop (AOV_DIRECT); an area light's samples share
/// their layer, which is then accumulated.
Scene one_record_scene() {
    Scene s = aov_scene();
    s.lights.erase(s.lights.begin() + 3);
    return s;
}

GBuffer two_material_sphere(int w, int h) {
    GBuffer g = sphere_gbuffer(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = w / 2; x < w; ++x) g.material[g.index(x, y)] = 1;
    return g;
}

} // namespace

TEST_CASE("every split output matches the reference split, in every precision mode and VW=1", "[aov]") {
    // The specialised kernels shade the scene of one record a layer (per-light layers
    // stored from the light loop), the generic ones the scene with an area light
    // (accumulated): both ways in every mode, without building twice the programs.
    const GBuffer g = two_material_sphere(53, 37);
    const Scene with_area = aov_scene(), direct = one_record_scene();
    const AovRequest req_area = everything(with_area), req_direct = everything(direct);
    const std::vector<Layer> want_area = reference::shade_layers<double>(g, with_area, req_area);
    const std::vector<Layer> want_direct = reference::shade_layers<double>(g, direct, req_direct);
    REQUIRE(want_area.size() == 3 + 4);
    CHECK(want_area[3].name == "light.sun");
    CHECK(want_area[4].name == "light.key");
    CHECK(want_area[5].name == "light.2"); // unnamed: its index
    CHECK(want_area[6].name == "light.rim");
    REQUIRE(want_direct.size() == 3 + 3);
    EngineOptions eo;
    eo.vector_width = 1;
    Engine scalar(eo);
    for (Engine* e : {&engine(), &scalar})
        for (Precision p : all_precisions())
            for (KernelKind kind : {KernelKind::Specialised, KernelKind::Generic}) {
                if (e == &scalar && p != Precision::Precise) continue;
                const bool one_record = kind == KernelKind::Specialised;
                const Scene& s = one_record ? direct : with_area;
                const AovRequest& req = one_record ? req_direct : req_area;
                const std::vector<Layer>& want = one_record ? want_direct : want_area;
                ShadeOptions o;
                o.precision = p;
                o.kernel = kind;
                o.aovs = req;
                Image beauty;
                std::vector<Layer> got;
                const ShadeStats st = e->shade(g, s, beauty, got, o);
                CHECK_THAT(st.build_options, Catch::Matchers::Contains(one_record ? "#define AOV_LIGHTS 3"
                                                                                  : "#define AOV_LIGHTS 4"));
                CHECK_THAT(st.build_options, Catch::Matchers::Contains(one_record ? "#define AOV_DIRECT 1"
                                                                                  : "#define AOV_DIRECT 0"));
                REQUIRE(got.size() == want.size());
                // Half and oct16 store the G-buffer coarsely: at grazing light a layer is
                // off by what the input's rounding makes of it, as the beauty is. There
                // the bound is the beauty's own error against the reference.
                const bool stored = p == Precision::Half || p == Precision::Oct16;
                const ErrorMetrics be = compare(beauty, reference::shade_image<double>(g, s));
                for (std::size_t k = 0; k < want.size(); ++k) {
                    CHECK(got[k].name == want[k].name);
                    const ErrorMetrics m = compare(got[k].image, want[k].image);
                    INFO(to_string(p) << (kind == KernelKind::Generic ? " generic " : " specialised ")
                                      << (e == &scalar ? "VW=1 " : "") << got[k].name << ": " << m.describe());
                    CHECK(m.nonfinite == 0);
                    CHECK(m.negative == 0);
                    if (stored) CHECK(m.max_abs <= 1.5 * be.max_abs);
                    else CHECK(m.max_rel <= mode_tolerance(p));
                }
                // The beauty is what it is without split outputs (in precise: the
                // split sums do not depend on the math mode, and each plain shade is
                // another kernel to build).
                if (p != Precision::Precise) continue;
                ShadeOptions plain = o;
                plain.aovs = {};
                const ErrorMetrics b = compare(beauty, e->shade(g, s, plain));
                CHECK(b.max_rel <= 1e-6);
            }
}

TEST_CASE("split outputs add up to the beauty before fog, randomised scenes, culled too", "[aov]") {
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
        const GBuffer g = random_gbuffer(300 + seed, 61, 29, 4, seed % 2 == 0);
        Scene s = random_scene(seed + 40, 6 + int(seed) * 2, 4, /*fog=*/false);
        if (seed >= 3)
            for (Light& l : s.lights)
                if (l.type == LightType::Point || l.type == LightType::Spot) l.range = 3.0; // culled dispatch
        ShadeOptions o;
        o.aovs = everything(s);
        Image beauty;
        std::vector<Layer> layers;
        engine().shade(g, s, beauty, layers, o);
        // Each against the reference split.
        const std::vector<Layer> want = reference::shade_layers<double>(g, s, o.aovs);
        for (std::size_t k = 0; k < want.size(); ++k) {
            const ErrorMetrics m = compare(layers[k].image, want[k].image);
            INFO("seed " << seed << " " << want[k].name << ": " << m.describe());
            CHECK(m.max_rel <= kPreciseRel);
        }
        // ambient + diffuse + specular = ambient + sum_j light_j = beauty (lit pixels).
        Image parts(g.width, g.height), lights(g.width, g.height);
        for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i) {
            parts.rgb[i] = layers[0].image.rgb[i] + layers[1].image.rgb[i] + layers[2].image.rgb[i];
            float sum = layers[0].image.rgb[i];
            for (std::size_t k = 3; k < layers.size(); ++k) sum += layers[k].image.rgb[i];
            lights.rgb[i] = sum;
            if (g.is_background(i / 3)) parts.rgb[i] = lights.rgb[i] = beauty.rgb[i]; // background: 0 in layers
        }
        INFO("seed " << seed);
        CHECK(compare(parts, beauty).max_rel <= 1e-5);
        CHECK(compare(lights, beauty).max_rel <= 1e-5);
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            if (g.is_background(i)) {
                REQUIRE(layers[1].image.rgb[3 * i] == 0.0f);
                REQUIRE(layers.back().image.rgb[3 * i + 2] == 0.0f);
            }
    }
}

TEST_CASE("one light's layer equals the scene with only that light", "[aov]") {
    const GBuffer g = two_material_sphere(40, 30);
    const Scene s = aov_scene();
    for (std::size_t j : {std::size_t(1), std::size_t(3)}) { // the point and the area light
        ShadeOptions o;
        o.aovs.lights = {j};
        Image beauty;
        std::vector<Layer> layers;
        const ShadeStats st = engine().shade(g, s, beauty, layers, o);
        CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define AOV_LIGHTS 1"));
        CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define AOV_DIFFUSE 0"));
        // The point light is one record (stored from the light loop), the area light
        // several samples (accumulated).
        CHECK_THAT(st.build_options, Catch::Matchers::Contains(j == 1 ? "#define AOV_DIRECT 1" : "#define AOV_DIRECT 0"));
        REQUIRE(layers.size() == 1);
        CHECK(layers[0].name == "light." + light_name(s, j));
        Scene alone = s;
        alone.lights = {s.lights[j]};
        alone.ambient = dvec3(0.0);
        const Image want = engine().shade(g, alone);
        const ErrorMetrics m = compare(layers[0].image, want);
        INFO(layers[0].name << ": " << m.describe());
        CHECK(m.max_rel <= 1e-5);
    }
}

TEST_CASE("no AOV code without split outputs; bad requests are errors", "[aov][specialise]") {
    const GBuffer g = sphere_gbuffer(16, 16);
    const Scene s = aov_scene();
    const ShadeStats plain = engine().prepare(g, s);
    for (const char* d : {"#define AOV_AMBIENT 0", "#define AOV_DIFFUSE 0", "#define AOV_SPECULAR 0",
                          "#define AOV_LIGHTS 0"})
        CHECK_THAT(plain.build_options, Catch::Matchers::Contains(d));
    ShadeOptions o;
    o.aovs.diffuse = true;
    Image out;
    CHECK_THROWS_WITH(engine().shade(g, s, out, o),
                      "options.aovs: split outputs need the Engine::shade() that takes a std::vector<Layer>&");
    std::vector<Layer> layers;
    o.aovs.lights = {4};
    CHECK_THROWS_WITH(engine().shade(g, s, out, layers, o),
                      "aovs.lights[0]: light 4 is ambient: its part is the ambient layer");
    o.aovs.lights = {1, 1};
    CHECK_THROWS_WITH(engine().shade(g, s, out, layers, o), "aovs.lights[1]: light key is asked for twice");
    o.aovs.lights = {9};
    CHECK_THROWS_WITH(engine().shade(g, s, out, layers, o),
                      "aovs.lights[0]: light 9 is out of range: the scene has 5 lights");
    Scene dup = s;
    dup.lights[2].name = "key";
    CHECK_THROWS_WITH(validate(dup), "lights[1].name: \"key\" is also the name of lights[2]");
    dup.lights[2].name = "a.b";
    CHECK_THROWS_AS(validate(dup), ValidationError);
}

TEST_CASE("split outputs with alpha coverage, colour passes and shadows: premultiplied like the beauty", "[aov][coverage][shadows]") {
    // Coverage in (0, 1], normals and colour passes premultiplied by it (a renderer's
    // pixel filter; positions as stored), and an occluder shadowing every light: each layer against the
    // reference split, and the layers adding up to the premultiplied beauty.
    GBuffer g = random_gbuffer(77, 47, 31, 2);
    g.add_alpha();
    g.add_kd();
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        const float r = u(rng);
        const float c = r < 0.15f ? 0.0f : r < 0.6f ? 1.0f : 0.05f + 0.95f * u(rng);
        g.alpha[i] = c;
        if (c == 0.0f) continue;
        for (auto* a : {&g.nx, &g.ny, &g.nz}) (*a)[i] *= c; // positions as stored
        g.kd_r[i] = c * u(rng), g.kd_g[i] = c * u(rng), g.kd_b[i] = c * u(rng);
    }
    // Premultiplied: the scene of one record a layer (stored from the light loop);
    // composite: with the area light (accumulated).
    for (AlphaOutput mode : {AlphaOutput::Premultiplied, AlphaOutput::Composite}) {
        Scene s = mode == AlphaOutput::Premultiplied ? one_record_scene() : aov_scene();
        s.occluders = {icosphere(0.4, 1)};
        for (glm::vec3& p : s.occluders[0].positions) p += glm::vec3(0.3f, 1.2f, 0.8f);
        ShadeOptions o;
        o.aovs = everything(s);
        o.alpha = mode;
        Image beauty;
        std::vector<Layer> layers;
        const ShadeStats st = engine().shade(g, s, beauty, layers, o);
        CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define HAS_SHADOWS 1"));
        CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define HAS_ALPHA 1"));
        CHECK_THAT(st.build_options, Catch::Matchers::Contains(mode == AlphaOutput::Premultiplied ? "#define AOV_DIRECT 1"
                                                                                                  : "#define AOV_DIRECT 0"));
        {
            const ErrorMetrics m = compare(beauty, reference::shade_image<double>(g, s, mode));
            INFO("beauty: " << m.describe());
            CHECK(m.max_rel <= kPreciseRel);
        }
        const std::vector<Layer> want = reference::shade_layers<double>(g, s, o.aovs);
        REQUIRE(layers.size() == want.size());
        for (std::size_t k = 0; k < want.size(); ++k) {
            const ErrorMetrics m = compare(layers[k].image, want[k].image);
            INFO((mode == AlphaOutput::Composite ? "composite " : "premultiplied ") << want[k].name << ": "
                                                                                    << m.describe());
            CHECK(m.nonfinite == 0);
            CHECK(m.max_rel <= kPreciseRel);
        }
        if (mode != AlphaOutput::Premultiplied) continue;
        // ambient + diffuse + specular = c I, the premultiplied beauty (no fog).
        Image parts(g.width, g.height);
        for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i)
            parts.rgb[i] = layers[0].image.rgb[i] + layers[1].image.rgb[i] + layers[2].image.rgb[i];
        const ErrorMetrics m = compare(parts, beauty);
        INFO(m.describe());
        CHECK(m.max_rel <= kPreciseRel);
    }
}

TEST_CASE("half split outputs are the float ones rounded to nearest even, bit for bit", "[aov][half]") {
    // 53 x 37: full 16-pixel groups and a partial one per row end (the per-lane path);
    // a bright light takes some values past half's range (65504: Inf in both).
    // Specialised: one record a layer (stored from the light loop); generic: with the
    // area light (accumulated).
    const GBuffer g = two_material_sphere(53, 37);
    Scene with_area = aov_scene(), direct = one_record_scene();
    for (Scene* sc : {&with_area, &direct}) {
        sc->lights.push_back(Light::point({0.5, 0.5, 1.6}, {2e5, 2e5, 2e5}));
        sc->lights.back().name = "hot";
    }
    EngineOptions eo;
    eo.vector_width = 1;
    Engine scalar(eo);
    bool some_inf = false, some_rounded = false;
    for (Engine* e : {&engine(), &scalar})
        for (Precision p : {Precision::Precise, Precision::Half})
            for (KernelKind kind : {KernelKind::Specialised, KernelKind::Generic}) {
                if (e == &scalar && p == Precision::Half) continue;
                const bool one_record = kind == KernelKind::Specialised;
                const Scene& s = one_record ? direct : with_area;
                ShadeOptions o;
                o.precision = p;
                o.kernel = kind;
                o.aovs = everything(s);
                Image beauty, beauty_h;
                std::vector<Layer> f, h;
                e->shade(g, s, beauty, f, o);
                o.aovs.half = true;
                const ShadeStats st = e->shade(g, s, beauty_h, h, o);
                CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define AOV_HALF 1"));
                CHECK_THAT(st.build_options,
                           Catch::Matchers::Contains(one_record ? "#define AOV_DIRECT 1" : "#define AOV_DIRECT 0"));
                REQUIRE(h.size() == f.size());
                CHECK(std::memcmp(beauty.rgb.data(), beauty_h.rgb.data(), beauty.rgb.size() * sizeof(float)) == 0);
                for (std::size_t k = 0; k < f.size(); ++k) {
                    INFO(to_string(p) << (e == &scalar ? " VW=1 " : " ") << f[k].name);
                    CHECK(h[k].name == f[k].name);
                    std::size_t bad = 0;
                    for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i) {
                        const float want = float(Imath::half(f[k].image.rgb[i]));
                        const float got = h[k].image.rgb[i];
                        if (std::memcmp(&want, &got, sizeof want) != 0) ++bad;
                        some_inf = some_inf || std::isinf(got);
                        some_rounded = some_rounded || got != f[k].image.rgb[i];
                    }
                    CHECK(bad == 0);
                }
            }
    CHECK(some_inf);     // the overflow case was met
    CHECK(some_rounded); // and the comparison can tell half from float
}

namespace {

/// 32 pixels facing +z in two groups of 16, the first at x = 0, the next at x = 1.
GBuffer two_group_line() {
    GBuffer g(32, 1);
    for (std::size_t i = 0; i < 32; ++i) {
        g.nz[i] = 1;
        g.px[i] = i < 16 ? 0.0f : 1.0f;
    }
    return g;
}
/// One material whose kd and ks have a green of 0 (0 x a huge weight must stay 0), and
/// two point lights: `near` (above two_group_line's first group) of colour `near_colour`,
/// and a moderate one. The caller sets their attenuations.
Scene near_light_scene(dvec3 near, dvec3 near_colour) {
    Scene s;
    s.eye = {0, 0, 3};
    s.ambient = {0.02, 0.02, 0.02};
    s.materials = {Material{{0.2, 0.2, 0.2}, {0.6, 0.0, 0.4}, {0.5, 0.0, 0.5}, 32}};
    s.lights = {Light::point(near, near_colour), Light::point({0.3, 0.1, 2}, {2, 2, 2})};
    return s;
}

/// Shades `s` over `g` with every split output, float and half, in a program built with
/// each of `defines`, and checks every layer value against the reference split: never
/// NaN or negative; float within kPreciseRel (saturated where the reference is); half 0
/// where the reference is 0 and +Inf beyond half's range. `beauty_too`: the beauty too.
void check_stiff_layers(const GBuffer& g, const Scene& s, const std::vector<std::string>& defines, bool beauty_too) {
    for (bool as_half : {false, true}) {
        ShadeOptions o;
        o.aovs = everything(s);
        o.aovs.half = as_half;
        Image beauty;
        std::vector<Layer> layers;
        const ShadeStats st = engine().shade(g, s, beauty, layers, o);
        for (const std::string& d : defines) CHECK_THAT(st.build_options, Catch::Matchers::Contains(d));
        if (beauty_too) {
            const ErrorMetrics bm = compare(beauty, reference::shade_image<double>(g, s));
            INFO("beauty: " << bm.describe());
            CHECK(bm.nonfinite == 0);
            CHECK(bm.max_rel <= kPreciseRel);
        }
        const std::vector<Layer> want = reference::shade_layers<double>(g, s, o.aovs);
        REQUIRE(layers.size() == want.size());
        for (std::size_t k = 0; k < layers.size(); ++k) {
            INFO((as_half ? "half " : "float ") << layers[k].name);
            for (std::size_t i = 0; i < layers[k].image.rgb.size(); ++i) {
                const float got = layers[k].image.rgb[i], ref = want[k].image.rgb[i];
                INFO("value " << i << " = " << got << ", reference " << ref);
                CHECK(!std::isnan(got));
                CHECK(got >= 0.0f);
                if (!as_half) CHECK(got == Approx(ref).epsilon(kPreciseRel).margin(1e-30));
                else if (ref == 0.0f) CHECK(got == 0.0f);
                else if (ref > 65520.0f) CHECK(std::isinf(got));
            }
        }
    }
}

} // namespace

TEST_CASE("split outputs stay finite with an unbounded light weight, one material", "[aov]") {
    // One material (the one-material per-light formula, stored from the light loop) and
    // general attenuation 1 / (1e-30 d^2): a light 1e-5 above the first 16 pixels has
    // w = +Inf there (the formula with zero tests: kd's green is 0, and 0 x Inf must give
    // 0), the next 16 pixels, at distance 1, see w = 1e30 (the formula without).
    Scene s = near_light_scene({0, 0, 1e-5}, {1, 1, 1});
    s.lights[0].attenuation.kq = 1e-30;
    check_stiff_layers(two_group_line(), s, {"#define AOV_DIRECT 1", "#define UNIFORM_MATERIAL 1"}, false);
}

TEST_CASE("a bounded attenuation keeps overflow saturated", "[aov]") {
    // kc = 1.2e-38 (just above FLT_MIN): every weight is at most 1/kc. A light
    // 2e-19 above the first 16 pixels (|D|^2 = 4e-38, still a normal float: the direct
    // path) has w = 1.9e37 there, and its colour 1e3 takes kd I w past float's range: the
    // products overflow to +Inf, which must saturate (never NaN, even where kd is 0). The
    // next 16 pixels, at distance 1, see w = 1.
    Scene s = near_light_scene({0, 0, 2e-19}, {1e3, 1e3, 1e3});
    s.lights[0].attenuation = Attenuation{1.2e-38, 0, 1};
    s.lights[1].attenuation = Attenuation{1, 0.5, 0.25};
    check_stiff_layers(two_group_line(), s, {"#define AOV_DIRECT 1", "#define UNIFORM_MATERIAL 1"}, true);
}
