// Internal: each kernel's arguments, bound in one place beside the kernel's signature,
// in signature order by a binder that counts the slots (kernel_args.cpp).
#pragma once
#include <array>

#include "engine/opencl.hpp"
#include "types.h"

namespace clshade::detail {

/// G-buffer planes px py pz nx ny nz in the program's GB_FORMAT (oct16: nx ny nz are
/// the same packed plane).
using Planes = std::array<cl::Buffer, 6>;

/// deferred.cl:
///   shade_deferred(gpx, gpy, gpz, gnx, gny, gnz, const uint* gmat, const float* gcov,
///                  const float* galpha, gkd_r, gkd_g, gkd_b, gks_r, gks_g, gks_b,
///                  float* out, float* out_alpha, const cls_frame frame, const cls_dir_light* dirs,
///                  const cls_pos_light* points, spots, areas, const cls_material* mats,
///                  const uint* cull_masks, volatile uint* invalid_count, const uchar* vis,
///                  float* aov_out, const uint aov_stride)
struct ShadeArgs {
    const Planes* planes;
    const cl::Buffer *material, *coverage, *alpha;
    const std::array<const cl::Buffer*, 6>* colour; ///< kd r g b, ks r g b
    const cl::Buffer *out, *out_alpha;
    const cls_frame* frame;
    const cl::Buffer *dirs, *points, *spots, *areas, *materials, *cull_masks, *invalid_count;
    const cl::Buffer* vis; ///< the visibility input (shadow.cl), or any buffer without shadows
    const cl::Buffer* aov_out; ///< the split-output layers (aov.cl), aov_stride floats apart
    cls_uint aov_stride;
};
void bind(cl::Kernel& shade_deferred, const ShadeArgs& a);

/// cull.cl:
///   cull_tiles(gpx, gpy, gpz, gnx, gny, gnz (float), const float* gcov, const float* galpha,
///              const cls_frame frame,
///              const cls_pos_light* points, spots, uint* masks)
struct CullArgs {
    const Planes* planes;
    const cl::Buffer *coverage, *alpha;
    const cls_frame* frame;
    const cl::Buffer *points, *spots, *masks;
};
void bind(cl::Kernel& cull_tiles, const CullArgs& a);

/// vertex.cl:
///   facet_points(const float* vx, vy, vz, const uint* idx, const uint n_tri,
///                float* px, py, pz, nx, ny, nz)
struct FacetArgs {
    const std::array<cl::Buffer, 3>* vertices;
    const cl::Buffer* indices;
    cls_uint n_tri;
    const Planes* out;
};
void bind(cl::Kernel& facet_points, const FacetArgs& a);

} // namespace clshade::detail
