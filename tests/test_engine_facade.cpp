// The engine facade: statistics per call, prepare() and the bounded program cache,
// threads, moved-from engines, G-buffer validation before allocation.
#include <catch2/catch.hpp>

#include <cstring>
#include <thread>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

bool same(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height &&
           std::memcmp(a.rgb.data(), b.rgb.data(), 3 * a.pixel_count() * sizeof(float)) == 0;
}

Scene lit(double x) {
    Scene s;
    s.lights = {Light::point({x, 0.5, 2}, {1, 1, 1}), Light::directional({0, -1, -1}, {0.2, 0.2, 0.2})};
    return s;
}

} // namespace

TEST_CASE("shade returns its statistics", "[engine][stats]") {
    const GBuffer g = sphere_gbuffer(48, 32);
    Image img(48, 32);
    const ShadeStats st = engine().shade(g, lit(0), img);
    CHECK(st.kernel_ms > 0);
    CHECK(st.total_ms > 0);
    CHECK(st.precision == Precision::Precise);
    CHECK_THAT(st.build_options, Catch::Matchers::Contains("#define N_POINT 1"));
    CHECK(engine().last_stats().build_options == st.build_options);
    ShadeStats out;
    const Image again = engine().shade(g, lit(0), ShadeOptions{}, &out);
    CHECK(out.cache_hit);
    CHECK(same(again, img));
}

TEST_CASE("points shaded in half or oct16 say they used precise", "[engine][stats]") {
    const Mesh m = uv_sphere(1.0, 8, 4);
    for (Precision p : {Precision::Half, Precision::Oct16, Precision::Native}) {
        ShadeOptions o;
        o.precision = p;
        ShadeStats sv, sf;
        const std::vector<float> v = engine().shade_vertices(m, lit(0), o, &sv);
        const std::vector<float> f = engine().shade_facets(m, lit(0), o, &sf);
        CHECK(sv.precision == point_precision(p));
        CHECK(sf.precision == point_precision(p));
        CHECK(v.size() == 3 * m.positions.size());
        CHECK(f.size() == 3 * m.triangle_count());
    }
    CHECK(point_precision(Precision::Half) == Precision::Precise);
    CHECK(point_precision(Precision::Native) == Precision::Native);
}

TEST_CASE("facet shading is repeatable and reuses its buffers", "[engine][facets]") {
    const Mesh a = uv_sphere(1.0, 12, 6), b = icosphere(0.5, 1);
    const std::vector<float> fa = engine().shade_facets(a, lit(0.3));
    const std::vector<float> fb = engine().shade_facets(b, lit(0.3));
    CHECK(engine().shade_facets(a, lit(0.3)) == fa); // a bigger mesh, then a smaller one
    CHECK(engine().shade_facets(b, lit(0.3)) == fb);
}

TEST_CASE("prepare builds ahead, and the program cache is bounded", "[engine][cache]") {
    EngineOptions eo;
    eo.program_cache_capacity = 2;
    Engine e(eo);
    const GBuffer g = sphere_gbuffer(32, 32);
    Scene one = lit(0), two = lit(0), three = lit(0);
    two.lights.push_back(Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 20));
    three.fog.mode = FogMode::Exp;
    three.fog.density = 0.1;
    const ShadeStats p = e.prepare(g, one);
    CHECK_FALSE(p.cache_hit);
    CHECK(p.build_ms > 0);
    Image img32(32, 32);
    const ShadeStats s = e.shade(g, one, img32);
    CHECK(s.cache_hit);
    CHECK(s.build_options == p.build_options);
    e.prepare(g, two);
    e.prepare(g, one);   // one is now the most recent
    e.prepare(g, three); // evicts two
    ProgramCacheStats cs = e.cache_stats();
    CHECK(cs.builds == 3);
    CHECK(cs.evictions == 1);
    CHECK(cs.entries == 2);
    CHECK(cs.capacity == 2);
    CHECK(e.prepare(g, one).cache_hit);
    CHECK_FALSE(e.prepare(g, two).cache_hit);
    CHECK(e.cache_stats().builds == 4);
    const EncodedGBuffer enc(g, Precision::Oct16);
    ShadeOptions oct;
    oct.precision = Precision::Oct16;
    CHECK_FALSE(e.prepare(enc, one, oct).cache_hit);
    Image img;
    CHECK(e.shade(enc, one, img, oct).cache_hit);
}

TEST_CASE("lights_per_pixel of culling is measured only when asked", "[engine][cull]") {
    GBuffer g(64, 64);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        g.px[i] = float(i % 64) / 16 - 2;
        g.py[i] = float(i / 64) / 16 - 2;
        g.nz[i] = 1;
    }
    Scene s;
    for (int j = 0; j < 8; ++j) {
        s.lights.push_back(Light::point({-2 + 0.5 * j, -2 + 0.5 * j, 0.1}, {1, 1, 1}));
        s.lights.back().range = 0.3;
    }
    ShadeOptions o;
    Image a, b;
    const ShadeStats plain = engine().shade(g, s, a, o);
    CHECK(plain.lights_per_pixel == 8); // the light count, an upper bound
    o.cull_stats = true;
    const ShadeStats measured = engine().shade(g, s, b, o);
    CHECK(measured.lights_per_pixel < 8);
    CHECK(same(a, b));
}

TEST_CASE("one engine shaded from two threads gives the sequential images", "[engine][threads]") {
    Engine e;
    const GBuffer g = random_gbuffer(7, 96, 64, 3);
    const Scene s1 = random_scene(1, 12, 3), s2 = random_scene(2, 5, 3, false);
    ShadeOptions half;
    half.precision = Precision::Half;
    const Image want1 = e.shade(g, s1), want2 = e.shade(g, s2, half);
    const Mesh m = uv_sphere(1.0, 16, 8);
    const std::vector<float> want3 = e.shade_facets(m, s1);
    bool ok1 = true, ok2 = true;
    std::thread t1([&] {
        for (int i = 0; i < 20; ++i) ok1 = same(e.shade(g, s1), want1) && e.shade_facets(m, s1) == want3 && ok1;
    });
    std::thread t2([&] {
        Image img;
        for (int i = 0; i < 20; ++i) {
            e.shade(g, s2, img, half);
            ok2 = same(img, want2) && ok2;
        }
    });
    t1.join();
    t2.join();
    CHECK(ok1);
    CHECK(ok2);
}

TEST_CASE("a moved-from engine throws clshade::Error", "[engine][validation]") {
    Engine a;
    Engine b(std::move(a));
    const GBuffer g = sphere_gbuffer(8, 8);
    CHECK_THROWS_AS(a.shade(g, lit(0)), Error); // NOLINT(bugprone-use-after-move)
    CHECK_THROWS_AS(a.device(), Error);
    CHECK_THROWS_AS(a.last_stats(), Error);
    CHECK_THROWS_AS(a.cache_stats(), Error);
    CHECK_THROWS_AS(a.shade_facets(uv_sphere(), lit(0)), Error);
    CHECK_THROWS_WITH(a.prepare(g, lit(0)), Catch::Matchers::Contains("moved from"));
    CHECK_NOTHROW(b.shade(g, lit(0)));
    a = std::move(b); // assignment revives it
    CHECK_NOTHROW(a.shade(g, lit(0)));
}

TEST_CASE("G-buffer sizes are validated before anything is allocated", "[engine][validation]") {
    auto path_of = [](auto&& f) {
        try {
            f();
        } catch (const ValidationError& e) {
            return e.path();
        } catch (const std::exception& e) {
            return std::string("other: ") + e.what();
        }
        return std::string("no throw");
    };
    GBuffer g;
    g.width = -5;
    g.height = 10;
    CHECK(path_of([&] { engine().shade(g, lit(0)); }) == "gbuffer.width");
    g.width = 10;
    g.height = -5;
    Image img;
    CHECK(path_of([&] { engine().shade(g, lit(0), img); }) == "gbuffer.height");
    CHECK(path_of([&] { engine().prepare(g, lit(0)); }) == "gbuffer.height");
    CHECK(path_of([&] { EncodedGBuffer enc(g, Precision::Half); }) == "gbuffer.height");
    g.width = g.height = 1 << 30;
    CHECK(path_of([&] { engine().shade(g, lit(0)); }) == "gbuffer.px");
    GBuffer short_material(16, 16);
    short_material.material.resize(5);
    CHECK(path_of([&] { engine().shade(short_material, lit(0)); }) == "gbuffer.material");
}
