// Internal to the lecture's figures (src/content/): the parts figures.cpp assembles:
// each figure's panels (figure_scenes.cpp) and the label font (figure_text.cpp).
#pragma once
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/figures.hpp>
#include <clshade/image.hpp>
#include <clshade/scene.hpp>

namespace clshade::figure_parts {

inline const double kAzimuths1[] = {0, 60, 120, 180, 240, 300};
inline const double kAmbients[] = {0, 0.1, 0.2, 0.4, 0.6, 0.8};
inline const double kAzimuths3[] = {-75, -45, -15, 15, 45, 75};
inline const double kShininess[] = {1, 5, 10, 50, 100, 500};
inline const double kDistances[] = {1.5, 2, 3, 4, 6, 8};

/// What a figure's panels are rendered with.
struct Ctx {
    Engine& engine;
    const FigureOptions& options;
    int width, height;
    bool quick;
};

/// The panels of each figure, one image each, in the catalog's order.
std::vector<Image> fig1(const Ctx& c);
std::vector<Image> fig2(const Ctx& c);
std::vector<Image> fig3a(const Ctx& c);
std::vector<Image> fig3b(const Ctx& c);
std::vector<Image> fig4(const Ctx& c);
std::vector<Image> fig4b(const Ctx& c);
std::vector<Image> fig5(const Ctx& c);
std::vector<Image> fig5e(const Ctx& c);
std::vector<Image> fig5b(const Ctx& c);
std::vector<Image> fig5c(const Ctx& c);
std::vector<Image> fig5d(const Ctx& c);

/// A number as a label shows it (the shortest form that reads back).
std::string fmt(double v);

/// Fills the rectangle, clipped to the image.
void fill(Image& img, int x0, int y0, int w, int h, const dvec3& c);
/// Draws `text` centred in the box, clipped to as many characters as fit.
void draw_text(Image& img, const std::string& text, int box_x, int box_y, int box_w, int box_h, int scale);

} // namespace clshade::figure_parts
