#include "engine/buffers.hpp"

#include <algorithm>
#include <cstring>

namespace clshade::detail {

const cl::Buffer& HostBuffer::wrap(const cl::Context& ctx, cl_mem_flags f, const void* p, std::size_t n) {
    if (p != ptr || n != bytes || f != flags || buf() == nullptr) {
        buf = cl::Buffer(ctx, f | CL_MEM_USE_HOST_PTR, n, const_cast<void*>(p));
        ptr = p;
        bytes = n;
        flags = f;
    }
    return buf;
}

const cl::Buffer& GrowBuffer::ensure(const cl::Context& ctx, cl_mem_flags f, std::size_t n) {
    n = std::max<std::size_t>(n, 64);
    if (n > bytes) {
        buf = cl::Buffer(ctx, f, n);
        bytes = n;
        held.clear();
    }
    return buf;
}

void GrowBuffer::write(const cl::CommandQueue& q, const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    if (n == 0 || (held.size() == n && std::memcmp(held.data(), p, n) == 0)) return;
    q.enqueueWriteBuffer(buf, CL_TRUE, 0, n, data); // blocking: `data` may be a temporary
    held.assign(p, p + n);
}

} // namespace clshade::detail
