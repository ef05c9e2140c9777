// Split outputs between the kernel's buffer and the caller's layers (layers.hpp).
#include "engine/layers.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "engine/dispatch.hpp"
#include "engine/half.hpp"

namespace clshade {

void detail::prepare_layers(AlignedVector<float>& aov_storage, const Scene& scene, const ShadeOptions& o, int width,
                            int height) {
    const std::size_t n = o.aovs.count();
    const std::size_t stride = detail::aov_layer_stride(std::size_t(width) * std::size_t(height), o.aovs.half);
    // Halves: two to a float of the buffer (the stride is even). The buffer is kept
    // across frames (no allocation or page faults once it has its size).
    aov_storage.resize(o.aovs.half ? (n * stride + 1) / 2 : n * stride);
    (void)scene;
}

namespace {

using detail::half_to_float;

/// Half bits to float, exactly. F16C where the CPU has it (every x86-64 since 2012:
/// the conversion runs at the speed of memory), bit by bit otherwise. (No Imath here:
/// the engine does not link it, and a static build's pkg-config file does not list it.)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx,f16c"))) void halves_to_floats_f16c(const std::uint16_t* src, float* dst, std::size_t n) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8)
        _mm256_storeu_ps(dst + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i))));
    for (; i < n; ++i) dst[i] = half_to_float(src[i]);
}
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// The same with AVX-512: the kernel's interleave (deferred.cl cls_store_rgb), two
/// two-source permutes a vector.
__attribute__((target("avx512f"))) void unpack_grouped_avx512(const float* src, std::size_t step, float* dst,
                                                               std::size_t groups) {
    static_assert(detail::kGroup == 16, "a group is one 16-float vector a channel");
    const __m512i a0 = _mm512_setr_epi32(0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5);
    const __m512i b0 = _mm512_setr_epi32(0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15);
    const __m512i a1 = _mm512_setr_epi32(21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26);
    const __m512i b1 = _mm512_setr_epi32(0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15);
    const __m512i a2 = _mm512_setr_epi32(0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0);
    const __m512i b2 = _mm512_setr_epi32(26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31);
    for (std::size_t b = 0; b < groups; ++b, dst += 48) {
        const float* f = src + b * step;
        const __m512 r = _mm512_loadu_ps(f), g = _mm512_loadu_ps(f + 16), bl = _mm512_loadu_ps(f + 32);
        _mm512_storeu_ps(dst, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a0, g), b0, bl));
        _mm512_storeu_ps(dst + 16, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a1, g), b1, bl));
        _mm512_storeu_ps(dst + 32, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a2, g), b2, bl));
    }
}
#endif

/// Layer k's groups, `step` elements apart from `src` on, interleaved into `dst`
/// (`samples`: 3 x padded pixels, whole groups).
template <class T>
void interleave_groups(const T* src, std::size_t step, T* dst, std::size_t samples) {
    constexpr std::size_t g = detail::kGroup;
    for (std::size_t b = 0; b < samples / (3 * g); ++b, dst += 3 * g) {
        const T* s = src + b * step;
        for (std::size_t i = 0; i < g; ++i) {
            dst[3 * i] = s[i];
            dst[3 * i + 1] = s[g + i];
            dst[3 * i + 2] = s[2 * g + i];
        }
    }
}

/// Where layer k's first group lies in a grouped buffer, and the distance between its
/// groups, in elements: a region of `stride` a layer, float or half alike.
void grouped_place(std::size_t stride, std::size_t k, std::size_t& first, std::size_t& step) {
    first = k * stride;
    step = 3 * detail::kGroup;
}

/// A layer's size, windows (`out`'s) and storage in format `f` (`samples` values),
/// reusing what it holds.
void shape_layer(Layer& l, const Image& out, LayerFormat f, std::size_t samples) {
    Image& im = l.image;
    l.format = f;
    if (f == LayerFormat::Float) {
        if (im.width != out.width || im.height != out.height || im.rgb.size() < samples)
            im = Image(out.width, out.height);
        l.half_rgb = AlignedVector<std::uint16_t>();
    } else {
        im.width = out.width;
        im.height = out.height;
        im.rgb = AlignedVector<float>();
        l.half_rgb.resize(samples);
    }
    im.alpha.clear();
    im.origin_x = out.origin_x;
    im.origin_y = out.origin_y;
    im.display = out.display;
}

} // namespace

void detail::unpack_grouped_layer(const float* buffer, std::size_t stride, std::size_t k, float* dst,
                                  std::size_t floats) {
    std::size_t first = 0, step = 0;
    grouped_place(stride, k, first, step);
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512) return unpack_grouped_avx512(buffer + first, step, dst, floats / (3 * kGroup));
#endif
    interleave_groups(buffer + first, step, dst, floats);
}

void detail::unpack_grouped_halves(const std::uint16_t* buffer, std::size_t stride, std::size_t k,
                                   std::uint16_t* dst, std::size_t halves) {
    std::size_t first = 0, step = 0;
    grouped_place(stride, k, first, step);
    interleave_groups(buffer + first, step, dst, halves);
}

void detail::halves_to_floats(const std::uint16_t* src, float* dst, std::size_t n, bool allow_f16c) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    static const bool f16c = detail::cpu_has_f16c(); // clang 14 (the fuzz build) knows no "f16c"
    if (f16c && allow_f16c) return halves_to_floats_f16c(src, dst, n);
#endif
    (void)allow_f16c;
    for (std::size_t i = 0; i < n; ++i) dst[i] = half_to_float(src[i]);
}

void detail::fill_layers(const AlignedVector<float>& aov_storage, bool aov_grouped, const Scene& scene,
                         const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs) {
    const std::vector<std::string> names = aov_layer_names(scene, o.aovs);
    aovs.resize(names.size());
    const bool half = o.aovs.half;
    const std::size_t samples = 3 * padded_pixels(out.pixel_count());
    const std::size_t stride = detail::aov_layer_stride(out.pixel_count(), half);
    const auto* halves = reinterpret_cast<const std::uint16_t*>(aov_storage.data());
    for (std::size_t k = 0; k < names.size(); ++k) {
        Layer& l = aovs[k];
        l.name = names[k];
        shape_layer(l, out, half ? LayerFormat::Half : LayerFormat::Float, samples);
        if (aov_storage.empty()) continue;
        // As the kernel stored them: halves stay halves.
        if (half && aov_grouped)
            detail::unpack_grouped_halves(halves, stride, k, l.half_rgb.data(), samples);
        else if (half)
            std::copy_n(halves + k * stride, samples, l.half_rgb.data());
        else if (aov_grouped)
            detail::unpack_grouped_layer(aov_storage.data(), stride, k, l.image.rgb.data(), samples);
        else
            std::copy_n(aov_storage.data() + k * stride, samples, l.image.rgb.data());
    }
}

const char* to_string(LayerFormat f) noexcept { return f == LayerFormat::Half ? "half" : "float"; }

float Layer::value(std::size_t i, int c) const {
    const std::size_t at = 3 * i + std::size_t(c);
    return is_half() ? half_to_float(half_rgb[at]) : image.rgb[at];
}

Image Layer::float_image() const {
    if (!is_half()) return image;
    Image f(image.width, image.height);
    f.origin_x = image.origin_x;
    f.origin_y = image.origin_y;
    f.display = image.display;
    detail::halves_to_floats(half_rgb.data(), f.rgb.data(), std::min(half_rgb.size(), f.rgb.size()));
    return f;
}

} // namespace clshade
