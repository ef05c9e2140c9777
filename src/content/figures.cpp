// The lecture's figures (see clshade/figures.hpp): small scenes, one per panel, rendered
// with render() and composited into one PNG per figure.
#include <clshade/figures.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <clshade/camera.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/scene.hpp>
#include <clshade/shapes.hpp>

#include "figure_parts.hpp"

namespace clshade {

namespace {

using namespace figure_parts;

// --- Layout ----------------------------------------------------------------------

constexpr int kBorder = 4;                       // pixels between and around panels
constexpr int kQuickPanel = 96;
const dvec3 kBorderColor{0.18, 0.18, 0.2};
const dvec3 kBandColor{0.0, 0.0, 0.0};

int label_scale(const PanelRect& panel) { return std::max(1, panel.width / 128); }
int band_height(const FigureOptions& o, const PanelRect& panel) {
    return o.labels ? 7 * label_scale(panel) + 6 * label_scale(panel) : 0;
}

using FigureFn = std::vector<Image> (*)(const Ctx&);

struct Entry {
    FigureInfo info;
    FigureFn fn;
};

std::vector<std::string> labels(const std::string& prefix, const double* values, std::size_t n,
                                const std::string& suffix = "") {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(prefix + fmt(values[i]) + suffix);
    return out;
}

/// Appends one figure of one row of panels (their labels) to `e`.
void add_figure(std::vector<Entry>& e, std::string file, std::string title, std::string desc,
                std::vector<std::string> panels, FigureFn fn) {
    FigureInfo i;
    i.file = std::move(file);
    i.title = std::move(title);
    i.description = std::move(desc);
    i.columns = int(panels.size());
    i.rows = 1;
    i.panels = std::move(panels);
    e.push_back({std::move(i), fn});
}

/// Figures 1 to 4b: the terms of the equation and the shading frequencies.
void add_reflection_figures(std::vector<Entry>& e) {
    add_figure(e, "fig1_light_directions.png", "Diffuse reflection: the light's direction",
        "A purely diffuse sphere (kd = 0.8, no ambient, no specular) lit by one white directional "
        "light 30 degrees above the horizon, arriving from azimuth 0 (the viewer's side), 60, 120, "
        "180 (behind), 240 and 300 degrees. Only the hemisphere with n.L > 0 is lit; the rest is black.",
        {"FRONT", "FRONT-RIGHT", "BACK-RIGHT", "BACK", "BACK-LEFT", "FRONT-LEFT"}, fig1);
    add_figure(e, "fig2_ambient.png", "Ambient + diffuse",
        "The same diffuse sphere (ka = kd, orange) under one directional light from the upper left, "
        "with a growing ambient intensity Ia: the unlit side rises from black, the contrast and the "
        "sense of shape fall.",
        labels("IA=", kAmbients, 6), fig2);
    add_figure(e, "fig3a_specular_light_motion.png", "Phong specular: a moving light",
        "A glossy blue sphere (kd = 0.45 blue, ks = 0.55 white, s = 50) with a directional light "
        "swinging from the left (-75 degrees) to the right (+75): the highlight follows at about half "
        "the light's angle, where the mirror direction R meets the eye.",
        labels("AZ ", kAzimuths3, 6), fig3a);
    add_figure(e, "fig3b_shininess.png", "Phong specular: the shininess exponent",
        "The same sphere and light, shininess s = 1, 5, 10, 50, 100, 500: max(R.V,0)^s narrows "
        "from a broad sheen to a small sharp highlight.",
        labels("S=", kShininess, 6), fig3b);
    add_figure(e, "fig4_frequencies.png", "Shading frequency: flat, Gouraud, Phong",
        "One low-polygon sphere (uv_sphere(1, 12, 8), 168 triangles) with the highlight centred on "
        "a vertex: flat shades each facet once at its centroid (visible facets), "
        "Gouraud shades the vertices and blends the colours (the highlight becomes a star spread "
        "over the triangles around that vertex, Mach bands along the edges), Phong interpolates "
        "the normals and shades every pixel (a round highlight; only the silhouette is polygonal).",
        {"FLAT", "GOURAUD", "PHONG"}, fig4);
    add_figure(e, "fig4b_gouraud_artifacts.png", "Gouraud's artifacts",
        "Left pair: a shiny (s = 200) low-polygon sphere with the light placed so that the mirror "
        "direction reaches the eye in the middle of a triangle: Gouraud, which evaluates only the "
        "vertices, misses the highlight; Phong shows it. Right three: one big two-triangle floor just "
        "in front of the camera, a red point light beyond its far edge and a blue one behind its "
        "near edge, so the far vertices are red and the near ones (below the screen) blue: "
        "screen-space Gouraud blends linearly on the screen and stays red almost to the bottom; "
        "perspective-correct Gouraud blends linearly along the floor, purple at its middle (the "
        "screen centre); Phong shading shows the true per-pixel fall-off, which neither "
        "interpolation reproduces exactly.",
        {"GOURAUD", "PHONG", "SCREEN-SPACE", "PERSP.-CORRECT", "PHONG"}, fig4b);
}

/// Figures 5 to 5e: the light types, attenuation, colour, fog and shadows.
void add_light_figures(std::vector<Entry>& e) {
    add_figure(e, "fig5_light_types.png", "Light types",
        "A red plastic sphere over a grey floor, one light per panel: ambient only (never "
        "shadowed), directional (a sharp, stretched shadow), point (1/d^2; a hard shadow that grows "
        "with the light's nearness), spot with a soft edge (inner 16, outer 28 degrees, exponent 1; "
        "the shadow inside its pool) and a 1.6 x 1.6 rectangular area light (k x k samples, each "
        "with its own visibility: a soft shadow).",
        {"AMBIENT", "DIRECTIONAL", "POINT", "SPOT", "AREA"}, fig5);
    add_figure(e, "fig5b_attenuation.png", "Distance attenuation",
        "The same scene lit by a point light (intensity 2.5, att = 1/d^2) moved away from the "
        "sphere's centre along one direction: d = 1.5, 2, 3, 4, 6, 8. The light falls off with the "
        "square of the distance, and its pool on the floor widens and fades.",
        labels("D=", kDistances, 6), fig5b);
    add_figure(e, "fig5c_colored_lights.png", "Coloured lights",
        "A white sphere on a white floor seen from above, lit by a red, a green and a blue point "
        "light, one at a time and then all three: where the pools overlap the colours add "
        "(yellow, cyan, magenta, white), and each light makes its own coloured highlight. The lights "
        "sit at the sphere's height, so each casts a long shadow across the floor; with all three on, "
        "each shadow is lit by the other two lights and takes their mixed colour.",
        {"RED", "GREEN", "BLUE", "RED+GREEN+BLUE"}, fig5c);
    add_figure(e, "fig5d_fog.png", "Atmospheric attenuation (fog)",
        "A row of spheres receding in depth on a floor: no fog, linear fog (start 2, end 22), "
        "exponential (density 0.1) and squared exponential (density 0.07), all fading towards the "
        "background colour. exp fogs the near spheres already; exp2 keeps them clear and "
        "closes in faster.",
        {"NO FOG", "LINEAR", "EXP", "EXP2"}, fig5d);
    add_figure(e, "fig5e_soft_shadows.png", "Hard and soft shadows",
        "The same sphere under three lights of equal power centred at one point: a point light "
        "casts a hard shadow (each floor point sees the light or not); a small 0.3 x 0.3 area light "
        "a narrow penumbra; a large 1.8 x 1.8 one a wide penumbra around a small umbra (area lights "
        "as 8 x 8 samples, each with its own visibility: the penumbra is 64 overlapping hard "
        "shadows).",
        {"POINT", "SMALL AREA", "LARGE AREA"}, fig5e);
}

const std::vector<Entry>& entries() {
    static const std::vector<Entry> list = [] {
        std::vector<Entry> e;
        add_reflection_figures(e);
        add_light_figures(e);
        return e;
    }();
    return list;
}

void check_options(const FigureOptions& o) {
    if (o.quick) return;
    if (o.width < 16 || o.width > 4096)
        throw ValidationError("figures.width", "must be in [16, 4096], got " + std::to_string(o.width));
    if (o.height < 16 || o.height > 4096)
        throw ValidationError("figures.height", "must be in [16, 4096], got " + std::to_string(o.height));
}

const Entry& entry_for(const FigureInfo& info) {
    for (const Entry& e : entries())
        if (e.info.file == info.file) return e;
    throw ValidationError("figures.file", "unknown figure '" + info.file + "'");
}

} // namespace

const std::vector<FigureInfo>& figure_catalog() {
    static const std::vector<FigureInfo> list = [] {
        std::vector<FigureInfo> out;
        for (const Entry& e : entries()) out.push_back(e.info);
        return out;
    }();
    return list;
}

const FigureInfo& figure_info(const std::string& file) {
    for (const FigureInfo& i : figure_catalog())
        if (i.file == file || i.file == file + ".png") return i;
    throw ValidationError("figures.file", "unknown figure '" + file + "'");
}

PanelRect figure_panel_size(const FigureOptions& options) {
    check_options(options);
    PanelRect r;
    r.width = options.quick ? kQuickPanel : options.width;
    r.height = options.quick ? kQuickPanel : options.height;
    return r;
}

PanelRect figure_panel(const FigureInfo& info, const FigureOptions& options, int index) {
    if (index < 0 || index >= info.columns * info.rows)
        throw ValidationError("figures.panel", "index " + std::to_string(index) + " out of range");
    PanelRect r = figure_panel_size(options);
    const int band = band_height(options, r);
    r.x = kBorder + (index % info.columns) * (r.width + kBorder);
    r.y = kBorder + (index / info.columns) * (r.height + band + kBorder);
    return r;
}

PanelRect figure_image_size(const FigureInfo& info, const FigureOptions& options) {
    const PanelRect p = figure_panel_size(options);
    const int band = band_height(options, p);
    PanelRect r;
    r.width = kBorder + info.columns * (p.width + kBorder);
    r.height = kBorder + info.rows * (p.height + band + kBorder);
    return r;
}

Image render_figure(Engine& engine, const FigureInfo& info, const FigureOptions& options) {
    const Entry& e = entry_for(info);
    const PanelRect p = figure_panel_size(options);
    const Ctx ctx{engine, options, p.width, p.height, options.quick};
    const std::vector<Image> panels = e.fn(ctx);
    if (int(panels.size()) != info.columns * info.rows)
        throw Error("figure " + info.file + ": " + std::to_string(panels.size()) + " panels rendered, " +
                    std::to_string(info.columns * info.rows) + " expected");
    const PanelRect size = figure_image_size(info, options);
    Image img(size.width, size.height);
    fill(img, 0, 0, img.width, img.height, kBorderColor);
    const int band = band_height(options, p);
    for (std::size_t i = 0; i < panels.size(); ++i) {
        const PanelRect r = figure_panel(info, options, int(i));
        for (int y = 0; y < r.height; ++y)
            for (int x = 0; x < r.width; ++x) {
                const float* src = panels[i].at(x, y);
                float* dst = img.at(r.x + x, r.y + y);
                dst[0] = src[0];
                dst[1] = src[1];
                dst[2] = src[2];
            }
        if (band > 0) {
            fill(img, r.x, r.y + r.height, r.width, band, kBandColor);
            if (i < info.panels.size())
                draw_text(img, info.panels[i], r.x, r.y + r.height, r.width, band, label_scale(r));
        }
    }
    return img;
}

std::vector<std::string> write_figures(Engine& engine, const std::string& out_dir,
                                       const FigureOptions& options) {
    check_options(options);
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw IoError(out_dir + ": cannot create directory: " + ec.message());
    std::vector<std::string> written;
    for (const FigureInfo& info : figure_catalog()) {
        const std::string path = (fs::path(out_dir) / info.file).string();
        write_image(path, render_figure(engine, info, options));
        written.push_back(path);
    }
    if (options.readme) {
        const std::string path = (fs::path(out_dir) / "README.md").string();
        const std::string tmp = path + ".tmp";
        {
            std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
            f << figures_readme();
            f.close();
            if (!f) {
                fs::remove(tmp, ec);
                throw IoError(path + ": cannot write");
            }
        }
        fs::rename(tmp, path, ec);
        if (ec) {
            fs::remove(tmp, ec);
            throw IoError(path + ": cannot rename into place");
        }
        written.push_back(path);
    }
    return written;
}

std::string figures_readme() {
    std::ostringstream o;
    o << "# The lecture's figures\n\n"
         "Written by `clshade::write_figures` (clshade/figures.hpp). Every figure is one PNG, its "
         "panels left to right, each labelled underneath. Phong shading (per pixel) unless a "
         "panel says otherwise; the meshes cast shadows (exact visibility, docs/model.md section 7).\n";
    for (const FigureInfo& i : figure_catalog()) {
        o << "\n## " << i.file << ": " << i.title << "\n\n![" << i.title << "](" << i.file << ")\n\n"
          << i.description << "\n\nPanels:";
        for (std::size_t k = 0; k < i.panels.size(); ++k) o << (k ? ", " : " ") << "`" << i.panels[k] << "`";
        o << ".\n";
    }
    return o.str();
}

} // namespace clshade
