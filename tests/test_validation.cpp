// Every invalid scene is rejected before a kernel runs, with the field and value.
#include <catch2/catch.hpp>

#include <functional>
#include <limits>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;

namespace {

Scene valid() {
    Scene s;
    s.lights = {Light::directional({0, -1, 0}, {1, 1, 1}), Light::point({0, 1, 1}, {1, 1, 1}),
                Light::spot({0, 2, 0}, {0, -1, 0}, {1, 1, 1}, 30, 20),
                Light::area({0, 2, 0}, {1, 0, 0}, {0, 0, 1}, {1, 1, 1})};
    s.materials = {Material{}, Material::metal({0.5, 0.5, 0.5}, 10)};
    return s;
}

void expect_rejected(const std::function<void(Scene&)>& edit, const std::string& path,
                     const std::string& value) {
    Scene s = valid();
    edit(s);
    GBuffer g(4, 4);
    g.nz.assign(g.nz.size(), 1.0f);
    Image out(4, 4);
    out.rgb.assign(out.rgb.size(), 42.0f);
    try {
        engine().shade(g, s, out);
        FAIL("accepted an invalid scene, expected an error at " << path);
    } catch (const ValidationError& e) {
        INFO(e.what());
        CHECK(e.path() == path);
        CHECK_THAT(std::string(e.what()), Contains(value));
    }
    CHECK(out.rgb[0] == 42.0f); // nothing was shaded
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

} // namespace

TEST_CASE("invalid scenes name the field and the value", "[validation]") {
    CHECK_NOTHROW(validate(valid()));
    expect_rejected([](Scene& s) { s.materials[1].shininess = -2; }, "materials[1].shininess", "-2");
    expect_rejected([](Scene& s) { s.materials[0].kd.y = kNaN; }, "materials[0].kd", "nan");
    expect_rejected([](Scene& s) { s.materials[0].ks.x = 1.5; }, "materials[0].ks", "1.5");
    expect_rejected([](Scene& s) { s.lights[0].direction = dvec3(0.0); }, "lights[0].direction", "[0, 0, 0]");
    expect_rejected([](Scene& s) { s.lights[2].direction = dvec3(0.0); }, "lights[2].direction", "[0, 0, 0]");
    expect_rejected([](Scene& s) { s.lights[2].inner_angle = 40; }, "lights[2].inner_angle", "40");
    expect_rejected([](Scene& s) { s.lights[2].outer_angle = 0; }, "lights[2].outer_angle", "0");
    expect_rejected([](Scene& s) { s.lights[2].outer_angle = 190; }, "lights[2].outer_angle", "190");
    expect_rejected([](Scene& s) { s.lights[2].exponent = -1; }, "lights[2].exponent", "-1");
    expect_rejected([](Scene& s) { s.lights[3].samples = 0; }, "lights[3].samples", "0");
    expect_rejected([](Scene& s) { s.lights[3].v = s.lights[3].u * 2.0; }, "lights[3].u", "zero area");
    expect_rejected([](Scene& s) { s.lights[1].attenuation = {0, 0, 0}; }, "lights[1].attenuation", "[0, 0, 0]");
    expect_rejected([](Scene& s) { s.lights[1].attenuation.kl = -1; }, "lights[1].attenuation", "-1");
    expect_rejected([](Scene& s) { s.lights[1].radius = -0.5; }, "lights[1].radius", "-0.5");
    expect_rejected([](Scene& s) { s.lights[1].range = 0.0; }, "lights[1].range", "0");
    expect_rejected([](Scene& s) { s.lights[1].color.z = -1; }, "lights[1].color", "-1");
    expect_rejected([](Scene& s) { s.lights[1].position.x = kNaN; }, "lights[1].position", "nan");
    expect_rejected([](Scene& s) { s.eye.z = std::numeric_limits<double>::infinity(); }, "eye", "inf");
    expect_rejected([](Scene& s) { s.fog = Fog{FogMode::Linear, 5, 2, 0, {0, 0, 0}}; }, "fog.start", "5");
    expect_rejected([](Scene& s) { s.fog = Fog{FogMode::Exp, 0, 1, -0.1, {0, 0, 0}}; }, "fog.density", "-0.1");
    expect_rejected([](Scene& s) { s.materials.clear(); }, "materials", "at least one");
}

TEST_CASE("a material index out of range is rejected with the pixel", "[validation]") {
    Scene s = valid();
    GBuffer g(5, 3);
    g.nz.assign(g.nz.size(), 1.0f);
    g.material[g.index(3, 2)] = 2; // the scene has 2 materials
    try {
        engine().shade(g, s);
        FAIL("accepted an out-of-range material index");
    } catch (const ValidationError& e) {
        CHECK_THAT(std::string(e.what()), Contains("(3, 2)") && Contains("index 2"));
    }
    // At a background pixel the index is ignored.
    g.nz[g.index(3, 2)] = 0;
    CHECK_NOTHROW(engine().shade(g, s));
}

TEST_CASE("an unpadded G-buffer is rejected, not read out of bounds", "[validation]") {
    GBuffer g(5, 3);
    g.px.resize(15);
    CHECK_THROWS_AS(engine().shade(g, valid()), ValidationError);
}

TEST_CASE("precision names parse and unknown ones are rejected", "[validation][unit]") {
    for (Precision p : all_precisions()) CHECK(parse_precision(to_string(p)) == p);
    CHECK_THROWS_WITH(parse_precision("turbo"), Contains("turbo"));
    CHECK(all_precisions().size() == 4);
    // The removed mode says so, and what to use instead.
    CHECK_THROWS_AS(parse_precision("fast"), ValidationError);
    CHECK_THROWS_WITH(parse_precision("fast"), Equals("precision: precision mode 'fast' was removed (it was at most "
                                                      "1.17x faster than precise at 100x the error); expected "
                                                      "precise, native, half or oct16"));
}

TEST_CASE("a device that does not exist is a clear error", "[validation]") {
    EngineOptions o;
    o.device = "no-such-device-xyz";
    CHECK_THROWS_WITH(Engine(o), Contains("no-such-device-xyz") && Contains("devices seen"));
}

TEST_CASE("enum values outside their enumeration are rejected, not shaded as something", "[validation]") {
    // A Scene or ShadeOptions built in code can hold any value of the underlying type.
    expect_rejected([](Scene& s) { s.lights[1].type = LightType(7); }, "lights[1].type", "7");
    expect_rejected([](Scene& s) { s.fog.mode = FogMode(9); }, "fog.mode", "9");
    expect_rejected([](Scene& s) { s.specular = SpecularModel(5); }, "specular", "5");
    GBuffer g(4, 4);
    g.nz.assign(g.nz.size(), 1.0f);
    auto rejected = [&](const std::function<void(ShadeOptions&)>& edit, const std::string& path) {
        ShadeOptions o;
        edit(o);
        try {
            engine().shade(g, valid(), o);
            FAIL("accepted an invalid option, expected an error at " << path);
        } catch (const ValidationError& e) {
            INFO(e.what());
            CHECK(e.path() == path);
        }
    };
    rejected([](ShadeOptions& o) { o.precision = Precision(9); }, "options.precision");
    rejected([](ShadeOptions& o) { o.kernel = KernelKind(4); }, "options.kernel");
    rejected([](ShadeOptions& o) { o.alpha = AlphaOutput(3); }, "options.alpha");
    rejected([](ShadeOptions& o) { o.shadows = ShadowMode(6); }, "options.shadows");
}
