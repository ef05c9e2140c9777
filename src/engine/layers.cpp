// Split outputs between the kernel's buffer and the caller's layers (layers.hpp).
#include "engine/layers.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "engine/dispatch.hpp"
#include "engine/features.hpp"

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

/// One half's bits as a float, exactly (IEEE binary16: every half is a float).
float half_to_float(std::uint16_t h) {
    const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16, e = (h >> 10) & 0x1fu, m = h & 0x3ffu;
    std::uint32_t bits = sign;
    if (e == 0x1fu) {
        bits |= 0x7f800000u | (m << 13); // Inf, NaN
    } else if (e != 0) {
        bits |= ((e + 112u) << 23) | (m << 13); // rebias 15 -> 127
    } else if (m != 0) {
        float f = float(m) * 5.9604644775390625e-8f; // subnormal: m 2^-24, exact
        std::uint32_t fb;
        std::memcpy(&fb, &f, sizeof fb);
        bits |= fb;
    }
    float out;
    std::memcpy(&out, &bits, sizeof out);
    return out;
}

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

/// One grouped group (dispatch.hpp): kGroup reds, greens and blues to interleaved RGB.
void interleave_group(const float* src, float* dst) {
    constexpr std::size_t g = detail::kGroup;
    for (std::size_t i = 0; i < g; ++i) {
        dst[3 * i] = src[i];
        dst[3 * i + 1] = src[g + i];
        dst[3 * i + 2] = src[2 * g + i];
    }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// The same with AVX-512: the kernel's interleave (deferred.cl cls_store_rgb), two
/// two-source permutes a vector; halves converted on the way (F16C's AVX-512 form).
__attribute__((target("avx512f"))) void unpack_grouped_avx512(const void* src, bool half, std::size_t step,
                                                               float* dst, std::size_t groups) {
    static_assert(detail::kGroup == 16, "a group is one 16-float vector a channel");
    const __m512i a0 = _mm512_setr_epi32(0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5);
    const __m512i b0 = _mm512_setr_epi32(0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15);
    const __m512i a1 = _mm512_setr_epi32(21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26);
    const __m512i b1 = _mm512_setr_epi32(0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15);
    const __m512i a2 = _mm512_setr_epi32(0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0);
    const __m512i b2 = _mm512_setr_epi32(26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31);
    for (std::size_t b = 0; b < groups; ++b, dst += 48) {
        __m512 r, g, bl;
        if (half) { // (the masked form: GCC 12 warns of the plain one's undefined source)
            const auto* h = static_cast<const std::uint16_t*>(src) + b * step;
            r = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h)));
            g = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h + 16)));
            bl = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h + 32)));
        } else {
            const float* f = static_cast<const float*>(src) + b * step;
            r = _mm512_loadu_ps(f);
            g = _mm512_loadu_ps(f + 16);
            bl = _mm512_loadu_ps(f + 32);
        }
        _mm512_storeu_ps(dst, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a0, g), b0, bl));
        _mm512_storeu_ps(dst + 16, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a1, g), b1, bl));
        _mm512_storeu_ps(dst + 32, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a2, g), b2, bl));
    }
}
#endif

} // namespace

void detail::unpack_grouped_layer(const void* buffer, bool half, std::size_t stride, std::size_t layers,
                                  std::size_t k, float* dst, std::size_t floats) {
    constexpr std::size_t g = 3 * kGroup;
    // Halves: layers paired (k's group after its partner's, or before); floats: a
    // region a layer. `step` is the distance between a layer's groups, in elements.
    const std::size_t pair = k / 2, in_pair = half && 2 * pair + 1 < layers ? 2 : 1;
    const std::size_t first = half ? 2 * pair * stride + (k % 2) * g : k * stride, step = g * in_pair;
    const std::size_t groups = floats / g; // floats: 3 x padded pixels, whole groups
    const auto* h = static_cast<const std::uint16_t*>(buffer) + first;
    const float* f = static_cast<const float*>(buffer) + first;
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512) return unpack_grouped_avx512(half ? static_cast<const void*>(h) : f, half, step, dst, groups);
#endif
    float tmp[g];
    for (std::size_t b = 0; b < groups; ++b, dst += g) {
        if (half) halves_to_floats(h + b * step, tmp, g);
        else std::copy_n(f + b * step, g, tmp);
        interleave_group(tmp, dst);
    }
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
    const std::size_t floats = 3 * padded_pixels(out.pixel_count());
    const std::size_t stride = detail::aov_layer_stride(out.pixel_count(), o.aovs.half);
    for (std::size_t k = 0; k < names.size(); ++k) {
        Layer& l = aovs[k];
        l.name = names[k];
        if (l.image.width != out.width || l.image.height != out.height || l.image.rgb.size() < floats)
            l.image = Image(out.width, out.height);
        l.image.alpha.clear();
        l.image.origin_x = out.origin_x;
        l.image.origin_y = out.origin_y;
        l.image.display = out.display;
        if (aov_storage.empty()) continue;
        if (aov_grouped)
            detail::unpack_grouped_layer(aov_storage.data(), o.aovs.half, stride, names.size(), k, l.image.rgb.data(),
                                         floats);
        else if (o.aovs.half)
            detail::halves_to_floats(reinterpret_cast<const std::uint16_t*>(aov_storage.data()) + k * stride, l.image.rgb.data(),
                             floats);
        else
            std::copy_n(aov_storage.data() + k * stride, floats, l.image.rgb.data());
    }
}

} // namespace clshade
