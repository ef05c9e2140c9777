// The shadow builder (src/engine/shadows/impl.hpp): the frame's points, kept and compared.
#include "engine/shadows/impl.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <thread>

#include <glm/geometric.hpp>

#include <clshade/error.hpp>
#include <clshade/reference.hpp>

namespace clshade::detail {

void ShadowBuilder::Impl::interleave(const ShadowPoints& p, std::size_t i0, std::size_t m, float* __restrict out) {
    const float* __restrict px = p.p[0] + i0;
    const float* __restrict py = p.p[1] + i0;
    const float* __restrict pz = p.p[2] + i0;
    if (p.n[0] && p.n[1] && p.n[2]) {
        const float* __restrict nx = p.n[0] + i0;
        const float* __restrict ny = p.n[1] + i0;
        const float* __restrict nz = p.n[2] + i0;
        for (std::size_t i = 0; i < m; ++i) {
            out[6 * i] = px[i], out[6 * i + 1] = py[i], out[6 * i + 2] = pz[i];
            out[6 * i + 3] = nx[i], out[6 * i + 4] = ny[i], out[6 * i + 5] = nz[i];
        }
    } else {
        for (std::size_t i = 0; i < m; ++i) {
            out[6 * i] = px[i], out[6 * i + 1] = py[i], out[6 * i + 2] = pz[i];
            out[6 * i + 3] = out[6 * i + 4] = out[6 * i + 5] = 0.0f;
        }
    }
}

bool ShadowBuilder::Impl::same_points(const ShadowPoints& p, std::size_t n) const {
    if (pn.size() != 6 * n) return false;
    constexpr std::size_t kBlock = 1024;
    float block[6 * kBlock];
    for (std::size_t i0 = 0; i0 < n; i0 += kBlock) {
        const std::size_t m = std::min(kBlock, n - i0);
        interleave(p, i0, m, block);
        if (std::memcmp(block, pn.data() + 6 * i0, m * 6 * sizeof(float)) != 0) return false;
    }
    return true;
}

void ShadowBuilder::Impl::set_points(const ShadowPoints& p) {
    const std::size_t n = std::size_t(p.width) * std::size_t(p.height);
    const bool with_normals = p.n[0] != nullptr && p.n[1] != nullptr && p.n[2] != nullptr;
    const bool same_shape = p.width == width && p.height == height && with_normals == normals;
    const bool known = p.id != 0 || p.frame != 0;
    if (known && p.id == points_id && p.frame == points_frame && same_shape) return;
    if (!known && same_shape && std::memcmp(lit.data(), p.lit, n) == 0 &&
        same_points(p, n))
        return;
    points_id = p.id;
    points_frame = p.frame;
    width = p.width;
    height = p.height;
    normals = with_normals;
    ShadowPoints q = p;
    if (!normals) q.n[0] = q.n[1] = q.n[2] = nullptr;
    pn.resize(6 * n);
    interleave(q, 0, n, pn.data());
    lit.assign(p.lit, p.lit + n);
    ++generation;
}

} // namespace clshade::detail
