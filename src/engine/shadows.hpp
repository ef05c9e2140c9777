// Internal: the visibility input of kernels/shadow.cl, by ray casting on the host with
// Embree 3 (docs/model.md section 7). No OpenCL here.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/mesh.hpp>

#include "engine/records.hpp"

namespace clshade::detail {

/// The points a dispatch shades, as visibility needs them: world positions (float
/// planes) and which of them are lit (background points get no rays).
struct ShadowPoints {
    int width = 0, height = 0;      ///< a 2-D image when height > 1 (the fast grid needs one)
    const float* p[3] = {};         ///< x, y, z planes, width * height each
    /// The normals (any non-zero length), x, y, z planes; null: not known, so every lit
    /// point gets its rays (with them, points where a light adds nothing get none).
    const float* n[3] = {};
    const std::uint8_t* lit = nullptr; ///< 1 where the point is shaded, else 0
    /// Non-zero: the points never change under this id (an EncodedGBuffer), so they are
    /// not compared; 0: they are compared with the last frame's to reuse visibility.
    std::uint64_t id = 0;
    /// Non-zero: the caller's identity of the points (ShadeOptions::frame_id), as `id`.
    std::uint64_t frame = 0;
};

/// Builds and keeps the visibility planes: one bit per point (bit k of byte j: point
/// 8 j + k; 1 visible, 0 hidden) per shadow target, planes `stride` bytes apart. The
/// occluders' BVH is rebuilt only when they change; each plane is kept (up to a memory
/// budget) and reused while the points, its target, the occluders and the mode stay.
class ShadowBuilder {
public:
    ShadowBuilder();
    ~ShadowBuilder();
    ShadowBuilder(const ShadowBuilder&) = delete;
    ShadowBuilder& operator=(const ShadowBuilder&) = delete;

    /// The planes of `targets` at `pts`, in target order; adds to st's shadow_ms,
    /// shadow_planes, shadow_planes_built and shadow_rays. The memory stays valid until
    /// the next call.
    /// `bias`: the scene's shadow_bias (0: the default offset).
    const std::uint8_t* build(const std::vector<Mesh>& occluders, double bias, const ShadowPoints& pts,
                              const std::vector<ShadowTarget>& targets, const ShadeOptions& o,
                              ShadeStats& st, std::size_t& stride, std::size_t& bytes);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// A fresh id for ShadowPoints::id (never 0).
std::uint64_t new_shadow_points_id();

} // namespace clshade::detail
