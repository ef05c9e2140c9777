// `clshade render`: rasterize a scene file's meshes and shade them at a frequency.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include <clshade/defaults.hpp>
#include <clshade/engine.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>
#include <clshade/render.hpp>
#include <clshade/scene_io.hpp>

#include "commands.hpp"

namespace clshade::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    return ext;
}

void check_output(const std::string& flag, const std::string& path, bool exr_only) {
    const std::string ext = lower_extension(path);
    if (exr_only ? ext != ".exr" : !output_format_of(path))
        throw UsageError(flag + " " + path + ": unsupported output format \"" + ext + "\" (use " +
                         (exr_only ? ".exr" : ".exr for linear float RGB, or a display format: " + output_extension_list(true)) +
                         ")");
    const fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw UsageError(flag + " " + path + ": output directory " + parent.string() + " does not exist");
}

/// The meshes' OBJ files are inputs too: neither output may be one (UsageError), and
/// the writers refuse them just before the rename.
void protect_obj_files(const RenderArgs& a, const MeshCache& meshes) {
    for (const std::string& obj : meshes.obj_files()) {
        for (const auto& [flag, path] : {std::pair<const char*, const std::string&>{"-o", a.output},
                                         std::pair<const char*, const std::string&>{"--gbuffer", a.gbuffer}})
            if (!path.empty() && file_identity(path) == file_identity(obj))
                throw UsageError(std::string(flag) + " " + path + ": would overwrite the OBJ file " + obj);
        protect_from_overwrite({obj});
    }
}

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// The outputs: writable, not the same file twice, none over the scene file (which
/// is then protected, by device and inode); the size flags in range.
void check_render_outputs(const RenderArgs& a) {
    if (a.output.empty()) throw UsageError("-o: an output image is required");
    check_output("-o", a.output, false);
    if (!a.gbuffer.empty()) check_output("--gbuffer", a.gbuffer, true);
    // No output over the scene file or over the other output (same device and inode).
    if (!a.gbuffer.empty() && file_identity(a.gbuffer) == file_identity(a.output))
        throw UsageError("--gbuffer " + a.gbuffer + ": the same file as -o " + a.output + " (one would replace the other)");
    if (!a.scene.empty())
        for (const auto& [flag, path] : {std::pair<const char*, const std::string&>{"-o", a.output},
                                         std::pair<const char*, const std::string&>{"--gbuffer", a.gbuffer}})
            if (!path.empty() && file_identity(path) == file_identity(a.scene))
                throw UsageError(std::string(flag) + " " + path + ": would overwrite the scene file " + a.scene);
    if (!a.scene.empty()) protect_from_overwrite({a.scene});
    for (const auto& [flag, v] : {std::pair<const char*, int>{"--width", a.width}, {"--height", a.height}})
        if (v < 0 || v > kMaxRenderSize)
            throw UsageError(std::string(flag) + ": must be in [1, " + std::to_string(kMaxRenderSize) + "], got " +
                             std::to_string(v));
}

/// --json: what was rendered and written, and the times.
void print_render_json(const RenderArgs& a, const RenderScene& rs, const RenderOptions& options,
                       const DeviceInfo& device, const ShadeStats& stats, double render_ms, double write_ms,
                       double total_ms, const std::string& error) {
    nlohmann::ordered_json j;
    j["command"] = "render";
    j["scene"] = a.scene.empty() ? nlohmann::ordered_json("(built-in)") : nlohmann::ordered_json(a.scene);
    j["device"] = device.platform + " / " + device.name;
    j["shading"] = to_string(options.frequency);
    j["samples"] = options.samples;
    j["precision"] = to_string(options.shade.precision);
    j["output"] = a.output;
    j["gbuffer"] = a.gbuffer.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(a.gbuffer);
    j["width"] = rs.width;
    j["height"] = rs.height;
    j["pixels"] = std::size_t(rs.width) * std::size_t(rs.height);
    j["meshes"] = rs.meshes.size();
    j["kernel_ms"] = stats.kernel_ms;
    j["tier"] = to_string(stats.tier);
    j["render_ms"] = render_ms;
    j["write_ms"] = write_ms;
    j["total_ms"] = total_ms;
    j["error"] = error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(error);
    print_json(j);
    std::fflush(stdout);
}

} // namespace

int checked_samples(int samples) {
    if (samples < 1 || samples > kMaxRenderSamples)
        throw UsageError("--samples: must be in [1, " + std::to_string(kMaxRenderSamples) + "], got " +
                         std::to_string(samples));
    return samples;
}

int run_render(const RenderArgs& a) {
    const auto t_start = Clock::now();
    RenderOptions options;
    options.shade = a.common.shade_options();
    options.frequency = parse_shading_frequency(a.shading);
    options.cull_backfaces = a.cull_backfaces;
    options.perspective_correct_colors = a.perspective_correct;
    options.samples = checked_samples(a.samples);
    check_render_outputs(a);
    // Without a scene file: the built-in scene (defaults.hpp), at its default size.
    SceneReadOptions scene_options{a.max_scene_mb << 20};
    scene_options.meshes = std::make_shared<MeshCache>();
    RenderScene rs = a.scene.empty() ? default_render_scene() : load_render_scene(a.scene, scene_options);
    protect_obj_files(a, *scene_options.meshes);
    if (a.width) rs.width = a.width;
    if (a.height) rs.height = a.height;

    Engine engine(a.common.engine_options());
    GBuffer gbuffer;
    const auto t0 = Clock::now();
    ShadeStats stats;
    const Image image = render(engine, rs, options, a.gbuffer.empty() ? nullptr : &gbuffer, &stats);
    const double render_ms = ms_since(t0);

    std::string error;
    const auto t1 = Clock::now();
    try {
        write_image(a.output, image);
        if (!a.gbuffer.empty()) write_gbuffer_exr(a.gbuffer, gbuffer);
    } catch (const IoError& e) {
        error = e.what();
        print_error(error);
    }
    const double write_ms = ms_since(t1);

    if (!a.common.quiet && error.empty())
        std::fprintf(stderr, "clshade: rendered %s (%dx%d, %zu meshes, %s shading) in %.1f ms on %s\n",
                     a.output.c_str(), rs.width, rs.height, rs.meshes.size(), to_string(options.frequency),
                     render_ms, engine.device().name.c_str());
    if (a.common.json)
        print_render_json(a, rs, options, engine.device(), stats, render_ms, write_ms, ms_since(t_start), error);
    return error.empty() ? kExitOk : kExitFrameFailed;
}

} // namespace clshade::cli
