// reader.hpp - the batch's reader thread: decodes the frames ahead of the shading loop,
// within a memory budget, pausing at the kernel gate. Internal: not installed.
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <clshade/batch.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "batch/bounded_queue.hpp"
#include "batch/kernel_gate.hpp"

namespace clshade::detail {

/// A frame as the reader thread hands it over.
struct Decoded {
    std::size_t slot = 0; ///< position in the batch's frame list
    std::optional<GBuffer> gbuffer;
    std::shared_ptr<const InputChannels> kept; ///< keep_channels: the input as stored
    GBufferReadReport report;
    std::string error; ///< empty: read fine
    double read_ms = 0;
    std::size_t reserved = 0; ///< bytes of the reader's memory budget this frame holds
};

/// Runs the reader thread. Its state is shared with the thread, so that a thread stuck
/// in a read that never returns (a hung network file system) can be left behind.
class Reader {
    struct State;

public:
    /// `material_counts[k]`: the material count of frame k's scene.
    Reader(std::vector<BatchFrame> frames, std::vector<std::size_t> material_counts, GBufferReadOptions options,
           std::size_t depth, std::size_t budget_bytes, bool keep_channels, bool pause_for_kernel);

    /// While one of these lives, the reader pauses between strips (unless it reads
    /// during kernels); it is made after the strip under way (a 1080p float strip of 64
    /// rows decodes in about 15 ms), so the kernel runs alone.
    class KernelRunning {
    public:
        explicit KernelRunning(Reader& r);
        ~KernelRunning();
        KernelRunning(const KernelRunning&) = delete;
        KernelRunning& operator=(const KernelRunning&) = delete;

    private:
        State& st_;
    };
    ~Reader() { stop(std::chrono::seconds(2)); }
    Reader(const Reader&) = delete;
    Reader& operator=(const Reader&) = delete;

    /// The next frame; std::nullopt at the end, or as soon as `stop()` is true (polled
    /// every 50 ms; may be empty).
    std::optional<Decoded> next(const std::function<bool()>& stop);
    /// The frame's memory may go to the frames after it.
    void done_with(Decoded& d);
    /// Stops the reader and joins it, waiting at most `grace`. False: the thread is
    /// stuck in a read and was left behind (detached); the process must then end
    /// with std::_Exit, not by unwinding what the thread may still touch.
    bool stop(std::chrono::milliseconds grace);

private:
    struct State {
        State(std::vector<BatchFrame> f, std::vector<std::size_t> m, std::size_t depth, std::size_t budget_bytes)
            : frames(std::move(f)), material_counts(std::move(m)), queue(depth), budget(budget_bytes) {}
        const std::vector<BatchFrame> frames;
        const std::vector<std::size_t> material_counts;
        BoundedQueue<Decoded> queue;
        MemoryBudget budget;
        std::atomic<bool> stopping{false};
        std::mutex mutex;
        std::condition_variable finished_cv;
        bool finished = false;
        bool pause_for_kernel = true;
        KernelGate gate;
    };

    static void run(State& st, GBufferReadOptions options, bool keep_channels);

    std::shared_ptr<State> state_;
    std::thread thread_;
};

} // namespace clshade::detail
