#include "engine/program_cache.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <clshade/error.hpp>

#include "engine/device.hpp"
#include "engine/kernel_source.hpp"
#include "engine/warm_up.hpp"

namespace clshade::detail {
namespace {
using Clock = std::chrono::steady_clock;

std::string build_options(const std::string& extra) {
    std::string opts = "-cl-std=CL1.2";
    if (!extra.empty()) opts += " " + extra;
    const std::string env_opts = env("CLSHADE_BUILD_OPTIONS");
    if (!env_opts.empty()) opts += " " + env_opts;
    return opts;
}
} // namespace

ProgramCache::ProgramCache(cl::Context context, cl::Device device, std::string device_name,
                           std::string extra_options, std::string dump_dir, std::size_t capacity)
    : context_(std::move(context)), device_(std::move(device)), device_name_(std::move(device_name)),
      options_(build_options(extra_options)),
      dump_dir_(dump_dir.empty() ? env("CLSHADE_DUMP_DIR") : dump_dir),
      capacity_(std::max<std::size_t>(capacity, 1)) {
    stats_.capacity = capacity_;
    // Dumps into a missing directory or a file would be dropped without a word.
    std::error_code ec;
    if (!dump_dir_.empty() && !std::filesystem::is_directory(dump_dir_, ec))
        throw ValidationError(dump_dir.empty() ? "CLSHADE_DUMP_DIR" : "dump_dir",
                              dump_dir_ + " is not a directory (kernel sources are dumped into one)");
}

ProgramCache::~ProgramCache() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
        for (const ProgramKey& k : queue_) building_.erase(k);
        queue_.clear();
    }
    changed_.notify_all();
    if (worker_.joinable()) worker_.join();
}

std::shared_ptr<Program> ProgramCache::lookup_locked(const ProgramKey& key) {
    const auto it = index_.find(key);
    if (it == index_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second); // most recently used
    ++stats_.hits;
    return it->second->second;
}

void ProgramCache::insert_locked(const ProgramKey& key, std::shared_ptr<Program> prog, double ms) {
    ++stats_.builds;
    stats_.build_ms_total += ms;
    if (index_.count(key) == 0) {
        lru_.emplace_front(key, std::move(prog));
        index_[key] = lru_.begin();
    }
    while (lru_.size() > capacity_) {
        index_.erase(lru_.back().first);
        lru_.pop_back();
        ++stats_.evictions;
    }
    stats_.entries = lru_.size();
}

ProgramCache::Lookup ProgramCache::get(const ProgramKey& k) {
    const ProgramKey key = k.normalised();
    {
        std::unique_lock<std::mutex> lock(mutex_);
        // Built by the worker meanwhile, or not at all (a failure, built again here).
        changed_.wait(lock, [&] { return building_.count(key) == 0; });
        if (auto prog = lookup_locked(key)) return {prog, true, 0.0};
    }
    const auto t0 = Clock::now();
    std::shared_ptr<Program> prog = build(key);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(mutex_);
    insert_locked(key, prog, ms);
    return {prog, false, ms};
}

std::shared_ptr<Program> ProgramCache::find(const ProgramKey& k) {
    const ProgramKey key = k.normalised();
    std::lock_guard<std::mutex> lock(mutex_);
    return lookup_locked(key);
}

void ProgramCache::build_async(const ProgramKey& k) {
    const ProgramKey key = k.normalised();
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stop_ || index_.count(key) != 0 || !building_.insert(key).second) return;
        queue_.push_back(key);
        ++stats_.background_builds;
        if (!worker_.joinable()) worker_ = std::thread([this] { work(); });
    }
    changed_.notify_all();
}

void ProgramCache::finish() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return building_.empty(); });
}

void ProgramCache::work() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
        changed_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return; // stopped
        const ProgramKey key = queue_.front();
        queue_.pop_front();
        lock.unlock();
        std::shared_ptr<Program> prog;
        const auto t0 = Clock::now();
        try {
            prog = build(key);
        } catch (const std::exception&) {
            prog = nullptr; // get() builds it again in the caller's thread and reports the error
        }
        try {
            if (prog) warm_up(context_, device_, *prog, key); // its first launch, here
        } catch (const std::exception&) {
            // Not warmed: the first frame that uses it launches it first.
        }
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        lock.lock();
        if (prog) insert_locked(key, std::move(prog), ms);
        building_.erase(key);
        changed_.notify_all();
    }
}

ProgramCacheStats ProgramCache::stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
}

std::shared_ptr<Program> ProgramCache::build(const ProgramKey& key) {
    const std::string prolog = "/* clshade specialised program */\n" + key.prolog();
    const std::string source = kernel_source(prolog);
    const std::string& opts = options_;
    auto prog = std::make_shared<Program>();
    prog->options = opts;
    std::string log;
    try {
        prog->program = cl::Program(context_, source);
        try {
            prog->program.build({device_}, opts.c_str());
        } catch (const cl::Error&) {
            log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
            dump(prolog, source, log);
            throw BuildError("clshade: kernel program failed to build on '" + device_name_ + "'", log, opts);
        }
        log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
        prog->shade = cl::Kernel(prog->program, "shade_deferred");
        prog->cull = cl::Kernel(prog->program, "cull_tiles");
        prog->facets = cl::Kernel(prog->program, "facet_points");
    } catch (const cl::Error& e) {
        throw DeviceError("building the kernel program: " + describe(e));
    }
    dump(prolog, source, log);
    return prog;
}

void ProgramCache::dump(const std::string& prolog, const std::string& source, const std::string& log) const {
    if (dump_dir_.empty()) return;
    std::ostringstream name;
    name << dump_dir_ << "/clshade_" << std::hex << std::hash<std::string>{}(prolog + "|" + options_);
    std::ofstream(name.str() + ".cl") << source;
    std::ofstream(name.str() + ".options") << options_ << '\n';
    std::ofstream(name.str() + ".log") << log;
}

} // namespace clshade::detail
