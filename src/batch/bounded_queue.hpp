// bounded_queue.hpp - a small blocking queue between the batch's reader thread and its
// shading loop, and the memory budget of the frames read ahead. Internal: not installed.
#pragma once
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>

namespace clshade::detail {

/// Bytes that frames in memory may take together: acquire() waits while others hold
/// some and this one would go past the limit, so one frame larger than the limit
/// still runs, alone. stop() wakes every waiter (acquire then returns false).
class MemoryBudget {
public:
    explicit MemoryBudget(std::size_t limit) : limit_(limit) {}
    bool acquire(std::size_t bytes) {
        std::unique_lock<std::mutex> lock(mutex_);
        freed_.wait(lock, [&] { return stopped_ || used_ == 0 || used_ + bytes <= limit_; });
        if (stopped_) return false;
        used_ += bytes;
        return true;
    }
    void release(std::size_t bytes) {
        std::lock_guard<std::mutex> lock(mutex_);
        used_ -= bytes < used_ ? bytes : used_;
        freed_.notify_all();
    }
    void stop() {
        std::lock_guard<std::mutex> lock(mutex_);
        stopped_ = true;
        freed_.notify_all();
    }

private:
    std::mutex mutex_;
    std::condition_variable freed_;
    std::size_t limit_, used_ = 0;
    bool stopped_ = false;
};

/// push() waits while `capacity` items are queued; pop() waits for an item. After
/// close(), push() refuses (returns false) and pop() drains what is left, then
/// returns std::nullopt.
template <class T>
class BoundedQueue {
public:
    explicit BoundedQueue(std::size_t capacity) : capacity_(capacity ? capacity : 1) {}

    bool push(T item) {
        std::unique_lock<std::mutex> lock(mutex_);
        not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
        if (closed_) return false;
        items_.push_back(std::move(item));
        not_empty_.notify_one();
        return true;
    }

    std::optional<T> pop() {
        std::unique_lock<std::mutex> lock(mutex_);
        not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
        if (items_.empty()) return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        not_full_.notify_one();
        return item;
    }

    /// As pop(), but gives up (std::nullopt, `*gave_up` set) as soon as `stop()` is true;
    /// it is polled every `poll` (a signal handler cannot notify a condition variable).
    template <class Stop, class Duration>
    std::optional<T> pop_unless(Stop&& stop, Duration poll, bool* gave_up) {
        *gave_up = false;
        std::unique_lock<std::mutex> lock(mutex_);
        while (!not_empty_.wait_for(lock, poll, [&] { return closed_ || !items_.empty(); }))
            if (stop()) {
                *gave_up = true;
                return std::nullopt;
            }
        if (items_.empty()) return std::nullopt;
        T item = std::move(items_.front());
        items_.pop_front();
        not_full_.notify_one();
        return item;
    }

    void close() {
        std::lock_guard<std::mutex> lock(mutex_);
        closed_ = true;
        not_full_.notify_all();
        not_empty_.notify_all();
    }

private:
    std::mutex mutex_;
    std::condition_variable not_full_, not_empty_;
    std::deque<T> items_;
    std::size_t capacity_;
    bool closed_ = false;
};

} // namespace clshade::detail
