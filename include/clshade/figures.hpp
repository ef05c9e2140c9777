// clshade/figures.hpp - the lecture's figures: the illumination model shown panel by panel.
//
// Each figure is one PNG: a grid of panels (rendered scenes) composited side by side,
// separated by a thin border, each with a short text label in a band under it (a
// built-in 5x7 pixel font; no font library). figure_catalog() lists what every figure
// and panel shows; figures_readme() renders that list as Markdown.
#pragma once
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/image.hpp>

namespace clshade {

struct FigureOptions {
    int width = 256;    ///< pixels per panel, [16, 4096]
    int height = 256;   ///< pixels per panel, [16, 4096]
    /// Tests: 96x96 panels and coarser meshes, whatever width and height say.
    bool quick = false;
    bool labels = true;  ///< a label band under every panel (outside the panel's pixels)
    bool readme = true;  ///< write_figures also writes out_dir/README.md (figures_readme())
    ShadeOptions shade;  ///< passed to every render
};

/// One figure: its file name, what it shows, and its panels (row-major).
struct FigureInfo {
    std::string file;        ///< e.g. "fig1_light_directions.png"
    std::string title;
    std::string description; ///< one or two sentences: what to look for
    int columns = 1;
    int rows = 1;
    std::vector<std::string> panels; ///< label of each panel, columns * rows of them
};

/// Every figure, in order (fig1, fig2, fig3a, fig3b, fig4, fig4b, fig5, fig5b, fig5c, fig5d, fig5e).
const std::vector<FigureInfo>& figure_catalog();
/// The catalog entry named `file` (with or without ".png"); throws ValidationError.
const FigureInfo& figure_info(const std::string& file);

/// A rectangle in a composited figure image (pixels, y down).
struct PanelRect {
    int x = 0, y = 0, width = 0, height = 0;
};
/// The panel size `options` gives (96x96 in quick mode). Throws ValidationError.
PanelRect figure_panel_size(const FigureOptions& options);
/// Where panel `index` (row-major) of `info` lies in its image: the rendered pixels only,
/// without border or label band.
PanelRect figure_panel(const FigureInfo& info, const FigureOptions& options, int index);
/// The whole composited image's width and height.
PanelRect figure_image_size(const FigureInfo& info, const FigureOptions& options);

/// Renders one figure (linear RGB, composited with borders and labels).
Image render_figure(Engine& engine, const FigureInfo& info, const FigureOptions& options = {});

/// Renders every figure and writes it as `out_dir/<file>` (8-bit sRGB PNG, atomically),
/// creating `out_dir` if needed; with options.readme also `out_dir/README.md`.
/// Returns the written paths: the PNGs in catalog order, then README.md.
std::vector<std::string> write_figures(Engine& engine, const std::string& out_dir,
                                       const FigureOptions& options = {});

/// The catalog as Markdown: one section per figure with its panels.
std::string figures_readme();

} // namespace clshade
