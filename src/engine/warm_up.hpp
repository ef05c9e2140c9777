// Internal: a program's first launch, ahead of the frames that use it.
#pragma once
#include "engine/program_key.hpp"
#include "engine/opencl.hpp"
#include "engine/program_cache.hpp"

namespace clshade::detail {

/// Runs `prog`'s shading (and, with culling, culling) kernel once on a one-pixel
/// background frame, with the work-group shape Dispatcher::run uses, on a queue of its
/// own, and waits: PoCL compiles a kernel's work-group function at its first launch
/// (seconds for a program its disk cache does not hold), so a program built in the
/// background (ProgramCache::build_async) pays for it there, not in the first frame it
/// shades. Throws cl::Error.
void warm_up(const cl::Context& context, const cl::Device& device, const Program& prog, const ProgramKey& ft);

} // namespace clshade::detail
