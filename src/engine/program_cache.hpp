// Internal: the program cache, keyed by the normalised program key (program_key.hpp;
// the build options are the cache's own, fixed when it is made), bounded (least recently used out first), with one worker thread that builds programs
// in the background (the build tiers: src/engine/tiers.hpp).
#pragma once
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <clshade/engine.hpp>

#include "engine/program_key.hpp"
#include "engine/opencl.hpp"

namespace clshade::detail {

/// One built program and its kernels. Kernels hold their bound arguments, so a program
/// is used by one dispatch at a time (the engine serialises calls).
struct Program {
    cl::Program program;
    cl::Kernel shade, cull, facets;
    std::string options; ///< the build options (without the prolog)
};

/// Thread safety: get(), find(), build_async(), finish() and stats() may be called from
/// any thread; builds run outside the lock (OpenCL builds are thread-safe).
class ProgramCache {
public:
    /// `extra_options` are appended to every build (EngineOptions::build_options, and
    /// CLSHADE_BUILD_OPTIONS read here, once); `dump_dir` as EngineOptions::dump_dir. `capacity` >= 1 programs are kept.
    ProgramCache(cl::Context context, cl::Device device, std::string device_name,
                 std::string extra_options, std::string dump_dir, std::size_t capacity);
    /// Waits for the build in progress (the queued ones are dropped) and joins the worker.
    ~ProgramCache();
    ProgramCache(const ProgramCache&) = delete;
    ProgramCache& operator=(const ProgramCache&) = delete;

    struct Lookup {
        std::shared_ptr<Program> program;
        bool hit = false;
        double build_ms = 0; ///< 0 on a hit
    };
    /// The program of `key` (its shape, vw and pixvec, already chosen; normalised here),
    /// built on a miss (or waited for, when the worker is building it).
    Lookup get(const ProgramKey& key);
    /// The program of `key` if it is built (a hit), else null; builds nothing.
    std::shared_ptr<Program> find(const ProgramKey& key);
    /// Queues a build of `key` for the worker unless it is built or queued already. A
    /// build that fails in the background is dropped (get() rebuilds it and reports).
    void build_async(const ProgramKey& key);
    /// The build options of every program (without the prolog).
    const std::string& options() const { return options_; }
    /// Waits until the worker has built everything queued.
    void finish();

    ProgramCacheStats stats() const;

private:
    using Entry = std::pair<ProgramKey, std::shared_ptr<Program>>;
    std::shared_ptr<Program> lookup_locked(const ProgramKey& key); ///< a hit, or null
    void insert_locked(const ProgramKey& key, std::shared_ptr<Program> prog, double ms);
    void work();
    std::shared_ptr<Program> build(const ProgramKey& key);
    void dump(const std::string& prolog, const std::string& source, const std::string& log) const;

    cl::Context context_;
    cl::Device device_;
    std::string device_name_, options_, dump_dir_;
    std::size_t capacity_;
    std::list<Entry> lru_; ///< most recently used first
    std::unordered_map<ProgramKey, std::list<Entry>::iterator, ProgramKeyHash> index_;
    ProgramCacheStats stats_;
    mutable std::mutex mutex_;         ///< guards everything above and below
    std::condition_variable changed_;  ///< a job queued, a build done, or stop
    std::deque<ProgramKey> queue_;     ///< background builds not started
    std::unordered_set<ProgramKey, ProgramKeyHash> building_; ///< keys queued or being built by the worker
    bool stop_ = false;
    std::thread worker_; ///< started with the first background build
};

} // namespace clshade::detail
