// Whole-scene rendering at the three shading frequencies (see clshade/render.hpp).
#include <clshade/render.hpp>

#include <algorithm>
#include <cstdint>
#include <cctype>
#include <string>
#include <utility>
#include <vector>

#include <clshade/error.hpp>
#include <clshade/raster.hpp>

namespace clshade {

const char* to_string(ShadingFrequency f) noexcept {
    switch (f) {
    case ShadingFrequency::Flat: return "flat";
    case ShadingFrequency::Gouraud: return "gouraud";
    case ShadingFrequency::Phong: return "phong";
    }
    return "unknown";
}

ShadingFrequency parse_shading_frequency(const std::string& name) {
    std::string lower(name);
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    for (ShadingFrequency f : {ShadingFrequency::Flat, ShadingFrequency::Gouraud, ShadingFrequency::Phong})
        if (lower == to_string(f)) return f;
    throw ValidationError("shading", "unknown shading frequency '" + name +
                                         "' (expected flat, gouraud or phong)");
}

namespace {

/// The box filter of the flat and Gouraud colours: the mean of each n x n block.
Image downsample(const Image& big, int n) {
    Image out(big.width / n, big.height / n);
    const double inv = 1.0 / (double(n) * double(n));
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            double sum[3] = {0, 0, 0};
            for (int sy = 0; sy < n; ++sy)
                for (int sx = 0; sx < n; ++sx) {
                    const std::size_t i = std::size_t(n * y + sy) * std::size_t(big.width) + std::size_t(n * x + sx);
                    for (std::size_t c = 0; c < 3; ++c) sum[c] += big.rgb[3 * i + c];
                }
            const std::size_t o = std::size_t(y) * std::size_t(out.width) + std::size_t(x);
            for (std::size_t c = 0; c < 3; ++c) out.rgb[3 * o + c] = float(sum[c] * inv);
        }
    return out;
}

/// The G-buffer as the engine reads it today: its coverage path divides positions by
/// alpha, so the one-sample positions are handed over multiplied by it (the stored
/// G-buffer keeps them undivided, as docs/model.md's coverage contract says).
GBuffer engine_input(const GBuffer& g) {
    GBuffer in = g;
    for (std::size_t i = 0; i < in.pixel_count(); ++i) {
        const float c = in.alpha[i];
        if (c > 0.0f && c < 1.0f) {
            in.px[i] *= c;
            in.py[i] *= c;
            in.pz[i] *= c;
        }
    }
    return in;
}

} // namespace

Image render(Engine& engine, const RenderScene& scene, const RenderOptions& options, GBuffer* gbuffer_out,
             ShadeStats* stats) {
    const int n = options.samples;
    if (n < 1 || n > kMaxRenderSamples)
        throw ValidationError("samples", "must be in [1, " + std::to_string(kMaxRenderSamples) + "], got " +
                                             std::to_string(n));
    if (scene.width < 1 || scene.height < 1 || std::int64_t(scene.width) * n > kMaxRasterSize ||
        std::int64_t(scene.height) * n > kMaxRasterSize)
        throw ValidationError("samples", std::to_string(n) + " samples per edge at " + std::to_string(scene.width) +
                                             "x" + std::to_string(scene.height) + " exceed the rasterizer's " +
                                             std::to_string(kMaxRasterSize) + " pixels per edge");
    RasterOptions raster;
    raster.cull_backfaces = options.cull_backfaces;
    raster.terminator_offset = options.terminator_offset && options.frequency == ShadingFrequency::Phong;
    const RasterFrame frame(scene.meshes, scene.camera, n * scene.width, n * scene.height, raster);
    // The meshes cast the shadows (with the scene's own occluders, if any).
    Scene lighting;
    const Scene* lit_scene = &scene.scene;
    if (options.mesh_shadows && !scene.meshes.empty()) {
        lighting = scene.scene;
        lighting.occluders.insert(lighting.occluders.end(), scene.meshes.begin(), scene.meshes.end());
        lit_scene = &lighting;
    }
    // The G-buffer is built only where it is shaded or asked for.
    if (options.frequency == ShadingFrequency::Phong) {
        GBuffer gbuffer = n == 1 ? frame.gbuffer() : frame.resolve_gbuffer(n);
        ShadeOptions shade = options.shade;
        if (n > 1) shade.alpha = options.opaque ? AlphaOutput::Composite : AlphaOutput::Premultiplied;
        Image image = n == 1 ? engine.shade(gbuffer, *lit_scene, shade, stats)
                             : engine.shade(engine_input(gbuffer), *lit_scene, shade, stats);
        if (gbuffer_out) *gbuffer_out = std::move(gbuffer);
        return image;
    }
    if (gbuffer_out) *gbuffer_out = n == 1 ? frame.gbuffer() : frame.resolve_gbuffer(n);

    std::vector<std::vector<float>> colors;
    colors.reserve(scene.meshes.size());
    const bool gouraud = options.frequency == ShadingFrequency::Gouraud;
    ShadeStats sum, one;
    sum.cache_hit = true;
    sum.precision = point_precision(options.shade.precision);
    for (const Mesh& mesh : scene.meshes) {
        if (mesh.triangle_count() == 0) { // nothing to shade; keep the per-mesh layout
            colors.emplace_back(3 * (gouraud ? mesh.positions.size() : 0), 0.0f);
            continue;
        }
        colors.push_back(gouraud ? engine.shade_vertices(mesh, *lit_scene, options.shade, &one)
                                 : engine.shade_facets(mesh, *lit_scene, options.shade, &one));
        const double kernel_ms = sum.kernel_ms + one.kernel_ms, build_ms = sum.build_ms + one.build_ms;
        const double shadow_ms = sum.shadow_ms + one.shadow_ms;
        const std::size_t rays = sum.shadow_rays + one.shadow_rays;
        const std::size_t invalid = sum.invalid_pixels + one.invalid_pixels;
        const bool hit = sum.cache_hit && one.cache_hit;
        sum = one;
        sum.kernel_ms = kernel_ms;
        sum.build_ms = build_ms;
        sum.invalid_pixels = invalid;
        sum.cache_hit = hit;
        sum.shadow_ms = shadow_ms;
        sum.shadow_rays = rays;
    }
    if (stats) *stats = sum;
    const ColorInterpolation mode = options.perspective_correct_colors ? ColorInterpolation::PerspectiveCorrect
                                                                       : ColorInterpolation::ScreenSpace;
    Image image = gouraud ? frame.vertex_colors(colors, mode, scene.scene.background)
                          : frame.facet_colors(colors, scene.scene.background);
    return n == 1 ? image : downsample(image, n);
}

} // namespace clshade
