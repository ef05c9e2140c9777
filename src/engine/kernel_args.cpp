#include "engine/kernel_args.hpp"

namespace clshade::detail {

void bind(cl::Kernel& k, const ShadeArgs& a) {
    for (cl_uint c = 0; c < 6; ++c) k.setArg(c, (*a.planes)[c]); // gpx .. gnz
    k.setArg(6, *a.material);                                    // gmat
    k.setArg(7, *a.coverage);                                    // gcov
    k.setArg(8, *a.out);                                         // out
    k.setArg(9, sizeof(cls_frame), a.frame);                     // frame
    k.setArg(10, *a.dirs);
    k.setArg(11, *a.points);
    k.setArg(12, *a.spots);
    k.setArg(13, *a.areas);
    k.setArg(14, *a.materials);                                  // mats
    k.setArg(15, *a.cull_masks);
    k.setArg(16, *a.invalid_count);
    k.setArg(17, *a.aov_out);
    k.setArg(18, a.aov_stride);
}

void bind(cl::Kernel& k, const CullArgs& a) {
    for (cl_uint c = 0; c < 6; ++c) k.setArg(c, (*a.planes)[c]); // gpx .. gnz
    k.setArg(6, *a.coverage);                                    // gcov
    k.setArg(7, sizeof(cls_frame), a.frame);                     // frame
    k.setArg(8, *a.points);
    k.setArg(9, *a.spots);
    k.setArg(10, *a.masks);
}

void bind(cl::Kernel& k, const FacetArgs& a) {
    for (cl_uint c = 0; c < 3; ++c) k.setArg(c, (*a.vertices)[c]); // vx vy vz
    k.setArg(3, *a.indices);                                       // idx
    k.setArg(4, a.n_tri);
    for (cl_uint c = 0; c < 6; ++c) k.setArg(5 + c, (*a.out)[c]);  // px .. nz
}

} // namespace clshade::detail
