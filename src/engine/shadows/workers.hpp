// Internal to the shadow builder (src/engine/shadows/): its workers, on the library's
// one thread pool (util/parallel.hpp).
#pragma once
#include <algorithm>
#include <atomic>

#include "util/parallel.hpp"

namespace clshade::detail::shadow_build {

/// The threads a build may use: the pool's.
inline int hardware_threads() { return pool_threads(); }

/// run(n, threads, f) runs f(row, worker) for rows [0, n) on up to `threads` workers,
/// the caller's thread among them (1: inline), rows handed out in order as workers ask
/// for them; worker in [0, threads) names the worker running the row (one at a time
/// each, so per-worker scratch needs no lock). A row may wait for an earlier row: every
/// row handed out is being run, so the earliest unfinished one always makes progress.
/// The first exception a row throws is rethrown once every running row has returned;
/// failing() tells a waiting row to give up.
class Workers {
public:
    template <class F>
    void run(int n, int threads, F&& f) {
        threads = std::max(1, std::min(threads, n));
        failed_ = false;
        if (threads == 1) {
            for (int r = 0; r < n; ++r) f(r, 0);
            return;
        }
        std::atomic<int> next{0};
        parallel_tasks(threads, [&](int worker) {
            try {
                for (int r = next++; r < n && !failing(); r = next++) f(r, worker);
            } catch (...) {
                failed_ = true;
                throw;
            }
        });
    }

    /// Whether a row of the run under way has thrown (a row waiting on another row can
    /// give up: the run rethrows that row's exception).
    bool failing() const { return failed_.load(std::memory_order_relaxed); }

private:
    std::atomic<bool> failed_{false};
};

} // namespace clshade::detail::shadow_build
