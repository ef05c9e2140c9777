// Split outputs between the kernel's buffer and the caller's layers: the buffer sized
// for a frame's layers, and each layer taken from it (flat or grouped, float or half).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/output.hpp>

namespace clshade::detail {

/// Layer k of grouped float layers (aov_grouped(), `stride` apart) to `floats`
/// interleaved RGB floats (3 x padded pixels).
void unpack_grouped_layer(const float* buffer, std::size_t stride, std::size_t k, float* dst, std::size_t floats);
/// The same for half layers: to `halves` interleaved RGB halves, bits unchanged.
void unpack_grouped_halves(const std::uint16_t* buffer, std::size_t stride, std::size_t k, std::uint16_t* dst,
                           std::size_t halves);

/// Sizes `aov_storage` for o.aovs' layers of a width x height frame (kept across frames).
void prepare_layers(AlignedVector<float>& aov_storage, const Scene& scene, const ShadeOptions& o, int width,
                    int height);
/// The layers of o.aovs from `aov_storage` (grouped when `aov_grouped`) into `aovs`,
/// with `out`'s size and windows, in the format the kernel stored them (half layers
/// with o.aovs.half).
void fill_layers(const AlignedVector<float>& aov_storage, bool aov_grouped, const Scene& scene,
                 const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs);

} // namespace clshade::detail
