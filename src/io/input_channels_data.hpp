// Private to the I/O sources: what an InputChannels holds (output.hpp), shared by the
// reader that fills it (gbuffer_io.cpp, output_io.cpp) and the writer (output_io.cpp).
#pragma once
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <sys/mman.h>

#include <OpenImageIO/imageio.h>

#include <clshade/output.hpp>

namespace clshade {

namespace detail {

/// A std::allocator whose value-less construct leaves the value uninitialised: a
/// vector of bytes resized to a frame's size is not first set to zero (a memset of
/// 100 MB a 20-channel 1080p frame) only to be overwritten by the decoder.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() noexcept = default;
    template <class U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    /// A frame's worth (4 MB and more) on transparent huge pages where the system
    /// offers them (madvise mode): its first touch then takes one page fault per 2 MB
    /// instead of one per 4 KB, and in a VM each fault is dear (a fifth of a 20-channel
    /// frame's decode time went to them).
    T* allocate(std::size_t n) {
        const std::size_t bytes = n * sizeof(T);
        if (bytes < kHuge) return std::allocator<T>::allocate(n);
        void* p = nullptr;
        if (::posix_memalign(&p, kHugePage, bytes) != 0) throw std::bad_alloc();
        ::madvise(p, bytes / kHugePage * kHugePage, MADV_HUGEPAGE); // a hint: failure is fine
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t n) noexcept {
        if (n * sizeof(T) < kHuge) std::allocator<T>::deallocate(p, n);
        else std::free(p);
    }
    static constexpr std::size_t kHugePage = std::size_t(2) << 20, kHuge = std::size_t(4) << 20;
    template <class U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible<U>::value) {
        ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// Bytes that a decoder or an encoder fills whole.
using ByteBuffer = std::vector<unsigned char, DefaultInitAllocator<unsigned char>>;

/// An OpenImageIO spec's data window.
inline Window data_window_of(const OIIO::ImageSpec& s) { return {s.x, s.y, s.width, s.height}; }

} // namespace detail

/// Every part of an input as stored: its spec (header attributes, windows, channel
/// formats) and its pixels in the native per-channel layout (TypeUnknown).
struct InputChannels::Data {
    std::string path;
    struct Part {
        OIIO::ImageSpec spec;
        detail::ByteBuffer pixels;
    };
    std::vector<Part> parts;
};

/// The header attributes an output keeps (InputHeader): those of one part, less the
/// ones derived from the file's layout or codec.
struct InputHeader::Data {
    OIIO::ParamValueList attributes;
};

namespace detail {
/// `spec`'s attributes that an output keeps (read_gbuffer_exr's report, read_input_header).
std::shared_ptr<const InputHeader> input_header(const OIIO::ImageSpec& spec);
} // namespace detail

} // namespace clshade
