// clshade command-line tool: the subcommands, each parsed into its arguments struct
// by main.cpp and run by its own source file.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <clshade/io.hpp>
#include <clshade/render.hpp>
#include <clshade/scene_io.hpp>

#include "common.hpp"

namespace clshade::cli {

/// `clshade shade --scene S.json IN.exr... -o OUT`
struct ShadeArgs {
    CommonOptions common;
    std::string scene;
    std::vector<std::string> inputs;
    std::string output;         ///< a file (one input), a directory, or a %d pattern
    std::string format;         ///< "png" or "exr" for directory outputs; empty: png
    std::string shard = "0/1";  ///< "I/N": every N-th frame starting at I
    bool lenient = false;
    bool fail_fast = false;
    // What each output holds (OutputOptions).
    bool half = false;                 ///< --half
    std::string compression;           ///< --compression; empty: not given (zip)
    double exposure = 0.0;             ///< --exposure (display outputs)
    int bits = 0;                      ///< --bits (display outputs); 0: the format's default
    int quality = 0;                   ///< --quality (JPEG); 0: 95
    std::string ocio_config;           ///< --ocio-config; empty: $OCIO, else the fixed sRGB curve
    std::string display, view, look;   ///< --display, --view, --look; empty: the config's defaults
    std::string input_space;           ///< --input-space; empty: the config's scene_linear role
    bool keep_channels = false;        ///< --keep-channels
    std::string layer_name;            ///< --layer-name; empty: not given (Relit, or relit with --layer-model flat)
    std::string layer_model;           ///< --layer-model view-layer|flat; empty: not given (view-layer)
    bool lossy_data = false;           ///< --lossy-data
    std::string aov;                   ///< --aov: ambient,diffuse,specular,lights
    std::string aov_lights;            ///< --aov-lights: names or indices; empty: all
    std::string layer;                  ///< --layer: the G-buffer layer to read
    std::string positions = "stored";   ///< --positions: stored (one sample) or filtered (premultiplied)
    std::string alpha = "premultiplied"; ///< --alpha: premultiplied (RGBA) or composite (RGB over the background)
    // Limits (docs/cli.md, "Reliability"; flags and CLSHADE_* environment variables).
    std::uint64_t max_pixels = GBufferReadOptions::kDefaultMaxPixels; ///< --max-pixels
    int max_side = GBufferReadOptions::kDefaultMaxSide;                ///< --max-side
    std::uint64_t max_scene_mb = SceneReadOptions::kDefaultMaxFileBytes >> 20; ///< --max-scene-mb
    std::size_t read_ahead = 2;       ///< --read-ahead: frames decoded ahead at most
    std::size_t read_ahead_mb = 1024; ///< --read-ahead-mb: G-buffers in memory together
    bool read_during_kernel = false;  ///< --read-during-kernel: the reader does not pause while the kernel runs
};
int run_shade(const ShadeArgs& args);

/// `clshade render [S.json] -o OUT --shading flat|gouraud|phong [--gbuffer G.exr]`
struct RenderArgs {
    CommonOptions common;
    std::string scene;          ///< empty: the built-in default scene (defaults.hpp)
    std::string output;
    std::string shading = "phong";
    std::string gbuffer;        ///< also write the rasterized G-buffer here
    int width = 0, height = 0;  ///< > 0: override the scene's image size
    bool cull_backfaces = false;
    bool perspective_correct = false;
    int samples = kDefaultRenderSamples; ///< --samples: anti-aliasing, per pixel edge
    std::uint64_t max_scene_mb = SceneReadOptions::kDefaultMaxFileBytes >> 20; ///< --max-scene-mb
};
int run_render(const RenderArgs& args);
/// --samples of render and demo: in [1, kMaxRenderSamples], else a UsageError.
int checked_samples(int samples);

/// `clshade figures -o DIR`
struct FiguresArgs {
    CommonOptions common;
    std::string output;               ///< directory, created if needed
    std::vector<std::string> only;    ///< figure files to render; empty: all
    int width = 0, height = 0;        ///< > 0: panel size
    bool quick = false;
    bool no_labels = false;
};
int run_figures(const FiguresArgs& args);

/// `clshade demo [-o DIR]`: the main job on the built-in default scene.
struct DemoArgs {
    CommonOptions common;
    std::string output = "out";
    int width = 960, height = 540;
    int samples = kDefaultRenderSamples; ///< --samples: anti-aliasing, per pixel edge
};
int run_demo(const DemoArgs& args);

/// `clshade info`
struct InfoArgs {
    CommonOptions common;
};
int run_info(const InfoArgs& args);

} // namespace clshade::cli
