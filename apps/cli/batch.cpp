// `clshade shade`: deferred shading of a batch of G-buffer files.
//
// A reader thread decodes the next frames (a queue of two) while this thread shades
// and writes the current one. A bad frame is reported and the batch goes on (or stops,
// with --fail-fast); outputs are written atomically, so a failed frame never replaces
// an existing file.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include <clshade/engine.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include "bounded_queue.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "progress.hpp"

namespace clshade::cli {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// A frame as the reader thread hands it over.
struct Decoded {
    std::size_t slot = 0; ///< position in this shard's frame list
    std::optional<GBuffer> gbuffer;
    GBufferReadReport report;
    std::string error; ///< empty: read fine
    double read_ms = 0;
};

enum class Status { Pending, Ok, Failed, Skipped };

struct Record {
    Frame frame;
    Status status = Status::Pending;
    std::string error;
    int width = 0, height = 0;
    std::size_t bad_pixels = 0;
    std::vector<GBufferIssue> issues;
    double read_ms = 0, kernel_ms = 0, shade_ms = 0, write_ms = 0;
};

const char* to_string(Status s) {
    switch (s) {
    case Status::Ok: return "ok";
    case Status::Failed: return "failed";
    case Status::Skipped: return "skipped";
    case Status::Pending: break;
    }
    return "pending";
}

/// Runs the reader; on destruction (any exit path) stops it and joins.
class Reader {
public:
    Reader(const std::vector<Frame>& frames, GBufferReadOptions options)
        : queue_(2), thread_([this, &frames, options] { run(frames, options); }) {}
    ~Reader() { stop(); }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;

    std::optional<Decoded> next() { return queue_.pop(); }
    void stop() {
        stop_ = true;
        queue_.close();
        if (thread_.joinable()) thread_.join();
    }

private:
    void run(const std::vector<Frame>& frames, GBufferReadOptions options) {
        for (std::size_t k = 0; k < frames.size() && !stop_; ++k) {
            Decoded d;
            d.slot = k;
            const auto t0 = Clock::now();
            try {
                d.gbuffer = read_gbuffer_exr(frames[k].input, options, &d.report);
            } catch (const std::exception& e) {
                d.error = e.what();
                if (dynamic_cast<const std::bad_alloc*>(&e)) d.error = frames[k].input + ": out of memory";
            }
            d.read_ms = ms_since(t0);
            if (!queue_.push(std::move(d))) break;
        }
        queue_.close();
    }

    BoundedQueue<Decoded> queue_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

std::string describe_issue(const GBufferIssue& i) {
    return i.channel + " " + i.what + " at pixel (" + std::to_string(i.x) + ", " + std::to_string(i.y) + ")";
}

std::string frame_line(const Record& r) {
    char buf[96];
    std::snprintf(buf, sizeof buf, " (%dx%d, kernel %.2f ms, %.1f ms)", r.width, r.height, r.kernel_ms,
                  r.read_ms + r.shade_ms + r.write_ms);
    return r.frame.input + " -> " + r.frame.output + buf;
}

nlohmann::ordered_json record_json(const Record& r) {
    nlohmann::ordered_json j;
    j["index"] = r.frame.index;
    j["input"] = r.frame.input;
    j["output"] = r.frame.output;
    j["status"] = to_string(r.status);
    j["width"] = r.width;
    j["height"] = r.height;
    j["pixels"] = std::size_t(r.width) * std::size_t(r.height);
    j["bad_pixels"] = r.bad_pixels;
    if (!r.issues.empty()) {
        auto& list = j["bad_pixel_list"] = nlohmann::ordered_json::array();
        for (const GBufferIssue& i : r.issues)
            list.push_back({{"x", i.x}, {"y", i.y}, {"channel", i.channel}, {"what", i.what}});
    }
    j["read_ms"] = r.read_ms;
    j["kernel_ms"] = r.kernel_ms;
    j["shade_ms"] = r.shade_ms;
    j["write_ms"] = r.write_ms;
    j["total_ms"] = r.read_ms + r.shade_ms + r.write_ms;
    j["error"] = r.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(r.error);
    return j;
}

} // namespace

int run_shade(const ShadeArgs& a) {
    const auto t_start = Clock::now();
    // Everything that can be checked before shading is: options, outputs, the scene.
    const ShadeOptions shade_options = a.common.shade_options();
    const Shard shard = parse_shard(a.shard);
    const std::vector<Frame> all = plan_outputs(a.inputs, a.output, a.format);
    const Scene scene = load_scene(a.scene);
    const std::vector<Frame> frames = select_shard(all, shard);

    std::vector<Record> records(frames.size());
    for (std::size_t k = 0; k < frames.size(); ++k) records[k].frame = frames[k];

    install_interrupt_handler();
    GBufferReadOptions read_options;
    read_options.material_count = scene.materials.size();
    read_options.lenient = a.lenient;
    Reader reader(frames, read_options); // starts reading while the device initialises

    Engine engine(a.common.engine_options()); // DeviceError: exit 3 (main)
    Progress progress(frames.size(), Progress::choose(a.common.quiet));

    bool stopped = false, device_failed = false;
    while (!stopped) {
        std::optional<Decoded> d = reader.next();
        if (!d) break;
        Record& r = records[d->slot];
        r.read_ms = d->read_ms;
        if (!d->error.empty()) {
            r.status = Status::Failed;
            r.error = d->error;
        } else {
            const GBuffer& g = *d->gbuffer;
            r.width = g.width;
            r.height = g.height;
            r.bad_pixels = d->report.bad_pixels;
            r.issues = d->report.issues;
            if (r.bad_pixels)
                progress.warning(r.frame.input + ": " + std::to_string(r.bad_pixels) +
                                 " bad pixel(s) shaded as background (first: " +
                                 describe_issue(d->report.issues.front()) + ")");
            try {
                const auto t0 = Clock::now();
                ShadeStats stats;
                Image image = engine.shade(g, scene, shade_options, &stats);
                r.shade_ms = ms_since(t0);
                r.kernel_ms = stats.kernel_ms;
                d->gbuffer.reset(); // free it before writing
                const auto t1 = Clock::now();
                write_image(r.frame.output, image);
                r.write_ms = ms_since(t1);
                r.status = Status::Ok;
            } catch (const DeviceError& e) {
                r.status = Status::Failed;
                r.error = r.frame.input + ": " + e.what();
                device_failed = true; // the device is gone or cannot build: no point going on
            } catch (const IoError& e) {
                r.status = Status::Failed;
                r.error = e.what(); // names the output
            } catch (const std::exception& e) {
                r.status = Status::Failed;
                r.error = r.frame.input + ": " + e.what();
            }
        }
        if (r.status == Status::Failed) progress.error(r.error);
        progress.frame_done(frame_line(r), r.status == Status::Failed);
        if ((r.status == Status::Failed && a.fail_fast) || device_failed || interrupted()) stopped = true;
    }
    reader.stop();
    progress.finish();

    std::size_t ok = 0, failed = 0, skipped = 0, pixels = 0;
    double kernel_ms = 0;
    for (Record& r : records) {
        if (r.status == Status::Pending) r.status = Status::Skipped;
        ok += r.status == Status::Ok;
        failed += r.status == Status::Failed;
        skipped += r.status == Status::Skipped;
        if (r.status == Status::Ok) pixels += std::size_t(r.width) * std::size_t(r.height);
        kernel_ms += r.kernel_ms;
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();

    if (!a.common.quiet) {
        std::string line = (shard.count > 1 ? "shard " + a.shard + ": " : std::string()) + "shaded " +
                           std::to_string(ok) + " of " + std::to_string(frames.size()) + " frame(s)";
        std::string notes;
        if (failed) notes += std::to_string(failed) + " failed";
        if (skipped) notes += (notes.empty() ? "" : ", ") + std::to_string(skipped) + " skipped";
        if (!notes.empty()) line += " (" + notes + ")";
        char buf[96];
        std::snprintf(buf, sizeof buf, " in %s (%.1f frames/s) on %s", format_duration(wall_s).c_str(),
                      wall_s > 0 ? double(ok) / wall_s : 0.0, engine.device().name.c_str());
        std::fprintf(stderr, "clshade: %s%s\n", line.c_str(), buf);
    }
    if (a.common.json) {
        nlohmann::ordered_json j;
        j["command"] = "shade";
        j["scene"] = a.scene;
        j["device"] = engine.device().platform + " / " + engine.device().name;
        j["precision"] = to_string(shade_options.precision);
        j["kernel"] = shade_options.kernel == KernelKind::Generic ? "generic" : "specialised";
        j["cull"] = shade_options.cull;
        j["shard"] = {{"index", shard.index}, {"count", shard.count}};
        auto& list = j["frames"] = nlohmann::ordered_json::array();
        for (const Record& r : records) list.push_back(record_json(r));
        j["totals"] = {{"frames", frames.size()}, {"ok", ok},           {"failed", failed},
                       {"skipped", skipped},      {"pixels", pixels},   {"kernel_ms", kernel_ms},
                       {"total_ms", wall_s * 1e3}, {"frames_per_second", wall_s > 0 ? double(ok) / wall_s : 0.0}};
        std::printf("%s\n", j.dump(2).c_str());
        std::fflush(stdout);
    }
    if (device_failed) return kExitDevice;
    if (interrupted()) return kExitInterrupted;
    return failed || skipped ? kExitFrameFailed : kExitOk;
}

} // namespace clshade::cli
