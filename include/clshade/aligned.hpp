// clshade/aligned.hpp - 64-byte aligned storage, so the CPU device can use host
// memory in place (CL_MEM_USE_HOST_PTR) and kernels can use full-width vector loads.
#pragma once
#include <cstddef>
#include <new>
#include <vector>

namespace clshade {

inline constexpr std::size_t kAlignment = 64;

namespace detail {
/// kAlignment-aligned storage; a frame's worth (4 MB and more) is 2 MB aligned and
/// offered transparent huge pages where the system has them in madvise mode (a hint:
/// its first touch then faults once per 2 MB, not once per 4 KB). Throws bad_alloc.
void* allocate_aligned(std::size_t bytes);
void free_aligned(void* p, std::size_t bytes) noexcept;
} // namespace detail

template <class T>
struct AlignedAllocator {
    using value_type = T;
    AlignedAllocator() noexcept = default;
    template <class U>
    AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        if (n > std::size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
        return static_cast<T*>(detail::allocate_aligned(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { detail::free_aligned(p, n * sizeof(T)); }
    template <class U>
    bool operator==(const AlignedAllocator<U>&) const noexcept { return true; }
    template <class U>
    bool operator!=(const AlignedAllocator<U>&) const noexcept { return false; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/// Pixel storage is padded to a multiple of this many pixels (one 512-bit vector of
/// floats, and whole cache lines); padding pixels are background.
inline constexpr std::size_t kPixelPadding = 16;

inline std::size_t padded_pixels(std::size_t n) {
    return (n + kPixelPadding - 1) / kPixelPadding * kPixelPadding;
}

} // namespace clshade
