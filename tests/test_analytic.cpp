// Closed-form checks that do not lean on the reference (pbrt-v4's manner).
#include <catch2/catch.hpp>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;
using Catch::Matchers::WithinRel;

namespace {

/// One pixel at the origin with normal +z.
GBuffer one_pixel(glm::vec3 N = {0, 0, 1}) {
    GBuffer g(1, 1);
    g.nx[0] = N.x; g.ny[0] = N.y; g.nz[0] = N.z;
    return g;
}

Scene diffuse_only(dvec3 kd = dvec3(0.8, 0.6, 0.4)) {
    Scene s;
    s.eye = {0, 0, 5};
    s.materials = {Material{dvec3(0.0), kd, dvec3(0.0), 10}};
    return s;
}

} // namespace

TEST_CASE("a directional light at angle theta gives kd * I * cos(theta)", "[analytic]") {
    const GBuffer g = one_pixel();
    for (double deg : {0.0, 10.0, 37.0, 60.0, 85.0, 89.9}) {
        const double th = deg * 3.14159265358979323846 / 180;
        Scene s = diffuse_only();
        // Light travels towards -z tilted by theta: L = -D makes angle theta with n.
        s.lights = {Light::directional({-std::sin(th), 0, -std::cos(th)}, {1.0, 2.0, 0.5})};
        const Image img = engine().shade(g, s);
        const double c = std::cos(th);
        INFO("theta " << deg);
        CHECK_THAT(img.rgb[0], WithinRel(float(0.8 * 1.0 * c), 2e-6f));
        CHECK_THAT(img.rgb[1], WithinRel(float(0.6 * 2.0 * c), 2e-6f));
        CHECK_THAT(img.rgb[2], WithinRel(float(0.4 * 0.5 * c), 2e-6f));
    }
}

TEST_CASE("doubling a point light's distance quarters its contribution", "[analytic]") {
    const GBuffer g = one_pixel();
    for (double d : {0.5, 1.0, 3.0, 100.0}) {
        Scene s = diffuse_only();
        s.lights = {Light::point({0, 0, d}, {1, 1, 1})};
        const float near = engine().shade(g, s).rgb[0];
        s.lights = {Light::point({0, 0, 2 * d}, {1, 1, 1})};
        const float far = engine().shade(g, s).rgb[0];
        INFO("d = " << d);
        CHECK_THAT(near, WithinRel(float(0.8 / (d * d)), 2e-6f));
        CHECK_THAT(near / far, WithinRel(4.0f, 4e-6f));
    }
}

TEST_CASE("a pixel outside a spot cone gets only ambient", "[analytic]") {
    const GBuffer g = one_pixel();
    Scene s = diffuse_only();
    s.materials[0].ka = {0.5, 0.5, 0.5};
    s.materials[0].ks = {1, 1, 1};
    s.ambient = {0.2, 0.1, 0.4};
    // Spot at (3, 0, 1) pointing straight down: the origin is ~72 degrees off its axis.
    for (double inner : {20.0, 30.0}) {
        s.lights = {Light::spot({3, 0, 1}, {0, 0, -1}, {50, 50, 50}, 30, inner, 2)};
        const Image img = engine().shade(g, s);
        CHECK(img.rgb[0] == float(0.5 * 0.2));
        CHECK(img.rgb[1] == float(0.5 * 0.1));
        CHECK(img.rgb[2] == float(0.5 * 0.4));
    }
    // And inside the cone, on its axis, the full 1/d^2 light arrives.
    s.lights = {Light::spot({0, 0, 2}, {0, 0, -1}, {4, 4, 4}, 30, 20, 2)};
    s.materials[0].ks = dvec3(0.0);
    CHECK_THAT(engine().shade(g, s).rgb[0], WithinRel(float(0.5 * 0.2 + 0.8 * 4 / 4.0), 2e-6f));
}

TEST_CASE("a light behind the surface adds nothing, whatever the shininess", "[analytic]") {
    const GBuffer g = one_pixel();
    for (double sh : {0.0, 1e-3, 1.0, 32.0, 1e6}) {
        for (SpecularModel model : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
            Scene s = diffuse_only();
            s.specular = model;
            s.materials[0] = Material{{0.3, 0.3, 0.3}, {1, 1, 1}, {1, 1, 1}, sh};
            s.ambient = {0.1, 0.1, 0.1};
            s.lights = {Light::point({0.3, 0.2, -1.0}, {10, 10, 10}),
                        Light::directional({0, 0, 1}, {5, 5, 5}),
                        Light::spot({0, 0, -2}, {0, 0, 1}, {9, 9, 9}, 60, 50),
                        Light::area({0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {9, 9, 9})};
            const Image img = engine().shade(g, s);
            INFO("shininess " << sh << " " << to_string(model));
            CHECK(img.rgb[0] == float(0.3 * 0.1));
        }
    }
}

TEST_CASE("shininess 0 gives every lit pixel the whole ks term", "[analytic]") {
    const GBuffer g = one_pixel();
    Scene s = diffuse_only(dvec3(0.0));
    s.materials[0].ks = {0.25, 0.5, 1.0};
    s.materials[0].shininess = 0;
    s.lights = {Light::directional({-0.8, 0, -0.2}, {2, 2, 2})}; // grazing, far from the mirror
    const Image img = engine().shade(g, s);
    CHECK_THAT(img.rgb[0], WithinRel(0.5f, 1e-6f));
    CHECK_THAT(img.rgb[2], WithinRel(2.0f, 1e-6f));
}

TEST_CASE("ambient counts once with many lights", "[analytic]") {
    const GBuffer g = one_pixel();
    Scene s = diffuse_only(dvec3(0.0));
    s.materials[0].ka = {0.5, 0.25, 1.0};
    s.ambient = {0.1, 0.1, 0.1};
    for (int i = 0; i < 10; ++i) s.lights.push_back(Light::ambient({0.01, 0.02, 0.03}));
    for (int i = 0; i < 5; ++i) s.lights.push_back(Light::point({0, 0, -1.0 - i}, {1, 1, 1})); // behind
    const Image img = engine().shade(g, s);
    CHECK_THAT(img.rgb[0], WithinRel(float(0.5 * 0.2), 1e-6f));
    CHECK_THAT(img.rgb[1], WithinRel(float(0.25 * 0.3), 1e-6f));
    CHECK_THAT(img.rgb[2], WithinRel(float(1.0 * 0.4), 1e-6f));
}

TEST_CASE("background pixels take the background colour and are not fogged", "[analytic]") {
    GBuffer g(3, 1, true, true);
    g.nz[0] = 1; g.coverage[0] = 1;              // lit
    g.nz[1] = 1; g.coverage[1] = 0;              // masked out
    g.px[2] = std::numeric_limits<float>::infinity(); // zero normal: background, Inf ignored
    Scene s = diffuse_only();
    s.background = {0.25, 0.5, 0.75};
    s.fog = Fog{FogMode::Exp, 0, 1, 10.0, {1, 0, 0}};
    s.lights = {Light::directional({0, 0, -1}, {1, 1, 1})};
    const Image img = engine().shade(g, s);
    for (int i : {1, 2}) {
        CHECK(img.rgb[3 * i] == 0.25f);
        CHECK(img.rgb[3 * i + 1] == 0.5f);
        CHECK(img.rgb[3 * i + 2] == 0.75f);
    }
    CHECK(img.rgb[1] < 1e-10f); // fogged nearly to (1, 0, 0)
}

TEST_CASE("a light exactly on the point adds nothing", "[analytic]") {
    GBuffer g(1, 1);
    g.px[0] = 0.5f; g.py[0] = -0.25f; g.pz[0] = 1.0f; g.nz[0] = 1;
    Scene s = diffuse_only();
    s.materials[0].ks = dvec3(1.0);
    s.lights = {Light::point({0.5, -0.25, 1.0}, {100, 100, 100})};
    const Image img = engine().shade(g, s);
    CHECK(img.rgb[0] == 0.0f);
    CHECK(img.rgb[1] == 0.0f);
}
