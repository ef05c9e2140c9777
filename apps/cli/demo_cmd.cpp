// `clshade demo`: the main job. Rasterizes the built-in default scene (every light type,
// plastic and metal materials, fog), shades it, writes DIR/default.png and
// DIR/default.exr, and checks the image against the double-precision reference.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include <clshade/defaults.hpp>
#include <clshade/engine.hpp>
#include <clshade/io.hpp>
#include <clshade/reference.hpp>
#include <clshade/render.hpp>

#include "commands.hpp"

namespace clshade::cli {

namespace {

/// The kernel's worst error against the double-precision reference.
struct ReferenceError {
    double max_rel = 0, max_abs = 0;
    int max_level = 0;                   ///< sRGB 8-bit levels
    static constexpr double kFloor = 1e-3; ///< the relative error's denominator, at least
};

/// The double-precision reference on the same G-buffer: the kernel's error. The
/// meshes are the occluders (as render() made them); the reference casts its shadow
/// rays by brute force, so it is evaluated at every 4th pixel of every 4th row.
ReferenceError reference_error(const RenderScene& rs, const GBuffer& gbuffer, const Image& image) {
    Scene lit = rs.scene;
    lit.occluders.insert(lit.occluders.end(), rs.meshes.begin(), rs.meshes.end());
    const reference::OccluderBounds bounds = reference::occluder_bounds(lit);
    constexpr int kStep = 4;
    double max_rel = 0, max_abs = 0;
    int max_level = 0;
    const double floor = ReferenceError::kFloor;
    for (int y = 0; y < gbuffer.height; y += kStep)
        for (int x = 0; x < gbuffer.width; x += kStep) {
            const std::size_t p = gbuffer.index(x, y);
            reference::vec3<double> want(lit.background);
            if (!gbuffer.is_background(p)) {
                // Edge pixels: the coverage c composited over the background.
                const double c = gbuffer.coverage_at(p);
                const reference::vec3<double> lit_colour =
                    reference::shade_point<double>(lit, {gbuffer.px[p], gbuffer.py[p], gbuffer.pz[p]},
                                                   {gbuffer.nx[p], gbuffer.ny[p], gbuffer.nz[p]},
                                                   gbuffer.material_at(p), &bounds, std::uint32_t(x),
                                                   std::uint32_t(y));
                for (int ch = 0; ch < 3; ++ch) want[ch] = c * lit_colour[ch] + (1 - c) * lit.background[ch];
            }
            for (int c = 0; c < 3; ++c) {
                const double g = image.rgb[3 * p + std::size_t(c)], w = reference::saturate_to_float(want[c]);
                max_abs = std::max(max_abs, std::fabs(g - w));
                max_rel = std::max(max_rel, std::fabs(g - w) / std::max(std::fabs(w), floor));
                max_level = std::max(max_level, std::abs(int(srgb_encode8(float(g))) - int(srgb_encode8(float(w)))));
            }
        }
    return {max_rel, max_abs, max_level};
}

/// What the demo did: --json on stdout, else (unless --quiet) a report.
void print_demo(const DemoArgs& a, const DeviceInfo& dev, const RenderOptions& options, const ShadeStats& stats,
                double render_ms, const ReferenceError& err, const std::string& png, const std::string& exr) {
    if (a.common.json) {
        nlohmann::ordered_json j{{"command", "demo"},
                                 {"device", dev.platform + " / " + dev.name},
                                 {"precision", to_string(options.shade.precision)},
                                 {"width", a.width},
                                 {"height", a.height},
                                 {"samples", options.samples},
                                 {"outputs", {png, exr}},
                                 {"kernel_ms", stats.kernel_ms},
                                 {"tier", to_string(stats.tier)},
                                 {"render_ms", render_ms},
                                 {"max_rel_error", err.max_rel},
                                 {"rel_error_floor", ReferenceError::kFloor},
                                 {"max_abs_error", err.max_abs},
                                 {"max_srgb8_levels", err.max_level}};
        print_json(j);
    } else if (!a.common.quiet) {
        std::printf("clshade demo: the built-in scene (3 spheres on a plane; ambient, directional, point,\n"
                    "  spot and 4x4 area lights; plastic and metal; exp2 fog), %d x %d, Phong shading,\n"
                    "  %d x %d samples per pixel\n"
                    "device:        %s / %s\n"
                    "precision:     %s\n"
                    "kernel time:   %.3f ms (shading kernel, device time)\n"
                    "render time:   %.1f ms (rasterize + shade, wall)\n"
                    "worst error:   %.3g relative (floor %g), %.3g absolute, %d sRGB 8-bit levels,\n"
                    "               against the double-precision reference on the same G-buffer\n"
                    "               (every 4th pixel of every 4th row; shadows by exact ray casting)\n"
                    "wrote:         %s and %s\n",
                    a.width, a.height, options.samples, options.samples, dev.platform.c_str(), dev.name.c_str(), to_string(options.shade.precision),
                    stats.kernel_ms, render_ms, err.max_rel, ReferenceError::kFloor, err.max_abs, err.max_level, png.c_str(),
                    exr.c_str());
    }
}

} // namespace

int run_demo(const DemoArgs& a) {
    namespace fs = std::filesystem;
    if (a.width < 16 || a.width > 8192 || a.height < 16 || a.height > 8192)
        throw UsageError("--width/--height: must be in [16, 8192], got " + std::to_string(a.width) + " x " +
                         std::to_string(a.height));
    std::error_code ec;
    fs::create_directories(a.output, ec);
    if (ec) throw IoError(a.output + ": cannot create the output directory: " + ec.message());

    const RenderScene rs = default_render_scene(a.width, a.height);
    RenderOptions options;
    options.shade = a.common.shade_options();
    options.samples = checked_samples(a.samples);
    Engine engine(a.common.engine_options());
    GBuffer gbuffer;
    render(engine, rs, options, &gbuffer); // warm-up: builds (or loads) the program
    const auto t0 = std::chrono::steady_clock::now();
    ShadeStats stats;
    const Image image = render(engine, rs, options, &gbuffer, &stats);
    const double render_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    const std::string png = (fs::path(a.output) / "default.png").string();
    const std::string exr = (fs::path(a.output) / "default.exr").string();
    as_output_failure([&] {
        write_image(png, image);
        write_image(exr, image);
    });

    const ReferenceError err = reference_error(rs, gbuffer, image);
    print_demo(a, engine.device(), options, stats, render_ms, err, png, exr);
    return kExitOk;
}

} // namespace clshade::cli
