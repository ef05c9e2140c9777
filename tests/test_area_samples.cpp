// The area light's samples (docs/model.md section 6, include/clshade/area_samples.hpp):
// each sample's visibility point stays in its cell, moves from point to point, is the
// same in every run (a function of integers), and the engine's shadows follow it in
// every run and whichever thread casts a plane.
#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include <clshade/area_samples.hpp>
#include <clshade/shapes.hpp>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

TEST_CASE("area samples: every visibility point lies in its own cell, jittered per point", "[unit][area]") {
    for (int k : {1, 2, 4, 7}) {
        // Orthogonal edges of different lengths, off the origin.
        const Light l = Light::area({0.3, 2.0, -0.4}, {1.5, 0, 0}, {0, 0, -0.5}, {1, 1, 1}, k);
        for (std::uint32_t light : {0u, 3u})
            for (int a = 0; a < k; ++a)
                for (int b = 0; b < k; ++b) {
                    const AreaSampleCell c = area_sample_cell(l, light, a, b);
                    std::set<double> seen_u;
                    for (std::uint32_t y = 0; y < 16; ++y)
                        for (std::uint32_t x = 0; x < 16; ++x) {
                            const glm::dvec2 j = area_sample_jitter(x, y, light, std::uint32_t(a * k + b));
                            REQUIRE(j.x >= 0.0);
                            REQUIRE(j.x < 1.0);
                            REQUIRE(j.y >= 0.0);
                            REQUIRE(j.y < 1.0);
                            REQUIRE(j.x * 0x1p24 == std::floor(j.x * 0x1p24)); // a multiple of 2^-24
                            seen_u.insert(j.x);
                            // The point, in the cell's coordinates: within [a, a + 1) x [b, b + 1).
                            const glm::dvec3 S = area_visibility_point(c, x, y);
                            const double u = (glm::dot(S - l.position, l.u) / glm::dot(l.u, l.u) + 0.5) * k;
                            const double w = (glm::dot(S - l.position, l.v) / glm::dot(l.v, l.v) + 0.5) * k;
                            REQUIRE(u >= a - 1e-9);
                            REQUIRE(u <= a + 1 + 1e-9);
                            REQUIRE(w >= b - 1e-9);
                            REQUIRE(w <= b + 1 + 1e-9);
                        }
                    CHECK(seen_u.size() >= 250); // 256 points: not one fixed point
                }
    }
}

TEST_CASE("area samples: the jitter is uniform over the cell and fixed by its four integers", "[unit][area]") {
    // A quarter of 4096 jitters in each quadrant of the cell, within a few percent.
    int quadrant[4] = {0, 0, 0, 0};
    double sum = 0;
    for (std::uint32_t i = 0; i < 4096; ++i) {
        const glm::dvec2 j = area_sample_jitter(i % 64, i / 64, 1, 5);
        ++quadrant[(j.x >= 0.5) + 2 * (j.y >= 0.5)];
        sum += j.x + j.y;
    }
    for (int q : quadrant) CHECK(std::abs(q - 1024) < 100);
    CHECK(std::abs(sum / 8192 - 0.5) < 0.01);
    // Neighbouring pixels, lights and samples get different jitters.
    const glm::dvec2 j0 = area_sample_jitter(10, 20, 0, 0);
    CHECK(j0 != area_sample_jitter(11, 20, 0, 0));
    CHECK(j0 != area_sample_jitter(10, 21, 0, 0));
    CHECK(j0 != area_sample_jitter(10, 20, 1, 0));
    CHECK(j0 != area_sample_jitter(10, 20, 0, 1));
    CHECK(j0 != area_sample_jitter(20, 10, 0, 0));
    // The pattern is part of what an image is: pinned, so a change to it is seen.
    const glm::dvec2 pinned = area_sample_jitter(3, 5, 1, 2);
    CHECK(pinned.x * 0x1p24 == 1446860.0);
    CHECK(pinned.y * 0x1p24 == 813983.0);
}

namespace {

GBuffer floor_gbuffer(int w, int h) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(((x + 0.5) / w * 2 - 1) * 2.0);
            g.pz[i] = float(((y + 0.5) / h * 2 - 1) * 2.0);
            g.ny[i] = 1.0f;
        }
    return g;
}

} // namespace

TEST_CASE("area penumbrae are the same in every run, engine and plane partition", "[shadows][area]") {
    // A sphere over the floor under a 3 x 3 area light: 9 planes. On the machine's
    // threads the exact mode casts whole rounds of planes one thread each and the rest
    // with every thread; with a point light added the area light's planes fall
    // differently. Its split output must not change, nor the beauty between runs,
    // engines and modes' own reruns.
    GBuffer g = floor_gbuffer(72, 56);
    Scene s;
    s.eye = {0, 10, 0};
    s.materials = {Material{{0, 0, 0}, {0.8, 0.8, 0.8}, {0.2, 0.2, 0.2}, 16}};
    Mesh sphere = icosphere(0.5, 2);
    for (glm::vec3& p : sphere.positions) p += glm::vec3(0.1f, 1.0f, 0.0f);
    s.occluders = {sphere};
    s.lights = {Light::area({0.2, 2.5, 0.1}, {1.6, 0, 0}, {0, 0, 1.6}, {6, 6, 6}, 3)}; // emits downwards
    Scene with_point = s;
    with_point.lights.push_back(Light::point({-0.5, 2.0, 0.4}, {4, 4, 4}));
    for (ShadowMode mode : {ShadowMode::Exact, ShadowMode::Fast}) {
        ShadeOptions o;
        o.shadows = mode;
        o.shadow_stride = 4;
        o.aovs.lights = {0};
        INFO(to_string(mode));
        std::vector<Layer> a1, a2, b, fresh_layers;
        Image i1, i2, i3, ib;
        engine().shade(g, s, i1, a1, o);
        engine().shade(g, s, i2, a2, o);
        Engine fresh;
        fresh.shade(g, s, i3, fresh_layers, o);
        engine().shade(g, with_point, ib, b, o);
        CHECK(i1.rgb == i2.rgb);
        CHECK(i1.rgb == i3.rgb);
        REQUIRE(a1.size() == 1);
        REQUIRE(b.size() == 1);
        CHECK(a1[0].image.rgb == a2[0].image.rgb);
        CHECK(a1[0].image.rgb == fresh_layers[0].image.rgb);
        CHECK(a1[0].image.rgb == b[0].image.rgb);
        const Image want = reference::shade_image<double>(g, s);
        if (mode == ShadowMode::Exact) CHECK(compare(i1, want).max_rel <= kPreciseRel);
        // A penumbra: pixels that see some of the samples but not all.
        std::size_t between = 0;
        const Image dark = engine().shade(g, [&] { Scene d = s; d.lights.clear(); return d; }());
        ShadeOptions plain;
        const Image open = engine().shade(g, [&] { Scene u = s; u.lights[0].shadows = false; return u; }(), plain);
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            between += i1.rgb[3 * i] > dark.rgb[3 * i] && i1.rgb[3 * i] < open.rgb[3 * i];
        CHECK(between > 100);
    }
}
