// The engine's host-side units without an OpenCL device: record packing, feature
// derivation, the define prolog, source assembly and the G-buffer encodings.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <regex>
#include <set>

#include <Imath/half.h>

#include <clshade/clshade.hpp>

#include "engine/dispatch.hpp"
#include "engine/features.hpp"
#include "engine/gbuffer_encoding.hpp"
#include "engine/kernel_source.hpp"
#include "engine/records.hpp"

using namespace clshade;
using namespace clshade::detail;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

SceneRecords pack_all(const Scene& s, const ShadeOptions& o = {}, const glm::dvec3& origin = glm::dvec3(0.0)) {
    return pack_records(s, o, false, 0, origin);
}

/// A lit, 2-D, float G-buffer with a uniform material 0 and no coverage plane.
SurfaceTraits image_traits() {
    SurfaceTraits t;
    t.has_material_plane = true;
    t.allow_cull = true;
    return t;
}

ProgramKey features_of(const Scene& s, const ShadeOptions& o = {}, const SurfaceTraits& t = image_traits()) {
    return pack(s, o, t).features;
}

/// Every NAME in lines "#define NAME value" of `prolog`.
std::vector<std::string> defined_names(const std::string& prolog) {
    std::vector<std::string> out;
    const std::regex re("#define ([A-Z_0-9]+) ");
    for (auto it = std::sregex_iterator(prolog.begin(), prolog.end(), re); it != std::sregex_iterator(); ++it)
        out.push_back((*it)[1]);
    return out;
}

/// Decodes oct_encode's 2 x 16 bits back to a unit vector (as the kernel does).
glm::dvec3 oct_decode(std::uint32_t e) {
    double u = double(e & 0xffffu) / 65535.0 * 2 - 1, v = double(e >> 16) / 65535.0 * 2 - 1;
    const double z = 1 - std::fabs(u) - std::fabs(v);
    if (z < 0) {
        const double ou = (1 - std::fabs(v)) * (u >= 0 ? 1 : -1), ov = (1 - std::fabs(u)) * (v >= 0 ? 1 : -1);
        u = ou;
        v = ov;
    }
    return glm::normalize(glm::dvec3(u, v, z));
}

} // namespace

TEST_CASE("packing: directional and point lights", "[units][records][unit]") {
    Scene s;
    s.lights = {Light::directional({0, 0, -2}, {0.5, 0.25, -1.0}),
                Light::point({1e6 + 0.1, -2, 3}, {1, 2, 3}, Attenuation{1, 0.5, 0.25})};
    s.lights[1].radius = 0.5;
    s.lights[1].range = 4.0;
    const SceneRecords r = pack_all(s);
    REQUIRE(r.dirs.size() == 1);
    CHECK(r.dirs[0].lx == 0.0f);
    CHECK(r.dirs[0].lz == 1.0f); // L = -normalize(D)
    CHECK(r.dirs[0].r == 0.5f);
    CHECK(r.dirs[0].b == 0.0f); // colours saturate into [0, FLT_MAX]
    REQUIRE(r.points.size() == 1);
    const cls_pos_light& p = r.points[0];
    // hi/lo: hi is the float of the position, hi + lo the double to about 48 bits.
    CHECK(p.sx == float(1e6 + 0.1));
    CHECK(p.slx != 0.0f);
    CHECK(double(p.sx) + double(p.slx) == Approx(1e6 + 0.1).epsilon(1e-14));
    CHECK(p.sy == -2.0f);
    CHECK(p.sly == 0.0f);
    CHECK(p.kc == 1.0f);
    CHECK(p.kl == 0.5f);
    CHECK(p.kq == 0.25f);
    CHECK(p.radius == 0.5f);
    CHECK(p.inv_range2 == float(1.0 / 16.0));
    CHECK(p.cull_radius == 4.0f);
    CHECK(r.frame.n_dir == 1);
    CHECK(r.frame.n_point == 1);
    CHECK(r.frame.n_spot == 0);
}

TEST_CASE("packing: one uniform material is folded into each light's colour", "[units][records][unit]") {
    Scene s;
    s.materials = {Material{dvec3(0.1), dvec3(0.7, 0.6, 0.5), dvec3(0.3, 0.2, 0.0), 32}};
    s.lights = {Light::directional({0, 0, -1}, {0.5, 0.25, 1.0}), Light::point({1, 2, 3}, {1, 2, 3}),
                Light::spot({0, 0, 5}, {0, 0, -1}, {0.1, 0.2, 0.3}, 30, 20)};
    const SceneRecords r = pack_records(s, {}, true, 0, glm::dvec3(0.0));
    REQUIRE(r.materials.size() == 1);
    const cls_material& m = r.materials[0];
    // The float product of the float kd (ks) and colour (illumination.cl, FOLD_MATERIAL).
    auto check = [&m](const auto& l) {
        CHECK(l.kd_r == m.kd_r * l.r);
        CHECK(l.kd_g == m.kd_g * l.g);
        CHECK(l.kd_b == m.kd_b * l.b);
        CHECK(l.ks_r == m.ks_r * l.r);
        CHECK(l.ks_g == m.ks_g * l.g);
        CHECK(l.ks_b == 0.0f);
    };
    REQUIRE(r.dirs.size() == 1);
    REQUIRE(r.points.size() == 1);
    REQUIRE(r.spots.size() == 1);
    check(r.dirs[0]);
    check(r.points[0]);
    check(r.spots[0]);
    CHECK(r.points[0].kd_g == 0.6f * 2.0f);
}

TEST_CASE("packing: positions relative to the origin", "[units][records][unit]") {
    Scene s;
    s.eye = {10, 20, 30};
    s.lights = {Light::point({11, 22, 33}, {1, 1, 1})};
    const SceneRecords r = pack_all(s, {}, s.eye);
    CHECK(r.points[0].sx == 1.0f);
    CHECK(r.points[0].sy == 2.0f);
    CHECK(r.points[0].sz == 3.0f);
    CHECK(r.frame.ex == 0.0f);
    CHECK(r.frame.elx == 0.0f);
}

TEST_CASE("packing: spot lights", "[units][records][unit]") {
    Scene s;
    s.lights = {Light::spot({0, 0, 2}, {0, 0, -3}, {1, 1, 1}, 30, 20, 2.0),
                Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 30)};
    const SceneRecords r = pack_all(s);
    REQUIRE(r.spots.size() == 2);
    const cls_pos_light& a = r.spots[0];
    CHECK(a.az == -1.0f); // unit axis
    CHECK_THAT(a.cos_outer, WithinRel(float(std::cos(30 * M_PI / 180)), 1e-6f));
    CHECK_THAT(a.inv_cos_span,
               WithinRel(float(1.0 / (std::cos(20 * M_PI / 180) - std::cos(30 * M_PI / 180))), 1e-5f));
    CHECK(a.exponent == 2.0f);
    CHECK(r.spots[1].inv_cos_span == 0.0f); // hard edge
}

TEST_CASE("packing: an area light is k x k samples sharing its colour", "[units][records][unit]") {
    Scene s;
    s.lights = {Light::area({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, {9, 18, 27}, 3)};
    const SceneRecords r = pack_all(s);
    REQUIRE(r.areas.size() == 9);
    CHECK(r.frame.n_area == 9);
    std::set<std::pair<float, float>> at;
    for (const cls_pos_light& a : r.areas) {
        CHECK(a.r == 1.0f); // 9 / 3^2
        CHECK(a.g == 2.0f);
        CHECK(a.b == 3.0f);
        CHECK(a.az == 1.0f); // normalize(U x W)
        CHECK(a.sz == 2.0f);
        CHECK(a.cull_radius == 0.0f);
        at.insert({a.sx, a.sy});
    }
    CHECK(at.size() == 9); // grid cell centres at -1/3, 0, 1/3
    CHECK(at.count({float(-1.0 / 3.0), float(1.0 / 3.0)}) == 1);
}

TEST_CASE("packing: materials carry ka * Ia, premultiplied in double", "[units][records][unit]") {
    Scene s;
    s.ambient = {0.1, 0.2, 0.3};
    s.lights = {Light::ambient({0.1, 0.0, 0.1})};
    s.materials = {Material{{0.5, 0.5, 0.5}, {0.7, 0.6, 0.5}, {0.3, 0.2, 0.1}, 16},
                   Material{{1, 1, 1}, {0, 0, 0}, {0, 0, 0}, 2}};
    const SceneRecords all = pack_all(s);
    REQUIRE(all.materials.size() == 2);
    CHECK(all.materials[0].ka_ia_r == float(0.5 * 0.2));
    CHECK(all.materials[0].ka_ia_g == float(0.5 * 0.2));
    CHECK(all.materials[0].ka_ia_b == float(0.5 * 0.4));
    CHECK(all.materials[0].kd_g == 0.6f);
    CHECK(all.materials[0].ks_b == 0.1f);
    CHECK(all.materials[0].shininess == 16.0f);
    CHECK(all.frame.n_materials == 2);
    const SceneRecords one = pack_records(s, {}, true, 1);
    REQUIRE(one.materials.size() == 1);
    CHECK(one.materials[0].ka_ia_b == float(0.4));
    CHECK(one.materials[0].shininess == 2.0f);
}

TEST_CASE("packing: fog and background in the frame", "[units][records][unit]") {
    Scene s;
    s.background = {0.1, 0.2, 0.3};
    s.fog.mode = FogMode::Linear;
    s.fog.start = 2;
    s.fog.end = 6;
    s.fog.color = {1, 1, 1};
    SceneRecords r = pack_all(s);
    CHECK(r.frame.bg_b == 0.3f);
    CHECK(r.frame.fog_mode == cls_uint(CLS_FOG_LINEAR));
    CHECK(r.frame.fog_a == 6.0f);
    CHECK(r.frame.fog_b2 == 0.25f);
    s.fog.mode = FogMode::Exp2;
    s.fog.density = 0.5;
    r = pack_all(s);
    CHECK(r.frame.fog_mode == cls_uint(CLS_FOG_EXP2));
    CHECK(r.frame.fog_a == 0.5f);
}

TEST_CASE("threshold culling radius", "[units][records][unit]") {
    Light l = Light::point({0, 0, 0}, {1, 1, 1}); // att = 1 / d^2
    CHECK_THAT(threshold_radius(l, 0.02), WithinRel(10.0, 1e-12)); // 2 / d^2 = 0.02
    ShadeOptions o;
    o.cull_threshold = 0.02;
    Scene s;
    s.lights = {l};
    CHECK_THAT(pack_all(s, o).points[0].cull_radius, WithinRel(10.0f, 1e-6f));
}

TEST_CASE("features: light counts and the compiled-count limit", "[units][features][unit]") {
    Scene s;
    s.lights = {Light::directional({0, 0, -1}, {1, 1, 1}), Light::point({0, 0, 2}, {1, 1, 1}),
                Light::area({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, {1, 1, 1}, 2)};
    ProgramKey f = features_of(s);
    CHECK(f.n_dir == 1);
    CHECK(f.n_point == 1);
    CHECK(f.n_spot == 0);
    CHECK(f.n_area == 4);
    for (int i = 0; i < kMaxCompiledCount; ++i) s.lights.push_back(Light::point({0, 0, 2}, {1, 1, 1}));
    CHECK(features_of(s).n_point == -1); // 17: read from the frame
    ShadeOptions generic;
    generic.kernel = KernelKind::Generic;
    f = features_of(s, generic);
    CHECK(f.n_dir == -1);
    CHECK(f.n_area == -1);
    CHECK(f.has_specular);
    CHECK(f.att_general);
    CHECK(f.fog_mode == CLS_FOG_RUNTIME);
    CHECK(f.uniform_material); // folded as the specialised program folds it (the same bits)
    SurfaceTraits plane;
    plane.has_material_plane = true;
    plane.uniform_material = false;
    CHECK_FALSE(features_of(s, generic, plane).uniform_material); // many materials: gathered per pixel
}

TEST_CASE("features: specular, SPEC_INT, blinn, uniform material", "[units][features][unit]") {
    Scene s;
    s.lights = {Light::point({0, 0, 2}, {1, 1, 1})};
    s.materials = {Material{{0.1, 0.1, 0.1}, {0.7, 0.7, 0.7}, {0.3, 0.3, 0.3}, 16}};
    ProgramKey f = features_of(s);
    CHECK(f.has_specular);
    CHECK(f.spec_int == 16);
    CHECK(f.uniform_material);
    CHECK_FALSE(f.spec_blinn);
    s.materials[0].shininess = 16.5;
    CHECK(features_of(s).spec_int == 0);
    s.materials[0].shininess = 65;
    CHECK(features_of(s).spec_int == 0);
    s.materials[0].ks = {0, 0, 0};
    f = features_of(s);
    CHECK_FALSE(f.has_specular);
    CHECK(f.spec_int == 0);
    s.specular = SpecularModel::BlinnPhong;
    CHECK_FALSE(features_of(s).spec_blinn); // no specular term: the model changes nothing (normalised)
    SurfaceTraits mixed = image_traits();
    mixed.uniform_material = false;
    s.materials[0].ks = {0.3, 0.3, 0.3};
    s.materials[0].shininess = 16;
    f = features_of(s, {}, mixed);
    CHECK_FALSE(f.uniform_material);
    CHECK(f.spec_int == 0);
    CHECK(f.spec_blinn);
}

TEST_CASE("features: attenuation, range, spot shape, fog, coverage, culling", "[units][features][unit]") {
    Scene s;
    s.lights = {Light::point({0, 0, 2}, {1, 1, 1})};
    ProgramKey f = features_of(s);
    CHECK_FALSE(f.att_general); // the default 1/d^2
    CHECK_FALSE(f.has_range);
    CHECK_FALSE(f.cull);
    CHECK(f.fog_mode == CLS_FOG_NONE);
    CHECK_FALSE(f.has_coverage);
    s.lights[0].attenuation = Attenuation{1, 0, 1};
    f = features_of(s);
    CHECK(f.att_general);
    s.lights[0].attenuation = Attenuation{};
    s.lights[0].radius = 0.1;
    f = features_of(s);
    CHECK(f.att_general);
    s.lights[0].range = 3.0;
    f = features_of(s);
    CHECK(f.has_range);
    CHECK(f.cull);
    CHECK(f.n_point == -1); // the culled loop reads counts from the frame
    CHECK(pack(s, {}, image_traits()).records.frame.cull_words == 1);
    SurfaceTraits points = image_traits();
    points.allow_cull = false;
    CHECK_FALSE(features_of(s, {}, points).cull);
    ShadeOptions nocull;
    nocull.cull = false;
    CHECK_FALSE(features_of(s, nocull).cull);
    s.lights = {Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 30)};
    f = features_of(s);
    CHECK_FALSE(f.spot_soft);
    CHECK_FALSE(f.spot_exponent);
    s.lights = {Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 20, 4)};
    f = features_of(s);
    CHECK(f.spot_soft);
    CHECK(f.spot_exponent);
    s.fog.mode = FogMode::Exp;
    CHECK(features_of(s).fog_mode == CLS_FOG_EXP);
    SurfaceTraits covered = image_traits();
    covered.has_coverage = true;
    CHECK(features_of(s, {}, covered).has_coverage);
    ShadeOptions half_opts;
    half_opts.precision = Precision::Half;
    f = features_of(s, half_opts);
    CHECK(f.gb_format == CLS_GB_HALF);
    CHECK(f.math_mode == CLS_MATH_PRECISE);
    ShadeOptions native_opts;
    native_opts.precision = Precision::Native;
    f = features_of(s, native_opts);
    CHECK(f.math_mode == CLS_MATH_NATIVE);
    CHECK(f.gb_format == CLS_GB_FLOAT);
}

TEST_CASE("the define prolog: every field, in order, the shared constants and the host's layout", "[units][features][unit]") {
    ProgramKey f;
    const std::string d = f.prolog();
    const std::vector<std::string> want = {"VW", "PIXVEC", "TILE_W", "TILE_H", "CHUNKS", "MATH_MODE", "GB_FORMAT",
                                           "N_DIR", "N_POINT", "N_SPOT", "N_AREA", "HAS_SPECULAR", "SPEC_INT",
                                           "SPEC_BLINN", "ATT_GENERAL", "HAS_RANGE", "SPOT_SOFT", "SPOT_EXPONENT",
                                           "FOG_MODE", "UNIFORM_MATERIAL", "HAS_COVERAGE", "HAS_ALPHA",
                                           "ALPHA_COMPOSITE", "KD_PLANE", "KS_PLANE", "CULL", "HAS_SHADOWS",
                                           "AOV_AMBIENT", "AOV_DIFFUSE", "AOV_SPECULAR", "AOV_LIGHTS",
                                           "AOV_HALF", "AOV_DIRECT", "COLOR_SCALE",
                                           // the layout derived on the host
                                           "AOV_COUNT", "AOV_KEPT", "AOV_GROUPED", "AOV_UNIFORM", "FOLD_MATERIAL"};
    CHECK(defined_names(d) == want);
    CHECK_THAT(d, Catch::Matchers::Contains("#define TILE_W 32\n"));
    CHECK_THAT(d, Catch::Matchers::Contains("#define TILE_H " + std::to_string(CLS_TILE_H) + "\n"));
    CHECK_THAT(d, Catch::Matchers::Contains("#define CHUNKS " + std::to_string(CLS_CHUNKS_CPU) + "\n"));
    CHECK_THAT(d, Catch::Matchers::Contains("#define FOG_MODE -1\n"));
    f.vw = 1;
    f.pixvec = 1;
    CHECK(f.tile_w() == CLS_TILE_W_MIN);
    CHECK(f.chunks() == 1);
}

TEST_CASE("every macro of the define prolog has an #ifndef default in common.cl", "[units][kernel_source][unit]") {
    // Each kernel file compiles on its own (STYLE.md): the host's macros are overrides.
    const std::string& common = embedded_file("common.cl");
    for (const std::string& name : defined_names(ProgramKey{}.prolog())) {
        INFO(name);
        CHECK(std::regex_search(common, std::regex("#ifndef " + name + "\\b")));
    }
}

TEST_CASE("kernel source assembly resolves every include once", "[units][kernel_source][unit]") {
    const std::string prolog = "/* test */\n#define VW 16\n";
    const std::string src = kernel_source(prolog);
    CHECK(src.rfind(prolog, 0) == 0); // the prolog first
    CHECK_FALSE(std::regex_search(src, std::regex("^[ \\t]*#include[ \\t]*\"", std::regex::multiline)));
    for (const char* entry : {"shade_deferred", "cull_tiles", "facet_points"})
        CHECK_THAT(src, Catch::Matchers::Contains(std::string("__kernel void ") + entry));
    CHECK_THAT(src, Catch::Matchers::Contains("#line 1 \"common.cl\""));
    CHECK_THAT(src, Catch::Matchers::Contains("typedef struct")); // types.h is inlined
    // Each file once: common.cl's first line appears once.
    std::size_t n = 0;
    for (std::size_t at = src.find("#line 1 \"common.cl\""); at != std::string::npos;
         at = src.find("#line 1 \"common.cl\"", at + 1))
        ++n;
    CHECK(n == 1);
    CHECK_THROWS_AS(embedded_file("missing.cl"), Error);
}

TEST_CASE("oct_encode: round trip, both hemispheres, no direction", "[units][encoding][unit]") {
    double worst = 0;
    std::uint32_t seed = 1;
    auto rnd = [&] { seed = seed * 1664525u + 1013904223u; return double(seed >> 8) / double(1u << 24) * 2 - 1; };
    for (int i = 0; i < 20000; ++i) {
        glm::dvec3 n(rnd(), rnd(), rnd());
        if (glm::length(n) < 1e-3) continue;
        const double scale = i % 3 == 0 ? 1e-20 : (i % 3 == 1 ? 1.0 : 1e20); // any length
        const glm::dvec3 d = oct_decode(oct_encode(float(n.x * scale), float(n.y * scale), float(n.z * scale)));
        worst = std::max(worst, std::acos(std::min(1.0, glm::dot(d, glm::normalize(n)))));
    }
    INFO("worst angle " << worst << " rad");
    CHECK(worst < 1e-4); // 16-bit octahedral: about 3e-5 rad
    // +z is the centre of the square, -z its corners.
    CHECK(oct_encode(0, 0, 1) == (32768u | (32768u << 16)));
    const std::uint32_t down = oct_encode(0, 0, -1);
    CHECK(((down & 0xffffu) == 65535u || (down & 0xffffu) == 0u));
    CHECK(((down >> 16) == 65535u || (down >> 16) == 0u));
    CHECK(glm::dot(oct_decode(down), glm::dvec3(0, 0, -1)) > 1 - 1e-9);
    CHECK(glm::dot(oct_decode(oct_encode(0.6f, 0, -0.8f)), glm::dvec3(0.6, 0, -0.8)) > 1 - 1e-8);
    CHECK(oct_encode(0, 0, 0) == 0u);
    CHECK(oct_encode(NAN, 0, 1) == 0u);
}

TEST_CASE("float_to_half: rounding, saturation, specials", "[units][encoding][unit]") {
    CHECK(float_to_half(1.0f) == 0x3c00u);
    CHECK(float_to_half(-2.0f) == 0xc000u);
    CHECK(float_to_half(65504.0f) == 0x7bffu);
    CHECK(float_to_half(1e9f) == 0x7bffu); // finite stays finite
    CHECK(float_to_half(INFINITY) == 0x7c00u);
    CHECK((float_to_half(NAN) & 0x7e00u) == 0x7e00u);
    CHECK(float_to_half(1e-10f) == 0u);
    CHECK(float_to_half(std::ldexp(1.0f, -24)) == 1u); // the smallest denormal
    float in[3] = {1.0f, 1e9f, -1e9f};
    std::uint16_t out[3];
    floats_to_halves(in, out, 3);
    CHECK(out[0] == 0x3c00u);
    CHECK(out[1] == 0x7bffu);
    CHECK(out[2] == 0xfbffu);
}

TEST_CASE("check_gbuffer names the field and allocates nothing", "[units][validation][unit]") {
    GBuffer g;
    g.width = -5;
    g.height = 10;
    try {
        check_gbuffer(g);
        FAIL("no throw");
    } catch (const ValidationError& e) {
        CHECK(e.path() == "gbuffer.width");
    }
    g.width = 10;
    g.height = -1;
    try {
        check_gbuffer(g);
        FAIL("no throw");
    } catch (const ValidationError& e) {
        CHECK(e.path() == "gbuffer.height");
    }
    g.width = g.height = 1 << 30; // 2^60 pixels, empty arrays
    try {
        check_gbuffer(g);
        FAIL("no throw");
    } catch (const ValidationError& e) {
        CHECK(e.path() == "gbuffer.px");
    }
    GBuffer ok(4, 4);
    CHECK_NOTHROW(check_gbuffer(ok));
    ok.coverage.resize(3);
    CHECK_THROWS_AS(check_gbuffer(ok), ValidationError);
}

TEST_CASE("half split-output layers convert back to float exactly, every half", "[units][aov][half][unit]") {
    std::vector<std::uint16_t> h(65536);
    for (std::size_t i = 0; i < h.size(); ++i) h[i] = std::uint16_t(i);
    std::vector<float> fast(h.size()), portable(h.size());
    halves_to_floats(h.data(), fast.data(), h.size());
    halves_to_floats(h.data(), portable.data(), h.size(), false);
    std::size_t bad = 0;
    for (std::size_t i = 0; i < h.size(); ++i) {
        Imath::half want;
        want.setBits(h[i]);
        const float w = float(want);
        if (std::isnan(w)) { // NaN: a NaN of the same sign (payload bits may differ)
            bad += !(std::isnan(fast[i]) && std::isnan(portable[i]) && std::signbit(fast[i]) == std::signbit(w) &&
                     std::signbit(portable[i]) == std::signbit(w));
            continue;
        }
        bad += std::memcmp(&w, &fast[i], 4) != 0 || std::memcmp(&w, &portable[i], 4) != 0;
    }
    CHECK(bad == 0);
    CHECK(aov_layer_stride(1920 * 1080, false) % 16 == 0);
    CHECK(aov_layer_stride(1920 * 1080, true) % 32 == 0);
    CHECK(aov_layer_stride(16, true) == 64);  // 48 halves, rounded up to a 64-byte line
    CHECK(aov_layer_stride(16, false) == 48); // 48 floats: 3 lines already
}
