// Stiff and extreme cases, every precision mode (issue "precision modes ... numerical
// stability"). Every mode must give finite, non-negative output from finite input.
// Accuracy is judged against the double reference with the mode's stated tolerance;
// where a mode cannot meet a case, the table below says so with the reason (and the
// table of modes in docs/performance.md lists it), and only the guarantees are asserted.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <map>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

std::string num(double x) {
    std::ostringstream o;
    o << x;
    return o.str();
}

struct Case {
    std::string name;
    GBuffer g;
    Scene s;
};

/// A small G-buffer of points around `centre` (spacing `step`) with normals around `n`.
GBuffer patch(glm::dvec3 centre, double step, glm::vec3 n, int w = 24, int h = 8) {
    GBuffer g(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(centre.x + (x - w / 2) * step);
            g.py[i] = float(centre.y + (y - h / 2) * step);
            g.pz[i] = float(centre.z);
            // Tilt the normals a little across the patch so highlights have a shape.
            g.nx[i] = n.x + 0.02f * float(x - w / 2) / float(w);
            g.ny[i] = n.y + 0.02f * float(y - h / 2) / float(h);
            g.nz[i] = n.z;
        }
    return g;
}

Scene lit(std::vector<Light> lights, double shininess = 32, dvec3 eye = {0, 0, 3}) {
    Scene s;
    s.eye = eye;
    s.ambient = {0.02, 0.02, 0.02};
    s.materials = {Material{{0.2, 0.2, 0.2}, {0.6, 0.5, 0.4}, {0.5, 0.5, 0.5}, shininess}};
    s.lights = std::move(lights);
    return s;
}

std::vector<Case> cases() {
    std::vector<Case> v;
    const glm::vec3 up{0, 0, 1};
    const GBuffer flat = patch({0, 0, 0}, 0.01, up);
    for (double sh : {0.0, 1e-3, 1e3, 1e4, 1e6}) {
        // Light and eye placed so the mirror direction sweeps through the eye: the
        // highlight's peak lies inside the patch.
        v.push_back({"shininess " + num(sh), flat,
                     lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})}, sh, {-0.3, -0.1, 2})});
    }
    v.push_back({"spot exponent 1e3", flat,
                 lit({Light::spot({0.01, 0, 1}, {0, 0, -1}, {5, 5, 5}, 20, 10, 1e3)})});
    {
        // R.V rounds above 1: eye exactly on the mirror direction of a unit normal.
        GBuffer g = patch({0, 0, 0}, 1e-7, up);
        v.push_back({"cosine rounding above 1", g, lit({Light::point({0, 0, 1}, {1, 1, 1})}, 1e6, {0, 0, 1})});
    }
    for (double d : {0.0, 1e-20, 1e-10, 1e10, 1e20}) {
        GBuffer g(4, 1);
        for (int i = 0; i < 4; ++i) g.nz[std::size_t(i)] = 1;
        Scene s = lit({Light::point({d, 0, 0}, {1, 1, 1})});
        s.lights[0].position = {d * 0.6, 0, d * 0.8};
        v.push_back({"light at distance " + num(d), g, s});
    }
    {
        GBuffer g(4, 1);
        for (int i = 0; i < 4; ++i) g.nz[std::size_t(i)] = 1;
        Scene s = lit({Light::point({1e-3, 0, 1e-3}, {1, 1, 1})});
        s.lights[0].radius = 0.5;
        v.push_back({"radius larger than the distance", g, s});
        s.lights[0].radius = 0;
        s.lights[0].position = {1e-20, 0, 1e-20};
        s.lights[0].radius = 1e-3;
        v.push_back({"radius at distance 1e-20", g, s});
    }
    for (double c : {1e-30, 1e30}) {
        v.push_back({"intensity " + num(c), flat,
                     lit({Light::point({0.3, 0.1, 2}, {c, c, c}), Light::directional({0, 0, -1}, {c, c, c})})});
    }
    {
        // Positions at 1e6 with features of 1e-2; eye and lights nearby.
        const double o = 1e6;
        GBuffer g = patch({o, o, 0}, 1.0 / 64, {0.1f, 0.2f, 1.0f}); // float-exact positions
        Scene s = lit({Light::point({o + 0.02, o - 0.01, 0.03}, {0.01, 0.01, 0.01}),
                       Light::spot({o, o + 0.05, 0.2}, {0, -0.2, -1}, {1, 1, 1}, 40, 30, 1)},
                      64, {o + 0.01, o + 0.02, 0.5});
        v.push_back({"positions at 1e6, features 1e-2", g, s});
    }
    for (double gz : {1e-7, -1e-7}) {
        // Grazing: n.L = gz exactly (in double) for a directional light.
        const double sz = std::sqrt(1 - gz * gz);
        v.push_back({"grazing n.L = " + num(gz), flat,
                     lit({Light::directional({-sz, 0, -gz}, {1, 1, 1})}, 10, {0, 0.5, 2})});
    }
    {
        // Alpha coverage (docs/model.md section 9): normals and colour passes premultiplied
        // by c, positions as stored; c = 1e-30 divides the colours by 1e-30, c = 1 by 1; a diffuse colour
        // pass of 0 (ka follows it: only the specular pass is left).
        for (float c : {1e-30f, 1.0f}) {
            GBuffer g = patch({0, 0, 0}, 0.01, up);
            g.add_alpha();
            g.add_kd();
            g.add_ks();
            for (std::size_t i = 0; i < g.pixel_count(); ++i) {
                g.alpha[i] = c;
                for (auto* a : {&g.nx, &g.ny, &g.nz}) (*a)[i] *= c;
                g.kd_r[i] = 0.6f * c, g.kd_g[i] = 0.5f * c, g.kd_b[i] = 0.4f * c;
                g.ks_r[i] = g.ks_g[i] = g.ks_b[i] = 0.5f * c;
            }
            v.push_back({"coverage " + num(c), g, lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})})});
        }
        GBuffer g = patch({0, 0, 0}, 0.01, up);
        g.add_alpha();
        g.add_kd();
        g.add_ks();
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            g.alpha[i] = 0.5f;
            for (auto* a : {&g.nx, &g.ny, &g.nz}) (*a)[i] *= 0.5f;
            g.ks_r[i] = g.ks_g[i] = g.ks_b[i] = 0.25f;
        }
        Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
        s.materials[0].ka_follows_kd = true;
        v.push_back({"DiffCol 0", g, s});
    }
    for (float len : {1e-30f, 1e30f}) {
        GBuffer g = patch({0, 0, 0}, 0.01, {0.3f * len, 0.2f * len, 0.9f * len});
        v.push_back({"normal length " + num(len), g, lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})})});
    }
    {
        // Normal lengths from 2^-50 to 2^50 side by side, so one 16-pixel group mixes
        // lengths inside and outside the range the kernel normalises without a rescale.
        GBuffer g = patch({0, 0, 0}, 0.01, up);
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            const float len = std::ldexp(1.0f, int(i % 21) * 5 - 50);
            g.nx[i] *= len;
            g.ny[i] *= len;
            g.nz[i] *= len;
        }
        v.push_back({"normal lengths 2^-50 to 2^50 mixed", g, lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})})});
    }
    for (double e : {1e13, 1e-13}) {
        // The view vector beyond, and below, the direct range (eye far away; eye almost
        // on the surface).
        GBuffer g = patch({0, 0, 0}, e < 1 ? 1e-16 : 0.01, up);
        v.push_back({"eye at distance " + num(e), g,
                     lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})}, 32, {0.6 * e, 0, 0.8 * e})});
    }
    {
        GBuffer g = patch({0, 0, 0}, 0.01, up);
        const float den = std::numeric_limits<float>::denorm_min() * 37;
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            g.nx[i] = den * 2;
            g.ny[i] = -den;
            g.nz[i] = den * 5;
        }
        g.nx[3] = g.ny[3] = g.nz[3] = 0; // one zero normal: background
        v.push_back({"denormal normals", g, lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})})});
    }
    for (double dens : {0.0, 1e6}) {
        Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
        s.fog = Fog{FogMode::Exp2, 0, 1, dens, {0.3, 0.4, 0.5}};
        v.push_back({"exp2 fog density " + num(dens), flat, s});
        s.fog.mode = FogMode::Exp;
        v.push_back({"exp fog density " + num(dens), flat, s});
    }
    {
        Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
        s.fog = Fog{FogMode::Linear, 3.0, 3.0, 0, {0.3, 0.4, 0.5}};
        GBuffer g = patch({0, 0, 0.0}, 0.01, up); // z = 3 at the centre: the step's edge
        v.push_back({"linear fog start = end", g, s});
    }
    return v;
}

/// |I(perturbed inputs) - I| / |I| of the double reference, perturbing every normal
/// component, and every position below 1e3 in magnitude, by one float ulp: how much
/// the rounding of the inputs alone can move the answer. (Positions at 1e6 are exact
/// inputs whose ulp, 1/16, is larger than the features: perturbing them would measure
/// the scene, not the arithmetic.)
double input_sensitivity(const GBuffer& g, const Scene& s) {
    const Image base = reference::shade_image<double>(g, s);
    double worst = 0;
    for (int trial = 0; trial < 4; ++trial) {
        GBuffer p = g;
        for (auto* a : {&p.px, &p.py, &p.pz, &p.nx, &p.ny, &p.nz})
            for (std::size_t i = 0; i < p.pixel_count(); ++i) {
                const float x = (*a)[i];
                if (x == 0 || (a < &p.nx && std::fabs(x) >= 1e3f)) continue;
                const bool upward = ((i * 7 + std::size_t(trial) * 3 + std::size_t(a - &p.px)) % 2) == 0;
                (*a)[i] = std::nextafter(x, upward ? std::numeric_limits<float>::infinity()
                                                   : -std::numeric_limits<float>::infinity());
            }
        worst = std::max(worst, compare(reference::shade_image<double>(p, s), base).max_rel);
    }
    return worst;
}

/// Where a mode cannot meet a case, and why. Only finiteness and non-negativity are
/// asserted there.
std::string known_limit(Precision p, const std::string& c) {
    const bool stiff_lobe = c == "shininess 10000" || c == "shininess 1e+06" ||
                            c == "cosine rounding above 1";
    if (p == Precision::Native) {
        if (stiff_lobe) return "pow of a rounded cosine loses ~s * 2^-24 (no 1 - cos = |R-V|^2/2 form)";
        if (c == "spot exponent 1e3") return "pow of a rounded cosine at exponent 1e3";
    }
    if (p == Precision::Half) {
        if (c == "positions at 1e6, features 1e-2") return "half positions: 11 bits, 1e-2 features vanish";
        if (c == "light at distance 1e-20" || c == "radius at distance 1e-20")
            return "camera-relative positions: S - E in double rounds a 1e-20 offset away";
        if (stiff_lobe || c == "spot exponent 1e3") return "half normals: ~5e-4 rad, too coarse for the lobe";
        if (c == "eye at distance 1e-13") return "camera-relative half positions: a 1e-16 patch is below half's 6e-8";
    }
    if (p == Precision::Oct16 && stiff_lobe) return "16-bit octahedral normals: ~3e-5 rad, too coarse for a 1e-3 rad lobe";
    return "";
}

} // namespace

TEST_CASE("stiff and extreme cases: finite, non-negative, within tolerance in every mode", "[stability]") {
    std::ostringstream table;
    table << "case | mode | max rel error | tolerance | note\n";
    // CLSHADE_STABILITY_TABLE=file.md: also write docs/performance.md's table (modes as columns).
    std::map<std::string, std::map<std::string, std::string>> grid;
    std::vector<std::string> order;
    for (const Case& c : cases()) {
        const Image want = reference::shade_image<double>(c.g, c.s);
        const double sens = input_sensitivity(c.g, c.s);
        for (Precision p : all_precisions()) {
            ShadeOptions o;
            o.precision = p;
            Image got;
            try {
                got = engine().shade(c.g, c.s, o);
            } catch (const ValidationError& err) {
                // Half positions beyond half's range (65504 from the origin) are refused,
                // never shaded wrong: the only case a mode may reject.
                INFO(c.name << " [" << to_string(p) << "]: " << err.what());
                CHECK((p == Precision::Half && std::string(err.what()).find("65504") != std::string::npos));
                table << c.name << " | " << to_string(p) << " | rejected | | " << err.what() << "\n";
                if (grid.find(c.name) == grid.end()) order.push_back(c.name);
                grid[c.name][to_string(p)] = "rejected";
                continue;
            }
            const ErrorMetrics e = compare(got, want);
            INFO(c.name << " [" << to_string(p) << "]: " << e.describe() << "; input sensitivity " << sens);
            CHECK(e.nonfinite == 0);
            CHECK(e.negative == 0);
            const std::string limit = known_limit(p, c.name);
            const double tol = std::max(mode_tolerance(p, 1e-3), 4 * sens);
            if (limit.empty()) CHECK(e.max_rel <= tol);
            table << c.name << " | " << to_string(p) << " | " << e.max_rel << " | " << tol << " | "
                  << (limit.empty() ? "" : "known limit: " + limit) << "\n";
            if (grid.find(c.name) == grid.end()) order.push_back(c.name);
            std::ostringstream cell;
            cell.precision(2);
            cell << std::scientific << e.max_rel << (limit.empty() ? "" : " (limit)");
            grid[c.name][to_string(p)] = cell.str();
        }
    }
    WARN(table.str());
    if (const char* path = std::getenv("CLSHADE_STABILITY_TABLE")) {
        std::ofstream md(path);
        md << "| case |";
        for (Precision p : all_precisions()) md << ' ' << to_string(p) << " |";
        md << "\n|---|";
        for (std::size_t k = 0; k < all_precisions().size(); ++k) md << "---|";
        md << '\n';
        for (const std::string& name : order) {
            md << "| " << name << " |";
            for (Precision p : all_precisions()) md << ' ' << grid[name][to_string(p)] << " |";
            md << '\n';
        }
    }
}

TEST_CASE("NaN and Inf in lit G-buffer pixels are rejected or masked, never spread", "[stability]") {
    GBuffer g = patch({0, 0, 0}, 0.01, {0, 0, 1});
    g.px[g.index(5, 2)] = std::numeric_limits<float>::quiet_NaN();
    g.nz[g.index(7, 3)] = std::numeric_limits<float>::infinity();
    g.coverage.clear();
    const Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
    for (Precision p : all_precisions()) {
        ShadeOptions o;
        o.precision = p;
        INFO(to_string(p));
        try {
            engine().shade(g, s, o);
            FAIL("accepted NaN input");
        } catch (const ValidationError& e) {
            CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains("(5, 2)"));
        }
        o.mask_invalid = true;
        const Image img = engine().shade(g, s, o);
        CHECK(engine().last_stats().invalid_pixels == 2);
        for (std::size_t i = 0; i < img.pixel_count() * 3; ++i) REQUIRE(std::isfinite(img.rgb[i]));
        CHECK(img.rgb[3 * g.index(5, 2)] == float(s.background.x));
        // The count is per call: a clean G-buffer next reports none.
        engine().shade(patch({0, 0, 0}, 0.01, {0, 0, 1}), s, o);
        CHECK(engine().last_stats().invalid_pixels == 0);
    }
}

// --- Issue 28: the edges of float (items 4-9) ---------------------------------

namespace {

/// Engine (every mode that holds to precise's tolerance here: precise) against the
/// double reference on `g`, `s`.
ErrorMetrics engine_vs_reference(const GBuffer& g, const Scene& s) {
    const Image want = reference::shade_image<double>(g, s);
    return compare(engine().shade(g, s, ShadeOptions{}), want);
}

std::string validation_path(const Scene& s) {
    try {
        validate(s);
    } catch (const ValidationError& e) {
        return e.path() + " | " + e.what();
    }
    return "(valid)";
}

} // namespace

TEST_CASE("issue 28.4: eye and light positions beyond float range are rejected by path and value", "[stability][issue28]") {
    Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})}, 32, {1e39, 0, 3});
    CHECK_THAT(validation_path(s), Catch::Matchers::StartsWith("eye | ") && Catch::Matchers::Contains("1e+39"));
    s.eye = {0, 0, 3};
    s.lights[0].position = {1e39, 0, 3};
    CHECK_THAT(validation_path(s), Catch::Matchers::StartsWith("lights[0].position | "));
    s.lights = {Light::area({0, 0, 1e39}, {1, 0, 0}, {0, 0, 1}, {1, 1, 1})};
    CHECK_THAT(validation_path(s), Catch::Matchers::StartsWith("lights[0].center | "));
    s.lights = {Light::area({0, 0, 2}, {1e39, 0, 0}, {0, 0, 1}, {1, 1, 1})};
    CHECK_THAT(validation_path(s), Catch::Matchers::StartsWith("lights[0].u | "));
    // At the bound itself the engine still agrees with the reference.
    s.lights = {Light::point({0.3, 0.1, 2}, {2, 2, 2})};
    s.eye = {0.6e38, 0, 0.8e38};
    CHECK(validation_path(s) == "(valid)");
    CHECK(engine_vs_reference(patch({0, 0, 0}, 0.01, {0, 0, 1}), s).max_rel <= 1e-3);
}

TEST_CASE("issue 28.5: a light colour beyond float range saturates on output, not on input", "[stability][issue28]") {
    const GBuffer g = patch({0, 0, 0}, 0.01, {0, 0, 1});
    for (double c : {4e38, 1e39, 1e100, 1e300}) {
        INFO("colour " << c);
        // A point light at distance ~2 (att ~1/4) and a directional one; and a dim
        // light beside a huge one in another channel: each channel saturates alone.
        int k = 0;
        for (const Scene& s : {lit({Light::point({0.3, 0.1, 2}, {c, c, c})}),
                               lit({Light::spot({0.3, 0.1, 2}, {0, 0, -1}, {c, 1, 2}, 30, 20, 2)}),
                               lit({Light::directional({0.3, 0.1, -1}, {c, 0.5, 0})}),
                               lit({Light::point({0.3, 0.1, 2}, {1e-30 * c, 2, 2}),
                                    Light::directional({0.3, 0.1, -1}, {c, 0, 0.25})})}) {
            const Image want = reference::shade_image<double>(g, s);
            const Image got = engine().shade(g, s, ShadeOptions{});
            const ErrorMetrics e = compare(got, want);
            INFO("case " << k << ": " << e.describe());
            CHECK(e.nonfinite == 0);
            if (c == 4e38 && k >= 2) {
                // Known limit (docs/model.md section 11): the light sums are float, and
                // w I max(n.L, 0) = 3.8e38 of a directional light overflows the sum
                // though kd times it (2.3e38) would not: such a channel saturates early,
                // high, never low.
                for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i)
                    CHECK((std::fabs(got.rgb[i] - want.rgb[i]) <= 1e-3 * std::max(std::fabs(want.rgb[i]), 1e-3f) ||
                           got.rgb[i] == std::numeric_limits<float>::max()));
            } else {
                CHECK(e.max_rel <= 1e-3);
            }
            ++k;
        }
    }
}

TEST_CASE("issue 28.6: linear fog with start and end beyond float range", "[stability][issue28]") {
    Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
    s.fog = Fog{FogMode::Linear, -1e300, 1e300, 0, {0.3, 0.4, 0.5}};
    CHECK(reference::fog_factor(s.fog, 3.0) == Approx(0.5));
    const GBuffer g = patch({0, 0, 0}, 0.01, {0, 0, 1});
    for (auto [a, b] : std::vector<std::pair<double, double>>{{-1e300, 1e300}, {-1e308, 1.7e308}, {-1e39, 1e39},
                                                               {2.0, 1e39}, {-1e39, 4.0}, {1e-300, 5.0}}) {
        s.fog.start = a, s.fog.end = b;
        INFO("fog " << a << " .. " << b);
        CHECK(engine_vs_reference(g, s).max_rel <= 1e-3);
    }
}

TEST_CASE("issue 28.7: the double reference does not overflow |E - P|^2 or |S - P|^2", "[stability][issue28][unit]") {
    Scene s = lit({}, 8, {0.6e308, 0, 0.8e308});
    const auto surf = reference::make_surface<double>(s, {0, 0, 0}, {0, 0, 1}, 8);
    CHECK(surf.V.x == Approx(0.6));
    CHECK(surf.V.z == Approx(0.8));
    CHECK(surf.z == Approx(1e308));
    // A light 1e308 away with constant attenuation lights the point fully.
    Light far = Light::point({0.6e308, 0, 0.8e308}, {1, 1, 1}, Attenuation{1, 0, 0});
    s.lights = {far};
    s.eye = {0, 0, 3};
    const glm::dvec3 I = reference::shade_point<double>(s, {0, 0, 0}, {0, 0, 1}, 0);
    // ka Ia + kd n.L + ks (R.V)^8, L = (0.6, 0, 0.8), R = (-0.6, 0, 0.8), V = (0, 0, 1).
    CHECK(I.x == Approx(0.2 * 0.02 + 0.6 * 0.8 + 0.5 * std::pow(0.8, 8)).epsilon(1e-9));
    // The highlight of an eye far away (Phong and Blinn-Phong) matches that of a nearer
    // eye in the same direction.
    for (SpecularModel m : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
        Scene a = lit({Light::directional({-0.6, 0, -0.8}, {1, 1, 1})}, 8, {0.6e308, 0, 0.8e308});
        a.specular = m;
        Scene b = a;
        b.eye = {0.6e30, 0, 0.8e30};
        const glm::dvec3 Ia = reference::shade_point<double>(a, {0, 0, 0}, {0, 0, 1}, 0);
        const glm::dvec3 Ib = reference::shade_point<double>(b, {0, 0, 0}, {0, 0, 1}, 0);
        CHECK(Ia.x == Approx(Ib.x).epsilon(1e-12));
        CHECK(Ia.x > 0.4);
    }
}

TEST_CASE("issue 28.8: shininess and spot exponents below float's smallest value", "[stability][issue28]") {
    const GBuffer g = sphere_gbuffer(32, 32);
    for (double sh : {1e-46, 5e-46, 7e-46, 1e-45, 1e-40, 1e-300}) {
        INFO("shininess " << sh);
        Scene s = lit({Light::point({2, 1, 2}, {2, 2, 2})}, sh, {-2, -1, 1});
        CHECK(engine_vs_reference(g, s).max_rel <= 1e-3);
        s.specular = SpecularModel::BlinnPhong;
        CHECK(engine_vs_reference(g, s).max_rel <= 1e-3);
        // A spot exponent that small: behind the spot (c <= 0) the factor is 0.
        Scene t = lit({Light::spot({0, 0, 2}, {0, 0, 1}, {2, 2, 2}, 180, 180, sh)}, 8);
        CHECK(engine_vs_reference(g, t).max_rel <= 1e-3);
    }
}

TEST_CASE("issue 28.9: negative or non-finite per-pixel kd/ks are bad pixels, named", "[stability][issue28]") {
    GBuffer g = patch({0, 0, 0}, 0.01, {0, 0, 1});
    g.add_kd();
    g.add_ks();
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.kd_r[i] = g.kd_g[i] = g.kd_b[i] = g.ks_r[i] = g.ks_g[i] = g.ks_b[i] = 0.5f;
    const Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
    for (auto [plane, name] : std::vector<std::pair<AlignedVector<float>*, std::string>>{
             {&g.kd_r, "kd_r"}, {&g.kd_b, "kd_b"}, {&g.ks_g, "ks_g"}}) {
        for (float bad : {-1.0f, -1e-30f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
            INFO(name << " = " << bad);
            GBuffer h = g;
            AlignedVector<float>* p = reinterpret_cast<AlignedVector<float>*>(
                reinterpret_cast<char*>(&h) + (reinterpret_cast<char*>(plane) - reinterpret_cast<char*>(&g)));
            (*p)[h.index(3, 2)] = bad;
            try {
                engine().shade(h, s, ShadeOptions{});
                FAIL("accepted a bad colour pass value");
            } catch (const ValidationError& e) {
                CHECK(e.path() == "gbuffer." + name);
                CHECK_THAT(std::string(e.what()), Catch::Matchers::Contains("(3, 2)"));
            }
            // At a background pixel the value is ignored.
            h.nx[h.index(3, 2)] = h.ny[h.index(3, 2)] = h.nz[h.index(3, 2)] = 0;
            CHECK_NOTHROW(engine().shade(h, s, ShadeOptions{}));
        }
    }
}

TEST_CASE("issue 28 decided: cull_threshold must be finite and >= 0; a 0 x 0 G-buffer shades to an empty image",
          "[stability][issue28]") {
    const GBuffer g = patch({0, 0, 0}, 0.01, {0, 0, 1});
    const Scene s = lit({Light::point({0.3, 0.1, 2}, {2, 2, 2})});
    for (double t : {std::numeric_limits<double>::quiet_NaN(), -1.0, std::numeric_limits<double>::infinity()}) {
        ShadeOptions o;
        o.cull_threshold = t;
        INFO(t);
        CHECK_THROWS_AS(engine().shade(g, s, o), ValidationError);
    }
    ShadeOptions o;
    o.cull_threshold = 1e-3;
    CHECK_NOTHROW(engine().shade(g, s, o));
    const Image empty = engine().shade(GBuffer(0, 0), s, ShadeOptions{});
    CHECK(empty.width == 0);
    CHECK(empty.height == 0);
}
