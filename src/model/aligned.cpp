// aligned.cpp - see clshade/aligned.hpp.
#include <clshade/aligned.hpp>

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace clshade::detail {

namespace {
constexpr std::size_t kHugePage = std::size_t(2) << 20;
constexpr std::size_t kHuge = std::size_t(4) << 20;
} // namespace

void* allocate_aligned(std::size_t bytes) {
    if (bytes < kHuge) return ::operator new(bytes, std::align_val_t{kAlignment});
    void* p = nullptr;
    if (::posix_memalign(&p, kHugePage, bytes) != 0) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    ::madvise(p, bytes / kHugePage * kHugePage, MADV_HUGEPAGE); // a hint: failure is fine
#endif
    return p;
}

void free_aligned(void* p, std::size_t bytes) noexcept {
    if (!p) return;
    if (bytes < kHuge) ::operator delete(p, std::align_val_t{kAlignment});
    else std::free(p);
}

} // namespace clshade::detail
