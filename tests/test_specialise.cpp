// Specialised kernels equal the generic kernel and the reference; culling is exact
// for ranged lights; the program cache builds once per feature set.
#include <catch2/catch.hpp>

#include "feature_scene.hpp"
#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

TEST_CASE("specialised kernels equal the generic kernel and the reference", "[specialise]") {
    std::mt19937 rng(2024);
    double worst = 0;
    for (int trial = 0; trial < 14; ++trial) {
        const unsigned mask = unsigned(rng()) & 2047u;
        const Scene s = feature_scene(mask, std::uint32_t(trial));
        const GBuffer g = random_gbuffer(std::uint32_t(trial), 45, 23, std::uint32_t(s.materials.size()), trial % 2 == 0);
        ShadeOptions spec, gen;
        gen.kernel = KernelKind::Generic;
        const Image a = engine().shade(g, s, spec);
        const std::string spec_opts = engine().last_stats().build_options;
        const Image b = engine().shade(g, s, gen);
        const Image want = reference::shade_image<double>(g, s);
        const ErrorMetrics ab = compare(a, b), aw = compare(a, want), bw = compare(b, want);
        INFO("feature mask " << mask << "\n" << spec_opts << "specialised vs generic: " << ab.describe()
                             << "\nspecialised vs reference: " << aw.describe() << "\ngeneric vs reference: " << bw.describe());
        CHECK(ab.max_rel <= kPreciseRel);
        CHECK(aw.max_rel <= kPreciseRel);
        CHECK(bw.max_rel <= kPreciseRel);
        worst = std::max({worst, aw.max_rel, bw.max_rel});
    }
    WARN("worst relative error, specialised and generic against the reference: " << worst);
}

TEST_CASE("a specialised program leaves out what the scene does not have", "[specialise]") {
    Scene s;
    s.materials = {Material{{0.1, 0.1, 0.1}, {0.5, 0.5, 0.5}, {0, 0, 0}, 10}};
    s.lights = {Light::point({0, 0, 2}, {1, 1, 1}), Light::point({1, 0, 2}, {1, 1, 1})};
    const GBuffer g = sphere_gbuffer(16, 16);
    engine().shade(g, s);
    const std::string opts = engine().last_stats().build_options;
    INFO(opts);
    CHECK_THAT(opts, Catch::Matchers::Contains("#define N_POINT 2"));
    CHECK_THAT(opts, Catch::Matchers::Contains("#define N_SPOT 0"));
    CHECK_THAT(opts, Catch::Matchers::Contains("#define N_AREA 0"));
    CHECK_THAT(opts, Catch::Matchers::Contains("#define HAS_SPECULAR 0"));
    CHECK_THAT(opts, Catch::Matchers::Contains("#define FOG_MODE 0"));
    CHECK_THAT(opts, Catch::Matchers::Contains("#define ATT_GENERAL 0"));
    ShadeOptions gen;
    gen.kernel = KernelKind::Generic;
    engine().shade(g, s, gen);
    CHECK_THAT(engine().last_stats().build_options, Catch::Matchers::Contains("#define N_POINT -1"));
}

TEST_CASE("culled and unculled shading agree exactly where lights have a range", "[specialise][cull]") {
    // Many small ranged lights over a wide G-buffer: most tiles see few of them.
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> u(0, 1);
    Scene s;
    s.eye = {0, 0, 3};
    s.materials = {Material{{0.1, 0.1, 0.1}, {0.6, 0.5, 0.4}, {0.3, 0.3, 0.3}, 16}};
    for (int j = 0; j < 150; ++j) {
        Light l = j % 5 == 0 ? Light::spot({4 * u(rng) - 2, 4 * u(rng) - 2, 0.6}, {0, 0, -1}, {2, 2, 2}, 50, 30)
                             : Light::point({4 * u(rng) - 2, 4 * u(rng) - 2, 0.3}, {1, 0.8, 0.6});
        l.range = 0.2 + 0.4 * u(rng);
        s.lights.push_back(l);
    }
    s.lights.push_back(Light::directional({0, 0, -1}, {0.2, 0.2, 0.2}));
    GBuffer g(150, 90, true, true);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(4.0 * (x + 0.5) / g.width - 2);
            g.py[i] = float(4.0 * (y + 0.5) / g.height - 2);
            g.pz[i] = float(0.05 * std::sin(x * 0.3));
            g.nx[i] = 0.1f; g.ny[i] = 0.0f; g.nz[i] = 1.0f;
            g.coverage[i] = (x * 7 + y * 3) % 11 == 0 ? 0.0f : 1.0f;
        }
    for (Precision p : {Precision::Precise, Precision::Oct16}) {
        ShadeOptions culled, plain;
        culled.precision = plain.precision = p;
        culled.cull_stats = true; // measure lights_per_pixel
        plain.cull = false;
        const Image a = engine().shade(g, s, culled);
        const double per_pixel = engine().last_stats().lights_per_pixel;
        CHECK_THAT(engine().last_stats().build_options, Catch::Matchers::Contains("#define CULL 1"));
        const Image b = engine().shade(g, s, plain);
        INFO(to_string(p) << ": culled evaluates " << per_pixel << " lights per tile of 151");
        CHECK(per_pixel < 60);
        std::size_t differ = 0;
        for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i) differ += a.rgb[i] != b.rgb[i];
        CHECK(differ == 0);
        CHECK(compare(a, reference::shade_image<double>(g, s)).max_rel <= mode_tolerance(p));
    }
}

TEST_CASE("culling reads half and oct16 G-buffers as the shading does", "[specialise][cull]") {
    // The cull kernel bounds the lit positions with the shading kernel's G-buffer
    // loader: in half mode it reads half planes, in oct16 mode it decodes the packed
    // normals (a normal near (0, 0, -1) packs to the word 0, which read as a float is a
    // zero normal, i.e. background: its tiles lost the lights below the surface).
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    Scene s;
    s.eye = {0, 0, 3};
    s.materials = {Material{{0.1, 0.1, 0.1}, {0.6, 0.5, 0.4}, {0.3, 0.3, 0.3}, 16}};
    for (int j = 0; j < 120; ++j) {
        const double z = j % 2 == 0 ? 0.3 : -0.3; // above and below the surface
        Light l = j % 6 == 0 ? Light::spot({4 * u(rng) - 2, 4 * u(rng) - 2, 2 * z}, {0, 0, z > 0 ? -1 : 1}, {2, 2, 2}, 50, 30)
                             : Light::point({4 * u(rng) - 2, 4 * u(rng) - 2, z}, {1, 0.8, 0.6});
        l.range = 0.3 + 0.4 * u(rng);
        s.lights.push_back(l);
    }
    GBuffer g(150, 90, true, true);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(4.0 * (x + 0.5) / g.width - 2);
            g.py[i] = float(4.0 * (y + 0.5) / g.height - 2);
            g.pz[i] = float(0.05 * std::sin(x * 0.3));
            const bool down = x >= g.width / 2; // faces the lights below
            g.nx[i] = down ? -1e-7f : 0.1f;
            g.ny[i] = down ? -1e-7f : 0.0f;
            g.nz[i] = down ? -1.0f : 1.0f;
            g.coverage[i] = (x * 7 + y * 3) % 11 == 0 ? 0.0f : 1.0f;
        }
    for (Precision p : {Precision::Half, Precision::Oct16}) {
        for (KernelKind kind : {KernelKind::Specialised, KernelKind::Generic}) {
            ShadeOptions culled, plain;
            culled.precision = plain.precision = p;
            culled.kernel = plain.kernel = kind;
            plain.cull = false;
            culled.cull_stats = true; // read the per-tile masks back for lights_per_pixel
            ShadeStats culled_stats, plain_stats;
            const Image a = engine().shade(g, s, culled, &culled_stats);
            const double culled_lights = culled_stats.lights_per_pixel;
            CHECK_THAT(culled_stats.build_options, Catch::Matchers::Contains("#define CULL 1"));
            const Image b = engine().shade(g, s, plain, &plain_stats);
            const double plain_lights = plain_stats.lights_per_pixel;
            CHECK_THAT(plain_stats.build_options, Catch::Matchers::Contains("#define CULL 0"));
            INFO(to_string(p) << (kind == KernelKind::Generic ? " generic" : " specialised") << ": culled evaluates "
                              << culled_lights << " lights per tile, unculled " << plain_lights);
            CHECK(plain_lights == 120);
            CHECK(culled_lights < 0.5 * plain_lights);
            std::size_t differ = 0, lit_below = 0;
            for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i) differ += a.rgb[i] != b.rgb[i];
            for (int y = 0; y < g.height; ++y)
                for (int x = g.width / 2; x < g.width; ++x)
                    lit_below += b.rgb[3 * g.index(x, y)] > 0.1f; // the lights below do reach
            CHECK(differ == 0);
            CHECK(lit_below > 100);
        }
    }
}

TEST_CASE("threshold culling of unranged lights is a bounded precision trade", "[specialise][cull]") {
    Scene s;
    s.eye = {0, 0, 3};
    s.materials = {Material{{0.1, 0.1, 0.1}, {0.6, 0.5, 0.4}, {0.0, 0.0, 0.0}, 16}};
    for (int j = 0; j < 40; ++j) s.lights.push_back(Light::point({-2 + 0.1 * j, 0.5 * std::sin(j), 0.3}, {0.01, 0.01, 0.01}));
    GBuffer g(120, 60);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(4.0 * (x + 0.5) / g.width - 2);
            g.py[i] = float(2.0 * (y + 0.5) / g.height - 1);
            g.nz[i] = 1.0f;
        }
    const Image want = reference::shade_image<double>(g, s);
    ShadeOptions o;
    o.cull_threshold = 1e-2;
    o.cull_stats = true;
    const Image got = engine().shade(g, s, o);
    CHECK(engine().last_stats().lights_per_pixel < 30);
    // Each culled light contributes below the threshold: the error is bounded by
    // n_lights * threshold in absolute terms.
    const ErrorMetrics e = compare(got, want, 1.0);
    INFO(e.describe());
    CHECK(e.max_abs <= 40 * 1e-2);
    CHECK(e.max_abs > 0); // it is a trade, not exact
}

TEST_CASE("the program cache builds once per feature set and rebuilds on a change", "[specialise][cache]") {
    EngineOptions eo;
    eo.tiered = false; // no general program built behind the first frame
    Engine e(eo);
    Scene s;
    s.lights = {Light::point({0, 0, 2}, {1, 1, 1})};
    const GBuffer g = sphere_gbuffer(32, 32);
    e.shade(g, s);
    CHECK_FALSE(e.last_stats().cache_hit);
    CHECK(e.cache_stats().builds == 1);
    for (int frame = 0; frame < 5; ++frame) {
        s.lights[0].position.x = 0.1 * frame; // same features, other values
        e.shade(g, s);
        CHECK(e.last_stats().cache_hit);
        CHECK(e.last_stats().build_ms == 0);
    }
    CHECK(e.cache_stats().builds == 1);
    CHECK(e.cache_stats().hits == 5);
    s.lights.push_back(Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 20)); // a new feature
    e.shade(g, s);
    CHECK_FALSE(e.last_stats().cache_hit);
    CHECK(e.cache_stats().builds == 2);
    ShadeOptions native;
    native.precision = Precision::Native; // another precision mode is another program
    e.shade(g, s, native);
    CHECK(e.cache_stats().builds == 3);
    e.shade(g, s);
    CHECK(e.last_stats().cache_hit);
}

TEST_CASE("the generic kernel shades a G-buffer without a material plane", "[specialise]") {
    GBuffer g(300, 200, /*with_material=*/false, /*with_coverage=*/false);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        g.px[i] = float(i % 300) / 150.0f - 1.0f;
        g.nz[i] = 1.0f;
    }
    Scene s = feature_scene(2047u, 3);
    s.materials.resize(1);
    ShadeOptions gen;
    gen.kernel = KernelKind::Generic;
    const ErrorMetrics e = compare(engine().shade(g, s, gen), reference::shade_image<double>(g, s));
    INFO(e.describe());
    CHECK(e.max_rel <= kPreciseRel);
}
