// kernel_gate.hpp - keeps a reader thread's decoding off the cores while a kernel runs.
//
// The reader calls pass() before a frame's read and before each strip of rows
// (GBufferReadOptions::between_strips), and idle() when the frame is read or while it
// waits for something that takes no core; the shading thread closes the gate before its
// kernel and opens it after. close() waits for the work under way (a strip, or opening
// a file and allocating its planes), so the kernel runs alone. Used by clshade::Batch
// (src/batch/batch.cpp). Internal: not installed.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>

namespace clshade::detail {

class KernelGate {
public:
    /// From the return on, no strip is decoded until open(). Waits for the strip under
    /// way, at most `max_wait` (a read stuck on a hung file system must not stop the
    /// batch); true when the reader is paused.
    bool close(std::chrono::milliseconds max_wait = std::chrono::milliseconds(2000)) {
        std::unique_lock<std::mutex> lock(mutex_);
        closed_ = true;
        return idle_cv_.wait_for(lock, max_wait, [&] { return !in_strip_; });
    }
    void open() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            closed_ = false;
        }
        cv_.notify_all();
    }
    /// The reader, before a frame and before each strip: what it did since the last
    /// call is done; waits while closed.
    /// False when `stopping` was set meanwhile (no strip is then under way).
    bool pass(const std::atomic<bool>& stopping) {
        std::unique_lock<std::mutex> lock(mutex_);
        in_strip_ = false;
        idle_cv_.notify_all();
        while (closed_ && !stopping) cv_.wait_for(lock, std::chrono::milliseconds(50));
        in_strip_ = !stopping;
        return !stopping;
    }
    bool pass() {
        static const std::atomic<bool> never{false};
        return pass(never);
    }
    /// The reader has read its frame (or given up on it), or waits for memory.
    void idle() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            in_strip_ = false;
        }
        idle_cv_.notify_all();
    }

private:
    std::mutex mutex_;
    std::condition_variable cv_, idle_cv_;
    bool closed_ = false;
    bool in_strip_ = false;
};

} // namespace clshade::detail
