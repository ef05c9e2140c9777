// clshade/batch.hpp - a batch of G-buffer files shaded into images: what `clshade
// shade` runs, and Python's shade_batch.
//
// A reader thread decodes the next frames while the calling thread shades and writes
// the current one: up to BatchOptions::read_ahead frames ahead, and fewer when their
// buffers would pass read_ahead_bytes together with the frame in flight (a header gives
// a frame's size before its buffers exist; one frame larger than that still runs,
// alone). While the kernel runs the reader pauses between strips of rows, so that its
// decoding threads leave the kernel its cores (unless read_during_kernel); with
// keep_channels one decode of each input gives the G-buffer and the channels kept. A
// stop request (BatchCallbacks::stop) ends the batch after the frame in flight, even
// when the reader is stuck in a read. A bad frame is recorded and the batch goes on
// (or stops, with fail_fast); outputs are written atomically, so a failed frame never
// replaces an existing file.
#pragma once
#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// One input G-buffer and its output image.
struct BatchFrame {
    std::size_t index = 0; ///< its place in the whole input list (reported; a shard keeps it)
    std::string input;
    std::string output;
    std::size_t scene = 0; ///< which of the batch's scenes shades it
};

/// A scene of the batch and the split outputs of the frames it shades (light indices
/// are into its own lights).
struct BatchScene {
    Scene scene;
    AovRequest aovs;
};

enum class FrameStatus { Pending, Ok, Failed, Skipped };
/// "pending", "ok", "failed", "skipped".
const char* to_string(FrameStatus s) noexcept;

/// What became of one frame.
struct FrameRecord {
    BatchFrame frame;
    FrameStatus status = FrameStatus::Pending;
    std::string error; ///< Failed: one line, naming the input (or the output)
    int width = 0, height = 0;
    std::size_t bad_pixels = 0;
    std::vector<GBufferIssue> issues;
    std::string layer;                    ///< the layer read
    std::vector<GBufferChannelUse> taken; ///< the channels read, and what for
    bool alpha = false;
    Positions positions = Positions::Stored;  ///< how the positions were read (with alpha)
    PositionRepair repair;                    ///< with alpha: positions estimated, left out
    std::vector<GBufferLossyChannels> lossy;  ///< data channels a lossy codec quantised (warned)
    double read_ms = 0, kernel_ms = 0, shade_ms = 0, write_ms = 0;
    ShadeStats stats; ///< Engine::shade's (shadow planes built and reused among them)
    double done_ms = 0; ///< since BatchOptions::started, when the frame was done
};

struct BatchOptions {
    ShadeOptions shade;      ///< every frame's shading; aovs come from the frame's BatchScene
    /// Every output (keep, view_layer and header are the frame's own: its kept channels
    /// with keep_channels, the view layer and header attributes its G-buffer was read
    /// from); the constructor validates it for every frame's output.
    OutputOptions output;
    GBufferReadOptions read; ///< material_count is the frame's scene's; the callbacks are the batch's
    bool keep_channels = false; ///< write the input's channels beside the result (EXR outputs)
    std::size_t read_ahead = 2; ///< frames decoded ahead at most (0: none)
    std::size_t read_ahead_bytes = std::size_t(1024) << 20; ///< G-buffers in memory together
    bool read_during_kernel = false; ///< the reader does not pause while the kernel runs
    bool fail_fast = false;          ///< stop at the first failed frame
    /// The origin of FrameRecord::done_ms; empty: when run() starts.
    std::optional<std::chrono::steady_clock::time_point> started;
};

/// Called on the thread that runs the batch; each may be empty.
struct BatchCallbacks {
    std::function<void(const DeviceInfo&)> engine_ready;   ///< before the first frame is shaded
    std::function<void(const FrameRecord&)> frame_started; ///< its G-buffer was read (or failed to be)
    std::function<void(const FrameRecord&)> frame_done;    ///< written, or failed
    std::function<void(const std::string&)> warning;       ///< bad pixels shaded as background, lossy data passes
    /// Polled between frames and every 50 ms while waiting for the reader: true stops
    /// the batch after the frame in flight (safe to back with a signal handler's flag).
    std::function<bool()> stop;
};

struct BatchResult {
    std::vector<FrameRecord> records; ///< one per frame, in order; none Pending
    std::size_t ok = 0, failed = 0, skipped = 0;
    std::size_t pixels = 0;  ///< of the frames written
    double kernel_ms = 0;    ///< summed over the frames
    bool device_failed = false; ///< the device failed: the frames after it were skipped
    bool stopped = false;       ///< a stop request, or fail_fast, ended the batch early
    /// The reader was stuck in a read and was left behind (detached): a process should
    /// then end with std::_Exit, not by unwinding what the thread may still touch.
    bool reader_stuck = false;
};

/// A batch: its frames, scenes and options, run once or more.
class Batch {
public:
    /// Throws ValidationError for a frame whose output is an input of the batch (the
    /// same file: device and inode) or another frame's output, whose scene index is out of range, a scene's
    /// AovRequest that does not fit its scene, or output options that do not fit a
    /// frame's output (validate(OutputOptions, path, layer names, keep_channels)).
    Batch(std::vector<BatchFrame> frames, std::vector<BatchScene> scenes, BatchOptions options);

    const std::vector<BatchFrame>& frames() const { return frames_; }
    const std::vector<BatchScene>& scenes() const { return scenes_; }
    const BatchOptions& options() const { return options_; }

    /// Shades every frame with `engine`. A DeviceError on a frame ends the batch
    /// (device_failed); other errors fail that frame only.
    BatchResult run(Engine& engine, const BatchCallbacks& callbacks = {}) const;
    /// As above with an engine made from `engine_options` while the first frames are
    /// read (its DeviceError propagates), without build tiers (EngineOptions::tiered is
    /// set false: each scene's first frame waits for its specialised program).
    BatchResult run(const EngineOptions& engine_options, const BatchCallbacks& callbacks = {}) const;

private:
    BatchResult run_with(Engine* engine, const EngineOptions* engine_options, const BatchCallbacks& callbacks) const;

    std::vector<BatchFrame> frames_;
    std::vector<BatchScene> scenes_;
    BatchOptions options_;
};

} // namespace clshade
