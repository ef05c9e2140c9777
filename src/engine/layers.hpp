// Split outputs between the kernel's buffer and the caller's layers: the buffer sized
// for a frame's layers, and each layer taken from it (flat or grouped, float or half).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/output.hpp>

namespace clshade::detail {

/// Layer k of `layers` grouped ones (aov_grouped(); halves with `half`) to `floats`
/// interleaved RGB floats (3 x padded pixels), exactly.
void unpack_grouped_layer(const void* buffer, bool half, std::size_t stride, std::size_t layers, std::size_t k,
                          float* dst, std::size_t floats);

/// Half-stored layers (AovRequest::half) back to float, exactly: F16C where the CPU
/// has it (and `allow_f16c`), bit by bit otherwise.
void halves_to_floats(const std::uint16_t* src, float* dst, std::size_t n, bool allow_f16c = true);

/// Sizes `aov_storage` for o.aovs' layers of a width x height frame (kept across frames).
void prepare_layers(AlignedVector<float>& aov_storage, const Scene& scene, const ShadeOptions& o, int width,
                    int height);
/// The layers of o.aovs from `aov_storage` (grouped when `aov_grouped`) into `aovs`,
/// with `out`'s size and windows.
void fill_layers(const AlignedVector<float>& aov_storage, bool aov_grouped, const Scene& scene,
                 const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs);

} // namespace clshade::detail
