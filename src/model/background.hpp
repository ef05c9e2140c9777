// Internal: the one definition of a background pixel on the host (docs/model.md
// sections 2 and 9), in the pieces that the plane-wise loops (lit masks) use.
#pragma once
#include <cstddef>

namespace clshade::detail {

/// A mask or alpha sample that covers its pixel: > 0 (NaN does not).
inline bool covers(float c) { return c > 0.0f; }
/// A normal with a direction to shade by: not exactly (0, 0, 0).
inline bool has_normal(float x, float y, float z) { return (x != 0.0f) | (y != 0.0f) | (z != 0.0f); }

/// Pixel i is background: alpha (null: none) or the mask (null: none) does not cover
/// it, or its normal is exactly (0, 0, 0).
inline bool is_background(const float* alpha, const float* mask, const float* nx, const float* ny,
                          const float* nz, std::size_t i) {
    if (alpha != nullptr && !covers(alpha[i])) return true;
    if (mask != nullptr && !covers(mask[i])) return true;
    return !has_normal(nx[i], ny[i], nz[i]);
}

} // namespace clshade::detail
