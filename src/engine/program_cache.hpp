// Internal: the program cache, keyed by the full #define prolog and option string,
// bounded (least recently used out first).
#pragma once
#include <cstddef>
#include <list>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>

#include <clshade/engine.hpp>

#include "engine/features.hpp"
#include "engine/opencl.hpp"

namespace clshade::detail {

/// One built program and its kernels. Kernels hold their bound arguments, so a program
/// is used by one dispatch at a time (the engine serialises calls).
struct Program {
    cl::Program program;
    cl::Kernel shade, cull, facets;
    std::string options; ///< the build options (without the prolog)
};

class ProgramCache {
public:
    /// `extra_options` are appended to every build (EngineOptions::build_options);
    /// `dump_dir` as EngineOptions::dump_dir. `capacity` >= 1 programs are kept.
    ProgramCache(cl::Context context, cl::Device device, std::string device_name,
                 std::string extra_options, std::string dump_dir, std::size_t capacity);

    struct Lookup {
        std::shared_ptr<Program> program;
        bool hit = false;
        double build_ms = 0; ///< 0 on a hit
    };
    /// The program for `ft` (its shape, vw and pixvec, already chosen), built on a miss.
    Lookup get(const Features& ft);

    ProgramCacheStats stats() const;

private:
    using Entry = std::pair<std::string, std::shared_ptr<Program>>;
    std::shared_ptr<Program> build(const std::string& key, const std::string& prolog, const std::string& opts);
    void dump(const std::string& key, const std::string& source, const std::string& opts,
              const std::string& log) const;

    cl::Context context_;
    cl::Device device_;
    std::string device_name_, extra_options_, dump_dir_;
    std::size_t capacity_;
    std::list<Entry> lru_; ///< most recently used first
    std::unordered_map<std::string, std::list<Entry>::iterator> index_;
    ProgramCacheStats stats_;
};

} // namespace clshade::detail
