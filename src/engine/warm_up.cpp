#include "engine/warm_up.hpp"

#include <vector>

#include "engine/kernel_args.hpp"

namespace clshade::detail {

void warm_up(const cl::Context& context, const cl::Device& device, const Program& prog, const ProgramKey& ft) {
    // Every argument a zeroed buffer, large enough for what a one-pixel frame reads
    // (padded planes, records up to the compiled counts, layers); outputs apart.
    constexpr std::size_t kBytes = std::size_t(1) << 16;
    std::vector<unsigned char> zeros(kBytes, 0);
    cl::CommandQueue queue(context, device);
    cl::Buffer in(context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, kBytes, zeros.data());
    cl::Buffer out(context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, kBytes, zeros.data());
    Planes planes;
    planes.fill(in);
    const std::array<const cl::Buffer*, 6> colour = {&in, &in, &in, &in, &in, &in};
    cls_frame f{};
    f.width = f.height = 1;
    f.tiles_x = 1;
    f.n_materials = 1;
    f.vis_stride = 64;
    cl::Kernel shade(prog.program, "shade_deferred");
    bind(shade, ShadeArgs{&planes, &in, &in, &in, &colour, &out, &out, &f, &in, &in, &in, &in, &in, &out, &out,
                          &in, &out, 16});
    const int per_item = ft.vw * ft.pixvec;
    if (ft.cull) {
        cl::Kernel cull(prog.program, "cull_tiles");
        bind(cull, CullArgs{&planes, &in, &in, &f, &in, &in, &out});
        queue.enqueueNDRangeKernel(cull, cl::NullRange, cl::NDRange(1, 1),
                                   per_item > 1 ? cl::NDRange(1, 1) : cl::NullRange);
        const cl::NDRange tile = per_item > 1 ? cl::NDRange(1, 1) : cl::NDRange(std::size_t(ft.tile_w()), ProgramKey::tile_h);
        queue.enqueueNDRangeKernel(shade, cl::NullRange, tile, tile);
    } else {
        const std::size_t local = per_item == 1 ? 256 : 1;
        queue.enqueueNDRangeKernel(shade, cl::NullRange, cl::NDRange(local), cl::NDRange(local));
    }
    queue.finish();
}

} // namespace clshade::detail
