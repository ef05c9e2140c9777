// The lecture's figures: write_figures in quick mode writes every PNG at the size its
// layout says, and the panels show what the catalog claims (monotone ambient, shrinking
// highlight, facets under flat shading, Gouraud's missed highlight).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include <clshade/defaults.hpp>
#include <clshade/error.hpp>
#include <clshade/figures.hpp>
#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/shapes.hpp>

#include "fixtures.hpp"

using namespace clshade;
namespace fs = std::filesystem;

namespace {

struct Png {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
    const std::uint8_t* at(int x, int y) const { return &rgb[3 * (std::size_t(y) * std::size_t(width) + std::size_t(x))]; }
};

/// One panel of a figure file, cut out by figure_panel().
struct Panel {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
    const std::uint8_t* at(int x, int y) const { return &rgb[3 * (std::size_t(y) * std::size_t(width) + std::size_t(x))]; }
    double mean() const {
        double s = 0;
        for (std::uint8_t v : rgb) s += v;
        return s / double(rgb.size());
    }
    int max_channel(int c) const {
        int m = 0;
        for (std::size_t i = 0; i < rgb.size() / 3; ++i) m = std::max(m, int(rgb[3 * i + std::size_t(c)]));
        return m;
    }
};

Panel cut(const Png& png, const FigureInfo& info, const FigureOptions& o, int index) {
    const PanelRect r = figure_panel(info, o, index);
    Panel p;
    p.width = r.width;
    p.height = r.height;
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const std::uint8_t* s = png.at(r.x + x, r.y + y);
            p.rgb.insert(p.rgb.end(), s, s + 3);
        }
    return p;
}

/// Written once for every test case in this file (rendering is the slow part).
struct Written {
    fs::path dir;
    FigureOptions options;
    std::vector<std::string> paths;
    std::map<std::string, Png> png;
};

const Written& written() {
    static const Written w = [] {
        Written r;
        r.options.quick = true;
        r.dir = fs::temp_directory_path() /
                ("clshade_figures_" + std::to_string(std::random_device{}()) + "_" +
                 std::to_string(std::rand()));
        fs::remove_all(r.dir);
        r.paths = write_figures(test::engine(), r.dir.string(), r.options);
        for (const FigureInfo& i : figure_catalog()) {
            Png p;
            p.rgb = read_image8((r.dir / i.file).string(), p.width, p.height);
            r.png[i.file] = std::move(p);
        }
        return r;
    }();
    return w;
}

struct Cleanup {
    ~Cleanup() {
        std::error_code ec;
        if (!written_dir.empty()) fs::remove_all(written_dir, ec);
    }
    fs::path written_dir;
};
Cleanup cleanup;

/// The panels of one figure as write_figures writes it (render_figure, then the 8-bit
/// sRGB PNG, read back): only that figure is rendered, so a test case (a process of its
/// own) builds only its figure's kernels, not all eleven figures'.
std::vector<Panel> panels_of(const std::string& file) {
    const FigureInfo& info = figure_info(file);
    FigureOptions o;
    o.quick = true;
    const fs::path path = fs::temp_directory_path() / ("clshade_figure_" + std::to_string(std::random_device{}()) +
                                                       "_" + info.file);
    write_image(path.string(), render_figure(test::engine(), info, o));
    Png png;
    png.rgb = read_image8(path.string(), png.width, png.height);
    std::error_code ec;
    fs::remove(path, ec);
    std::vector<Panel> out;
    for (int i = 0; i < info.columns * info.rows; ++i) out.push_back(cut(png, info, o, i));
    return out;
}

/// Fraction of the panel's covered pixels (not the background colour of pixel (0,0))
/// whose right and lower neighbours have exactly the same colour.
double flat_fraction(const Panel& p) {
    const std::uint8_t* bg = p.at(0, 0);
    auto same = [](const std::uint8_t* a, const std::uint8_t* b) { return a[0] == b[0] && a[1] == b[1] && a[2] == b[2]; };
    std::size_t covered = 0, equal = 0;
    for (int y = 0; y + 1 < p.height; ++y)
        for (int x = 0; x + 1 < p.width; ++x) {
            const std::uint8_t* c = p.at(x, y);
            const std::uint8_t* r = p.at(x + 1, y);
            const std::uint8_t* d = p.at(x, y + 1);
            if (same(c, bg) || same(r, bg) || same(d, bg)) continue;
            ++covered;
            if (same(c, r) && same(c, d)) ++equal;
        }
    return covered ? double(equal) / double(covered) : 0.0;
}

} // namespace

TEST_CASE("write_figures writes every figure as a PNG of its layout's size", "[figures]") {
    const Written& w = written();
    cleanup.written_dir = w.dir;
    const auto& catalog = figure_catalog();
    REQUIRE(catalog.size() == 11);
    REQUIRE(w.paths.size() == catalog.size() + 1); // + README.md
    std::set<std::string> names;
    for (const std::string& p : w.paths) names.insert(fs::path(p).filename().string());
    for (const char* f : {"fig1_light_directions.png", "fig2_ambient.png", "fig3a_specular_light_motion.png",
                          "fig3b_shininess.png", "fig4_frequencies.png", "fig4b_gouraud_artifacts.png",
                          "fig5_light_types.png", "fig5b_attenuation.png", "fig5c_colored_lights.png",
                          "fig5d_fog.png", "fig5e_soft_shadows.png", "README.md"})
        CHECK(names.count(f) == 1);

    std::ifstream readme(w.dir / "README.md");
    std::stringstream text;
    text << readme.rdbuf();
    for (const FigureInfo& info : catalog) {
        INFO(info.file);
        CHECK(int(info.panels.size()) == info.columns * info.rows);
        CHECK(text.str().find(info.file) != std::string::npos);
        const Png& png = w.png.at(info.file);
        const PanelRect size = figure_image_size(info, w.options);
        CHECK(png.width == size.width);
        CHECK(png.height == size.height);
        CHECK(png.rgb.size() == 3 * std::size_t(png.width) * std::size_t(png.height));
        // Every panel has content: more than a handful of distinct colours.
        for (int i = 0; i < info.columns * info.rows; ++i) {
            const Panel p = cut(png, info, w.options, i);
            CHECK(p.width == 96);
            std::set<std::uint32_t> colors;
            for (std::size_t k = 0; k < p.rgb.size(); k += 3)
                colors.insert(std::uint32_t(p.rgb[k]) << 16 | std::uint32_t(p.rgb[k + 1]) << 8 | p.rgb[k + 2]);
            INFO("panel " << i);
            CHECK(colors.size() >= 3); // background and the surfaces at least
        }
    }
}

TEST_CASE("figures: growing ambient brightens every panel", "[figures]") {
    const auto p = panels_of("fig2_ambient.png");
    REQUIRE(p.size() == 6);
    for (std::size_t i = 1; i < p.size(); ++i) {
        INFO("panel " << i << ": " << p[i].mean() << " after " << p[i - 1].mean());
        CHECK(p[i].mean() > p[i - 1].mean() + 1.0);
    }
}

TEST_CASE("figures: the highlight shrinks as shininess grows", "[figures]") {
    const auto p = panels_of("fig3b_shininess.png");
    REQUIRE(p.size() == 6);
    // Red is (almost) all specular on the blue sphere: count the bright red pixels.
    std::vector<int> area;
    for (const Panel& q : p) {
        int n = 0;
        for (std::size_t i = 0; i < q.rgb.size(); i += 3) n += q.rgb[i] > 150;
        area.push_back(n);
    }
    INFO("areas " << area[0] << " " << area[1] << " " << area[2] << " " << area[3] << " " << area[4] << " "
                  << area[5]);
    for (std::size_t i = 1; i < area.size(); ++i) CHECK(area[i] <= area[i - 1]);
    CHECK(area[0] > area[1]);
    CHECK(area[1] > area[2]);
    CHECK(area[2] > area[3]);
    CHECK(area[3] > area[5]);
    CHECK(area[0] > 20 * std::max(area[5], 1));
}

TEST_CASE("figures: flat shading shows facets, Phong shading does not", "[figures]") {
    const auto p = panels_of("fig4_frequencies.png");
    REQUIRE(p.size() == 3);
    const double flat = flat_fraction(p[0]), gouraud = flat_fraction(p[1]), phong = flat_fraction(p[2]);
    INFO("equal-neighbour fractions: flat " << flat << ", gouraud " << gouraud << ", phong " << phong);
    CHECK(flat > 0.5);
    CHECK(phong < flat / 2);
    CHECK(gouraud < flat / 2);
    // Flat: one colour per facet (168 triangles) besides the background; Phong: smooth.
    auto distinct = [](const Panel& q) {
        std::set<std::uint32_t> colors;
        for (std::size_t k = 0; k < q.rgb.size(); k += 3)
            colors.insert(std::uint32_t(q.rgb[k]) << 16 | std::uint32_t(q.rgb[k + 1]) << 8 | q.rgb[k + 2]);
        return colors.size();
    };
    INFO("distinct colours: flat " << distinct(p[0]) << ", phong " << distinct(p[2]));
    CHECK(distinct(p[0]) <= 168 + 1);
    CHECK(distinct(p[2]) > 3 * distinct(p[0]));
}

TEST_CASE("figures: Gouraud misses a mid-facet highlight that Phong shows", "[figures]") {
    const auto p = panels_of("fig4b_gouraud_artifacts.png");
    REQUIRE(p.size() == 5);
    // The sphere is dark red: a green channel near white is the (white) highlight.
    INFO("max green: gouraud " << p[0].max_channel(1) << ", phong " << p[1].max_channel(1));
    CHECK(p[1].max_channel(1) > 200);
    CHECK(p[0].max_channel(1) < 140);
    // Screen-space and perspective-correct Gouraud differ visibly on the near plane.
    double diff = 0;
    for (std::size_t i = 0; i < p[2].rgb.size(); ++i) diff += std::abs(int(p[2].rgb[i]) - int(p[3].rgb[i]));
    diff /= double(p[2].rgb.size());
    INFO("mean |screen - perspective| = " << diff);
    CHECK(diff > 3.0);
}

TEST_CASE("figures: options are validated and the catalog is consistent", "[figures][unit]") {
    FigureOptions o;
    o.width = 8;
    CHECK_THROWS_AS(figure_panel_size(o), ValidationError);
    CHECK_THROWS_AS(figure_info("fig9_nothing"), ValidationError);
    CHECK(figure_info("fig2_ambient").file == "fig2_ambient.png");
    FigureOptions full;
    const PanelRect r = figure_panel(figure_info("fig4_frequencies.png"), full, 2);
    CHECK(r.width == 256);
    CHECK(r.height == 256);
    CHECK(r.x == 4 + 2 * (256 + 4));
    CHECK(figures_readme().find("fig5d_fog.png") != std::string::npos);
}

namespace {

/// The shadow terminator: of the sphere pixels whose shading normal faces the light
/// (lit on an analytic sphere, which never shadows itself there), the fraction that
/// the coarse mesh's own shadow darkens. One directional light at a grazing angle from
/// the side, a 32 x 16 uv sphere, one sample per pixel.
double terminator_fraction(bool offset, ShadowMode mode, int width, int height) {
    RenderScene rs;
    rs.scene.background = {0, 0, 0};
    rs.scene.ambient = {0, 0, 0};
    const glm::dvec3 D = glm::normalize(glm::dvec3(-1.0, -0.25, 0.35));
    rs.scene.lights = {Light::directional(D, {1, 1, 1})};
    rs.scene.materials = {Material{{0, 0, 0}, {0.8, 0.8, 0.8}, {0, 0, 0}, 1}};
    rs.meshes = {uv_sphere(1.0, 32, 16)};
    rs.camera.position = {0, 0, 4};
    rs.camera.target = {0, 0, 0};
    rs.camera.fov_y = 35;
    rs.scene.eye = rs.camera.position;
    rs.width = width;
    rs.height = height;
    RenderOptions on, off;
    on.samples = off.samples = 1;
    on.terminator_offset = off.terminator_offset = offset;
    on.shade.shadows = off.shade.shadows = mode;
    off.mesh_shadows = false;
    GBuffer g;
    const Image a = render(test::engine(), rs, on, &g), b = render(test::engine(), rs, off);
    std::size_t lit = 0, dark = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const std::size_t i = g.index(x, y);
            if (g.is_background(i)) continue;
            const glm::dvec3 N = glm::normalize(glm::dvec3(g.nx[i], g.ny[i], g.nz[i]));
            if (!(glm::dot(N, -D) > 1e-3)) continue; // the light's side of the shading normal
            ++lit;
            const std::size_t o = std::size_t(y) * std::size_t(width) + std::size_t(x);
            if (a.rgb[3 * o] < 0.999 * b.rgb[3 * o]) ++dark;
        }
    REQUIRE(lit > 0);
    return double(dark) / double(lit);
}

} // namespace

TEST_CASE("render: the terminator offset removes the coarse sphere's self-shadowing", "[figures][terminator]") {
    for (ShadowMode mode : {ShadowMode::Exact, ShadowMode::Fast}) {
        const double before = terminator_fraction(false, mode, 240, 180);
        const double after = terminator_fraction(true, mode, 240, 180);
        INFO(to_string(mode) << ": darkened fraction of lit sphere pixels " << before << " -> " << after);
        CHECK(before > 0.01);   // the artifact is there without the offset
        CHECK(after < 0.002);
        CHECK(after < before / 10);
    }
}

// A measurement, not a check (hidden; run with "[.][penumbra]"): the default scene lit by its
// area light alone, the error of k x k samples against the converged penumbra (k = 64),
// RMS of the linear red channel over the penumbra pixels (0.02 < vis < 0.98 at k = 64).
TEST_CASE("measure: area-light penumbra error against k = 64", "[.][penumbra]") {
    const int W = 240, H = 135;
    RenderScene rs = default_render_scene(W, H);
    Light area;
    for (const Light& l : rs.scene.lights)
        if (l.type == LightType::Area) area = l;
    rs.scene.lights = {area};
    rs.scene.ambient = {0, 0, 0};
    rs.scene.fog = Fog{};
    auto draw_k = [&](int k, bool shadows) {
        RenderScene r = rs;
        r.scene.lights[0].samples = k;
        RenderOptions o;
        o.samples = 1;
        o.mesh_shadows = shadows;
        if (!shadows) r.scene.occluders.clear();
        return render(test::engine(), r, o);
    };
    const Image conv = draw_k(64, true), open = draw_k(64, false);
    for (int k : {4, 8, 16}) {
        const Image img = draw_k(k, true);
        double sum = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < std::size_t(W) * H; ++i) {
            const double o = open.rgb[3 * i], c = conv.rgb[3 * i];
            if (!(o > 1e-4)) continue;
            const double vis = c / o;
            if (vis < 0.02 || vis > 0.98) continue;
            const double d = img.rgb[3 * i] - c;
            sum += d * d;
            ++n;
        }
        WARN("k = " << k << ": RMS " << std::sqrt(sum / double(n)) << " over " << n << " penumbra pixels");
    }
}
