// Visibility (docs/model.md section 7): closed forms first (a sphere's shadow on a
// plane, a light shut in a box, a cube standing on the plane, grazing light), then the
// engine against the reference's exact ray casting (area penumbrae, spot, directional,
// far from and near the origin), in every precision mode and both shadow modes.
#include <catch2/catch.hpp>

#include <clshade/shapes.hpp>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

/// The plane y = 0 seen from above: pixel (x, y) is the point (u, 0, v) with u, v in
/// [-half, half], normal +y, everything scaled by `scale`.
GBuffer plane_gbuffer(int w, int h, double half, double scale = 1.0) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(((x + 0.5) / w * 2 - 1) * half * scale);
            g.py[i] = 0.0f;
            g.pz[i] = float(((y + 0.5) / h * 2 - 1) * half * scale);
            g.ny[i] = 1.0f;
        }
    return g;
}

Mesh moved(Mesh m, dvec3 translate, double scale = 1.0) {
    Transform t;
    t.translate = translate * scale;
    t.scale = dvec3(scale);
    apply_transform(m, t.worldFromObject());
    return m;
}

/// No ambient, one diffuse material: a pixel is lit exactly when its value is > 0.
Scene dark_scene(double scale = 1.0) {
    Scene s;
    s.eye = dvec3(0, 10, 0) * scale;
    s.materials = {Material{{0, 0, 0}, {0.8, 0.8, 0.8}, {0.2, 0.2, 0.2}, 16}};
    return s;
}

bool lit(const Image& img, std::size_t i) { return img.rgb[3 * i] > 0 || img.rgb[3 * i + 1] > 0 || img.rgb[3 * i + 2] > 0; }

/// Distance of the segment P -> S from the point C.
double segment_distance(dvec3 P, dvec3 S, dvec3 C) {
    const dvec3 d = S - P;
    const double t = std::clamp(glm::dot(C - P, d) / glm::dot(d, d), 0.0, 1.0);
    return glm::length(P + t * d - C);
}

std::vector<ShadeOptions> shadow_options() {
    std::vector<ShadeOptions> out;
    for (Precision p : all_precisions())
        for (ShadowMode m : {ShadowMode::Exact, ShadowMode::Fast}) {
            ShadeOptions o;
            o.precision = p;
            o.shadows = m;
            // The stride these tests' small images are drawn for (their features are a few
            // cells of it across); every stride's own guarantee, the default's included, is
            // tested in "fast shadows differ from exact ones only within their stride".
            o.shadow_stride = 4;
            out.push_back(o);
        }
    return out;
}

std::string describe(const ShadeOptions& o) {
    return std::string(to_string(o.precision)) + " / " + to_string(o.shadows);
}

Engine& gpu_style_engine() {
    static Engine e(EngineOptions{"", "", "", 1});
    return e;
}

} // namespace

TEST_CASE("a sphere's shadow on a plane under a point light matches the closed form", "[shadows]") {
    // Sphere radius 0.5 at (0, 1, 0) as a 128 x 64 UV sphere: the mesh lies between the
    // sphere of radius r cos(pi/64) cos(pi/128) ~ 0.99849 r and the sphere itself, so a
    // pixel whose segment to the light passes farther than r from the centre is lit, and
    // one whose segment passes nearer than 0.9984 r is shadowed. Between the two is the
    // method's resolution band: the pixels there are only counted.
    const double r = 0.5;
    const dvec3 C(0, 1, 0), S(0.3, 3.0, 0.2);
    for (double scale : {1.0, 1e6}) {
        Scene s = dark_scene(scale);
        s.lights = {Light::point(S * scale, dvec3(4) * scale * scale)};
        s.occluders = {moved(uv_sphere(r, 128, 64), C, scale)};
        const int w = 96, h = 96;
        const GBuffer g = plane_gbuffer(w, h, 2.0, scale);
        std::size_t near_edge = 0, shadowed = 0;
        std::vector<int> want(g.pixel_count()); // 1 lit, 0 shadowed, -1 in the band
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            const dvec3 P = dvec3(g.px[i], g.py[i], g.pz[i]) / scale;
            const double d = segment_distance(P, S, C);
            want[i] = d > r * (1 + 1e-6) ? 1 : d < r * 0.9984 ? 0 : -1;
            near_edge += want[i] < 0;
            shadowed += want[i] == 0;
        }
        INFO("scale " << scale << ": " << shadowed << " pixels in the umbra, " << near_edge << " in the band");
        CHECK(shadowed > 300);
        CHECK(near_edge < 40); // the band is ~0.2% of the radius wide: a thin ring of pixels
        for (const ShadeOptions& o : shadow_options()) {
            // Half holds eye-relative positions up to 65504: a scene 1e7 from its eye is
            // beyond the format (engine.hpp), shadows or not.
            if (o.precision == Precision::Half && scale > 1e4) continue;
            const Image img = engine().shade(g, s, o);
            std::size_t wrong = 0;
            for (std::size_t i = 0; i < g.pixel_count(); ++i)
                if (want[i] >= 0 && int(lit(img, i)) != want[i]) ++wrong;
            INFO(describe(o));
            CHECK(wrong == 0);
        }
        const Image vw1 = gpu_style_engine().shade(g, s);
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            if (want[i] >= 0 && int(lit(vw1, i)) != want[i]) ++wrong;
        CHECK(wrong == 0);
    }
}

TEST_CASE("at 1e-6 scale the self-intersection offset's floor of 1e-4 hides the occluders", "[shadows]") {
    // delta = 1e-4 (1 + max |P_i|) is at least 1e-4: a scene a micrometre across lies
    // wholly within it, so (docs/model.md section 7) nothing is shadowed. The engine
    // agrees with the reference there, in every mode.
    const double scale = 1e-6;
    Scene s = dark_scene(scale);
    s.lights = {Light::point(dvec3(0.3, 3.0, 0.2) * scale, dvec3(4) * scale * scale)};
    s.occluders = {moved(icosphere(0.5, 2), {0, 1, 0}, scale)};
    const GBuffer g = plane_gbuffer(48, 48, 2.0, scale);
    const Image want = reference::shade_image<double>(g, s);
    Scene free = s;
    free.lights[0].shadows = false;
    CHECK(want.rgb == reference::shade_image<double>(g, free).rgb);
    for (const ShadeOptions& o : shadow_options()) {
        const Image got = engine().shade(g, s, o);
        INFO(describe(o));
        CHECK(got.rgb == engine().shade(g, free, o).rgb);
        if (o.precision == Precision::Precise) CHECK(compare(got, want).max_rel <= kPreciseRel);
    }
}

TEST_CASE("exact shadows agree with the reference's ray casting: area, spot, directional", "[shadows]") {
    // An icosphere and a cube over the plane, one light of each kind at a time; the
    // reference casts every ray in double against every triangle.
    Scene base = dark_scene();
    base.ambient = {0.05, 0.05, 0.05};
    base.occluders = {moved(icosphere(0.5, 2), {0, 1, 0}), moved(cube(0.4), {-0.9, 0.2, 0.6})};
    const GBuffer g = plane_gbuffer(64, 64, 2.0);
    struct Case {
        const char* name;
        Light light;
    };
    const Case cases[] = {
        // U x W points down: the emitter faces the plane.
        {"small area light", Light::area({0.2, 2.5, 0.1}, {0.3, 0, 0}, {0, 0, 0.3}, {6, 6, 6}, 4)},
        {"large area light", Light::area({0.2, 2.5, 0.1}, {2.0, 0, 0}, {0, 0, 2.0}, {6, 6, 6}, 4)},
        {"spot", Light::spot({0.4, 3.0, 0.3}, {-0.1, -1, -0.1}, {9, 9, 9}, 40, 30, 1)},
        {"directional", Light::directional({0.3, -1, 0.2}, {0.9, 0.9, 0.9})},
        {"point", Light::point({-0.5, 2.0, 0.4}, {4, 4, 4})},
    };
    for (const Case& c : cases) {
        Scene s = base;
        s.lights = {c.light};
        Scene unshadowed = s;
        unshadowed.lights[0].shadows = false;
        const Image want = reference::shade_image<double>(g, s);
        const Image free = engine().shade(g, unshadowed);
        // Per pixel: how many of the light's samples the reference sees.
        const Light& l = s.lights[0];
        std::size_t umbra = 0, full = 0, penumbra = 0;
        std::vector<int> seen(g.pixel_count()), samples(g.pixel_count());
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            const dvec3 P(g.px[i], g.py[i], g.pz[i]);
            auto test = [&](dvec3 D, double dist) {
                ++samples[i];
                seen[i] += int(reference::visible(s, P, D, dist));
            };
            if (l.type == LightType::Directional) test(-unit_direction(l.direction), INFINITY);
            else if (l.type == LightType::Area)
                for_each_area_sample<double>(l, [&](const dvec3&, int a, int b) { // towards its visibility point
                    const dvec3 S = area_visibility_point(area_sample_cell(l, 0, a, b), std::uint32_t(i % 64),
                                                          std::uint32_t(i / 64));
                    test(glm::normalize(S - P), glm::length(S - P));
                });
            else test(glm::normalize(l.position - P), glm::length(l.position - P));
            umbra += seen[i] == 0;
            full += seen[i] == samples[i];
            penumbra += seen[i] > 0 && seen[i] < samples[i];
        }
        INFO(c.name << ": umbra " << umbra << ", penumbra " << penumbra << ", fully lit " << full);
        CHECK(umbra > 0);
        CHECK(full > 0);
        if (l.type == LightType::Area) CHECK(penumbra > 50);
        const Image ambient_only = engine().shade(g, [&] { Scene a = s; a.lights.clear(); return a; }());
        // Precise for every light type; the other modes (finite, non-negative) on the
        // first: the visibility input does not depend on the mode, and each light type x
        // mode is another kernel to build.
        for (Precision p : all_precisions()) {
            if (p != Precision::Precise && &c != &cases[0]) continue;
            ShadeOptions o;
            o.precision = p;
            const Image got = engine().shade(g, s, o);
            const ErrorMetrics e = compare(got, want);
            INFO(to_string(p) << ": " << e.max_rel);
            if (p == Precision::Precise) CHECK(e.max_rel <= kPreciseRel);
            CHECK(e.nonfinite == 0);
            CHECK(e.negative == 0);
            if (p != Precision::Precise) continue;
            // The umbra is exactly ambient, the fully lit region exactly the unshadowed image.
            std::size_t bad_umbra = 0, bad_full = 0;
            for (std::size_t i = 0; i < g.pixel_count(); ++i)
                for (int k = 0; k < 3; ++k) {
                    const float v = got.rgb[3 * i + std::size_t(k)];
                    if (seen[i] == 0 && v != ambient_only.rgb[3 * i + std::size_t(k)]) ++bad_umbra;
                    if (seen[i] == samples[i] && v != free.rgb[3 * i + std::size_t(k)]) ++bad_full;
                }
            CHECK(bad_umbra == 0);
            CHECK(bad_full == 0);
        }
        const ErrorMetrics e1 = compare(gpu_style_engine().shade(g, s), want);
        CHECK(e1.max_rel <= kPreciseRel);
    }
}

TEST_CASE("visibility bits line up at any width: odd widths, culled tiles, both kernel shapes", "[shadows]") {
    // The kernel reads a bit per pixel: a group of pixels may start at any bit of a byte
    // (a width that is not a multiple of 8; the tiles of a culled dispatch start rows
    // anywhere). Exact shadows against the reference's ray casting at such widths, with
    // and without a ranged light (which turns tiled culling on), on the CPU (16 lanes)
    // and the GPU-style (1 lane) kernels; fast shadows at a stride of 2 agree with them
    // where the shadow is many cells across (at 7 pixels wide it is about 2: a feature
    // a grid of stride 2 may miss, as it is made to).
    Scene base = dark_scene();
    base.ambient = {0.05, 0.05, 0.05};
    base.occluders = {moved(cube(0.5), {0.1, 0.8, -0.2})};
    for (const auto& [w, h] : {std::pair{61, 37}, std::pair{93, 50}, std::pair{7, 29}}) {
        const GBuffer g = plane_gbuffer(w, h, 2.0);
        for (bool ranged : {false, true}) {
            Scene s = base;
            Light l = Light::point({-0.2, 2.2, 0.3}, {5, 5, 5});
            if (ranged) l.range = 6.0;
            s.lights = {l, Light::directional({0.2, -1, 0.3}, {0.3, 0.3, 0.3})};
            const Image want = reference::shade_image<double>(g, s);
            std::size_t hidden = 0; // pixels the cube hides from the point light
            for (std::size_t i = 0; i < g.pixel_count(); ++i) {
                const dvec3 P(g.px[i], g.py[i], g.pz[i]);
                hidden += !reference::visible(s, P, glm::normalize(l.position - P), glm::length(l.position - P));
            }
            INFO(w << " x " << h << (ranged ? ", ranged (culled tiles)" : ""));
            CHECK(hidden > 0);
            CHECK(compare(engine().shade(g, s), want).max_rel <= kPreciseRel);
            CHECK(compare(gpu_style_engine().shade(g, s), want).max_rel <= kPreciseRel);
            if (w < 60) continue;
            ShadeOptions fast;
            fast.shadows = ShadowMode::Fast;
            fast.shadow_stride = 2;
            const ErrorMetrics e = compare(engine().shade(g, s, fast), want);
            CHECK(e.nonfinite == 0);
            CHECK(e.negative == 0);
            CHECK(e.max_rel <= kPreciseRel);
        }
    }
}

TEST_CASE("fast shadows differ from exact ones only within their stride of an edge", "[shadows]") {
    Scene s = dark_scene();
    s.occluders = {moved(icosphere(0.5, 3), {0, 1, 0}), moved(cube(0.4), {-0.9, 0.2, 0.6})};
    s.lights = {Light::point({0.3, 3.0, 0.2}, {4, 4, 4}),
                Light::area({-0.2, 2.5, 0.1}, {1.0, 0, 0}, {0, 0, 1.0}, {6, 6, 6}, 3)}; // facing the plane
    // The whole plane, and the plane with holes of background (a disc, a diagonal
    // stripe, scattered single pixels) at an odd size: a cell's corners may then be
    // unlit, or its lit pixels cut off from its corners. And narrow planes: 5 pixels
    // wide (a byte of the visibility bits spans rows of neighbouring bands, refined by
    // different threads at once), 2 x 2 (one cell).
    struct Size {
        int w, h;
        bool holes;
    };
    for (const Size& size : {Size{80, 72, false}, Size{83, 61, true}, Size{5, 257, false}, Size{2, 2, false}}) {
        const int w = size.w, h = size.h;
        const bool holes = size.holes;
        GBuffer g = plane_gbuffer(w, h, 2.0);
        if (holes)
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const bool disc = (x - 20) * (x - 20) + (y - 40) * (y - 40) < 81;
                    const bool stripe = std::abs(x - y - 30) < 2;
                    const bool speck = (x * 7 + y * 13) % 97 == 0;
                    if (disc || stripe || speck) g.ny[g.index(x, y)] = 0.0f;
                }
        ShadeOptions exact;
        ShadeStats exact_st;
        const Image want = engine().shade(g, s, exact, &exact_st);
        for (int stride : {2, 3, 4, 8, 16, 33}) {
            ShadeOptions fast;
            fast.shadows = ShadowMode::Fast;
            fast.shadow_stride = stride;
            ShadeStats st;
            const Image got = engine().shade(g, s, fast, &st);
            if (w * h > 4) CHECK(st.shadow_rays < exact_st.shadow_rays);
            // A pixel farther than stride * sqrt(2) from every pixel of another value
            // (and from the background) has the corners of its cell on its own side:
            // it is exact.
            std::size_t far_wrong = 0, wrong = 0;
            const int reach = int(std::ceil(stride * std::sqrt(2.0)));
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const std::size_t i = g.index(x, y);
                    if (got.rgb[3 * i] == want.rgb[3 * i]) continue;
                    ++wrong;
                    bool edge = false;
                    for (int dy = -reach; dy <= reach && !edge; ++dy)
                        for (int dx = -reach; dx <= reach && !edge; ++dx) {
                            const int xx = x + dx, yy = y + dy;
                            if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                            const std::size_t k = g.index(xx, yy);
                            edge = want.rgb[3 * k] != want.rgb[3 * i] || g.is_background(k);
                        }
                    far_wrong += !edge;
                }
            INFO(w << " x " << h << (holes ? " with background, " : ", ") << "stride " << stride << ": " << wrong << " pixels differ, "
                                                    << st.shadow_rays << " rays (exact " << exact_st.shadow_rays << ")");
            CHECK(far_wrong == 0);
            // The background stays background, whatever the visibility next to it.
            std::size_t background_wrong = 0;
            for (std::size_t i = 0; i < g.pixel_count(); ++i)
                background_wrong += g.is_background(i) && got.rgb[3 * i] != want.rgb[3 * i];
            CHECK(background_wrong == 0);
        }
    }
}

TEST_CASE("a light inside a closed box lights nothing outside it, in every mode", "[shadows][stability]") {
    Scene s = dark_scene();
    s.ambient = {0.1, 0.1, 0.1};
    s.lights = {Light::point({0, 1, 0}, {1e6, 1e6, 1e6}), Light::area({0, 1, 0}, {0.2, 0, 0}, {0, 0, -0.2}, {50, 50, 50}, 2),
                Light::spot({0, 1, 0}, {0, -1, 0}, {1e30, 1e30, 1e30}, 90, 90)};
    s.lights[0].radius = 1e-20; // an enormous weight: hidden, it still adds nothing (no Inf * 0)
    s.occluders = {moved(cube(0.5), {0, 1, 0})};
    const GBuffer g = plane_gbuffer(48, 40, 2.0);
    Scene none = s;
    none.lights.clear();
    for (const ShadeOptions& o : shadow_options()) {
        const Image got = engine().shade(g, s, o);
        const Image ambient = engine().shade(g, none, o);
        const ErrorMetrics e = compare(got, ambient);
        INFO(describe(o));
        CHECK(e.nonfinite == 0);
        CHECK(e.negative == 0);
        CHECK(got.rgb == ambient.rgb);
    }
    CHECK(gpu_style_engine().shade(g, s).rgb == gpu_style_engine().shade(g, none).rgb);
}

TEST_CASE("a cube resting on the plane: no light leaks under it", "[shadows]") {
    // The cube's bottom face lies in the plane; rays from points under it start delta
    // inside the cube and leave through its sides or top, which are occluders too.
    Scene s = dark_scene();
    s.lights = {Light::point({2.5, 0.6, 0.3}, {8, 8, 8}), Light::directional({-1, -0.2, 0.1}, {1, 1, 1})};
    s.occluders = {moved(cube(1.0), {0, 0.5, 0})};
    const int w = 80, h = 80;
    const GBuffer g = plane_gbuffer(w, h, 2.0);
    const Image want = reference::shade_image<double>(g, s);
    for (const ShadeOptions& o : shadow_options()) {
        const Image got = engine().shade(g, s, o);
        std::size_t under = 0, leaks = 0, lit_outside = 0;
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            const bool below = std::abs(g.px[i]) < 0.5f && std::abs(g.pz[i]) < 0.5f;
            under += below;
            if (below && lit(got, i)) ++leaks;
            if (!below && lit(got, i)) ++lit_outside;
        }
        INFO(describe(o) << ": " << under << " pixels under the cube");
        CHECK(under > 300);
        CHECK(leaks == 0);
        CHECK(lit_outside > 1000);
        if (o.precision == Precision::Precise && o.shadows == ShadowMode::Exact)
            CHECK(compare(got, want).max_rel <= kPreciseRel);
    }
}

TEST_CASE("grazing light at 89.9 degrees gives no shadow acne on an occluding plane", "[shadows]") {
    // The receiving plane is an occluder itself, tilted and shifted so that the float
    // positions lie off it by rounding; light 0.1 degrees above it reaches every point.
    const double tilt = 0.37;
    Transform t;
    t.euler_degrees = {tilt * 57.29577951308232, 0, 0};
    t.translate = {0.3, 0.71, -0.2};
    Mesh ground = plane(8, 8, 4);
    apply_transform(ground, t.worldFromObject());
    const glm::dvec3 n(0, std::cos(tilt), std::sin(tilt)); // the plane's normal after the tilt
    const glm::dvec3 ex(1, 0, 0), ez = glm::cross(ex, n);
    GBuffer g(64, 64, true, false);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const glm::dvec3 P = t.translate + ex * ((x + 0.5) / 64 * 6 - 3) + ez * ((y + 0.5) / 64 * 6 - 3);
            const std::size_t i = g.index(x, y);
            g.px[i] = float(P.x); g.py[i] = float(P.y); g.pz[i] = float(P.z);
            g.nx[i] = float(n.x); g.ny[i] = float(n.y); g.nz[i] = float(n.z);
        }
    const double elev = 0.1 * 3.14159265358979323846 / 180; // 89.9 degrees from the normal
    const glm::dvec3 toward = std::cos(elev) * ex + std::sin(elev) * n;
    Scene s = dark_scene();
    s.eye = t.translate + 5.0 * n;
    s.occluders = {ground};
    s.lights = {Light::directional(-toward, {100, 100, 100}), Light::point(t.translate + 1e3 * toward, {1e8, 1e8, 1e8})};
    Scene free = s;
    for (Light& l : free.lights) l.shadows = false;
    for (const ShadeOptions& o : shadow_options()) {
        INFO(describe(o));
        CHECK(engine().shade(g, s, o).rgb == engine().shade(g, free, o).rgb);
    }
}

TEST_CASE("shadow code is compiled only where a light is shadowed, and visibility is reused", "[shadows][specialise]") {
    const GBuffer g = plane_gbuffer(32, 32, 2.0);
    Scene s = dark_scene();
    s.lights = {Light::point({0.3, 3.0, 0.2}, {4, 4, 4}), Light::point({-1, 2, 0}, {2, 2, 2})};
    ShadeStats st;
    engine().shade(g, s, {}, &st);
    CHECK(st.build_options.find("#define HAS_SHADOWS 0") != std::string::npos); // no occluders
    CHECK(st.shadow_planes == 0);
    s.occluders = {moved(icosphere(0.5, 1), {0, 1, 0})};
    Scene off = s;
    for (Light& l : off.lights) l.shadows = false;
    engine().shade(g, off, {}, &st);
    CHECK(st.build_options.find("#define HAS_SHADOWS 0") != std::string::npos); // every light off
    const Image reference_off = engine().shade(g, off);
    CHECK(reference_off.rgb == engine().shade(g, [&] { Scene n = s; n.occluders.clear(); return n; }()).rgb);

    ShadeStats a, b, c, d;
    engine().shade(g, s, {}, &a);
    CHECK(a.build_options.find("#define HAS_SHADOWS 1") != std::string::npos);
    CHECK(a.shadow_planes == 2);
    engine().shade(g, s, {}, &b); // the same again: nothing rebuilt
    CHECK(b.shadow_planes_built == 0);
    CHECK(b.shadow_rays == 0);
    Scene recoloured = s;
    recoloured.lights[1].color = {5, 1, 1};
    engine().shade(g, recoloured, {}, &c); // colour only: visibility stays
    CHECK(c.shadow_planes_built == 0);
    Scene moved_light = s;
    moved_light.lights[1].position = {-1, 2.5, 0};
    engine().shade(g, moved_light, {}, &d); // one light moved: one plane
    CHECK(d.shadow_planes_built == 1);

    // An encoded G-buffer, relit under several scenes, builds each light's plane once.
    const EncodedGBuffer enc(g, Precision::Precise);
    std::size_t built = 0;
    for (int k = 0; k < 3; ++k) {
        Scene sk = s;
        sk.lights[0].color = dvec3(1 + k);
        ShadeStats e;
        engine().shade(enc, sk, {}, &e);
        built += e.shadow_planes_built;
    }
    CHECK(built == 2);
}

TEST_CASE("kept visibility comes back exactly as it was cast", "[shadows]") {
    // 37 x 29 points (not a multiple of the 8 a packed byte holds): scene a, then b
    // (every light moved), then a again, its planes unpacked from the kept ones.
    const GBuffer g = plane_gbuffer(37, 29, 2.0);
    Scene a = dark_scene();
    a.occluders = {moved(icosphere(0.5, 2), {0, 1, 0})};
    a.lights = {Light::point({0.3, 3.0, 0.2}, {4, 4, 4}),
                Light::area({-0.2, 2.5, 0.1}, {1.0, 0, 0}, {0, 0, 1.0}, {6, 6, 6}, 2)}; // facing the plane
    Scene b = a;
    b.lights[0].position = {-0.4, 2.0, 0.5};
    b.lights[1].position = {0.4, 2.2, -0.3};
    for (ShadowMode m : {ShadowMode::Exact, ShadowMode::Fast}) {
        ShadeOptions o;
        o.shadows = m;
        o.shadow_stride = 3;
        ShadeStats first, moved_st, again;
        const Image img_a = engine().shade(g, a, o, &first);
        const Image img_b = engine().shade(g, b, o, &moved_st);
        const Image img_a2 = engine().shade(g, a, o, &again);
        INFO(to_string(m));
        CHECK(moved_st.shadow_planes_built == moved_st.shadow_planes);
        CHECK(again.shadow_planes_built == 0);
        CHECK(again.shadow_rays == 0);
        CHECK(img_a2.rgb == img_a.rgb);
        CHECK(img_b.rgb != img_a.rgb);
    }
}

TEST_CASE("render's meshes cast shadows at every shading frequency", "[shadows]") {
    RenderScene rs;
    rs.scene = dark_scene();
    rs.scene.lights = {Light::point({0.3, 3.0, 0.2}, {6, 6, 6})};
    rs.meshes = {moved(icosphere(0.5, 2), {0, 1, 0}), plane(4, 4, 16)};
    rs.camera.position = {0, 6, 0.01};
    rs.camera.target = {0, 0, 0};
    rs.width = rs.height = 48;
    for (ShadingFrequency f : {ShadingFrequency::Phong, ShadingFrequency::Gouraud, ShadingFrequency::Flat}) {
        RenderOptions on, off;
        on.frequency = off.frequency = f;
        off.mesh_shadows = false;
        const Image a = render(engine(), rs, on), b = render(engine(), rs, off);
        // The centre of the plane, under the sphere, is in its shadow only with shadows on.
        double sum_on = 0, sum_off = 0;
        for (std::size_t i = 0; i < a.rgb.size(); ++i) { sum_on += a.rgb[i]; sum_off += b.rgb[i]; }
        INFO(to_string(f));
        CHECK(sum_on < sum_off * 0.97);
    }
}

TEST_CASE("scene files carry occluders and per-light shadows", "[shadows][scene_io]") {
    const std::string text = R"({
      "eye": [0, 10, 0],
      "lights": [{"type": "point", "position": [0.3, 3, 0.2], "color": [4, 4, 4]},
                 {"type": "directional", "direction": [0, -1, 0], "color": [1, 1, 1], "shadows": false}],
      "materials": [{"ka": [0, 0, 0], "kd": [0.8, 0.8, 0.8], "ks": [0, 0, 0], "shininess": 1}],
      "occluders": [{"shape": "icosphere", "radius": 0.5, "subdivisions": 2,
                     "transform": {"translate": [0, 1, 0]}}]
    })";
    const Scene s = parse_scene(text, "s.json");
    REQUIRE(s.occluders.size() == 1);
    CHECK(s.occluders[0].triangle_count() == 320);
    CHECK(s.lights[0].shadows);
    CHECK_FALSE(s.lights[1].shadows);
    CHECK(s.shadowed(0));
    CHECK_FALSE(s.shadowed(1));
    const Scene back = parse_scene(scene_to_json(s), "back.json");
    CHECK_FALSE(back.lights[1].shadows);
    CHECK(back.occluders.empty()); // built meshes are not written back
    // Shaded from the file: the sphere's shadow falls on the plane below it.
    const GBuffer g = plane_gbuffer(32, 32, 2.0);
    const Image img = engine().shade(g, s);
    const Image unshadowed = engine().shade(g, back);
    const std::size_t centre = 3 * g.index(16, 16);
    CHECK(img.rgb[centre] > 0.5f); // the directional light, unshadowed
    CHECK(img.rgb[centre] < unshadowed.rgb[centre] - 0.1f); // the point light hidden

    auto error_of = [](const std::string& t) {
        try {
            parse_scene(t, "bad.json");
        } catch (const std::exception& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string head = R"({"eye": [0, 1, 0], "materials": [{"preset": "metal", "color": [1, 1, 1], "shininess": 1}], )";
    CHECK(error_of(head + R"("lights": [{"type": "ambient", "color": [1, 1, 1], "shadows": false}]})")
              .find("bad.json: lights[0]") != std::string::npos);
    CHECK(error_of(head + R"("lights": [{"type": "point", "position": [0, 1, 0], "color": [1, 1, 1], "shadows": 1}]})")
              .find("lights[0].shadows") != std::string::npos);
    CHECK(error_of(head + R"("lights": [], "occluders": [{"shape": "sphere", "segments": 1}]})")
              .find("occluders[0].segments") != std::string::npos);
    CHECK(error_of(head + R"("lights": [], "occluders": [{"obj": "no/such/file.obj"}]})")
              .find("occluders[0].obj") != std::string::npos);
}

namespace {

/// The rays exact shadows must cast for light l at each of g's lit points: one per
/// sample where the reference lets the light add something (n.L > 0, the spot's or
/// emitter's factor > 0, within the range), docs/model.md section 7.
std::vector<int> rays_needed(const GBuffer& g, const Light& l) {
    std::vector<int> rays(g.pixel_count(), 0);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        if (g.is_background(i)) continue;
        const dvec3 P(g.px[i], g.py[i], g.pz[i]), n = glm::normalize(dvec3(g.nx[i], g.ny[i], g.nz[i]));
        auto adds = [&](const dvec3& S, double factor) {
            const double d = glm::length(S - P);
            return d > 0 && glm::dot(n, (S - P) / d) > 0 && reference::attenuation(l, d) * factor > 0;
        };
        if (l.type == LightType::Area) {
            const dvec3 m = area_emitter_normal<double>(l);
            for_each_area_sample<double>(l, [&](const dvec3& S, int, int) { // shaded at S: decided there
                rays[i] += adds(S, reference::emitter_factor(m, glm::normalize(S - P)));
            });
        } else {
            const double f = l.type == LightType::Spot ? reference::spot_factor(l, glm::normalize(l.position - P)) : 1.0;
            rays[i] += adds(l.position, f);
        }
    }
    return rays;
}

/// Shades g under s (one light) in every precision mode and both shadow modes: no ray
/// where the light adds nothing, the image (and the light's split output) the
/// reference's where shadows are exact, and every point the light cannot reach (nor
/// its neighbours: off the thin band where a mode's rounding moves that boundary) the
/// ambient image, whatever the mode.
void check_skip(const GBuffer& g, const Scene& s) {
    const std::vector<int> need = rays_needed(g, s.lights.at(0));
    std::size_t expected = 0, lit_points = 0, samples = 1;
    if (s.lights[0].type == LightType::Area) samples = std::size_t(s.lights[0].samples * s.lights[0].samples);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        expected += std::size_t(need[i]);
        lit_points += !g.is_background(i);
    }
    std::vector<char> idle(g.pixel_count(), 0); // the light adds nothing here nor next to it
    std::size_t n_idle = 0;
    for (int y = 1; y + 1 < g.height; ++y)
        for (int x = 1; x + 1 < g.width; ++x) {
            bool all = true;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const std::size_t k = g.index(x + dx, y + dy);
                    all = all && !g.is_background(k) && need[k] == 0;
                }
            idle[g.index(x, y)] = all;
            n_idle += all;
        }
    INFO(expected << " rays needed for " << lit_points << " lit points x " << samples << " samples; " << n_idle
                  << " points the light cannot reach");
    REQUIRE(expected > 50);
    REQUIRE(expected < lit_points * samples * 3 / 4); // a good part of the image is skipped
    REQUIRE(n_idle > 50);
    const Image want = reference::shade_image<double>(g, s);
    AovRequest req;
    req.lights = {0};
    const std::vector<Layer> want_layers = reference::shade_layers<double>(g, s, req);
    Scene none = s;
    none.lights.clear();
    for (const ShadeOptions& base : shadow_options()) {
        ShadeOptions o = base;
        ShadeStats st;
        const Image got = engine().shade(g, s, o, &st);
        const Image ambient = engine().shade(g, none, o);
        INFO(describe(o) << ": " << st.shadow_rays << " rays");
        const ErrorMetrics e = compare(got, want);
        CHECK(e.nonfinite == 0);
        CHECK(e.negative == 0);
        // Planes are kept across precision modes (and a spot's inner angle does not
        // change them): rays only where this call built the plane.
        const bool built = st.shadow_planes_built > 0;
        if (!built) CHECK(st.shadow_rays == 0);
        if (o.shadows == ShadowMode::Exact) {
            if (built) CHECK(st.shadow_rays == expected);
            if (o.precision == Precision::Precise) {
                CHECK(e.max_rel <= kPreciseRel);
                o.aovs = req;
                std::vector<Layer> layers;
                Image beauty;
                engine().shade(g, s, beauty, layers, o);
                REQUIRE(layers.size() == 1);
                CHECK(compare(layers[0].image, want_layers[0].image).max_rel <= kPreciseRel);
                // With one material and no split outputs the kernel folds kd and ks into
                // the light colours (rounded once more): the same to 1e-6, not bit for bit.
                CHECK(compare(beauty, got).max_rel <= 1e-6);
            }
        } else if (built) {
            CHECK(st.shadow_rays < expected);
        }
        std::size_t wrong = 0;
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            for (int c = 0; c < 3; ++c) wrong += idle[i] && got.rgb[3 * i + std::size_t(c)] != ambient.rgb[3 * i + std::size_t(c)];
        CHECK(wrong == 0);
    }
}

} // namespace

TEST_CASE("no shadow rays where the light adds nothing: a sphere lit from behind", "[shadows]") {
    // The unit sphere seen from +z, lit from behind and to the side: the dark side (n.L
    // <= 0) takes no rays, and a cube beside it shadows part of the lit crescent.
    const GBuffer g = sphere_gbuffer(64, 64);
    Scene s = dark_scene();
    s.eye = {0, 0, 6};
    s.ambient = {0.05, 0.05, 0.05};
    s.occluders = {uv_sphere(1.0, 64, 32), moved(cube(0.5), {1.6, 0.2, -0.4})};
    s.lights = {Light::point({3.0, 0.5, -2.0}, {9, 9, 9})};
    check_skip(g, s);
}

TEST_CASE("no shadow rays outside a spot's cone, nor beyond a light's range", "[shadows]") {
    const GBuffer g = plane_gbuffer(64, 64, 2.0);
    Scene s = dark_scene();
    s.ambient = {0.05, 0.05, 0.05};
    s.occluders = {moved(icosphere(0.3, 2), {0.2, 1.0, 0.1})};
    // A hard edge, then a soft one. (Soft edges here are 0.9-1.03e-4 off the reference
    // in precise mode, shadows or not: the kernel's own error, at the 1e-4 the checks
    // allow; inner 0 is 9.1e-5, inner 18 1.03e-4.)
    for (double inner : {25.0, 0.0}) {
        s.lights = {Light::spot({0.3, 3.0, 0.2}, {0.1, -1, 0}, {9, 9, 9}, 25, inner, 1)};
        INFO("spot, inner angle " << inner);
        check_skip(g, s);
    }
    s.lights = {Light::point({-0.3, 1.6, 0.2}, {4, 4, 4})};
    s.lights[0].range = 2.2;
    INFO("point light of range 2.2");
    check_skip(g, s);
}

TEST_CASE("no shadow rays from area-light samples that add nothing: below the plane, behind the emitter", "[shadows]") {
    // A vertical rectangle standing through the plane y = 0, facing +z: its samples
    // below the plane add nothing to it (n.L < 0), nor does any sample behind it (z < -1).
    const GBuffer g = plane_gbuffer(64, 64, 2.0);
    Scene s = dark_scene();
    s.ambient = {0.05, 0.05, 0.05};
    s.occluders = {moved(icosphere(0.3, 2), {0.2, 0.5, 0.1})};
    s.lights = {Light::area({0.0, 0.2, -1.0}, {2.0, 0, 0}, {0, 1.2, 0}, {6, 6, 6}, 4)};
    check_skip(g, s);
}

TEST_CASE("a frame id stands for the G-buffer's points: same id, nothing rebuilt; new id, new points", "[shadows]") {
    GBuffer g = plane_gbuffer(32, 32, 2.0);
    Scene s = dark_scene();
    s.occluders = {moved(icosphere(0.5, 1), {0, 1, 0})};
    s.lights = {Light::point({0.3, 3.0, 0.2}, {4, 4, 4}), Light::point({-1, 2, 0}, {2, 2, 2})};
    ShadeOptions o;
    o.frame_id = 7;
    ShadeStats a, b, c;
    const Image first = engine().shade(g, s, o, &a);
    engine().shade(g, s, o, &b);
    CHECK(a.shadow_planes_built == 2);
    CHECK(b.shadow_planes_built == 0);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.px[i] += 0.5f; // the plane moved under the sphere
    o.frame_id = 8;
    const Image moved_img = engine().shade(g, s, o, &c);
    CHECK(c.shadow_planes_built == 2);
    CHECK(moved_img.rgb != first.rgb);
    CHECK(moved_img.rgb == engine().shade(g, s).rgb); // no id: compared, and the same result
    CHECK(compare(moved_img, reference::shade_image<double>(g, s)).max_rel <= kPreciseRel);
}
