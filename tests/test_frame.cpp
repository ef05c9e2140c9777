// The engine's frame model (src/engine/frame.hpp) without an OpenCL device: a
// G-buffer's planes by role, and the summary that every shade reads.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include <clshade/clshade.hpp>

#include "engine/frame.hpp"

using namespace clshade;
using namespace clshade::detail;

namespace {

/// 8 x 4 pixels: lit with a normal (0, 0, 1), some made background by each rule.
GBuffer mixed_gbuffer() {
    GBuffer g(8, 4, true, true);
    g.add_alpha();
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        g.px[i] = float(i);
        g.nz[i] = 1.0f;
        g.coverage[i] = 1.0f;
        g.alpha[i] = 0.5f;
        g.material[i] = std::uint32_t(i % 3);
    }
    g.nz[g.index(1, 0)] = 0.0f;                                        // no normal
    g.coverage[g.index(2, 0)] = 0.0f;                                  // the mask
    g.alpha[g.index(3, 0)] = 0.0f;                                     // alpha
    g.alpha[g.index(4, 0)] = std::numeric_limits<float>::quiet_NaN(); // NaN alpha: background
    return g;
}

} // namespace

TEST_CASE("frame_of: each role is the G-buffer's member, absent planes null", "[frame][unit]") {
    GBuffer g = mixed_gbuffer();
    g.origin_x = 3;
    g.display = Window{0, 0, 20, 10};
    const Frame f = frame_of(g);
    CHECK(f.width == 8);
    CHECK(f.height == 4);
    CHECK(f.floats(kPx) == g.px.data());
    CHECK(f.floats(kNz) == g.nz.data());
    CHECK(f[kMaterial].words() == g.material.data());
    CHECK(f[kMaterial].format == SampleFormat::Index);
    CHECK(f.floats(kMask) == g.coverage.data());
    CHECK(f.floats(kAlpha) == g.alpha.data());
    CHECK_FALSE(f.has(kKd));
    CHECK_FALSE(f.has(kKsB));
    CHECK(f.origin_x == 3);
    CHECK(f.display.width == 20);
    CHECK(f.plane_bytes(kPx) == padded_pixels(32) * 4);
    for (int r = 0; r < kRoles; ++r) // the one table of members by role
        if (Role(r) != kMaterial) CHECK(float_planes(g)[std::size_t(r)] != nullptr);
}

TEST_CASE("summarize: the lit mask is GBuffer::is_background's complement", "[frame][unit]") {
    const GBuffer g = mixed_gbuffer();
    FrameSummary s;
    summarize(frame_of(g), SummaryParts{true, true}, s);
    REQUIRE(s.lit.size() == g.pixel_count());
    std::size_t lit = 0;
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        CHECK(bool(s.lit[i]) == !g.is_background(i));
        lit += s.lit[i];
    }
    CHECK(lit == g.pixel_count() - 4);
    CHECK_FALSE(s.uniform_material);
    CHECK(s.first_material == 0);
    CHECK(s.max_material == 2);
}

TEST_CASE("summarize: invalid samples at lit pixels, the first named", "[frame][unit]") {
    GBuffer g = mixed_gbuffer();
    g.py[g.index(1, 0)] = std::numeric_limits<float>::infinity(); // background: ignored
    g.ny[g.index(6, 1)] = std::numeric_limits<float>::quiet_NaN();
    g.pz[g.index(2, 2)] = -std::numeric_limits<float>::infinity();
    FrameSummary all, first;
    summarize(frame_of(g), SummaryParts{false, false, SummaryParts::Invalid::All}, all);
    CHECK(all.invalid == 2);
    CHECK(all.invalid_field == "gbuffer.N.y");
    CHECK_THAT(all.invalid_message, Catch::Matchers::Contains("at pixel (6, 1)"));
    summarize(frame_of(g), SummaryParts{false, false, SummaryParts::Invalid::First}, first);
    CHECK(first.invalid == 1);
    CHECK(first.invalid_field == all.invalid_field);
    const ValidationError e = first_invalid_error(frame_of(g));
    CHECK(e.path() == "gbuffer.N.y");
    FrameSummary none;
    summarize(frame_of(mixed_gbuffer()), SummaryParts{false, false, SummaryParts::Invalid::All}, none);
    CHECK(none.invalid == 0);
}

TEST_CASE("check_material_range: the first lit pixel out of range, background ignored", "[frame][unit]") {
    GBuffer g = mixed_gbuffer();
    g.material[g.index(2, 0)] = 9; // background (the mask)
    const Frame f = frame_of(g);
    FrameSummary s;
    summarize(f, SummaryParts{}, s);
    auto bg = [&g](std::size_t i) { return g.is_background(i); };
    CHECK_NOTHROW(check_material_range(f, s, 3, bg));
    g.material[g.index(5, 3)] = 7;
    g.material[g.index(6, 3)] = 8;
    summarize(f, SummaryParts{}, s);
    CHECK(s.max_material == 9);
    try {
        check_material_range(f, s, 3, bg);
        FAIL("accepted material 7 of 3");
    } catch (const ValidationError& err) {
        CHECK_THAT(std::string(err.what()), Catch::Matchers::Contains("index 7 at pixel (5, 3)"));
    }
}

TEST_CASE("EncodedGBuffer: its summary counts every invalid lit pixel once", "[frame][encoded][unit]") {
    GBuffer g = mixed_gbuffer();
    g.px[g.index(0, 1)] = std::numeric_limits<float>::quiet_NaN();
    g.nx[g.index(0, 1)] = std::numeric_limits<float>::quiet_NaN(); // the same pixel
    g.nx[g.index(7, 3)] = std::numeric_limits<float>::infinity();
    for (Precision p : all_precisions()) {
        INFO(to_string(p));
        CHECK(EncodedGBuffer(g, p, dvec3(0.0)).invalid_pixels() == 2);
    }
}
