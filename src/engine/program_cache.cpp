#include "engine/program_cache.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <clshade/error.hpp>

#include "engine/device.hpp"
#include "engine/kernel_source.hpp"

namespace clshade::detail {
namespace {
using Clock = std::chrono::steady_clock;
} // namespace

ProgramCache::ProgramCache(cl::Context context, cl::Device device, std::string device_name,
                           std::string extra_options, std::string dump_dir, std::size_t capacity)
    : context_(std::move(context)), device_(std::move(device)), device_name_(std::move(device_name)),
      extra_options_(std::move(extra_options)),
      dump_dir_(dump_dir.empty() ? env("CLSHADE_DUMP_DIR") : dump_dir),
      capacity_(std::max<std::size_t>(capacity, 1)) {
    stats_.capacity = capacity_;
    // Dumps into a missing directory or a file would be dropped without a word.
    std::error_code ec;
    if (!dump_dir_.empty() && !std::filesystem::is_directory(dump_dir_, ec))
        throw ValidationError(dump_dir.empty() ? "CLSHADE_DUMP_DIR" : "dump_dir",
                              dump_dir_ + " is not a directory (kernel sources are dumped into one)");
}

ProgramCache::Lookup ProgramCache::get(const Features& ft) {
    std::string opts = "-cl-std=CL1.2";
    if (!extra_options_.empty()) opts += " " + extra_options_;
    const std::string env_opts = env("CLSHADE_BUILD_OPTIONS");
    if (!env_opts.empty()) opts += " " + env_opts;
    const std::string prolog = "/* clshade specialised program */\n" + ft.defines();
    const std::string key = prolog + "|" + opts;
    if (auto it = index_.find(key); it != index_.end()) {
        lru_.splice(lru_.begin(), lru_, it->second); // most recently used
        ++stats_.hits;
        return {it->second->second, true, 0.0};
    }
    const auto t0 = Clock::now();
    std::shared_ptr<Program> prog = build(key, prolog, opts);
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    ++stats_.builds;
    stats_.build_ms_total += ms;
    lru_.emplace_front(key, prog);
    index_[key] = lru_.begin();
    while (lru_.size() > capacity_) {
        index_.erase(lru_.back().first);
        lru_.pop_back();
        ++stats_.evictions;
    }
    stats_.entries = lru_.size();
    return {prog, false, ms};
}

ProgramCacheStats ProgramCache::stats() const { return stats_; }

std::shared_ptr<Program> ProgramCache::build(const std::string& key, const std::string& prolog,
                                             const std::string& opts) {
    const std::string source = kernel_source(prolog);
    auto prog = std::make_shared<Program>();
    prog->options = opts;
    std::string log;
    try {
        prog->program = cl::Program(context_, source);
        try {
            prog->program.build({device_}, opts.c_str());
        } catch (const cl::Error&) {
            log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
            dump(key, source, opts, log);
            throw BuildError("clshade: kernel program failed to build on '" + device_name_ + "'", log, opts);
        }
        log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
        prog->shade = cl::Kernel(prog->program, "shade_deferred");
        prog->cull = cl::Kernel(prog->program, "cull_tiles");
        prog->facets = cl::Kernel(prog->program, "facet_points");
    } catch (const cl::Error& e) {
        throw DeviceError("building the kernel program: " + describe(e));
    }
    dump(key, source, opts, log);
    return prog;
}

void ProgramCache::dump(const std::string& key, const std::string& source, const std::string& opts,
                        const std::string& log) const {
    if (dump_dir_.empty()) return;
    std::ostringstream name;
    name << dump_dir_ << "/clshade_" << std::hex << std::hash<std::string>{}(key);
    std::ofstream(name.str() + ".cl") << source;
    std::ofstream(name.str() + ".options") << opts << '\n';
    std::ofstream(name.str() + ".log") << log;
}

} // namespace clshade::detail
