// support/blender_render.hpp - renders as a lighting artist gets them from Blender: two
// ray-cast spheres over a plane, 2 x 2 samples per pixel, the normal and colour passes
// box-filtered (premultiplied by the coverage, background samples zero), the position
// and depth from the first sample as Cycles writes them, written as multilayer
// OpenEXR files in the layouts renderers use (compression, half or float, cropped and
// negative data windows, multi-part with full or short names, two view layers).
//
// Library clshade_testsupport; namespace clshade::testsupport.
#pragma once
#include <string>
#include <vector>

#include <clshade/gbuffer.hpp>
#include <clshade/scene.hpp>
#include <clshade/window.hpp>

namespace clshade::testsupport {

/// A render of the frame's pixels in `window` (frame coordinates, origin anywhere).
struct BlenderRender {
    Window frame;      ///< the display window (0, 0, width, height)
    Window window;     ///< the data window rendered
    /// The exact, unfiltered per-sample G-buffer: 2 x 2 samples per pixel (sample (sx,
    /// sy) of pixel (x, y) at (2x + sx, 2y + sy) of the window), zero normal where the ray
    /// misses, per-sample material index and kd/ks planes.
    GBuffer samples;
    /// The G-buffer the renderer writes: alpha = hits / 4; N, kd, ks the sums over hits
    /// / 4 (premultiplied); P the first sample's ((0, 0, 0) where it missed: about half
    /// of the edge pixels), material of the first hit sample.
    GBuffer filtered;
    /// Per pixel: how many of its samples hit, and whether they hit one object.
    std::vector<int> hits;
    std::vector<bool> one_object;
};

/// The scene the spheres are lit with (three materials of one shininess, presets, so
/// that ka follows the per-pixel kd), and its camera's frame.
Scene blender_scene();
BlenderRender blender_render(int frame_w, int frame_h, const Window& window);

/// How the file is laid out.
struct BlenderLayout {
    std::string compression = "zip"; ///< "zip", "dwaa", "piz", "none"
    bool half = true;                ///< Position, Normal, colours as half (else float)
    enum class Parts { Single, FullNames, ShortNames } parts = Parts::Single;
    /// A second view layer "Layer2" (the same render, spheres' colours swapped).
    bool two_layers = false;
    std::string layer = "ViewLayer";
};

/// Writes `r` as ViewLayer.Combined.RGBA (half), .Position.XYZ, .Normal.XYZ, .Depth.Z,
/// .IndexMA.X, .DiffCol.RGB, .GlossCol.RGB with OpenImageIO. Throws std::runtime_error.
void write_blender_exr(const std::string& path, const BlenderRender& r, const BlenderLayout& layout);

} // namespace clshade::testsupport
