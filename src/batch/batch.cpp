// clshade::Batch: the shading loop on the calling thread, fed by the reader thread
// (reader.cpp).
#include <clshade/batch.hpp>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <clshade/error.hpp>

#include "batch/frame_files.hpp"
#include "batch/reader.hpp"

namespace clshade {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string describe_issue(const GBufferIssue& i) {
    return i.channel + " " + i.what + " at pixel (" + std::to_string(i.x) + ", " + std::to_string(i.y) + ")";
}

/// The G-buffer's report in its record.
void take_report(FrameRecord& r, const GBuffer& g, const GBufferReadReport& report) {
    r.width = g.width;
    r.height = g.height;
    r.bad_pixels = report.bad_pixels;
    r.issues = report.issues;
    r.layer = report.layer;
    r.taken = report.taken;
    r.alpha = g.has_alpha();
    r.positions = report.positions;
    r.repair = report.repair;
    r.lossy = report.lossy;
}

/// The warnings of a frame read fine: lossy channels, bad pixels shaded as background.
void warn_about_input(const FrameRecord& r, const GBufferReadReport& report, const BatchCallbacks& cb) {
    if (cb.warning)
        for (const GBufferLossyChannels& l : r.lossy) cb.warning(l.warning(r.frame.input));
    if (r.bad_pixels && cb.warning)
        cb.warning(r.frame.input + ": " + std::to_string(r.bad_pixels) +
                   " bad pixel(s) shaded as background (first: " + describe_issue(report.issues.front()) +
                   ")");
}

/// Shades the decoded frame `d` with `scene` and writes its output; the outcome (and
/// timings) go into `r`. `device_failed`: set when the device is gone or cannot build.
void shade_and_write(Engine& engine, detail::Reader& reader, detail::Decoded& d, const BatchScene& scene,
                     const BatchOptions& options, FrameRecord& r, bool& device_failed) {
    const GBuffer& g = *d.gbuffer;
    try {
        const auto t0 = Clock::now();
        Image image;
        OutputOptions out = options.output;
        out.keep = std::move(d.kept);
        out.view_layer = d.report.layer; // the result's passes go beside the G-buffer's
        out.header = d.report.header;    // frame, camera, renderer metadata
        validate(out, r.frame.output, aov_layer_names(scene.scene, scene.aovs), options.keep_channels);
        ShadeStats stats;
        ShadeOptions shade = options.shade;
        shade.aovs = scene.aovs;
        // No id: the shadow planes compare this frame's points with the last
        // frame's, so a still camera's frames keep the planes of lights that did
        // not move (a moving camera's differ at once: the compare stops there).
        shade.frame_id = 0;
        {
            const detail::Reader::KernelRunning running(reader);
            stats = engine.shade(g, scene.scene, image, out.layers, shade);
        }
        r.shade_ms = ms_since(t0);
        r.kernel_ms = stats.kernel_ms;
        r.stats = stats;
        d.gbuffer.reset(); // free it before writing
        const auto t1 = Clock::now();
        write_image(r.frame.output, image, out);
        r.write_ms = ms_since(t1);
        r.status = FrameStatus::Ok;
    } catch (const DeviceError& e) {
        r.status = FrameStatus::Failed;
        r.error = r.frame.input + ": " + e.what();
        device_failed = true; // the device is gone or cannot build: no point going on
    } catch (const IoError& e) {
        r.status = FrameStatus::Failed;
        r.error = e.what(); // names the output
    } catch (const std::exception& e) {
        r.status = FrameStatus::Failed;
        r.error = r.frame.input + ": " + e.what();
    }
}

/// Frames never begun are skipped; the totals over every record.
void count_totals(BatchResult& result) {
    for (FrameRecord& r : result.records) {
        if (r.status == FrameStatus::Pending) r.status = FrameStatus::Skipped;
        result.ok += r.status == FrameStatus::Ok;
        result.failed += r.status == FrameStatus::Failed;
        result.skipped += r.status == FrameStatus::Skipped;
        if (r.status == FrameStatus::Ok) result.pixels += std::size_t(r.width) * std::size_t(r.height);
        result.kernel_ms += r.kernel_ms;
    }
}

} // namespace

const char* to_string(FrameStatus s) noexcept {
    switch (s) {
    case FrameStatus::Ok: return "ok";
    case FrameStatus::Failed: return "failed";
    case FrameStatus::Skipped: return "skipped";
    case FrameStatus::Pending: break;
    }
    return "pending";
}

Batch::Batch(std::vector<BatchFrame> frames, std::vector<BatchScene> scenes, BatchOptions options)
    : frames_(std::move(frames)), scenes_(std::move(scenes)), options_(std::move(options)) {
    for (std::size_t k = 0; k < frames_.size(); ++k)
        if (frames_[k].scene >= scenes_.size())
            throw ValidationError("frames[" + std::to_string(k) + "].scene",
                                  "scene " + std::to_string(frames_[k].scene) + " is out of range (the batch has " +
                                      std::to_string(scenes_.size()) + " scene(s))");
    detail::check_frame_files(frames_);
    for (const BatchScene& s : scenes_) validate(s.aovs, s.scene);
    // Every output's options, before anything is shaded (a frame's own input is checked
    // again, with its channels, before its kernel runs).
    std::vector<std::vector<std::string>> layers;
    for (const BatchScene& s : scenes_) layers.push_back(aov_layer_names(s.scene, s.aovs));
    for (const BatchFrame& f : frames_) validate(options_.output, f.output, layers[f.scene], options_.keep_channels);
}

BatchResult Batch::run(Engine& engine, const BatchCallbacks& callbacks) const {
    return run_with(&engine, nullptr, callbacks);
}

BatchResult Batch::run(const EngineOptions& engine_options, const BatchCallbacks& callbacks) const {
    // Without build tiers: a batch gains nothing overall from shading its first frames
    // with the general program while the specialised one builds beside them
    // (bench_shots --tiers), and its engine would join a general build it never uses.
    EngineOptions o = engine_options;
    o.tiered = false;
    return run_with(nullptr, &o, callbacks);
}

BatchResult Batch::run_with(Engine* given, const EngineOptions* engine_options, const BatchCallbacks& cb) const {
    const Clock::time_point t_start = options_.started ? *options_.started : Clock::now();
    auto stop_requested = [&] { return cb.stop && cb.stop(); };
    BatchResult result;
    result.records.resize(frames_.size());
    for (std::size_t k = 0; k < frames_.size(); ++k) result.records[k].frame = frames_[k];

    std::vector<std::size_t> material_counts;
    for (const BatchFrame& f : frames_) material_counts.push_back(scenes_[f.scene].scene.materials.size());
    // Starts reading while the device initialises.
    detail::Reader reader(frames_, std::move(material_counts), options_.read, options_.read_ahead,
                          options_.read_ahead_bytes, options_.keep_channels, !options_.read_during_kernel);
    std::optional<Engine> own;
    if (!given) own.emplace(*engine_options); // DeviceError: to the caller (the reader stops)
    Engine& engine = given ? *given : *own;
    if (cb.engine_ready) cb.engine_ready(engine.device());

    bool stopped = false;
    while (!stopped && !stop_requested()) {
        std::optional<detail::Decoded> d = reader.next(cb.stop);
        if (!d) break;
        FrameRecord& r = result.records[d->slot];
        const BatchScene& scene = scenes_[r.frame.scene];
        r.read_ms = d->read_ms;
        if (cb.frame_started) cb.frame_started(r);
        if (!d->error.empty()) {
            r.status = FrameStatus::Failed;
            r.error = d->error;
        } else {
            take_report(r, *d->gbuffer, d->report);
            warn_about_input(r, d->report, cb);
            shade_and_write(engine, reader, *d, scene, options_, r, result.device_failed);
        }
        d->gbuffer.reset();
        d->kept.reset();
        reader.done_with(*d);
        r.done_ms = ms_since(t_start);
        if (cb.frame_done) cb.frame_done(r);
        if ((r.status == FrameStatus::Failed && options_.fail_fast) || result.device_failed || stop_requested())
            stopped = true;
    }
    // A reader stuck in a read is left behind after a grace period: the batch ends now.
    result.reader_stuck = !reader.stop(std::chrono::seconds(2));
    result.stopped = stopped || stop_requested();

    count_totals(result);
    return result;
}

} // namespace clshade
