// Kernel against the double-precision reference: each light type alone, each fog
// mode, both specular models, randomised scenes. Tolerance: relative 1e-4 with an
// absolute floor of 1e-3 (kPreciseRel); the worst error is printed.
#include <catch2/catch.hpp>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

Scene base_scene() {
    Scene s;
    s.eye = {0.2, 0.3, 3.0};
    s.ambient = {0.05, 0.04, 0.03};
    s.background = {0.1, 0.2, 0.3};
    s.materials = {Material{{0.2, 0.3, 0.4}, {0.7, 0.6, 0.5}, {0.4, 0.4, 0.3}, 24},
                   Material::metal({0.9, 0.6, 0.2}, 300), Material::plastic({0.2, 0.5, 0.9}, 0)};
    return s;
}

ErrorMetrics check_against_reference(const GBuffer& g, const Scene& s, ShadeOptions o = {}) {
    const Image got = engine().shade(g, s, o);
    const Image want = reference::shade_image<double>(g, s);
    ErrorMetrics e = compare(got, want);
    return e;
}

} // namespace

TEST_CASE("each light type alone matches the double reference", "[kernel]") {
    const GBuffer g = random_gbuffer(7, 61, 37, 3);
    struct Case { const char* name; Light light; };
    Light ranged = Light::point({0.5, 1.0, 1.5}, {4, 3, 2}, {0.1, 0.2, 0.7});
    ranged.range = 2.5;
    ranged.radius = 0.2;
    const Case cases[] = {
        {"ambient", Light::ambient({0.3, 0.2, 0.1})},
        {"directional", Light::directional({-0.3, -0.5, -1.0}, {1.0, 0.9, 0.8})},
        {"point 1/d^2", Light::point({0.5, 1.0, 1.5}, {4, 3, 2})},
        {"point kc kl kq radius range", ranged},
        {"spot hard edge", Light::spot({0, 0, 2.5}, {0, 0, -1}, {6, 6, 6}, 30, 30)},
        {"spot soft edge + exponent", Light::spot({0.4, -0.3, 2.5}, {-0.1, 0.1, -1}, {6, 5, 4}, 40, 20, 3)},
        {"area 4x4", Light::area({0, 0.5, 2.0}, {1.5, 0, 0}, {0, 0.5, -0.5}, {9, 8, 7}, 4)},
        {"area 1x1", Light::area({0.2, 0.5, 2.0}, {0.5, 0, 0}, {0, -0.5, 0}, {3, 3, 3}, 1)},
    };
    for (const Case& c : cases) {
        for (SpecularModel model : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
            Scene s = base_scene();
            s.specular = model;
            s.lights = {c.light};
            const ErrorMetrics e = check_against_reference(g, s);
            INFO(c.name << " / " << to_string(model) << ": " << e.describe());
            CHECK(e.nonfinite == 0);
            CHECK(e.negative == 0);
            CHECK(e.max_rel <= kPreciseRel);
        }
    }
}

TEST_CASE("each fog mode matches the double reference", "[kernel]") {
    const GBuffer g = random_gbuffer(11, 53, 29, 3);
    const Fog fogs[] = {
        {FogMode::Linear, 2.0, 5.0, 0.0, {0.5, 0.6, 0.7}},
        {FogMode::Linear, 3.5, 3.5, 0.0, {0.5, 0.6, 0.7}}, // start = end: a step
        {FogMode::Exp, 0, 1, 0.3, {0.2, 0.2, 0.2}},
        {FogMode::Exp2, 0, 1, 0.25, {0.9, 0.8, 0.7}},
    };
    for (const Fog& f : fogs) {
        Scene s = base_scene();
        s.lights = {Light::point({1, 1, 2}, {5, 5, 5}), Light::directional({0, -1, -1}, {0.5, 0.5, 0.5})};
        s.fog = f;
        const ErrorMetrics e = check_against_reference(g, s);
        INFO(to_string(f.mode) << " start " << f.start << " end " << f.end << ": " << e.describe());
        CHECK(e.nonfinite == 0);
        CHECK(e.max_rel <= kPreciseRel);
    }
}

TEST_CASE("randomised scenes of mixed lights match the double reference", "[kernel][random]") {
    double worst = 0;
    for (std::uint32_t seed = 1; seed <= 6; ++seed) {
        const GBuffer g = random_gbuffer(100 + seed, 67, 41, 4, seed % 2 == 0);
        const Scene s = random_scene(seed, 4 + int(seed) * 3, 4, seed % 3 != 0);
        for (KernelKind kind : {KernelKind::Specialised, KernelKind::Generic}) {
            ShadeOptions o;
            o.kernel = kind;
            const ErrorMetrics e = check_against_reference(g, s, o);
            INFO("seed " << seed << (kind == KernelKind::Generic ? " generic" : " specialised") << ": "
                         << e.describe());
            CHECK(e.nonfinite == 0);
            CHECK(e.negative == 0);
            CHECK(e.max_rel <= kPreciseRel);
            worst = std::max(worst, e.max_rel);
        }
    }
    WARN("worst relative error over the randomised scenes (precise): " << worst);
}

TEST_CASE("widths that are not a multiple of the vector width shade every pixel", "[kernel]") {
    Scene s = base_scene();
    Light l = Light::point({0, 0, 2}, {3, 3, 3});
    l.range = 3.0; // ranged: the tiled (culled) dispatch with partial tiles
    s.lights = {l, Light::directional({0, 0, -1}, {0.3, 0.3, 0.3})};
    for (int w : {1, 5, 17, 33, 47}) {
        const GBuffer g = random_gbuffer(5, w, 19, 3);
        for (bool cull : {true, false}) {
            ShadeOptions o;
            o.cull = cull;
            const ErrorMetrics e = check_against_reference(g, s, o);
            INFO("width " << w << (cull ? " culled" : "") << ": " << e.describe());
            CHECK(e.max_rel <= kPreciseRel);
        }
    }
}

TEST_CASE("the caller's image is written in place and reused", "[kernel]") {
    const GBuffer g = sphere_gbuffer(40, 40);
    Scene s = base_scene();
    s.lights = {Light::point({1, 1, 2}, {2, 2, 2})};
    Image out(40, 40);
    const float* data = out.rgb.data();
    engine().shade(g, s, out);
    engine().shade(g, s, out);
    CHECK(out.rgb.data() == data);
    CHECK(engine().last_stats().cache_hit);
    const ErrorMetrics e = compare(out, reference::shade_image<double>(g, s));
    CHECK(e.max_rel <= kPreciseRel);
}

TEST_CASE("the one-pixel-per-work-item (GPU) kernels match the reference too", "[kernel][vw1]") {
    // The kernels a GPU runs (VW = 1, a work-group per tile), forced on the CPU device.
    EngineOptions eo;
    eo.vector_width = 1;
    Engine scalar(eo);
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
        const GBuffer g = random_gbuffer(200 + seed, 37, 21, 4, seed != 2);
        Scene s = random_scene(seed + 10, 10, 4);
        for (Light& l : s.lights)
            if (l.type == LightType::Point) l.range = 2.5; // exercise the culled dispatch
        // Precise on every seed; the other math mode (native builtins) on the first.
        for (Precision p : {Precision::Precise, Precision::Native}) {
            if (p == Precision::Native && seed != 1) continue;
            ShadeOptions o;
            o.precision = p;
            const Image got = scalar.shade(g, s, o);
            CHECK_THAT(scalar.last_stats().build_options, Catch::Matchers::Contains("#define VW 1"));
            const ErrorMetrics e = compare(got, reference::shade_image<double>(g, s));
            INFO("seed " << seed << " " << to_string(p) << ": " << e.describe());
            CHECK(e.nonfinite == 0);
            CHECK(e.max_rel <= mode_tolerance(p));
            // And the 16-wide kernels agree with the scalar ones.
            const ErrorMetrics v = compare(engine().shade(g, s, o), got);
            CHECK(v.max_rel <= mode_tolerance(p));
        }
    }
}
