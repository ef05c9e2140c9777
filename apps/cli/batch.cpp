// `clshade shade`: deferred shading of a batch of G-buffer files.
//
// A reader thread decodes the next frames while this thread shades and writes the
// current one: up to --read-ahead frames ahead (default 2), and fewer when their
// buffers would pass --read-ahead-mb together with the frame in flight (a header gives
// a frame's size before its buffers exist; one frame larger than that still runs,
// alone). While the kernel runs the reader pauses between strips of rows, so that its
// decoding threads leave the kernel its cores (--read-during-kernel: it does not);
// with --keep-channels one decode of each input gives the G-buffer and the channels
// kept. The reader opens regular files only, and an interrupt stops the batch
// after the frame in flight even when the reader is stuck in a read. A bad frame is reported and the batch goes on (or stops,
// with --fail-fast); outputs are written atomically, so a failed frame never replaces
// an existing file.
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <mutex>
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
#include <clshade/output.hpp>
#include <clshade/scene_io.hpp>

#include "batch/bounded_queue.hpp"
#include "commands.hpp"
#include "outputs.hpp"
#include "progress.hpp"
#include "batch/kernel_gate.hpp"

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
    std::shared_ptr<const InputChannels> kept; ///< --keep-channels: the input as stored
    GBufferReadReport report;
    std::string error; ///< empty: read fine
    double read_ms = 0;
    std::size_t reserved = 0; ///< bytes of the reader's memory budget this frame holds
};

enum class Status { Pending, Ok, Failed, Skipped };

struct Record {
    Frame frame;
    Status status = Status::Pending;
    std::string error;
    int width = 0, height = 0;
    std::size_t bad_pixels = 0;
    std::vector<GBufferIssue> issues;
    std::string layer;                    ///< the layer read
    std::vector<GBufferChannelUse> taken; ///< the channels read, and what for
    bool alpha = false;
    double read_ms = 0, kernel_ms = 0, shade_ms = 0, write_ms = 0;
    double done_ms = 0; ///< since the command started, when the frame was done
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

/// Thrown from before_allocate when the batch stops while the reader waits for memory.
struct StopReading {};

/// Runs the reader thread. Its state is shared with the thread, so that a thread stuck
/// in a read that never returns (a hung network file system) can be left behind.
class Reader {
    struct State;

public:
    Reader(std::vector<Frame> frames, GBufferReadOptions options, std::size_t depth, std::size_t budget_bytes,
           bool keep_channels, bool pause_for_kernel)
        : state_(std::make_shared<State>(std::move(frames), depth, depth == 0 ? 0 : budget_bytes)) {
        state_->pause_for_kernel = pause_for_kernel;
        thread_ = std::thread([st = state_, options, keep_channels] { run(*st, options, keep_channels); });
    }

    /// While one of these lives, the reader pauses between strips (unless
    /// --read-during-kernel); it is made after the strip under way (a 1080p float strip
    /// of 64 rows decodes in about 15 ms), so the kernel runs alone.
    class KernelRunning {
    public:
        explicit KernelRunning(Reader& r) : st_(*r.state_) {
            if (st_.pause_for_kernel) st_.gate.close();
        }
        ~KernelRunning() {
            if (st_.pause_for_kernel) st_.gate.open();
        }
        KernelRunning(const KernelRunning&) = delete;
        KernelRunning& operator=(const KernelRunning&) = delete;

    private:
        State& st_;
    };
    ~Reader() { stop(std::chrono::seconds(2)); }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;

    /// The next frame; std::nullopt at the end, or as soon as the batch is interrupted.
    std::optional<Decoded> next() {
        bool gave_up = false;
        return state_->queue.pop_unless([] { return interrupted(); }, std::chrono::milliseconds(50), &gave_up);
    }
    /// The frame's memory may go to the frames after it.
    void done_with(Decoded& d) {
        state_->budget.release(d.reserved);
        d.reserved = 0;
    }
    /// Stops the reader and joins it, waiting at most `grace`. False: the thread is
    /// stuck in a read and was left behind (detached); the process must then end
    /// with std::_Exit, not by unwinding what the thread may still touch.
    bool stop(std::chrono::milliseconds grace) {
        if (!thread_.joinable()) return true;
        state_->stopping = true;
        state_->queue.close();
        state_->budget.stop();
        bool finished;
        {
            std::unique_lock<std::mutex> lock(state_->mutex);
            finished = state_->finished_cv.wait_for(lock, grace, [&] { return state_->finished; });
        }
        if (finished) thread_.join();
        else thread_.detach();
        return finished;
    }

private:
    struct State {
        State(std::vector<Frame> f, std::size_t depth, std::size_t budget_bytes)
            : frames(std::move(f)), queue(depth), budget(budget_bytes) {}
        const std::vector<Frame> frames;
        BoundedQueue<Decoded> queue;
        MemoryBudget budget;
        std::atomic<bool> stopping{false};
        std::mutex mutex;
        std::condition_variable finished_cv;
        bool finished = false;
        bool pause_for_kernel = true;
        detail::KernelGate gate;
    };

    static void run(State& st, GBufferReadOptions options, bool keep_channels) {
        for (std::size_t k = 0; k < st.frames.size() && !st.stopping; ++k) {
            Decoded d;
            d.slot = k;
            std::size_t reserved = 0;
            options.before_allocate = [&](int, int, std::size_t bytes) {
                st.gate.idle(); // waiting for memory takes no core: a kernel need not wait for it
                if (!st.budget.acquire(bytes) || !st.gate.pass(st.stopping)) throw StopReading{};
                reserved = bytes;
            };
            options.between_strips = [&] {
                if (!st.gate.pass(st.stopping)) throw StopReading{};
            };
            const auto t0 = Clock::now();
            try {
                // The whole read is work a kernel waits for (opening, the header, the last
                // chunk's check, allocating and clearing the planes, each strip), except
                // the waits at the gate and for memory.
                if (!st.gate.pass(st.stopping)) throw StopReading{};
                // With --keep-channels one decode gives both (each chunk decompressed once).
                d.gbuffer = read_gbuffer_exr(st.frames[k].input, options, &d.report, keep_channels ? &d.kept : nullptr);
            } catch (const StopReading&) {
                break;
            } catch (const std::bad_alloc&) {
                d.error = st.frames[k].input + ": out of memory";
            } catch (const std::exception& e) {
                d.error = e.what();
            }
            st.gate.idle();
            if (!d.error.empty()) d.gbuffer.reset(), d.kept.reset();
            if (!d.gbuffer && reserved) st.budget.release(reserved), reserved = 0;
            d.reserved = reserved;
            d.read_ms = ms_since(t0);
            if (!st.queue.push(std::move(d))) {
                st.budget.release(reserved);
                break;
            }
        }
        st.queue.close();
        std::lock_guard<std::mutex> lock(st.mutex);
        st.finished = true;
        st.finished_cv.notify_all();
    }

    std::shared_ptr<State> state_;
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
    if (!r.taken.empty()) {
        j["layer"] = r.layer;
        j["alpha"] = r.alpha;
        auto& ch = j["channels"] = nlohmann::ordered_json::object();
        for (const GBufferChannelUse& u : r.taken)
            ch[u.role] = {{"channel", u.channel}, {"part", u.part}, {"type", u.type}};
    }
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
    j["done_ms"] = r.done_ms;
    j["error"] = r.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(r.error);
    return j;
}

/// What every frame's shading and output take from the flags.
struct OutputPlan {
    ShadeOptions shade;
    OutputOptions output;
};

std::vector<std::string> split_list(const std::string& text) {
    std::vector<std::string> out;
    std::size_t at = 0;
    while (at <= text.size()) {
        const std::size_t comma = std::min(text.find(',', at), text.size());
        std::string item = text.substr(at, comma - at);
        while (!item.empty() && item.back() == ' ') item.pop_back();
        while (!item.empty() && item.front() == ' ') item.erase(0, 1);
        if (!item.empty()) out.push_back(item);
        at = comma + 1;
    }
    return out;
}

/// The output and AOV flags, checked against the outputs and the scene before anything
/// is shaded.
OutputPlan plan_output_options(const ShadeArgs& a, const ShadeOptions& base, const Scene& scene,
                               const std::vector<Frame>& frames) {
    OutputPlan p;
    p.shade = base; // --alpha and the common options
    try {
        p.output.compression = parse_compression(a.compression);
    } catch (const ValidationError& e) {
        throw UsageError("--compression: " + std::string(e.what()).substr(std::string("compression: ").size()));
    }
    p.output.half = a.half;
    p.output.exposure = a.exposure;
    if (!std::isfinite(a.exposure) || std::fabs(a.exposure) > 64)
        throw UsageError("--exposure: must be a number of stops in [-64, 64], got " + std::to_string(a.exposure));
    p.output.layer_name = a.layer_name;
    if (a.layer_name.empty() || a.layer_name.find_first_of(". \t") != std::string::npos)
        throw UsageError("--layer-name: must be a non-empty name without dots or spaces, got \"" + a.layer_name + "\"");
    AovRequest& aov = p.shade.aovs;
    bool lights = false;
    for (const std::string& item : split_list(a.aov)) {
        if (item == "ambient") aov.ambient = true;
        else if (item == "diffuse") aov.diffuse = true;
        else if (item == "specular") aov.specular = true;
        else if (item == "lights") lights = true;
        else throw UsageError("--aov: unknown split output \"" + item + "\" (expected ambient, diffuse, specular or lights)");
    }
    if (!a.aov_lights.empty() && !lights)
        throw UsageError("--aov-lights needs --aov lights");
    if (lights) {
        const std::vector<std::string> names = split_list(a.aov_lights);
        if (names.empty()) {
            for (std::size_t i = 0; i < scene.lights.size(); ++i)
                if (scene.lights[i].type != LightType::Ambient) aov.lights.push_back(i);
        }
        for (const std::string& n : names) {
            const std::optional<std::size_t> i = find_light(scene, n);
            if (!i) throw UsageError("--aov-lights: " + a.scene + " has no light named \"" + n + "\"");
            if (scene.lights[*i].type == LightType::Ambient)
                throw UsageError("--aov-lights: light \"" + n + "\" is ambient (its part is the ambient layer)");
            if (std::find(aov.lights.begin(), aov.lights.end(), *i) == aov.lights.end()) aov.lights.push_back(*i);
        }
    }
    // Half outputs: the kernel stores the layers as half already (the same file, half
    // the bytes written by the kernel; AovRequest::half).
    aov.half = a.half;
    const bool exr_only = a.keep_channels || aov.any() || a.half;
    for (const Frame& f : frames) {
        std::string ext = std::filesystem::path(f.output).extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (exr_only && ext != ".exr")
            throw UsageError(f.output + ": " +
                             std::string(a.keep_channels ? "--keep-channels" : aov.any() ? "--aov" : "--half") +
                             " needs an .exr output");
    }
    return p;
}

} // namespace

int run_shade(const ShadeArgs& a) {
    const auto t_start = Clock::now();
    // Everything that can be checked before shading is: options, outputs, the scene.
    ShadeOptions shade_options = a.common.shade_options(); // reported in --json
    shade_options.alpha = a.alpha == "composite" ? AlphaOutput::Composite : AlphaOutput::Premultiplied;
    const Shard shard = parse_shard(a.shard);
    const std::vector<Frame> all = plan_outputs(a.inputs, a.output, a.format);
    SceneReadOptions scene_options;
    scene_options.max_file_bytes = a.max_scene_mb << 20;
    const Scene scene = load_scene(a.scene, scene_options);
    const std::vector<Frame> frames = select_shard(all, shard);
    const OutputPlan plan = plan_output_options(a, shade_options, scene, frames);
    make_output_directories(frames, a.output);

    std::vector<Record> records(frames.size());
    for (std::size_t k = 0; k < frames.size(); ++k) records[k].frame = frames[k];

    // Temporaries that an earlier run killed mid-write left next to these outputs.
    std::vector<std::string> outputs;
    for (const Frame& f : frames) outputs.push_back(f.output);
    const std::size_t stale = remove_stale_temporaries(outputs);

    install_interrupt_handler();
    GBufferReadOptions read_options;
    read_options.material_count = scene.materials.size();
    read_options.lenient = a.lenient;
    read_options.layer = a.layer;
    read_options.max_pixels = a.max_pixels;
    read_options.max_side = a.max_side;
    // Starts reading while the device initialises.
    Reader reader(frames, read_options, a.read_ahead, std::size_t(a.read_ahead_mb) << 20, a.keep_channels,
                  !a.read_during_kernel);

    Engine engine(a.common.engine_options()); // DeviceError: exit 3 (main)
    Progress progress(frames.size(), Progress::choose(a.common.quiet));
    if (stale && !a.common.quiet)
        progress.warning("removed " + std::to_string(stale) + " stale temporary file(s) of an interrupted run");

    bool stopped = false, device_failed = false;
    while (!stopped && !interrupted()) {
        std::optional<Decoded> d = reader.next();
        if (!d) break;
        Record& r = records[d->slot];
        set_frame_in_flight(long(r.frame.index));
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
            r.layer = d->report.layer;
            r.taken = d->report.taken;
            r.alpha = g.has_alpha();
            if (r.bad_pixels)
                progress.warning(r.frame.input + ": " + std::to_string(r.bad_pixels) +
                                 " bad pixel(s) shaded as background (first: " +
                                 describe_issue(d->report.issues.front()) + ")");
            try {
                const auto t0 = Clock::now();
                Image image;
                OutputOptions out = plan.output;
                out.keep = std::move(d->kept);
                ShadeStats stats;
                ShadeOptions shade = plan.shade;
                shade.frame_id = d->slot + 1; // a G-buffer of its own: no compare of its points with the last
                {
                    const Reader::KernelRunning running(reader);
                    stats = engine.shade(g, scene, image, out.layers, shade);
                }
                r.shade_ms = ms_since(t0);
                r.kernel_ms = stats.kernel_ms;
                d->gbuffer.reset(); // free it before writing
                const auto t1 = Clock::now();
                write_image(r.frame.output, image, out);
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
        d->gbuffer.reset();
        d->kept.reset();
        reader.done_with(*d);
        set_frame_in_flight(-1);
        r.done_ms = ms_since(t_start);
        if (r.status == Status::Failed) progress.error(r.error);
        progress.frame_done(frame_line(r), r.status == Status::Failed);
        if ((r.status == Status::Failed && a.fail_fast) || device_failed || interrupted()) stopped = true;
    }
    // A reader stuck in a read is left behind after a grace period: the batch ends now.
    const bool reader_stuck = !reader.stop(std::chrono::seconds(2));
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
        // File names need not be UTF-8: invalid bytes become U+FFFD, the summary comes out.
        print_json(j);
        std::fflush(stdout);
    }
    const int code = device_failed ? kExitDevice
                     : interrupted() ? kExitInterrupted
                     : failed || skipped ? kExitFrameFailed
                                         : kExitOk;
    if (reader_stuck) {
        std::fflush(nullptr);
        std::_Exit(code);
    }
    return code;
}

} // namespace clshade::cli
