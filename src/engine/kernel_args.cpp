#include "engine/kernel_args.hpp"

#include <string>

#include <clshade/error.hpp>

namespace clshade::detail {

namespace {

/// Binds a kernel's arguments in the order of its signature, counting the slots: each
/// call takes the next one, and done() checks the count against the kernel's own, so
/// an argument added to a kernel and not here (or here and not there) is an error on
/// the first dispatch, not a silent shift of every later argument.
class ArgBinder {
public:
    explicit ArgBinder(cl::Kernel& k) : k_(k) {}
    ArgBinder& buffer(const cl::Buffer& b) {
        k_.setArg(next_++, b);
        return *this;
    }
    template <class Buffers>
    ArgBinder& buffers(const Buffers& bs) {
        for (const auto& b : bs) buffer(deref(b));
        return *this;
    }
    template <class T>
    ArgBinder& value(const T& v) {
        k_.setArg(next_++, sizeof(T), &v);
        return *this;
    }
    void done() const {
        const cl_uint want = k_.getInfo<CL_KERNEL_NUM_ARGS>();
        if (next_ != want)
            throw Error("kernel " + k_.getInfo<CL_KERNEL_FUNCTION_NAME>() + " takes " + std::to_string(want) +
                        " arguments, the host binds " + std::to_string(next_));
    }

private:
    static const cl::Buffer& deref(const cl::Buffer& b) { return b; }
    static const cl::Buffer& deref(const cl::Buffer* b) { return *b; }
    cl::Kernel& k_;
    cl_uint next_ = 0;
};

} // namespace

void bind(cl::Kernel& k, const ShadeArgs& a) {
    ArgBinder(k)
        .buffers(*a.planes) // gpx .. gnz
        .buffer(*a.material)
        .buffer(*a.coverage)
        .buffer(*a.alpha)
        .buffers(*a.colour) // gkd_r .. gks_b
        .buffer(*a.out)
        .buffer(*a.out_alpha)
        .value(*a.frame)
        .buffer(*a.dirs)
        .buffer(*a.points)
        .buffer(*a.spots)
        .buffer(*a.areas)
        .buffer(*a.materials)
        .buffer(*a.cull_masks)
        .buffer(*a.invalid_count)
        .buffer(*a.vis)
        .buffer(*a.aov_out)
        .value(a.aov_stride)
        .done();
}

void bind(cl::Kernel& k, const CullArgs& a) {
    ArgBinder(k)
        .buffers(*a.planes) // gpx .. gnz
        .buffer(*a.coverage)
        .buffer(*a.alpha)
        .value(*a.frame)
        .buffer(*a.points)
        .buffer(*a.spots)
        .buffer(*a.masks)
        .done();
}

void bind(cl::Kernel& k, const FacetArgs& a) {
    ArgBinder(k)
        .buffers(*a.vertices) // vx vy vz
        .buffer(*a.indices)
        .value(a.n_tri)
        .buffers(*a.out) // px .. nz
        .done();
}

} // namespace clshade::detail
