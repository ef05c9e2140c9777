// EncodedGBuffer: a G-buffer converted once, shaded many times (relighting). It must
// give exactly what shade(GBuffer) gives, and keep every check shade(GBuffer) makes.
#include <catch2/catch.hpp>

#include <cstring>
#include <limits>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {
bool same_bits(const Image& a, const Image& b) {
    if (a.width != b.width || a.height != b.height) return false;
    for (std::size_t i = 0; i < 3 * a.pixel_count(); ++i)
        if (std::memcmp(&a.rgb[i], &b.rgb[i], sizeof(float)) != 0) return false;
    return true;
}
} // namespace

TEST_CASE("an encoded G-buffer shades exactly like the G-buffer, in every mode", "[encoded]") {
    for (bool coverage : {false, true}) {
        const GBuffer g = random_gbuffer(7, 45, 23, 3, coverage);
        for (std::uint32_t seed : {1u, 2u}) {
            const Scene s = random_scene(seed, 6, 3);
            for (Precision p : all_precisions()) {
                INFO(to_string(p) << (coverage ? " with coverage" : "") << ", scene " << seed);
                ShadeOptions o;
                o.precision = p;
                const EncodedGBuffer e(g, p, s.eye);
                CHECK(e.width() == g.width);
                CHECK(e.height() == g.height);
                CHECK(e.precision() == p);
                const Image want = engine().shade(g, s, o);
                const Image got = engine().shade(e, s, o);
                CHECK(same_bits(got, want));
                // Shading it again (other lights, same encoding) still matches. The
                // lights move and change colour but keep their types, so the program
                // is the one just built (a kernel build per mode is the test's cost).
                Scene s2 = s;
                for (Light& l : s2.lights) {
                    l.position += dvec3(0.3, -0.2, 0.1);
                    l.color *= 0.7;
                }
                CHECK(same_bits(engine().shade(e, s2, o), engine().shade(g, s2, o)));
                CHECK(engine().last_stats().cache_hit);
            }
        }
    }
}

TEST_CASE("an encoded G-buffer keeps shade()'s checks", "[encoded][validation]") {
    GBuffer g = random_gbuffer(3, 20, 10, 2);
    Scene s = random_scene(3, 4, 2);

    SECTION("the precision must be the encoded one") {
        const EncodedGBuffer e(g, Precision::Half, s.eye);
        ShadeOptions o; // precise
        try {
            engine().shade(e, s, o);
            FAIL("accepted a precise shade of a half encoding");
        } catch (const ValidationError& err) {
            CHECK_THAT(std::string(err.what()), Catch::Matchers::Contains("options.precision") &&
                                                    Catch::Matchers::Contains("half"));
        }
    }
    SECTION("material indices beyond the scene's materials are named with the pixel") {
        g.material[g.index(4, 6)] = 9;
        const EncodedGBuffer e(g, Precision::Precise);
        try {
            engine().shade(e, s);
            FAIL("accepted material 9 of 2");
        } catch (const ValidationError& err) {
            CHECK_THAT(std::string(err.what()), Catch::Matchers::Contains("index 9 at pixel (4, 6)"));
        }
    }
    SECTION("NaN and Inf at lit pixels are rejected, or masked and counted") {
        g.coverage.clear();
        g.px[g.index(2, 1)] = std::numeric_limits<float>::quiet_NaN();
        g.ny[g.index(5, 3)] = -std::numeric_limits<float>::infinity();
        for (Precision p : all_precisions()) {
            INFO(to_string(p));
            const EncodedGBuffer e(g, p, s.eye);
            CHECK(e.invalid_pixels() == 2);
            ShadeOptions o;
            o.precision = p;
            try {
                engine().shade(e, s, o);
                FAIL("accepted NaN input");
            } catch (const ValidationError& err) {
                CHECK_THAT(std::string(err.what()), Catch::Matchers::Contains("(2, 1)"));
            }
            o.mask_invalid = true;
            const Image img = engine().shade(e, s, o);
            CHECK(engine().last_stats().invalid_pixels == 2);
            for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i) REQUIRE(std::isfinite(img.rgb[i]));
            CHECK(img.rgb[3 * g.index(2, 1)] == float(s.background.x));
        }
    }
    SECTION("an unpadded G-buffer is rejected when encoding") {
        g.nz.resize(5);
        CHECK_THROWS_AS(EncodedGBuffer(g, Precision::Precise), ValidationError);
    }
}
