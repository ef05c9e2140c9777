// Internal to the shadow builder (src/engine/shadows/): its thread pool.
#pragma once
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace clshade::detail::shadow_build {

/// The threads a build may use: the machine's cores.
inline int hardware_threads() { return std::max(1, int(std::thread::hardware_concurrency())); }

/// Threads kept from build to build (starting one took about 0.2 ms in a VM here, 2%
/// of a fast build): run(n, threads, f) runs f(row, worker) for rows [0, n) on up to
/// `threads` threads, the caller's among them (worker 0; 1 thread: inline, nothing
/// woken), rows shared out as they come; worker in [0, threads) names the thread
/// running the row. The first exception a row throws is rethrown, once every row has
/// run or been given up.
class Workers {
public:
    Workers() = default;
    Workers(const Workers&) = delete;
    Workers& operator=(const Workers&) = delete;
    ~Workers() {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            stop_ = true;
        }
        wake_.notify_all();
        for (std::thread& t : pool_) t.join();
    }

    template <class F>
    void run(int n, int threads, F&& f) {
        threads = std::max(1, std::min(threads, n));
        failed_ = false;
        if (threads == 1) {
            for (int r = 0; r < n; ++r) f(r, 0);
            return;
        }
        std::atomic<int> next{0};
        std::exception_ptr error;
        std::mutex error_mutex;
        const std::function<void(int)> work = [&](int worker) {
            try {
                for (int r = next++; r < n && !failing(); r = next++) f(r, worker);
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (!error) error = std::current_exception();
                failed_ = true;
            }
        };
        while (int(pool_.size()) < threads - 1) {
            const int index = int(pool_.size()) + 1;
            pool_.emplace_back([this, index] { serve(index); });
        }
        {
            std::lock_guard<std::mutex> lock(mutex_);
            job_ = &work;
            helpers_ = threads - 1;
            running_ = threads - 1;
            ++round_;
        }
        wake_.notify_all();
        work(0);
        {
            std::unique_lock<std::mutex> lock(mutex_);
            done_.wait(lock, [&] { return running_ == 0; });
            job_ = nullptr;
        }
        if (error) std::rethrow_exception(error);
    }

    /// Whether a row of the run under way has thrown (a row waiting on another row can
    /// give up: the run rethrows that row's exception).
    bool failing() const { return failed_.load(std::memory_order_relaxed); }

private:
    void serve(int index) {
        std::uint64_t seen = 0;
        std::unique_lock<std::mutex> lock(mutex_);
        for (;;) {
            wake_.wait(lock, [&] { return stop_ || (round_ != seen && index <= helpers_); });
            if (stop_) return;
            seen = round_;
            const std::function<void(int)>* job = job_;
            lock.unlock();
            (*job)(index);
            lock.lock();
            if (--running_ == 0) done_.notify_one();
        }
    }

    std::vector<std::thread> pool_;
    std::mutex mutex_;
    std::condition_variable wake_, done_;
    const std::function<void(int)>* job_ = nullptr;
    std::uint64_t round_ = 0;
    int helpers_ = 0, running_ = 0;
    bool stop_ = false;
    std::atomic<bool> failed_{false};
};

} // namespace clshade::detail::shadow_build
