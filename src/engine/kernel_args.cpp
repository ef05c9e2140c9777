#include "engine/kernel_args.hpp"

namespace clshade::detail {

void bind(cl::Kernel& k, const ShadeArgs& a) {
    for (cl_uint c = 0; c < 6; ++c) k.setArg(c, (*a.planes)[c]); // gpx .. gnz
    k.setArg(6, *a.material);                                    // gmat
    k.setArg(7, *a.coverage);                                    // gcov
    k.setArg(8, *a.alpha);                                       // galpha
    for (cl_uint c = 0; c < 6; ++c) k.setArg(9 + c, *(*a.colour)[c]); // gkd_r .. gks_b
    k.setArg(15, *a.out);                                        // out
    k.setArg(16, *a.out_alpha);                                  // out_alpha
    k.setArg(17, sizeof(cls_frame), a.frame);                    // frame
    k.setArg(18, *a.dirs);
    k.setArg(19, *a.points);
    k.setArg(20, *a.spots);
    k.setArg(21, *a.areas);
    k.setArg(22, *a.materials);                                  // mats
    k.setArg(23, *a.cull_masks);
    k.setArg(24, *a.invalid_count);
    k.setArg(25, *a.vis);                                        // vis
    k.setArg(26, *a.aov_out);                                    // aov_out
    k.setArg(27, a.aov_stride);                                  // aov_stride
}

void bind(cl::Kernel& k, const CullArgs& a) {
    for (cl_uint c = 0; c < 6; ++c) k.setArg(c, (*a.planes)[c]); // gpx .. gnz
    k.setArg(6, *a.coverage);                                    // gcov
    k.setArg(7, *a.alpha);                                       // galpha
    k.setArg(8, sizeof(cls_frame), a.frame);                     // frame
    k.setArg(9, *a.points);
    k.setArg(10, *a.spots);
    k.setArg(11, *a.masks);
}

void bind(cl::Kernel& k, const FacetArgs& a) {
    for (cl_uint c = 0; c < 3; ++c) k.setArg(c, (*a.vertices)[c]); // vx vy vz
    k.setArg(3, *a.indices);                                       // idx
    k.setArg(4, a.n_tri);
    for (cl_uint c = 0; c < 6; ++c) k.setArg(5 + c, (*a.out)[c]);  // px .. nz
}

} // namespace clshade::detail
