// Internal: the host's one IEEE binary16 conversion, both ways, for every host caller
// (the engine's half planes and layers, EncodedGBuffer). The file codec (src/io) keeps
// OpenEXR's own Imath::half; the kernels convert with vload_half/vstore_half.
#pragma once
#include <cstddef>
#include <cstdint>

namespace clshade::detail {

/// Whether the CPU (and OS) support F16C and AVX (CPUID under clang, whose 14's
/// __builtin_cpu_supports knows no "f16c").
bool cpu_has_f16c();

/// Round-to-nearest-even float -> IEEE half, saturating finite values to +-65504.
std::uint16_t float_to_half(float f);
/// The same for n values (F16C where the CPU has it); clamps `in` beyond 65504 first.
void floats_to_halves(float* in, std::uint16_t* out, std::size_t n);

/// One half's bits as a float, exactly (IEEE binary16: every half is a float).
float half_to_float(std::uint16_t h);
/// Half-stored layers (AovRequest::half) back to float, exactly: F16C where the CPU
/// has it (and `allow_f16c`), bit by bit otherwise (engine.cpp).
void halves_to_floats(const std::uint16_t* src, float* dst, std::size_t n, bool allow_f16c = true);

} // namespace clshade::detail
