// The test-support library itself (support/image_compare.hpp): the error metrics on
// hand-made images with known answers, and the sampled double reference against
// reference::shade_image. Every kernel test's verdict goes through these.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;
using Catch::Matchers::WithinRel;
using testsupport::ReferenceImage;

namespace {

Image filled(int w, int h, float v) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y)[c] = v;
    return img;
}

} // namespace

TEST_CASE("support: an exact match has no error", "[support][unit]") {
    const Image a = filled(5, 4, 0.375f);
    const ErrorMetrics e = compare(a, a);
    CHECK(e.compared == 5 * 4 * 3);
    CHECK(e.max_rel == 0);
    CHECK(e.max_abs == 0);
    CHECK(e.mean_abs == 0);
    CHECK(std::isinf(e.psnr_db));
    CHECK(e.max_srgb8 == 0);
    CHECK(e.srgb8_diff_count == 0);
    CHECK(e.nonfinite == 0);
    CHECK(e.negative == 0);
    CHECK(e.worst_x == -1);
    CHECK(e.worst_c == -1);
    CHECK(e.rel_floor == testsupport::kRelFloor);
}

TEST_CASE("support: a known relative error, and where it is", "[support][unit]") {
    const Image want = filled(6, 3, 2.0f);
    Image got = want;
    got.at(4, 1)[2] = 2.25f; // rel 0.125, abs 0.25
    got.at(1, 2)[0] = 2.125f; // smaller: not the worst
    const ErrorMetrics e = compare(got, want);
    INFO(e.describe());
    CHECK(e.max_rel == 0.125);
    CHECK(e.max_abs == 0.25);
    CHECK_THAT(e.mean_abs, WithinRel(0.375 / (6 * 3 * 3), 1e-12));
    CHECK(e.worst_x == 4);
    CHECK(e.worst_y == 1);
    CHECK(e.worst_c == 2);
    CHECK(e.worst_got == 2.25f);
    CHECK(e.worst_want == 2.0);
    // Above 1 both clamp to white: no PSNR or sRGB8 difference.
    CHECK(std::isinf(e.psnr_db));
    CHECK(e.max_srgb8 == 0);
}

TEST_CASE("support: below the floor the error is absolute", "[support][unit]") {
    const Image want = filled(2, 2, 0.0f);
    Image got = want;
    got.at(1, 0)[1] = 2e-4f;
    const double d = double(2e-4f);
    const ErrorMetrics def = compare(got, want);
    CHECK_THAT(def.max_rel, WithinRel(d / 1e-3, 1e-12)); // default floor 1e-3
    CHECK(def.max_abs == d);
    const ErrorMetrics one = compare(got, want, 1.0);
    CHECK(one.max_rel == d);
    CHECK(one.rel_floor == 1.0);
    // Above the floor the floor does not matter.
    Image big = filled(2, 2, 0.5f), big_got = big;
    big_got.at(0, 1)[0] = 0.625f;
    CHECK(compare(big_got, big).max_rel == 0.25);
    CHECK(compare(big_got, big, 1e-6).max_rel == 0.25);
}

TEST_CASE("support: NaN and Inf are counted as non-finite, negatives apart", "[support][unit]") {
    const Image want = filled(4, 1, 0.5f);
    Image got = want;
    got.at(0, 0)[0] = std::numeric_limits<float>::quiet_NaN();
    got.at(1, 0)[1] = std::numeric_limits<float>::infinity();
    got.at(2, 0)[2] = -std::numeric_limits<float>::infinity();
    got.at(3, 0)[0] = -0.25f;
    const ErrorMetrics e = compare(got, want);
    INFO(e.describe());
    CHECK(e.compared == 12);
    CHECK(e.nonfinite == 3);
    CHECK(e.negative == 1);
    // Only the finite -0.25 enters the figures: rel 0.75 / 0.5.
    CHECK(e.max_rel == 1.5);
    CHECK(e.max_abs == 0.75);
    CHECK(e.worst_x == 3);
    CHECK(std::isfinite(e.mean_abs));
    CHECK(std::isfinite(e.psnr_db));
}

TEST_CASE("support: PSNR and the sRGB8 level difference", "[support][unit]") {
    // Linear segment of sRGB (c <= 0.0031308): level = round(12.92 * 255 * c), so
    // 0.001 -> 3 and 0.002 -> 7: 4 levels apart.
    REQUIRE(srgb_encode8(0.001f) == 3);
    REQUIRE(srgb_encode8(0.002f) == 7);
    REQUIRE(srgb_encode8(0.00105f) == 3);
    const Image want = filled(3, 2, 0.001f);
    Image got = want;
    got.at(2, 1)[1] = 0.002f;
    got.at(0, 0)[0] = 0.00105f; // still level 3
    const ErrorMetrics e = compare(got, want);
    CHECK(e.max_srgb8 == 4);
    CHECK(e.srgb8_diff_count == 1);

    // Every value off by 0.1 in [0,1]: MSE 0.01, PSNR 20 dB.
    const ErrorMetrics p = compare(filled(4, 4, 0.1f), filled(4, 4, 0.0f));
    CHECK_THAT(p.psnr_db, WithinRel(20.0, 1e-6));
    CHECK_THAT(p.mean_abs, WithinRel(double(0.1f), 1e-12));
    CHECK(p.max_srgb8 == srgb_encode8(0.1f));
}

TEST_CASE("support: a row sample compares its rows only", "[support][unit]") {
    ReferenceImage want;
    want.width = 3;
    want.height = 5;
    want.row_step = 2;
    want.rows = {0, 2, 4};
    want.rgb.assign(3 * 3 * 3, 1.0);
    Image got = filled(3, 5, 1.0f);
    got.at(1, 1)[0] = 7.0f; // row 1 is not sampled
    got.at(2, 4)[1] = 1.5f;
    const ErrorMetrics e = compare(got, want);
    CHECK(e.compared == 27);
    CHECK(e.max_rel == 0.5);
    CHECK(e.worst_x == 2);
    CHECK(e.worst_y == 4);
    CHECK(e.worst_c == 1);
    CHECK_THROWS_AS(compare(filled(3, 4, 1.0f), want), std::invalid_argument);
    CHECK_THROWS_AS(compare(filled(3, 4, 1.0f), filled(4, 3, 1.0f)), std::invalid_argument);
}

TEST_CASE("support: the sampled reference is reference::shade_image before rounding", "[support][unit]") {
    const GBuffer g = random_gbuffer(11, 23, 9, 3);
    const Scene s = random_scene(11, 6, 3);
    const Image rounded = reference::shade_image<double>(g, s);
    const ReferenceImage full = testsupport::reference_image(g, s);
    REQUIRE(full.rows.size() == 9);
    REQUIRE(full.pixels() == 23 * 9);
    std::size_t differ = 0;
    for (std::size_t k = 0; k < full.rows.size(); ++k)
        for (int x = 0; x < g.width; ++x)
            for (int c = 0; c < 3; ++c)
                if (float(full.at(k, x)[c]) != rounded.at(x, full.rows[k])[c]) ++differ;
    CHECK(differ == 0);
    // Against its own rounding the error is float rounding at most.
    CHECK(compare(rounded, full).max_rel <= 0x1p-24);

    const ReferenceImage rows = testsupport::reference_rows(g, s, 4);
    CHECK(rows.rows == std::vector<int>{0, 4, 8});
    for (std::size_t k = 0; k < rows.rows.size(); ++k)
        for (int x = 0; x < g.width; ++x)
            for (int c = 0; c < 3; ++c) CHECK(rows.at(k, x)[c] == full.at(std::size_t(rows.rows[k]), x)[c]);
}

TEST_CASE("support: the reference saturates as the output contract says", "[support][unit]") {
    // A point light of absurd power next to the surface: beyond FLT_MAX in double.
    GBuffer g(2, 1, true, false);
    for (std::size_t i = 0; i < 2; ++i) {
        g.pz[i] = 0.0f;
        g.nz[i] = 1.0f;
    }
    g.px[1] = 0.5f;
    Scene s;
    s.eye = {0, 0, 2};
    s.lights = {Light::point({0, 0, 1e-3}, {1e300, 1e300, 1e300})};
    const ReferenceImage r = testsupport::reference_image(g, s);
    const double fmax = double(std::numeric_limits<float>::max());
    for (int c = 0; c < 3; ++c) {
        CHECK(r.at(0, 0)[c] == fmax);
        CHECK(r.at(0, 0)[c] == double(reference::shade_image<double>(g, s).at(0, 0)[c]));
    }
}
