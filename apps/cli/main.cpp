// clshade: the command-line tool. Parses the arguments (CLI11), runs one subcommand,
// and turns every exception into one line "clshade: error: ..." and an exit code.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <clshade/error.hpp>
#include <clshade/version.hpp>

#include "commands.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

using namespace clshade;
using namespace clshade::cli;

const char* const kFooter = R"(
Exit codes:
  0    everything was shaded and written
  1    some frames (or the render) failed, or an output could not be written; every
       other frame was written
  2    bad arguments, or an invalid scene or input list: nothing was shaded
  3    no usable OpenCL device, or a kernel failed to build
  130  interrupted (SIGINT/SIGTERM): the frame in flight was finished, the rest skipped

Errors are one line each: "clshade: error: <file>: <field or channel>: <what>".
Outputs are written to a temporary file and renamed: a failed frame never replaces an
existing output. Environment: CLSHADE_DEVICE (as --device), CLSHADE_BUILD_OPTIONS,
CLSHADE_DUMP_DIR (kernel sources and build logs).)";

/// For a string flag whose empty value would mean "not given" (`--compression ""` from a
/// script's unset variable): an explicit empty value is an error, not the default.
CLI::Validator not_empty() {
    return CLI::Validator(
        [](std::string& s) -> std::string {
            return s.empty() ? "must not be empty (leave the flag out for its default)" : "";
        },
        "TEXT");
}

void add_common(CLI::App* sub, CommonOptions& c, bool shading = true) {
    sub->add_option("--device", c.device,
                    "OpenCL device: a case-insensitive substring of \"platform / device\" (see `clshade info`)")
        ->check(not_empty());
    if (shading) {
        sub->add_option("--precision", c.precision, "precise (default), native, half or oct16");
        sub->add_option("--kernel", c.kernel, "specialised (default: compiled for the scene) or generic");
        sub->add_flag("--no-cull", c.no_cull, "no tiled culling of ranged lights");
        sub->add_option("--shadows", c.shadows,
                        "exact (default: a ray per pixel and light) or fast (rays on a grid, refined at edges)");
        sub->add_option("--shadow-stride", c.shadow_stride, "fast shadows: the grid step in pixels, 2..64 (default 16)");
        sub->add_flag("-q,--quiet", c.quiet, "print errors only");
    }
    sub->add_flag("--json", c.json, "a machine-readable summary on stdout");
}

/// A count that must be at least 1 (CLI::PositiveNumber's message prints the whole
/// double range: "Value 0 not in range 0.000000 to 1797693134862315708...").
CLI::Validator at_least_one() {
    return CLI::Validator(
        [](std::string& s) -> std::string {
            std::size_t used = 0;
            unsigned long long v = 0;
            try {
                if (!s.empty() && s[0] == '-') return "must be at least 1, got " + s;
                v = std::stoull(s, &used);
            } catch (const std::exception&) {
                return "must be a whole number of at least 1, got \"" + s + "\"";
            }
            if (used != s.size()) return "must be a whole number of at least 1, got \"" + s + "\"";
            if (v < 1) return "must be at least 1, got " + s;
            return "";
        },
        "N >= 1");
}

/// Whether --json is among the arguments (before a "--"): a usage error is then
/// reported on stdout too, as every other error is.
bool wants_json(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--") break;
        if (a == "--json") return true;
    }
    return false;
}

/// Runs a subcommand; every exception becomes one error line and an exit code.
template <class Run>
int guarded(bool json, Run&& run) {
    auto fail = [&](const std::string& message, int code) {
        print_error(message);
        if (json) {
            nlohmann::ordered_json j{{"error", message}, {"exit_code", code}};
            print_json(j);
        }
        return code;
    };
    try {
        return run();
    } catch (const UsageError& e) {
        return fail(e.what(), kExitUsage);
    } catch (const DeviceError& e) {
        return fail(e.what(), kExitDevice);
    } catch (const ValidationError& e) { // scene files, options, meshes
        return fail(e.what(), kExitUsage);
    } catch (const IoError& e) { // an unreadable scene or OBJ file
        return fail(e.what(), kExitUsage);
    } catch (const std::bad_alloc&) {
        return fail("out of memory", kExitFrameFailed);
    } catch (const std::exception& e) {
        return fail(e.what(), kExitFrameFailed);
    }
}

/// `shade`'s output file flags: format, codec, display encoding and OpenColorIO.
void add_shade_output_options(CLI::App* s, ShadeArgs& shade) {
    s->add_option("--format", shade.format, "png (default), exr, tif, jpg, dpx, ...: the extension of a directory output's files")
        ->check(not_empty());
    s->add_flag("--half", shade.half, "EXR: write the result (and its layers) as half float instead of float");
    s->add_option("--compression", shade.compression,
                  "EXR codec: none, rle, zips, zip (default), piz, pxr24, b44, b44a, dwaa or dwab; TIFF: none, lzw, "
                  "zip (default) or packbits (an error with the other formats)")
        ->check(not_empty());
    s->add_option("--exposure", shade.exposure,
                  "display outputs (.png, .tif, .jpg, .dpx, ...): scale by 2^STOPS before the display encode "
                  "(default 0; an error with .exr)");
    s->add_option("--bits", shade.bits, "display outputs: bits per channel (PNG, TIFF: 8 or 16; JPEG 8; DPX 8, 10 "
                                        "(default), 12 or 16)")
        ->check(at_least_one());
    s->add_option("--quality", shade.quality, "JPEG: quality 1 to 100 (default 95)")->check(at_least_one());
    s->add_option("--ocio-config", shade.ocio_config,
                  "display outputs: the OpenColorIO config whose view transform encodes them (default: $OCIO; "
                  "neither: the fixed sRGB curve)")
        ->check(not_empty());
    s->add_option("--display", shade.display, "OpenColorIO display (default: the config's default display)")
        ->check(not_empty());
    s->add_option("--view", shade.view, "OpenColorIO view of the display (default: the display's default view)")
        ->check(not_empty());
    s->add_option("--look", shade.look, "OpenColorIO looks in place of the view's own, e.g. \"High Contrast\" (Blender's config)")
        ->check(not_empty());
    s->add_option("--input-space", shade.input_space,
                  "OpenColorIO colour space of the shaded (scene-linear) image (default: the config's scene_linear role)")
        ->check(not_empty());
}

/// `shade`'s EXR layer flags: kept channels, layer names and models, split outputs.
void add_shade_layer_options(CLI::App* s, ShadeArgs& shade) {
    s->add_flag("--keep-channels", shade.keep_channels,
                "EXR: keep every channel, part and header attribute of the input and add the result as a "
                "layer (--layer-name)");
    s->add_option("--layer-name", shade.layer_name,
                  "EXR: the result's pass with --keep-channels (<view layer>.Relit.*) and the prefix of the split "
                  "outputs' passes (Relit_diffuse); with --layer-model flat its layer (relit.*)")
        ->check(not_empty());
    s->add_option("--layer-model", shade.layer_model,
                  "EXR: view-layer (default: the result and split outputs as passes of the input's view layer, as "
                  "Blender and Nuke read them) or flat (layers relit.*, diffuse.*, light.<name>.*)")
        ->check(CLI::IsMember({"view-layer", "flat"}));
    s->add_flag("--lossy-data", shade.lossy_data,
                "with --keep-channels and a lossy --compression: re-encode the kept channels with it too (by "
                "default they go to a zip part of their own)");
    s->add_option("--aov", shade.aov,
                  "EXR: split outputs, any of ambient,diffuse,specular,lights,light.<name> (passes Relit_ambient, "
                  "Relit_diffuse, Relit_specular, Relit_<light>; with --layer-model flat layers diffuse.*, light.<name>.*)")
        ->check(not_empty());
    s->add_option("--aov-lights", shade.aov_lights,
                  "with --aov lights: the lights to split out, by name or index (default: all)")
        ->check(not_empty());
}

/// `shade`'s input flags: the shard, the layer read, alpha, bad pixels, failures.
void add_shade_input_options(CLI::App* s, ShadeArgs& shade) {
    s->add_option("--shard", shade.shard, "I/N: shade every N-th input starting at I (0-based)");
    s->add_option("--layer", shade.layer,
                  "the layer to read (ViewLayer for ViewLayer.Position.X) when the file has several")
        ->check(not_empty());
    s->add_option("--positions", shade.positions,
                  "with alpha in the input: stored (default; positions from one sample, as Cycles, Arnold, "
                  "RenderMan and V-Ray write them) or filtered (premultiplied by alpha: divided by it)")
        ->check(CLI::IsMember({"stored", "filtered"}));
    s->add_option("--alpha", shade.alpha,
                  "with alpha in the input: premultiplied (default; RGBA output, c I) or composite "
                  "(RGB, c I + (1 - c) background)")
        ->check(CLI::IsMember({"premultiplied", "composite"}));
    s->add_flag("--lenient", shade.lenient, "shade bad G-buffer pixels (NaN/Inf, bad material) as background and report them");
    s->add_flag("--fail-fast", shade.fail_fast, "stop at the first failed frame");
}

/// `shade`'s limits and read-ahead flags.
void add_shade_limit_options(CLI::App* s, ShadeArgs& shade) {
    // Limits (each also settable by its environment variable; the flag wins).
    s->add_option("--max-pixels", shade.max_pixels, "refuse a G-buffer above this many pixels (default 67108864 = 8192 x 8192)")
        ->envname("CLSHADE_MAX_PIXELS")->check(at_least_one());
    s->add_option("--max-side", shade.max_side, "refuse a G-buffer wider or taller than this (default 16384)")
        ->envname("CLSHADE_MAX_SIDE")->check(at_least_one());
    s->add_option("--max-scene-mb", shade.max_scene_mb, "refuse a scene file above this many MiB (default 64)")
        ->envname("CLSHADE_MAX_SCENE_MB")->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 20));
    s->add_option("--read-ahead", shade.read_ahead, "decode at most this many frames ahead (default 2; 0: none)")
        ->envname("CLSHADE_READ_AHEAD")->check(CLI::Range(0, 64));
    s->add_option("--read-ahead-mb", shade.read_ahead_mb,
                  "frames ahead and the frame in flight share this many MiB of G-buffers (default 1024)")
        ->envname("CLSHADE_READ_AHEAD_MB")->check(CLI::Range(std::size_t(0), std::size_t(1) << 24));
    s->add_flag("--read-during-kernel", shade.read_during_kernel,
                "keep decoding the next frames while the kernel runs (by default the reader pauses then, so "
                "that it does not take the kernel's cores; worth it with cores to spare)");
}

CLI::App* add_shade_command(CLI::App& app, ShadeArgs& shade) {
    CLI::App* s = app.add_subcommand("shade", "Deferred (Phong) shading of one or many G-buffer EXR files");
    s->add_option("--scene", shade.scene, "scene JSON file (lights, materials, eye)")->required();
    s->add_option("inputs", shade.inputs, "G-buffer OpenEXR files (P.X.. N.X.., optional material, mask)")->required();
    s->add_option("-o,--output", shade.output,
                  "output: a file (.exr linear float RGB; .png, .tif, .jpg, .dpx display-encoded) for one input; a directory "
                  "(outputs named after the inputs) or a pattern such as out/%04d.png (%d: the input's "
                  "index in the list; #### the frame number in the input's name, padded to 4) for many; "
                  "missing folders are made")
        ->required();
    add_shade_output_options(s, shade);
    add_shade_layer_options(s, shade);
    add_shade_input_options(s, shade);
    add_shade_limit_options(s, shade);
    add_common(s, shade.common);
    return s;
}

CLI::App* add_render_command(CLI::App& app, RenderArgs& render) {
    CLI::App* r = app.add_subcommand("render", "Rasterize a scene file's meshes and shade them");
    r->add_option("scene", render.scene, "scene JSON file with meshes and a camera (default: the built-in scene)");
    r->add_option("-o,--output", render.output, "output image (.exr or .png)")->required();
    r->add_option("--shading", render.shading, "flat, gouraud or phong (default)");
    r->add_option("--gbuffer", render.gbuffer, "also write the rasterized G-buffer (.exr; `clshade shade` reads it)")
        ->check(not_empty());
    r->add_option("--width", render.width, "image width (default: the scene's)")->check(at_least_one());
    r->add_option("--height", render.height, "image height (default: the scene's)")->check(at_least_one());
    r->add_option("--samples", render.samples,
                  "anti-aliasing: N x N samples per pixel, N in [1, 16] (default " +
                      std::to_string(kDefaultRenderSamples) + "; 1: one sample, no edge coverage)");
    r->add_flag("--cull-backfaces", render.cull_backfaces, "skip back-facing triangles");
    r->add_flag("--perspective-correct", render.perspective_correct, "Gouraud: interpolate colours perspective-correct");
    r->add_option("--max-scene-mb", render.max_scene_mb, "refuse a scene file above this many MiB (default 64)")
        ->envname("CLSHADE_MAX_SCENE_MB")->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 20));
    add_common(r, render.common);
    return r;
}

CLI::App* add_figures_command(CLI::App& app, FiguresArgs& figures) {
    CLI::App* f = app.add_subcommand("figures", "Render the lecture's figures (one PNG each, and a README.md)");
    f->add_option("-o,--output", figures.output, "output directory (created if needed)")->required();
    f->add_option("--only", figures.only, "render just these figures (file names, e.g. fig1_light_directions.png)");
    f->add_option("--width", figures.width, "panel width in pixels (default 256)")->check(at_least_one());
    f->add_option("--height", figures.height, "panel height in pixels (default 256)")->check(at_least_one());
    f->add_flag("--quick", figures.quick, "small panels and coarse meshes (previews, tests)");
    f->add_flag("--no-labels", figures.no_labels, "no label band under the panels");
    add_common(f, figures.common);
    return f;
}

CLI::App* add_demo_command(CLI::App& app, DemoArgs& demo) {
    CLI::App* d = app.add_subcommand("demo", "The main job: render the built-in default scene to DIR/default.png and "
                                             ".exr and check it against the double-precision reference");
    d->add_option("-o,--output", demo.output, "output directory (default: out)");
    d->add_option("--width", demo.width, "image width (default 960)");
    d->add_option("--height", demo.height, "image height (default 540)");
    d->add_option("--samples", demo.samples,
                  "anti-aliasing: N x N samples per pixel, N in [1, 16] (default " +
                      std::to_string(kDefaultRenderSamples) + ")");
    add_common(d, demo.common);
    return d;
}

CLI::App* add_info_command(CLI::App& app, InfoArgs& info) {
    CLI::App* i = app.add_subcommand("info", "List the OpenCL platforms and devices and the one clshade would use");
    add_common(i, info.common, /*shading=*/false);
    return i;
}

/// A usage error: one error line (naming an unknown subcommand and the known ones), a
/// pointer to --help, and with --json the summary on stdout.
int usage_error(CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
    std::string message = e.what();
    // `clshade bogus`: name the word and the subcommands (CLI11 says only that a
    // subcommand is required, or that "bogus" was not expected).
    if (argc > 1 && argv[1][0] != '-') {
        bool known = false;
        for (const CLI::App* sub : app.get_subcommands({}))
            known = known || sub->get_name() == argv[1];
        if (!known) message = std::string("unknown subcommand \"") + argv[1] + "\" (shade, render, figures, demo or info)";
    }
    print_error(message);
    std::fprintf(stderr, "Run 'clshade --help' or 'clshade <command> --help' for usage.\n");
    if (wants_json(argc, argv)) {
        nlohmann::ordered_json j{{"error", message}, {"exit_code", kExitUsage}};
        print_json(j);
    }
    return kExitUsage;
}

} // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
    // The batch reader decodes and converts frames on several threads; glibc gives each
    // thread a malloc arena of its own, and the freed frame buffers stay in them: a
    // 20-frame 1080p batch peaked at 782 MB with glibc's default, 543 MB with two arenas
    // (no slower). MALLOC_ARENA_MAX, when set, wins.
    if (!std::getenv("MALLOC_ARENA_MAX")) mallopt(M_ARENA_MAX, 2);
#endif
    CLI::App app{"clshade: Phong illumination with OpenCL kernels. Deferred shading of G-buffer\n"
                 "files and rendering of scene files. The formats: docs/formats.md, the equation:\n"
                 "docs/model.md (installed in share/doc/clshade/)."};
    app.name("clshade");
    app.set_version_flag("--version", std::string("clshade ") + clshade::version());
    app.footer(kFooter);
    app.require_subcommand(1);

    ShadeArgs shade;
    CLI::App* s = add_shade_command(app, shade);
    RenderArgs render;
    CLI::App* r = add_render_command(app, render);
    FiguresArgs figures;
    CLI::App* f = add_figures_command(app, figures);
    DemoArgs demo;
    CLI::App* d = add_demo_command(app, demo);
    InfoArgs info;
    add_info_command(app, info);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return app.exit(e); // --help
        return usage_error(app, e, argc, argv);
    }
    if (s->parsed()) return with_json_written(guarded(shade.common.json, [&] { return run_shade(shade); }));
    if (r->parsed()) return with_json_written(guarded(render.common.json, [&] { return run_render(render); }));
    if (f->parsed()) return with_json_written(guarded(figures.common.json, [&] { return run_figures(figures); }));
    if (d->parsed()) return with_json_written(guarded(demo.common.json, [&] { return run_demo(demo); }));
    return with_json_written(guarded(info.common.json, [&] { return run_info(info); }));
}
