// `clshade shade`: deferred shading of a batch of G-buffer files. The flags become
// BatchOptions, clshade::Batch (src/batch/) runs the frames, and this file prints the
// progress, the summary and --json.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <clshade/batch.hpp>
#include <clshade/engine.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>
#include <clshade/scene_io.hpp>

#include "commands.hpp"
#include "outputs.hpp"
#include "progress.hpp"

namespace clshade::cli {

namespace {

using Clock = std::chrono::steady_clock;

std::string frame_line(const FrameRecord& r) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (%dx%d, kernel %.2f ms, %.1f ms)", r.width, r.height, r.kernel_ms,
                  r.read_ms + r.shade_ms + r.write_ms);
    return r.frame.input + " -> " + r.frame.output + buf;
}

nlohmann::ordered_json record_json(const FrameRecord& r) {
    nlohmann::ordered_json j;
    j["index"] = r.frame.index;
    j["input"] = r.frame.input;
    j["output"] = r.frame.output;
    j["status"] = to_string(r.status);
    j["width"] = r.width;
    j["height"] = r.height;
    j["pixels"] = std::size_t(r.width) * std::size_t(r.height);
    j["bad_pixels"] = r.bad_pixels;
    if (!r.taken.empty()) {
        j["layer"] = r.layer;
        j["alpha"] = r.alpha;
        auto& ch = j["channels"] = nlohmann::ordered_json::object();
        for (const GBufferChannelUse& u : r.taken)
            ch[u.role] = {{"channel", u.channel}, {"part", u.part}, {"type", u.type}};
        if (r.alpha)
            j["positions"] = {{"mode", to_string(r.positions)}, {"estimated", r.repair.estimated},
                              {"left_out", r.repair.left_out}};
        auto& lossy = j["lossy"] = nlohmann::ordered_json::array();
        for (const GBufferLossyChannels& l : r.lossy)
            lossy.push_back({{"codec", l.codec}, {"part", l.part}, {"channels", l.channels},
                             {"warning", l.warning(r.frame.input)}});
    }
    if (!r.issues.empty()) {
        auto& list = j["bad_pixel_list"] = nlohmann::ordered_json::array();
        for (const GBufferIssue& i : r.issues)
            list.push_back({{"x", i.x}, {"y", i.y}, {"channel", i.channel}, {"what", i.what}});
    }
    j["read_ms"] = r.read_ms;
    j["kernel_ms"] = r.kernel_ms;
    if (r.status == FrameStatus::Ok) j["tier"] = to_string(r.stats.tier);
    j["shade_ms"] = r.shade_ms;
    j["write_ms"] = r.write_ms;
    j["total_ms"] = r.read_ms + r.shade_ms + r.write_ms;
    j["done_ms"] = r.done_ms;
    j["error"] = r.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(r.error);
    return j;
}

/// What every frame's shading and output take from the flags, and the batch's scenes
/// with their split outputs.
struct OutputPlan {
    ShadeOptions shade;
    OutputOptions output;
    std::vector<BatchScene> scenes;
};

/// The output and AOV flags, checked against every scene of the shot (the outputs:
/// Batch's constructor, with validate(OutputOptions, ...)) before anything is shaded.
OutputPlan plan_output_options(const ShadeArgs& a, const ShadeOptions& base, ShotScenes& shot, const std::string& output) {
    OutputPlan p;
    p.shade = base; // --alpha and the common options
    const OutputFormat* format = output_format_of(output); // every frame's output has one extension
    try {
        if (format && format->name == "tiff") p.output.tiff_compression = a.compression;
        else if (!a.compression.empty()) p.output.compression = parse_compression(a.compression);
    } catch (const ValidationError& e) {
        throw UsageError("--compression: " + std::string(e.what()).substr(std::string("compression: ").size()));
    }
    p.output.half = a.half;
    p.output.exposure = a.exposure;
    p.output.bits = a.bits;
    p.output.quality = a.quality;
    p.output.ocio_config = a.ocio_config;
    p.output.display = a.display;
    p.output.view = a.view;
    p.output.look = a.look;
    p.output.input_space = a.input_space;
    p.output.layer_name = a.layer_name;
    if (!a.layer_model.empty()) p.output.layer_model = parse_layer_model(a.layer_model);
    p.output.lossy_data = a.lossy_data;
    const std::vector<std::string> items = split_list(a.aov), names = split_list(a.aov_lights);
    for (std::size_t s = 0; s < shot.scenes.size(); ++s) {
        // Messages name the scene file (the first frame's that has this scene).
        const std::size_t k = std::size_t(std::find(shot.of_frame.begin(), shot.of_frame.end(), s) - shot.of_frame.begin());
        AovRequest aov = as_flag(parse_aov_request, items, a.aov_lights.empty() ? nullptr : &names, shot.scenes[s],
                                 k < shot.files.size() ? shot.files[k] : a.scene);
        // Half outputs: the kernel stores the layers as half already (the same file, half
        // the bytes written by the kernel; AovRequest::half).
        aov.half = a.half;
        p.scenes.push_back({std::move(shot.scenes[s]), aov});
    }
    return p;
}

/// Each frame's scene: the --scene file, or with a `#` run the file of the frame's own
/// number (from the input's name, as for -o); all read and checked before shading.
/// `obj_files`: every OBJ file the scenes read (no output may replace one).
ShotScenes load_scenes(const ShadeArgs& a, std::vector<Frame>& frames, std::vector<std::string>& obj_files) {
    SceneReadOptions scene_options;
    scene_options.max_file_bytes = a.max_scene_mb << 20;
    scene_options.meshes = std::make_shared<MeshCache>();
    std::vector<std::string> numbers;
    for (const Frame& f : frames) {
        numbers.push_back(frame_number(f.input));
        if (is_frame_pattern(a.scene) && numbers.back().empty())
            throw UsageError("--scene " + a.scene + ": " + f.input +
                             " has no frame number (digits) in its file name for the pattern's #");
    }
    ShotScenes shot = load_shot_scenes(a.scene, numbers, scene_options);
    for (std::size_t k = 0; k < frames.size(); ++k) frames[k].scene = shot.of_frame[k];
    obj_files.assign(scene_options.meshes->obj_files().begin(), scene_options.meshes->obj_files().end());
    return shot;
}

/// Removes the temporaries that an earlier run killed mid-write left next to the
/// outputs (returns how many), and protects every input from being replaced.
std::size_t prepare_outputs(const ShadeArgs& a, const std::vector<Frame>& frames, const ShotScenes& shot,
                            const std::vector<std::string>& obj_files) {
    // Temporaries that an earlier run killed mid-write left next to these outputs.
    std::vector<std::string> outputs;
    for (const Frame& f : frames) outputs.push_back(f.output);
    const std::size_t stale = remove_stale_temporaries(outputs);

    // The inputs and the scene, by device and inode: checked again just before each
    // rename (a link or mount changed since planning cannot make an output replace one).
    std::vector<std::string> protect = a.inputs;
    protect.push_back(a.scene);
    protect.insert(protect.end(), shot.files.begin(), shot.files.end());
    protect.insert(protect.end(), obj_files.begin(), obj_files.end());
    protect_from_overwrite(protect);
    return stale;
}

/// The batch's options from the flags and the output plan.
BatchOptions batch_options(const ShadeArgs& a, const OutputPlan& plan, Clock::time_point t_start) {
    BatchOptions options;
    options.shade = plan.shade;
    options.output = plan.output;
    options.read.lenient = a.lenient;
    options.read.layer = a.layer;
    options.read.positions = parse_positions(a.positions);
    options.read.max_pixels = a.max_pixels;
    options.read.max_side = a.max_side;
    options.keep_channels = a.keep_channels;
    options.read_ahead = a.read_ahead;
    options.read_ahead_bytes = std::size_t(a.read_ahead_mb) << 20;
    options.read_during_kernel = a.read_during_kernel;
    options.fail_fast = a.fail_fast;
    options.started = t_start;
    return options;
}

/// The summary line on stderr: frames shaded, failed and skipped, the rate, the device.
void print_summary(const ShadeArgs& a, const Shard& shard, const BatchResult& result, std::size_t frames,
                   double wall_s, const DeviceInfo& device) {
    const std::size_t ok = result.ok, failed = result.failed, skipped = result.skipped;
    std::string line = (shard.count > 1 ? "shard " + a.shard + ": " : std::string()) + "shaded " +
                       std::to_string(ok) + " of " + std::to_string(frames) + " frame(s)";
    std::string notes;
    if (failed) notes += std::to_string(failed) + " failed";
    if (skipped) notes += (notes.empty() ? "" : ", ") + std::to_string(skipped) + " skipped";
    if (!notes.empty()) line += " (" + notes + ")";
    char buf[96];
    std::snprintf(buf, sizeof buf, " in %s (%.1f frames/s) on %s", format_duration(wall_s).c_str(),
                  wall_s > 0 ? double(ok) / wall_s : 0.0, device.name.c_str());
    std::fprintf(stderr, "clshade: %s%s\n", line.c_str(), buf);
}

/// --json: the options, every frame's record and the totals on stdout.
void print_json_summary(const ShadeArgs& a, const Shard& shard, const ShadeOptions& shade_options,
                        const BatchResult& result, std::size_t frames, double wall_s, const DeviceInfo& device) {
    const std::size_t ok = result.ok, failed = result.failed, skipped = result.skipped;
    nlohmann::ordered_json j;
    j["command"] = "shade";
    j["scene"] = a.scene;
    j["device"] = device.platform + " / " + device.name;
    j["precision"] = to_string(shade_options.precision);
    j["kernel"] = shade_options.kernel == KernelKind::Generic ? "generic" : "specialised";
    j["cull"] = shade_options.cull;
    j["shard"] = {{"index", shard.index}, {"count", shard.count}};
    auto& list = j["frames"] = nlohmann::ordered_json::array();
    for (const FrameRecord& r : result.records) list.push_back(record_json(r));
    j["totals"] = {{"frames", frames},         {"ok", ok},
                   {"failed", failed},         {"skipped", skipped},
                   {"pixels", result.pixels},  {"kernel_ms", result.kernel_ms},
                   {"total_ms", wall_s * 1e3}, {"frames_per_second", wall_s > 0 ? double(ok) / wall_s : 0.0}};
    // File names need not be UTF-8: invalid bytes become U+FFFD, the summary comes out.
    print_json(j);
    std::fflush(stdout);
}

} // namespace

int run_shade(const ShadeArgs& a) {
    const auto t_start = Clock::now();
    // Everything that can be checked before shading is: options, outputs, the scene.
    ShadeOptions shade_options = a.common.shade_options(); // reported in --json
    shade_options.alpha = as_flag(parse_alpha_output, a.alpha);
    const Shard shard = parse_shard(a.shard);
    const std::vector<Frame> all = plan_outputs(a.inputs, a.output, a.format, a.scene);
    std::vector<Frame> frames = select_shard(all, shard);
    std::vector<std::string> obj_files;
    ShotScenes shot = load_scenes(a, frames, obj_files);
    // Per-frame scene files (a `#` pattern) and the occluders' OBJ files are inputs too:
    // no output may replace one.
    refuse_overwrite(frames, shot.files, "scene file");
    refuse_overwrite(frames, obj_files, "OBJ file");
    OutputPlan plan = plan_output_options(a, shade_options, shot, all.front().output);

    const std::size_t stale = prepare_outputs(a, frames, shot, obj_files);

    install_interrupt_handler(a.common.json);
    const BatchOptions options = batch_options(a, plan, t_start);
    const Batch batch(frames, std::move(plan.scenes), options); // checks every output's options
    make_output_directories(frames, a.output);

    std::optional<Progress> progress;
    BatchCallbacks callbacks;
    callbacks.stop = [] { return interrupted(); };
    callbacks.frame_started = [](const FrameRecord& r) { set_frame_in_flight(long(r.frame.index)); };
    callbacks.warning = [&](const std::string& message) { progress->warning(message); };
    callbacks.frame_done = [&](const FrameRecord& r) {
        set_frame_in_flight(-1);
        if (r.status == FrameStatus::Failed) progress->error(r.error);
        progress->frame_done(frame_line(r), r.status == FrameStatus::Failed);
    };
    // The engine is made while the reader starts on the first frames; the progress
    // (and the note on stale temporaries) comes once it is (DeviceError: exit 3, main).
    EngineOptions engine_options = a.common.engine_options();
    DeviceInfo device;
    callbacks.engine_ready = [&](const DeviceInfo& d) {
        device = d;
        progress.emplace(frames.size(), Progress::choose(a.common.quiet));
        if (stale && !a.common.quiet)
            progress->warning("removed " + std::to_string(stale) + " stale temporary file(s) of an interrupted run");
    };
    BatchResult result = batch.run(engine_options, callbacks);
    progress->finish();
    const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (!a.common.quiet) print_summary(a, shard, result, frames.size(), wall_s, device);
    if (a.common.json) print_json_summary(a, shard, shade_options, result, frames.size(), wall_s, device);
    const int code = result.device_failed               ? kExitDevice
                     : interrupted()                    ? kExitInterrupted
                     : result.failed || result.skipped  ? kExitFrameFailed
                                                        : kExitOk;
    if (result.reader_stuck) {
        std::fflush(nullptr);
        std::_Exit(code);
    }
    return code;
}

} // namespace clshade::cli
