// Internal: the library's one thread pool, oneTBB's (the process's, shared with Embree
// and OpenImageIO, which load it too). Host work that splits over threads goes through
// these two calls; how the work is split is fixed by the caller's arguments, never by
// the scheduling, so every result is the same for any number of threads.
#pragma once
#include <algorithm>
#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace clshade::detail {

/// The threads the pool runs at most (the process's oneTBB concurrency).
inline int pool_threads() { return std::max(1, tbb::this_task_arena::max_concurrency()); }

/// Runs f(i) for every i in [0, tasks), each a task of its own, on the pool (at most
/// `tasks` at once; the caller takes part); the tasks must not wait for each other. An
/// exception from f cancels the tasks not yet started and is rethrown once all running
/// ones have returned.
template <class F>
void parallel_tasks(int tasks, const F& f) {
    if (tasks <= 1) {
        if (tasks == 1) f(0);
        return;
    }
    tbb::parallel_for(
        tbb::blocked_range<int>(0, tasks, 1),
        [&](const tbb::blocked_range<int>& r) {
            for (int i = r.begin(); i != r.end(); ++i) f(i);
        },
        tbb::simple_partitioner());
}

/// f(begin, end) over [0, n) in `parts` contiguous blocks of (nearly) equal size, the
/// blocks as parallel_tasks.
template <class F>
void parallel_blocks(std::size_t n, int parts, const F& f) {
    const int p = int(std::min<std::size_t>(std::size_t(std::max(parts, 1)), std::max<std::size_t>(n, 1)));
    parallel_tasks(p, [&](int i) {
        const std::size_t lo = n * std::size_t(i) / std::size_t(p), hi = n * std::size_t(i + 1) / std::size_t(p);
        if (lo < hi) f(lo, hi);
    });
}

} // namespace clshade::detail
