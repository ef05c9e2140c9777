#include "engine/half.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace clshade::detail {
namespace {

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx,f16c"))) void floats_to_halves_f16c(const float* in, std::uint16_t* out, std::size_t n) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m128i h = _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), h);
    }
    for (; i < n; ++i) out[i] = float_to_half(in[i]);
}
#endif

} // namespace

std::uint16_t float_to_half(float f) {
    // Round-to-nearest-even float -> IEEE half, saturating to +-65504 (finite input
    // stays finite), denormals kept.
    std::uint32_t x;
    std::memcpy(&x, &f, 4);
    const std::uint32_t sign = (x >> 16) & 0x8000u;
    x &= 0x7fffffffu;
    if (x > 0x7f800000u) return std::uint16_t(sign | 0x7e00u);  // NaN stays NaN (the kernel masks it)
    if (x == 0x7f800000u) return std::uint16_t(sign | 0x7c00u); // Inf stays Inf
    if (x >= 0x477fe000u) return std::uint16_t(sign | 0x7bffu); // finite beyond 65504 saturates
    if (x < 0x38800000u) {                                     // below half's normal range
        if (x < 0x33000000u) return std::uint16_t(sign);       // rounds to 0
        const std::uint32_t e = x >> 23, m = (x & 0x7fffffu) | 0x800000u;
        const std::uint32_t shift = 126 - e; // 14..24
        std::uint32_t h = m >> shift;
        const std::uint32_t rem = m & ((1u << shift) - 1u), half = 1u << (shift - 1);
        if (rem > half || (rem == half && (h & 1u))) ++h;
        return std::uint16_t(sign | h);
    }
    std::uint32_t h = ((x - 0x38000000u) >> 13);
    const std::uint32_t rem = x & 0x1fffu;
    if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;
    return std::uint16_t(sign | h);
}

#if defined(__x86_64__) && defined(__GNUC__)
/// F16C and AVX (with the OS's support for AVX state). Clang 14's
/// __builtin_cpu_supports knows no "f16c", so that bit comes from CPUID.
bool cpu_has_f16c() {
#if defined(__clang__)
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
    return (c & bit_F16C) != 0 && __builtin_cpu_supports("avx");
#else
    return __builtin_cpu_supports("f16c") && __builtin_cpu_supports("avx");
#endif
}
#endif

/// The F16C instruction where the CPU has it (it rounds finite values beyond 65504 to
/// Inf: those are clamped first), else the portable bit manipulation.
void floats_to_halves(float* in, std::uint16_t* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
    static const bool f16c = cpu_has_f16c();
    if (f16c) {
        for (std::size_t i = 0; i < n; ++i) // finite input must stay finite (docs/model.md section 11)
            if (std::fabs(in[i]) > 65504.0f && std::fabs(in[i]) <= std::numeric_limits<float>::max())
                in[i] = std::copysign(65504.0f, in[i]);
        floats_to_halves_f16c(in, out, n);
        return;
    }
#endif
    for (std::size_t i = 0; i < n; ++i) out[i] = float_to_half(in[i]);
}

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

} // namespace clshade::detail
