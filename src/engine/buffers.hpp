// Internal: the device buffers the dispatcher reuses across frames.
#pragma once
#include <cstddef>
#include <vector>

#include "engine/opencl.hpp"

namespace clshade::detail {

/// A cl::Buffer over caller memory (CL_MEM_USE_HOST_PTR: no copy on a CPU device),
/// re-created only when the pointer or size changes.
struct HostBuffer {
    const void* ptr = nullptr;
    std::size_t bytes = 0;
    cl_mem_flags flags = 0;
    cl::Buffer buf;
    const cl::Buffer& wrap(const cl::Context& ctx, cl_mem_flags f, const void* p, std::size_t n);
};

/// A device buffer that grows, never shrinks: no per-frame allocation. It remembers what
/// it holds, so records that did not change since the last frame are not sent again.
struct GrowBuffer {
    std::size_t bytes = 0;
    cl::Buffer buf;
    std::vector<unsigned char> held; ///< the bytes last written
    const cl::Buffer& ensure(const cl::Context& ctx, cl_mem_flags f, std::size_t n);
    /// Writes `n` bytes at offset 0 unless the buffer already holds exactly them.
    void write(const cl::CommandQueue& q, const void* data, std::size_t n);
};

} // namespace clshade::detail
