// Alpha coverage and per-pixel colour passes (docs/model.md sections 9 and 10): the
// kernels against the double reference with fractional coverage in every precision
// mode, and Blender-style renders (2 x 2 box-filtered spheres over a plane) read from
// the layouts renderers write, shaded and checked against the reference run on the
// exact per-sample G-buffer.
#include <catch2/catch.hpp>

#include <clshade/io.hpp>
#include <clshade/reference.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "fixtures.hpp"
#include "io_test_util.hpp"
#include "support/blender_render.hpp"

using namespace clshade;
using namespace clshade::test;
using clshade::testsupport::BlenderLayout;
using clshade::testsupport::BlenderRender;

namespace {

/// The mode's tolerance (relative, floor 1e-3) against the double reference.
double tolerance(Precision p) {
    switch (p) {
    case Precision::Precise: case Precision::Native: return kPreciseRel;
    case Precision::Half: return 2e-2;
    case Precision::Oct16: return 2e-3;
    }
    return 0;
}

/// A random G-buffer with alpha: coverage in (0, 1] (some 0, some tiny), normals and
/// colours premultiplied by it, positions as stored (not); per-pixel kd and ks.
GBuffer covered_gbuffer(std::uint32_t seed, int w, int h, bool kd, bool ks) {
    GBuffer g = random_gbuffer(seed, w, h, 3);
    g.add_alpha();
    if (kd) g.add_kd();
    if (ks) g.add_ks();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        const float r = u(rng);
        const float c = r < 0.15f ? 0.0f : r < 0.2f ? 1e-3f : r < 0.6f ? 1.0f : u(rng);
        g.alpha[i] = c;
        if (c == 0.0f) { // a lossy codec's noise where alpha says background
            g.nx[i] = -6e-8f;
            continue;
        }
        for (auto* a : {&g.nx, &g.ny, &g.nz}) (*a)[i] *= c;
        if (kd) g.kd_r[i] = c * u(rng), g.kd_g[i] = c * u(rng), g.kd_b[i] = c * u(rng);
        if (ks) g.ks_r[i] = c * u(rng), g.ks_g[i] = c * u(rng), g.ks_b[i] = c * u(rng);
    }
    return g;
}

/// The same surface without alpha: colour passes divided by c (positions as they are,
/// normals keep their direction), background a zero normal.
GBuffer unpremultiplied(const GBuffer& g) {
    GBuffer u = g;
    u.alpha = AlignedVector<float>();
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        const float c = g.coverage_at(i);
        if (!(c > 0.0f)) {
            u.nx[i] = u.ny[i] = u.nz[i] = 0.0f;
            continue;
        }
        if (u.has_kd()) for (auto* a : {&u.kd_r, &u.kd_g, &u.kd_b}) (*a)[i] = float(double((*a)[i]) / c);
        if (u.has_ks()) for (auto* a : {&u.ks_r, &u.ks_g, &u.ks_b}) (*a)[i] = float(double((*a)[i]) / c);
    }
    return u;
}

Scene coverage_scene() {
    Scene s = random_scene(5, 6, 3, true);
    s.background = {0.1, 0.2, 0.3};
    s.materials[1].ka_follows_kd = true; // ka from the pixel's kd; the others keep theirs
    // Lobes up to shininess 64: half's normals (~5e-4 rad) are a known limit of that
    // mode for stiffer ones (docs/performance.md, "Stability"), with or without alpha.
    for (Material& m : s.materials) m.shininess = std::min(m.shininess, 64.0);
    return s;
}

void check_alpha(const Image& got, const Image& want) {
    REQUIRE(got.alpha.size() >= got.pixel_count());
    REQUIRE(want.alpha.size() >= want.pixel_count());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < got.pixel_count(); ++i) differ += got.alpha[i] != want.alpha[i];
    CHECK(differ == 0);
}

} // namespace

TEST_CASE("fractional coverage and per-pixel colours match the reference in every mode", "[coverage]") {
    // Every precision mode on the G-buffer with both colour passes (kd and ks planes);
    // each pass alone (variants 1 and 2) in precise: the planes' code does not depend on
    // the mode, and each variant x mode is another kernel to build.
    const Scene s = coverage_scene();
    for (int variant = 0; variant < 3; ++variant) {
        const bool kd = variant != 1, ks = variant != 2;
        const GBuffer g = covered_gbuffer(11 + std::uint32_t(variant), 53, 19, kd, ks);
        // Half and oct16: the mode's own error on the same surface without alpha (half's
        // 11-bit positions near a light), which alpha may not add to; without alpha the
        // alpha mode changes nothing, so it is measured once a precision. Precise and
        // native are held to their own tolerance.
        const GBuffer u = unpremultiplied(g);
        const Image want_u = reference::shade_image<double>(u, s);
        std::map<Precision, double> own;
        for (Precision p : all_precisions()) {
            if (variant != 0 && p != Precision::Precise) continue;
            ShadeOptions o;
            o.precision = p;
            const bool stored = p == Precision::Half || p == Precision::Oct16;
            own[p] = stored ? compare(engine().shade(u, s, o), want_u).max_rel : 0.0;
        }
        for (AlphaOutput mode : {AlphaOutput::Premultiplied, AlphaOutput::Composite}) {
            const Image want = reference::shade_image<double>(g, s, mode);
            for (Precision p : all_precisions()) {
                if (variant != 0 && p != Precision::Precise) continue;
                ShadeOptions o;
                o.precision = p;
                o.alpha = mode;
                const double tol = std::max(tolerance(p), 1.5 * own[p]);
                const Image got = engine().shade(g, s, o);
                const ErrorMetrics e = compare(got, want);
                INFO("kd " << kd << " ks " << ks << " " << to_string(mode) << " " << to_string(p) << ": "
                           << e.describe() << "; without alpha " << own[p]);
                CHECK(e.nonfinite == 0);
                CHECK(e.negative == 0);
                CHECK(e.max_rel <= tol);
                if (mode == AlphaOutput::Premultiplied) check_alpha(got, want);
                else CHECK(got.alpha.empty());
                // The encoded path shades the same.
                const EncodedGBuffer enc(g, p, s.eye);
                const Image eg = engine().shade(enc, s, o);
                const ErrorMetrics ee = compare(eg, want);
                INFO("encoded: " << ee.describe());
                CHECK(ee.max_rel <= tol);
                if (mode == AlphaOutput::Premultiplied) check_alpha(eg, want);
            }
        }
    }
}

TEST_CASE("with alpha, positions are shaded as stored (never divided by the coverage)", "[coverage][positions]") {
    // The same surface with and without alpha: c times the shade of the unpremultiplied
    // colours at the same P, in every mode and through EncodedGBuffer. Dividing P by c
    // (the old reading) moves edge pixels along their eye ray, far off this.
    const Scene s = coverage_scene();
    const GBuffer g = covered_gbuffer(41, 29, 11, true, true);
    const GBuffer u = unpremultiplied(g);
    std::size_t edges = 0;
    for (Precision p : all_precisions()) {
        ShadeOptions o;
        o.precision = p;
        for (int encoded = 0; encoded < 2; ++encoded) {
            INFO(to_string(p) << (encoded ? " encoded" : ""));
            const Image got = encoded ? engine().shade(EncodedGBuffer(g, p, s.eye), s, o) : engine().shade(g, s, o);
            const Image want = encoded ? engine().shade(EncodedGBuffer(u, p, s.eye), s, o) : engine().shade(u, s, o);
            std::size_t bad = 0;
            for (std::size_t i = 0; i < g.pixel_count(); ++i) {
                if (g.is_background(i)) continue;
                const double c = g.coverage_at(i);
                edges += c < 1.0;
                for (int k = 0; k < 3; ++k) {
                    const double w = c * want.rgb[3 * i + std::size_t(k)], x = got.rgb[3 * i + std::size_t(k)];
                    if (std::fabs(x - w) > 2e-3 * std::max(std::fabs(w), 1e-3)) ++bad;
                }
            }
            CHECK(bad == 0);
        }
    }
    CHECK(edges > 0);
}

TEST_CASE("resolve_positions: unwritten edge positions from the closest normal, else left out; filtered",
          "[coverage][positions]") {
    GBuffer g(9, 5, true, false);
    g.add_alpha();
    auto set = [&g](int x, int y, float c, glm::vec3 P, glm::vec3 N) {
        const std::size_t i = g.index(x, y);
        g.alpha[i] = c;
        g.px[i] = P.x, g.py[i] = P.y, g.pz[i] = P.z;
        g.nx[i] = c * N.x, g.ny[i] = c * N.y, g.nz[i] = c * N.z; // premultiplied
    };
    const glm::vec3 up(0, 0, 1);
    set(2, 1, 0.5f, {0, 0, 0}, up);                   // unwritten: (3, 1) has the closest normal
    set(1, 1, 1.0f, {1, 2, 3}, {0, 0.6f, 0.8f});
    set(3, 1, 0.75f, {4, 5, 6}, {0, 0.1f, 1});
    set(2, 2, 0.25f, {0, 0, 0}, {0, 0.6f, 0.8f});     // unwritten: never a source; (1, 1) is closest
    set(2, 0, 0.0f, {7, 7, 7}, up);                   // background: never a source
    set(8, 4, 0.5f, {0, 0, 0}, up);                   // unwritten, no neighbour with a position in 5 x 5
    set(0, 3, 1.0f, {0, 0, 0}, up);                   // fully covered: (0, 0, 0) is a real position
    set(6, 1, 1.0f, {9, 9, 9}, up);
    set(6, 3, 0.5f, {0, 0, 0}, up);                   // unwritten: none in 3 x 3, (6, 1) in 5 x 5
    GBuffer r = g;
    const PositionRepair rep = resolve_positions(r, Positions::Stored);
    CHECK(rep.estimated == 3);
    CHECK(rep.left_out == 1);
    auto P = [&r](int x, int y) { const std::size_t i = r.index(x, y); return glm::vec3(r.px[i], r.py[i], r.pz[i]); };
    CHECK(P(2, 1) == glm::vec3(4, 5, 6));
    CHECK(P(2, 2) == glm::vec3(1, 2, 3));
    CHECK(P(0, 3) == glm::vec3(0, 0, 0));
    CHECK(P(6, 3) == glm::vec3(9, 9, 9));
    CHECK(!r.is_background(r.index(0, 3)));
    const std::size_t out = r.index(8, 4);
    CHECK(r.is_background(out));
    CHECK(r.alpha[out] == 0.5f); // alpha kept
    CHECK(r.nx[out] == 0.0f);
    CHECK(r.nz[out] == 0.0f);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) // nothing else changed
        if (i != g.index(2, 1) && i != g.index(2, 2) && i != g.index(6, 3) && i != out) {
            REQUIRE(r.px[i] == g.px[i]);
            REQUIRE(r.nz[i] == g.nz[i]);
        }
    // Without alpha nothing is touched.
    GBuffer plain = g;
    plain.alpha = AlignedVector<float>();
    CHECK(resolve_positions(plain).estimated == 0);
    CHECK(plain.px == g.px);
    // Filtered: every covered position divided by its coverage, nothing estimated.
    GBuffer f = g;
    const PositionRepair none = resolve_positions(f, Positions::Filtered);
    CHECK(none.estimated == 0);
    CHECK(none.left_out == 0);
    CHECK(f.px[f.index(3, 1)] == float(4.0 / 0.75));
    CHECK(f.pz[f.index(1, 1)] == 3.0f);
    CHECK(f.px[f.index(2, 0)] == 7.0f); // background
    CHECK(parse_positions("filtered") == Positions::Filtered);
    CHECK(std::string(to_string(Positions::Stored)) == "stored");
    CHECK_THROWS_AS(parse_positions("premultiplied"), ValidationError);

    // Through a file: the reader resolves them and reports it.
    test::TempDir dir;
    write_gbuffer_exr(dir.file("g.exr"), g);
    GBufferReadReport report;
    const GBuffer read = read_gbuffer_exr(dir.file("g.exr"), {}, &report);
    CHECK(report.positions == Positions::Stored);
    CHECK(report.repair.estimated == 3);
    CHECK(report.repair.left_out == 1);
    CHECK(read.px == r.px);
    CHECK(read.nx == r.nx);
    // Shaded: the estimated pixel at its neighbour's point; the left-out one background.
    const Scene s = coverage_scene();
    const Image img = engine().shade(read, s);
    const std::size_t i = read.index(2, 1);
    const auto want = reference::shade_gbuffer_pixel<double>(read, i, s);
    for (int k = 0; k < 3; ++k)
        CHECK(img.rgb[3 * i + std::size_t(k)] == Approx(want[k]).epsilon(kPreciseRel).margin(1e-6));
    CHECK(img.alpha[out] == 0.0f);
    GBufferReadOptions filtered;
    filtered.positions = Positions::Filtered;
    const GBuffer rf = read_gbuffer_exr(dir.file("g.exr"), filtered, &report);
    CHECK(report.positions == Positions::Filtered);
    CHECK(report.repair.estimated == 0);
    CHECK(rf.px == f.px);
}

TEST_CASE("coverage in the GPU-style and generic kernels and with culling", "[coverage][vw1]") {
    Scene s = coverage_scene();
    for (Light& l : s.lights)
        if (l.type == LightType::Point) l.range = 2.5; // the culled dispatch bounds the positions as stored
    const GBuffer g = covered_gbuffer(21, 45, 23, true, true);
    EngineOptions eo;
    eo.vector_width = 1;
    Engine scalar(eo);
    for (AlphaOutput mode : {AlphaOutput::Premultiplied, AlphaOutput::Composite}) {
        ShadeOptions o;
        o.alpha = mode;
        const Image want = reference::shade_image<double>(g, s, mode);
        for (Engine* e : {&scalar, &engine()})
            for (KernelKind kind : {KernelKind::Specialised, KernelKind::Generic}) {
                o.kernel = kind;
                const Image got = e->shade(g, s, o);
                const ErrorMetrics m = compare(got, want);
                INFO(to_string(mode) << (kind == KernelKind::Generic ? " generic" : "") << ": " << m.describe());
                CHECK(m.max_rel <= kPreciseRel);
                if (mode == AlphaOutput::Premultiplied) check_alpha(got, want);
            }
    }
}

TEST_CASE("a G-buffer without alpha or colour passes compiles none of their code", "[coverage][specialise]") {
    const Scene s = coverage_scene();
    GBuffer plain = random_gbuffer(3, 16, 4, 3);
    engine().shade(plain, s);
    const std::string plain_opts = engine().last_stats().build_options;
    CHECK_THAT(plain_opts, Catch::Matchers::Contains("#define HAS_ALPHA 0") &&
                               Catch::Matchers::Contains("#define KD_PLANE 0") &&
                               Catch::Matchers::Contains("#define KS_PLANE 0"));
    const GBuffer g = covered_gbuffer(3, 16, 4, true, false);
    const Image img = engine().shade(g, s);
    CHECK_THAT(engine().last_stats().build_options, Catch::Matchers::Contains("#define HAS_ALPHA 1") &&
                                                        Catch::Matchers::Contains("#define ALPHA_COMPOSITE 0") &&
                                                        Catch::Matchers::Contains("#define KD_PLANE 1") &&
                                                        Catch::Matchers::Contains("#define KS_PLANE 0"));
    CHECK(img.alpha.size() >= img.pixel_count());
    CHECK(engine().shade(plain, s).alpha.empty());
}

TEST_CASE("the G-buffer's windows are carried to the image", "[coverage]") {
    GBuffer g = random_gbuffer(4, 20, 10, 3);
    g.origin_x = -7;
    g.origin_y = 12;
    g.display = Window{0, 0, 640, 360};
    const Scene s = coverage_scene();
    const Image img = engine().shade(g, s);
    CHECK(img.data_window() == (Window{-7, 12, 20, 10}));
    CHECK(img.display_window() == (Window{0, 0, 640, 360}));
    const Image enc = engine().shade(EncodedGBuffer(g, Precision::Half, s.eye), s, [] {
        ShadeOptions o;
        o.precision = Precision::Half;
        return o;
    }());
    CHECK(enc.data_window() == (Window{-7, 12, 20, 10}));
    CHECK(enc.display == g.display);
}

namespace {

struct EdgeStats {
    std::size_t background = 0, interior = 0, edge = 0, edge_outside = 0, mixed = 0, mixed_outside = 0;
    double interior_rel = 0, edge_excess = 0;
    /// Against the supersampled truth c mean_s I_s, over the image's peak: the median
    /// of the edge pixels, and of those whose first sample missed (estimated).
    double edge_median = 0, unwritten_median = 0;
    std::size_t unwritten = 0;
};

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/// Shades the file's G-buffer and holds it to the render's per-sample G-buffer:
/// background exactly 0 with alpha 0; interior pixels (4 hits on one object) against
/// the reference on the exact filtered inputs at `interior_tol`; edge pixels within the
/// bound of the averaging (see docs/model.md section 9): per channel, the premultiplied
/// output lies within c [min_s I_s, max_s I_s] of the shades I_s of the pixel's hit
/// samples' normals and colours at the point shaded (the first sample's, or the
/// neighbour's the reader gave it), widened by half that range and by `interior_tol`
/// relative; and the edge pixels' median error against the supersampled truth.
EdgeStats check_render(const GBuffer& read, const BlenderRender& r, const Scene& s, double interior_tol) {
    EdgeStats st;
    const Image img = engine().shade(read, s);
    REQUIRE(img.alpha.size() >= img.pixel_count());
    const GBuffer& f = r.filtered;
    const GBuffer& smp = r.samples;
    std::vector<double> edge_err, unwritten_err;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const std::size_t i = f.index(x, y);
            const float* got = img.at(x, y);
            const int hits = r.hits[i];
            if (hits == 0) {
                ++st.background;
                INFO("background pixel (" << x << ", " << y << ")");
                REQUIRE(got[0] == 0.0f);
                REQUIRE(got[1] == 0.0f);
                REQUIRE(got[2] == 0.0f);
                REQUIRE(img.alpha[i] == 0.0f);
                continue;
            }
            REQUIRE(img.alpha[i] == float(hits) / 4.0f);
            const double c = hits / 4.0;
            if (hits == 4 && r.one_object[i]) {
                ++st.interior;
                const auto want = reference::shade_gbuffer_pixel<double>(f, i, s);
                for (int k = 0; k < 3; ++k) {
                    const double rel = std::fabs(got[k] - want[k]) / std::max(std::fabs(want[k]), 1e-3);
                    st.interior_rel = std::max(st.interior_rel, rel);
                }
                continue;
            }
            if (hits == 4 || !r.one_object[i] && hits > 0) {
                bool one = true;
                std::uint32_t m0 = ~0u;
                for (int sy = 0; sy < 2; ++sy)
                    for (int sx = 0; sx < 2; ++sx) {
                        const std::size_t j = smp.index(2 * x + sx, 2 * y + sy);
                        if (smp.is_background(j)) continue;
                        if (m0 != ~0u && smp.material[j] != m0) one = false;
                        m0 = smp.material[j];
                    }
                if (!one) {
                    // Samples on two objects: the averaged normal points where neither
                    // does, so the shade need not lie between theirs. The bound is the
                    // model's largest value at the averaged position for any normal:
                    // ka Ia + sum_j att_j I_j (kd + ks) (n.L <= 1, spec <= 1).
                    ++st.mixed;
                    const Material m = reference::pixel_material(f, i, s, c);
                    const glm::dvec3 P(read.px[i], read.py[i], read.pz[i]); // as shaded (estimated or not)
                    glm::dvec3 top = m.ka * s.total_ambient();
                    for (const Light& l : s.lights) {
                        if (l.type == LightType::Ambient) continue;
                        const double att = l.type == LightType::Directional
                                               ? 1.0
                                               : reference::attenuation<double>(l, glm::length(l.position - P));
                        top += att * l.color * (m.kd + m.ks);
                    }
                    for (int k = 0; k < 3; ++k)
                        if (!(got[k] >= 0.0f && got[k] <= c * top[k] * (1 + interior_tol))) ++st.mixed_outside;
                    continue;
                }
            }
            ++st.edge;
            glm::dvec3 lo(1e300), hi(-1e300), truth(0.0);
            GBuffer at(1, 1); // a hit sample moved to the point shaded
            at.add_kd();
            at.add_ks();
            at.px[0] = read.px[i], at.py[0] = read.py[i], at.pz[0] = read.pz[i];
            for (int sy = 0; sy < 2; ++sy)
                for (int sx = 0; sx < 2; ++sx) {
                    const std::size_t j = smp.index(2 * x + sx, 2 * y + sy);
                    if (smp.is_background(j)) continue;
                    truth += reference::shade_gbuffer_point<double>(smp, j, s) / 4.0;
                    at.nx[0] = smp.nx[j], at.ny[0] = smp.ny[j], at.nz[0] = smp.nz[j];
                    at.material[0] = smp.material[j];
                    at.kd_r[0] = smp.kd_r[j], at.kd_g[0] = smp.kd_g[j], at.kd_b[0] = smp.kd_b[j];
                    at.ks_r[0] = smp.ks_r[j], at.ks_g[0] = smp.ks_g[j], at.ks_b[0] = smp.ks_b[j];
                    const auto I = reference::shade_gbuffer_point<double>(at, 0, s);
                    lo = glm::min(lo, I);
                    hi = glm::max(hi, I);
                }
            const double e = (std::fabs(got[0] - truth[0]) + std::fabs(got[1] - truth[1]) +
                              std::fabs(got[2] - truth[2])) / 3.0;
            edge_err.push_back(e);
            if (smp.is_background(smp.index(2 * x, 2 * y))) unwritten_err.push_back(e); // the first sample missed
            for (int k = 0; k < 3; ++k) {
                const double margin = 0.5 * (hi[k] - lo[k]) + interior_tol * std::max(hi[k], 1e-3);
                const double a = c * (lo[k] - margin), b = c * (hi[k] + margin);
                const double excess = std::max(a - got[k], got[k] - b);
                if (excess > 0) {
                    ++st.edge_outside;
                    st.edge_excess = std::max(st.edge_excess, excess);
                }
            }
        }
    float peak = 0;
    for (std::size_t k = 0; k < 3 * img.pixel_count(); ++k) peak = std::max(peak, img.rgb[k]);
    st.edge_median = median(edge_err) / double(peak);
    st.unwritten_median = median(unwritten_err) / double(peak);
    st.unwritten = unwritten_err.size();
    return st;
}

} // namespace

TEST_CASE("Blender-style renders relight: alpha, edges, windows, layouts", "[coverage][blender]") {
    test::TempDir dir;
    const Scene s = testsupport::blender_scene();
    const int W = 96, H = 54;
    const BlenderRender full = testsupport::blender_render(W, H, Window{0, 0, W, H});
    struct Case {
        const char* name;
        BlenderLayout layout;
        Window window;
        double tol;
    };
    using Parts = BlenderLayout::Parts;
    const Case cases[] = {
        {"zip, float", {"zip", false}, {0, 0, W, H}, kPreciseRel},
        {"zip, half", {"zip", true}, {0, 0, W, H}, 2e-2},
        {"piz, half", {"piz", true}, {0, 0, W, H}, 2e-2},
        // DWAA is lossy (*.Y even in float, R/G/B in half): measured 8.8% at worst inside.
        {"dwaa, float", {"dwaa", false}, {0, 0, W, H}, 0.15},
        {"dwaa, half", {"dwaa", true}, {0, 0, W, H}, 0.15},
        {"cropped data window", {"zip", false}, {18, 6, 60, 40}, kPreciseRel},
        {"negative data window (overscan)", {"zip", false}, {-6, -4, W + 12, H + 8}, kPreciseRel},
        {"multi-part, full names", {"zip", false, Parts::FullNames}, {0, 0, W, H}, kPreciseRel},
        {"multi-part, short names", {"zip", false, Parts::ShortNames}, {0, 0, W, H}, kPreciseRel},
    };
    for (const Case& c : cases) {
        INFO(c.name);
        const BlenderRender r = c.window == full.window ? full : testsupport::blender_render(W, H, c.window);
        const std::string path = dir.file("render.exr");
        testsupport::write_blender_exr(path, r, c.layout);
        GBufferReadReport rep;
        const GBuffer g = read_gbuffer_exr(path, GBufferReadOptions{3}, &rep);
        CHECK(rep.layer == "ViewLayer");
        CHECK(g.data_window() == c.window);
        CHECK(g.display_window() == (Window{0, 0, W, H}));
        REQUIRE(g.has_alpha());
        REQUIRE(g.has_kd());
        REQUIRE(g.has_ks());
        CHECK(g.coverage.empty());
        for (std::size_t i = 0; i < g.pixel_count(); ++i) REQUIRE(g.alpha[i] == r.filtered.alpha[i]);
        // Edge pixels whose first sample missed: estimated from a neighbour (or left out).
        std::size_t unwritten = 0;
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            unwritten += r.hits[i] > 0 && r.hits[i] < 4 && r.filtered.px[i] == 0.0f && r.filtered.pz[i] == 0.0f;
        INFO("unwritten " << unwritten << ": estimated " << rep.repair.estimated << ", left out " << rep.repair.left_out);
        CHECK(unwritten > 10);
        CHECK(rep.repair.estimated + rep.repair.left_out == unwritten);
        CHECK(rep.lossy.empty() == (c.layout.compression != "dwaa"));
        const EdgeStats st = check_render(g, r, s, c.tol);
        INFO("background " << st.background << ", interior " << st.interior << " (max rel " << st.interior_rel
                           << "), edge " << st.edge << " (outside the bound: " << st.edge_outside
                           << ", by up to " << st.edge_excess << "), on two objects " << st.mixed << " (outside: "
                           << st.mixed_outside << "); against the supersampled truth: edge median "
                           << st.edge_median << ", first sample missed (" << st.unwritten << ") median "
                           << st.unwritten_median << " of the peak");
        CHECK(st.background > 0);
        // Measured: 2.1e-4 to 3.8e-4 (DWAA 1.2e-3); the estimated pixels 1.5e-3 to 1.7e-3
        // (DWAA 2.1e-3).
        CHECK(st.edge_median <= 2.5e-3);
        CHECK(st.unwritten_median <= 5e-3);
        CHECK(st.edge > 0);
        CHECK(st.interior_rel <= c.tol);
        CHECK(st.edge_outside == 0);
        CHECK(st.mixed > 0);
        CHECK(st.mixed_outside == 0);
        const Image img = engine().shade(g, s);
        CHECK(img.data_window() == c.window);
        CHECK(img.display_window() == (Window{0, 0, W, H}));
    }
}

TEST_CASE("Blender-style renders: two view layers, --layer, and the channels taken", "[coverage][blender][unit]") {
    test::TempDir dir;
    const BlenderRender r = testsupport::blender_render(32, 18, Window{0, 0, 32, 18});
    const std::string path = dir.file("layers.exr");
    BlenderLayout layout{"zip", false};
    layout.two_layers = true;
    testsupport::write_blender_exr(path, r, layout);
    try {
        read_gbuffer_exr(path);
        FAIL("two layers read without a choice");
    } catch (const FileValidationError& e) {
        CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains("ambiguous position") &&
                                              Catch::Matchers::Contains("ViewLayer (ViewLayer.Position.X") &&
                                              Catch::Matchers::Contains("Layer2 (Layer2.Position.X") &&
                                              Catch::Matchers::Contains("--layer"));
    }
    GBufferReadOptions o;
    o.layer = "Layer2";
    GBufferReadReport rep;
    const GBuffer g2 = read_gbuffer_exr(path, o, &rep);
    CHECK(rep.layer == "Layer2");
    REQUIRE(g2.has_kd());
    for (std::size_t i = 0; i < g2.pixel_count(); ++i) REQUIRE(g2.kd_r[i] == float(r.filtered.kd_r[i] * 0.5));
    bool alpha_from_combined = false;
    for (const GBufferChannelUse& u : rep.taken)
        if (u.role == "alpha") alpha_from_combined = u.channel == "Layer2.Combined.A";
    CHECK(alpha_from_combined);
    o.layer = "ViewLayer";
    const GBuffer g1 = read_gbuffer_exr(path, o);
    for (std::size_t i = 0; i < g1.pixel_count(); ++i) REQUIRE(g1.kd_r[i] == r.filtered.kd_r[i]);
    o.layer = "Nope";
    try {
        read_gbuffer_exr(path, o);
        FAIL("a missing layer was read");
    } catch (const FileValidationError& e) {
        CHECK(e.path() == "Nope");
        CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains("ViewLayer") && Catch::Matchers::Contains("Layer2"));
    }
    // Multi-part with the layers in parts: a missing pass lists every part's channels.
    layout.parts = BlenderLayout::Parts::ShortNames;
    layout.two_layers = false;
    testsupport::write_blender_exr(path, r, layout);
    const GBuffer mp = read_gbuffer_exr(path);
    CHECK(mp.has_alpha());
}

TEST_CASE("composited output: edges over the background colour, background exact", "[coverage][blender]") {
    Scene s = testsupport::blender_scene();
    s.background = {0.25, 0.5, 0.75};
    const BlenderRender r = testsupport::blender_render(48, 27, Window{0, 0, 48, 27});
    ShadeOptions o;
    o.alpha = AlphaOutput::Composite;
    const Image img = engine().shade(r.filtered, s, o);
    CHECK(img.alpha.empty());
    const Image pre = engine().shade(r.filtered, s);
    for (std::size_t i = 0; i < img.pixel_count(); ++i) {
        const float c = r.filtered.alpha[i];
        for (int k = 0; k < 3; ++k) {
            const float want = r.hits[i] == 0 ? float(s.background[k])
                                              : pre.rgb[3 * i + k] + (1.0f - c) * float(s.background[k]);
            if (r.hits[i] == 0) REQUIRE(img.rgb[3 * i + std::size_t(k)] == want);
            else REQUIRE(img.rgb[3 * i + std::size_t(k)] == Approx(want).epsilon(1e-5).margin(1e-6));
        }
    }
}

#include <clshade/scene_io.hpp>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

TEST_CASE("clshade shade --layer, and --json says which channels were taken for what", "[coverage][cli]") {
    test::TempDir dir;
    const BlenderRender r = testsupport::blender_render(32, 18, Window{4, -2, 24, 20});
    BlenderLayout layout{"zip", false};
    layout.two_layers = true;
    testsupport::write_blender_exr(dir.file("render.exr"), r, layout);
    test::write_file(dir.file("scene.json"), scene_to_json(testsupport::blender_scene()));
    const std::string base = "shade --json --quiet --scene " + test::q(dir.file("scene.json")) + " " +
                             test::q(dir.file("render.exr")) + " -o " + test::q(dir.file("out.exr"));
    const test::Result amb = test::run(dir, base);
    CHECK(amb.code == 1);
    CHECK_THAT(amb.out + amb.err, Catch::Matchers::Contains("ambiguous position") && Catch::Matchers::Contains("Layer2"));
    const test::Result ok = test::run(dir, base + " --layer Layer2");
    INFO(ok.err);
    REQUIRE(ok.code == 0);
    const nlohmann::json j = nlohmann::json::parse(ok.out);
    const auto& f = j["frames"][0];
    CHECK(f["layer"] == "Layer2");
    CHECK(f["alpha"] == true);
    CHECK(f["channels"]["position.x"]["channel"] == "Layer2.Position.X");
    CHECK(f["channels"]["normal.z"]["channel"] == "Layer2.Normal.Z");
    CHECK(f["channels"]["alpha"]["channel"] == "Layer2.Combined.A");
    CHECK(f["channels"]["kd.g"]["channel"] == "Layer2.DiffCol.G");
    CHECK(f["channels"]["ks.b"]["channel"] == "Layer2.GlossCol.B");
    CHECK(f["channels"]["material"]["channel"] == "Layer2.IndexMA.X");
    CHECK(f["channels"]["position.x"]["type"] == "float");
    CHECK(!f["channels"].contains("mask"));
    CHECK(test::run(dir, base + " --layer Layer2 --alpha composite").code == 0);
    CHECK(test::run(dir, base + " --layer Layer2 --alpha bogus").code == 2);
    // Positions as stored, the unwritten ones estimated; nothing lossy in a zip file.
    CHECK(f["positions"]["mode"] == "stored");
    CHECK(f["positions"]["estimated"].get<std::size_t>() > 0);
    CHECK(f["positions"]["left_out"].is_number());
    CHECK(f["lossy"].empty());
    CHECK(test::run(dir, base + " --layer Layer2 --positions bogus").code == 2);
}

TEST_CASE("clshade shade: --positions filtered, and a warning for DWAA data passes", "[coverage][cli][lossy]") {
    test::TempDir dir;
    const BlenderRender r = testsupport::blender_render(32, 18, Window{0, 0, 32, 18});
    testsupport::write_blender_exr(dir.file("dwaa.exr"), r, BlenderLayout{"dwaa", false});
    test::write_file(dir.file("scene.json"), scene_to_json(testsupport::blender_scene()));
    const std::string base = "shade --json --scene " + test::q(dir.file("scene.json")) + " " +
                             test::q(dir.file("dwaa.exr")) + " -o " + test::q(dir.file("out.exr"));
    const test::Result res = test::run(dir, base);
    INFO(res.err);
    REQUIRE(res.code == 0);
    CHECK_THAT(res.err, Catch::Matchers::Contains("ViewLayer.Position.Y, ViewLayer.Normal.Y") &&
                            Catch::Matchers::Contains("lossy dwaa codec"));
    const nlohmann::json j = nlohmann::json::parse(res.out);
    const auto& lossy = j["frames"][0]["lossy"];
    REQUIRE(lossy.size() == 1);
    CHECK(lossy[0]["codec"] == "dwaa");
    CHECK(lossy[0]["channels"] == nlohmann::json({"ViewLayer.Position.Y", "ViewLayer.Normal.Y", "ViewLayer.DiffCol.R",
                                                 "ViewLayer.DiffCol.G", "ViewLayer.DiffCol.B", "ViewLayer.GlossCol.R",
                                                 "ViewLayer.GlossCol.G", "ViewLayer.GlossCol.B"}));
    CHECK_THAT(lossy[0]["warning"].get<std::string>(), Catch::Matchers::Contains("lossy dwaa codec"));
    // The unwritten positions came back as (0, y, 0) with DWAA's y: still estimated.
    CHECK(j["frames"][0]["positions"]["estimated"].get<std::size_t>() > 0);
    const test::Result q = test::run(dir, base + " --quiet");
    CHECK(q.code == 0);
    CHECK(q.err.empty()); // --quiet: errors only

    // A renderer that filters its positions: --positions filtered divides them by alpha.
    GBuffer f = r.filtered;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) { // the box filter's sum over the hit samples / 4
            glm::dvec3 P(0.0);
            for (int k = 0; k < 4; ++k) {
                const std::size_t s = r.samples.index(2 * x + k % 2, 2 * y + k / 2);
                if (!r.samples.is_background(s)) P += glm::dvec3(r.samples.px[s], r.samples.py[s], r.samples.pz[s]);
            }
            const std::size_t i = f.index(x, y);
            f.px[i] = float(P.x / 4), f.py[i] = float(P.y / 4), f.pz[i] = float(P.z / 4);
        }
    write_gbuffer_exr(dir.file("filtered.exr"), f);
    const std::string fb = "shade --json --quiet --scene " + test::q(dir.file("scene.json")) + " " +
                           test::q(dir.file("filtered.exr")) + " -o ";
    const test::Result fr = test::run(dir, fb + test::q(dir.file("f.exr")) + " --positions filtered");
    INFO(fr.err);
    REQUIRE(fr.code == 0);
    const nlohmann::json fj = nlohmann::json::parse(fr.out);
    CHECK(fj["frames"][0]["positions"]["mode"] == "filtered");
    CHECK(fj["frames"][0]["positions"]["estimated"] == 0);
    GBufferReadOptions o;
    o.positions = Positions::Filtered;
    const Image want = engine().shade(read_gbuffer_exr(dir.file("filtered.exr"), o), testsupport::blender_scene());
    const Image got = read_image(dir.file("f.exr"));
    const Image stored = [&] {
        REQUIRE(test::run(dir, fb + test::q(dir.file("s.exr"))).code == 0);
        return read_image(dir.file("s.exr"));
    }();
    std::size_t differ = 0;
    for (std::size_t i = 0; i < want.pixel_count() * 3; ++i) {
        REQUIRE(got.rgb[i] == Approx(want.rgb[i]).epsilon(1e-6).margin(1e-7));
        differ += stored.rgb[i] != want.rgb[i];
    }
    CHECK(differ > 0); // read as stored, the premultiplied edges shade elsewhere
}

#include <future>

#include <OpenImageIO/imageio.h>

namespace {

/// An output file read back with OpenImageIO: its spec and every channel as float (a
/// PNG as its 8-bit values, straight alpha as stored).
struct ReadBack {
    OIIO::ImageSpec spec;
    std::vector<float> px;
    float at(int x, int y, int c) const { // data-window coordinates
        return px[(std::size_t(y) * std::size_t(spec.width) + std::size_t(x)) * std::size_t(spec.nchannels) +
                  std::size_t(c)];
    }
};

ReadBack read_back(const std::string& path) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1); // a PNG's alpha as stored, not premultiplied by OIIO
    auto in = OIIO::ImageInput::open(path, &config);
    REQUIRE(in);
    ReadBack r{in->spec(), {}};
    const bool png = r.spec.format == OIIO::TypeDesc::UINT8;
    r.px.resize(std::size_t(r.spec.image_pixels()) * std::size_t(r.spec.nchannels));
    if (png) {
        std::vector<std::uint8_t> b(r.px.size());
        REQUIRE(in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::UINT8, b.data()));
        for (std::size_t i = 0; i < b.size(); ++i) r.px[i] = float(b[i]);
    } else {
        REQUIRE(in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, r.px.data()));
    }
    return r;
}

} // namespace

TEST_CASE("clshade shade from an alpha input file: RGBA EXR, RGBA PNG, composite, windows kept", "[coverage][cli]") {
    test::TempDir dir;
    const int W = 64, H = 36;
    Scene s = testsupport::blender_scene();
    s.background = {0.25, 0.5, 0.75};
    test::write_file(dir.file("scene.json"), scene_to_json(s));
    // The presets' ka follows the per-pixel kd through the scene file too.
    const Scene back = load_scene(dir.file("scene.json"));
    for (std::size_t m = 0; m < s.materials.size(); ++m) CHECK(back.materials[m].ka_follows_kd);
    // A cropped data window with a negative origin (overscan on the left, cropped
    // above, below and on the right), and a cropped one inside the frame.
    for (const Window win : {Window{-5, 6, 52, 24}, Window{12, 4, 40, 26}}) {
        INFO("data window " << win.width << " x " << win.height << " at (" << win.x << ", " << win.y << ")");
        const BlenderRender r = testsupport::blender_render(W, H, win);
        const std::string in = dir.file("render.exr");
        testsupport::write_blender_exr(in, r, BlenderLayout{"zip", false});
        const std::string base = "shade --quiet --scene " + test::q(dir.file("scene.json")) + " " + test::q(in) + " -o ";
        const std::vector<std::string> runs = {base + test::q(dir.file("rgba.exr")), base + test::q(dir.file("rgba.png")),
                                               base + test::q(dir.file("comp.exr")) + " --alpha composite"};
        std::vector<std::future<test::Result>> futures;
        for (const std::string& a : runs) futures.push_back(std::async(std::launch::async, [&dir, a] { return test::run(dir, a); }));
        for (auto& f : futures) {
            const test::Result res = f.get();
            INFO(res.err);
            REQUIRE(res.code == 0);
        }
        // The scalar reference on the file's (filtered) G-buffer; interior pixels are
        // held to it at the precise tolerance.
        const GBuffer& f = r.filtered;
        const Image pre = reference::shade_image<double>(f, s, AlphaOutput::Premultiplied);
        const Image comp = reference::shade_image<double>(f, s, AlphaOutput::Composite);
        auto close = [](double got, double want) {
            return std::fabs(got - want) <= kPreciseRel * std::max(std::fabs(want), 1e-3);
        };

        const ReadBack exr = read_back(dir.file("rgba.exr"));
        REQUIRE(exr.spec.nchannels == 4);
        CHECK(exr.spec.channelnames == std::vector<std::string>{"R", "G", "B", "A"});
        CHECK((Window{exr.spec.x, exr.spec.y, exr.spec.width, exr.spec.height}) == win);
        CHECK((Window{exr.spec.full_x, exr.spec.full_y, exr.spec.full_width, exr.spec.full_height}) == (Window{0, 0, W, H}));
        const ReadBack cmp = read_back(dir.file("comp.exr"));
        REQUIRE(cmp.spec.nchannels == 3);
        CHECK((Window{cmp.spec.x, cmp.spec.y, cmp.spec.width, cmp.spec.height}) == win);
        CHECK((Window{cmp.spec.full_x, cmp.spec.full_y, cmp.spec.full_width, cmp.spec.full_height}) == (Window{0, 0, W, H}));
        const ReadBack png = read_back(dir.file("rgba.png"));
        REQUIRE(png.spec.nchannels == 4);
        CHECK((Window{png.spec.x, png.spec.y, png.spec.width, png.spec.height}) == (Window{0, 0, W, H})); // the display window

        std::size_t background = 0, interior = 0, edge = 0, bad_interior = 0, bad_png = 0, bad_comp_edge = 0;
        for (int y = 0; y < win.height; ++y)
            for (int x = 0; x < win.width; ++x) {
                const std::size_t i = f.index(x, y);
                const int hits = r.hits[i];
                const float a = float(hits) / 4.0f;
                INFO("pixel (" << x << ", " << y << ") of the data window");
                // RGBA EXR: premultiplied, alpha = coverage, background 0, 0, 0, 0.
                REQUIRE(exr.at(x, y, 3) == a);
                const int px = win.x + x, py = win.y + y; // frame coordinates: the PNG's pixel
                const bool in_frame = px >= 0 && px < W && py >= 0 && py < H;
                if (in_frame) REQUIRE(png.at(px, py, 3) == float(std::lround(a * 255.0f)));
                if (hits == 0) {
                    ++background;
                    for (int c = 0; c < 3; ++c) {
                        REQUIRE(exr.at(x, y, c) == 0.0f);
                        REQUIRE(cmp.at(x, y, c) == float(s.background[std::size_t(c)]));
                        if (in_frame) REQUIRE(png.at(px, py, c) == 0.0f);
                    }
                    continue;
                }
                for (int c = 0; c < 3; ++c) {
                    const float e = exr.at(x, y, c);
                    REQUIRE(e >= 0.0f);
                    // Composite = premultiplied + (1 - alpha) background, on every pixel.
                    const double want_comp = double(e) + (1.0 - a) * s.background[std::size_t(c)];
                    if (std::fabs(cmp.at(x, y, c) - want_comp) > 1e-5 * std::max(want_comp, 1.0)) ++bad_comp_edge;
                }
                if (hits < 4 || !r.one_object[i]) {
                    ++edge;
                    continue;
                }
                ++interior;
                for (int c = 0; c < 3; ++c) {
                    const float want = pre.rgb[3 * i + std::size_t(c)];
                    if (!close(exr.at(x, y, c), want)) ++bad_interior;
                    if (!close(cmp.at(x, y, c), comp.rgb[3 * i + std::size_t(c)])) ++bad_interior;
                    // PNG: straight alpha (alpha 1 inside: the value itself), sRGB 8-bit;
                    // one step for the float kernel's rounding at a code boundary.
                    if (in_frame && std::abs(int(png.at(px, py, c)) - int(srgb_encode8(want))) > 1) ++bad_png;
                }
            }
        INFO("background " << background << ", edge " << edge << ", interior " << interior);
        CHECK(background > 0);
        CHECK(edge > 0);
        CHECK(interior > 100);
        CHECK(bad_interior == 0);
        CHECK(bad_png == 0);
        CHECK(bad_comp_edge == 0);
        // Straight alpha in the PNG on an edge pixel: the stored colour times alpha is
        // the premultiplied EXR's (to 8-bit sRGB rounding).
        std::size_t straight = 0;
        for (int y = 0; y < win.height; ++y)
            for (int x = 0; x < win.width; ++x) {
                const std::size_t i = f.index(x, y);
                const int px = win.x + x, py = win.y + y;
                if (r.hits[i] != 2 || px < 0 || px >= W || py < 0 || py >= H) continue;
                for (int c = 0; c < 3; ++c) {
                    const int want = int(srgb_encode8(exr.at(x, y, c) / 0.5f));
                    CHECK(std::abs(int(png.at(px, py, c)) - want) <= 1);
                }
                ++straight;
            }
        CHECK(straight > 0);
        // PNG pixels outside the data window: transparent black.
        for (int py = 0; py < H; ++py)
            for (int px = 0; px < W; ++px)
                if (px < win.x || px >= win.x + win.width || py < win.y || py >= win.y + win.height)
                    for (int c = 0; c < 4; ++c) REQUIRE(png.at(px, py, c) == 0.0f);
    }
}

TEST_CASE("write_gbuffer_exr keeps alpha, colour passes and windows", "[coverage][gbuffer_io][unit]") {
    test::TempDir dir;
    GBuffer g = covered_gbuffer(31, 13, 7, true, true);
    g.origin_x = -3;
    g.origin_y = 5;
    g.display = Window{0, 0, 20, 12};
    write_gbuffer_exr(dir.file("g.exr"), g);
    const GBuffer r = read_gbuffer_exr(dir.file("g.exr"), GBufferReadOptions{3});
    CHECK(r.data_window() == g.data_window());
    CHECK(r.display_window() == g.display_window());
    REQUIRE(r.has_alpha());
    REQUIRE(r.has_kd());
    REQUIRE(r.has_ks());
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        REQUIRE(r.alpha[i] == g.alpha[i]);
        if (g.alpha[i] == 0.0f) continue;
        REQUIRE(r.px[i] == g.px[i]);
        REQUIRE(r.kd_g[i] == g.kd_g[i]);
        REQUIRE(r.ks_b[i] == g.ks_b[i]);
    }
}
