// clshade/aligned.hpp - 64-byte aligned storage, so the CPU device can use host
// memory in place (CL_MEM_USE_HOST_PTR) and kernels can use full-width vector loads.
#pragma once
#include <cstddef>
#include <new>
#include <vector>

namespace clshade {

inline constexpr std::size_t kAlignment = 64;

template <class T>
struct AlignedAllocator {
    using value_type = T;
    AlignedAllocator() noexcept = default;
    template <class U>
    AlignedAllocator(const AlignedAllocator<U>&) noexcept {}
    T* allocate(std::size_t n) {
        return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{kAlignment}));
    }
    void deallocate(T* p, std::size_t) noexcept {
        ::operator delete(p, std::align_val_t{kAlignment});
    }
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
