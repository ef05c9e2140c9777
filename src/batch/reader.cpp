#include "batch/reader.hpp"

#include <new>

namespace clshade::detail {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Thrown from before_allocate when the batch stops while the reader waits for memory.
struct StopReading {};

} // namespace

Reader::Reader(std::vector<BatchFrame> frames, std::vector<std::size_t> material_counts, GBufferReadOptions options,
               std::size_t depth, std::size_t budget_bytes, bool keep_channels, bool pause_for_kernel)
    : state_(std::make_shared<State>(std::move(frames), std::move(material_counts), depth,
                                     depth == 0 ? 0 : budget_bytes)) {
    state_->pause_for_kernel = pause_for_kernel;
    thread_ = std::thread([st = state_, options, keep_channels] { run(*st, options, keep_channels); });
}

Reader::KernelRunning::KernelRunning(Reader& r) : st_(*r.state_) {
    if (st_.pause_for_kernel) st_.gate.close();
}

Reader::KernelRunning::~KernelRunning() {
    if (st_.pause_for_kernel) st_.gate.open();
}

std::optional<Decoded> Reader::next(const std::function<bool()>& stop) {
    bool gave_up = false;
    return state_->queue.pop_unless([&] { return stop && stop(); }, std::chrono::milliseconds(50), &gave_up);
}

void Reader::done_with(Decoded& d) {
    state_->budget.release(d.reserved);
    d.reserved = 0;
}

bool Reader::stop(std::chrono::milliseconds grace) {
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

void Reader::run(State& st, GBufferReadOptions options, bool keep_channels) {
    for (std::size_t k = 0; k < st.frames.size() && !st.stopping; ++k) {
        Decoded d;
        d.slot = k;
        std::size_t reserved = 0;
        options.material_count = st.material_counts[k];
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
            // With keep_channels one decode gives both (each chunk decompressed once).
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

} // namespace clshade::detail
