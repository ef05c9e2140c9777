// The shadow builder (src/engine/shadows/impl.hpp): the shadow rays, a ray per point (the exact mode).
#include "engine/shadows/idle.hpp"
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

double ShadowBuilder::Impl::far_ray_start(glm::dvec3 rel, glm::dvec3 D, double delta, double dist) const {
    const double b = glm::dot(rel, D);
    const double disc = b * b - (glm::dot(rel, rel) - reach * reach);
    if (!(disc >= 0)) return -1;
    const double root = std::sqrt(disc);
    const double t0 = -b - root, t1 = -b + root;
    if (!(t1 > delta) || !(t0 < dist)) return -1;
    return std::max(t0, delta);
}

// Inline into cast, its one caller: a call per ray costs more than its arithmetic.
[[gnu::always_inline]] inline bool ShadowBuilder::Impl::ray_of(std::size_t i, const ShadowTarget& t, float org[3],
                                                               float dir[3], float& tnear, float& tfar) const {
    const float* r = pn.data() + 6 * i;
    glm::dvec3 P(r[0], r[1], r[2]);
    if (!std::isfinite(P.x) || !std::isfinite(P.y) || !std::isfinite(P.z)) return false;
    // A scene's shadow_bias: the ray starts that far along the normal, and skips
    // that much (reference::shadow_origin); else the default offset from P.
    const double delta = bias > 0 ? bias : reference::shadow_offset(P);
    if (bias > 0 && normals) P = reference::shadow_origin(P, glm::dvec3(r[3], r[4], r[5]), bias);
    glm::dvec3 D;
    double dist;
    if (t.directional) {
        D = t.target;
        dist = std::numeric_limits<double>::infinity();
    } else {
        // An area sample's ray goes to its cell's point for this point's place (x, y).
        glm::dvec3 toward = t.target;
        if (t.jittered)
            toward = area_visibility_point(t.cell, std::uint32_t(i % std::size_t(width)),
                                           std::uint32_t(i / std::size_t(width)));
        toward -= P;
        dist = glm::length(toward);
        if (!(dist > delta)) return false; // nothing fits between P and the light
        D = toward * (1.0 / dist); // one division, not three
    }
    glm::dvec3 rel = P - centre;
    double t_start = 0; // where the ray handed to Embree starts, along D
    if (far_origin(rel)) {
        t_start = far_ray_start(rel, D, delta, dist);
        if (!(t_start > 0)) return false; // the segment misses the occluders' sphere
        rel += t_start * D;
        dist -= t_start;
    }
    for (int c = 0; c < 3; ++c) {
        org[c] = float(rel[c]);
        dir[c] = float(D[c]);
    }
    // In locals, written once: the outputs may alias, so a test of them would reload.
    const float ray_near = float(std::max(delta - t_start, 0.0));
    // The open segment: the light's own position is not part of it.
    // (float(dist) >= delta > 0: the next float towards 0 is one ulp down.)
    float ray_far = std::numeric_limits<float>::infinity();
    if (std::isfinite(dist)) {
        std::uint32_t u;
        const float fd = float(dist);
        std::memcpy(&u, &fd, 4);
        --u;
        std::memcpy(&ray_far, &u, 4);
    }
    tnear = ray_near;
    tfar = ray_far;
    return ray_far > ray_near;
}

void ShadowBuilder::Impl::cast(const std::size_t* idx, std::size_t n, const ShadowTarget& t, std::uint8_t* out) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (std::size_t k0 = 0; k0 < n; k0 += 16) {
        RTCRay16 r;
        alignas(64) int valid[16];
        const std::size_t m = std::min<std::size_t>(16, n - k0);
        for (std::size_t k = 0; k < 16; ++k) {
            valid[k] = 0;
            r.tfar[k] = 0;
            if (k >= m) continue;
            float org[3], dir[3], tn, tf;
            if (!ray_of(idx[k0 + k], t, org, dir, tn, tf)) continue;
            valid[k] = -1;
            r.org_x[k] = org[0]; r.org_y[k] = org[1]; r.org_z[k] = org[2];
            r.dir_x[k] = dir[0]; r.dir_y[k] = dir[1]; r.dir_z[k] = dir[2];
            r.tnear[k] = tn;
            r.tfar[k] = tf;
            r.time[k] = 0;
            r.mask[k] = ~0u;
            r.id[k] = unsigned(k);
            r.flags[k] = 0;
        }
        rtcOccluded16(valid, scene, &ctx, &r);
        for (std::size_t k = 0; k < m; ++k) // Embree sets tfar to -inf on a hit
            out[k0 + k] = valid[k] && r.tfar[k] < 0 ? kHidden : kVisible;
    }
}

void ShadowBuilder::Impl::cast_to(const std::size_t* idx, std::uint8_t* const* at, std::size_t n, const ShadowTarget& t) const {
    constexpr std::size_t kBatch = 256;
    std::uint8_t hit[kBatch];
    for (std::size_t k0 = 0; k0 < n; k0 += kBatch) {
        const std::size_t m = std::min(kBatch, n - k0);
        cast(idx + k0, m, t, hit);
        for (std::size_t k = 0; k < m; ++k) *at[k0 + k] = hit[k];
    }
}

std::size_t ShadowBuilder::Impl::compute(const ShadowTarget& t, std::uint8_t* bits, int threads) {
    const std::size_t n = std::size_t(width) * std::size_t(height);
    std::atomic<std::size_t> rays{0};
    const bool skip = normals;
    constexpr std::size_t kChunk = 4096;
    const int chunks = int((n + kChunk - 1) / kChunk);
    workers_.run(chunks, threads, [&](int c, int) {
        std::vector<std::size_t> idx;
        idx.reserve(kChunk);
        std::uint8_t state[kChunk];
        std::uint8_t hit[kChunk];
        const std::size_t i0 = std::size_t(c) * kChunk, m = std::min(n - i0, kChunk);
        for (std::size_t k = 0; k < m; ++k) {
            const std::size_t i = i0 + k;
            state[k] = kVisible;
            if (!lit[i]) continue;
            if (skip && idle(i, t)) state[k] = kHidden; // the kernel multiplies it by 0 anyway
            else idx.push_back(i);
        }
        cast(idx.data(), idx.size(), t, hit);
        for (std::size_t k = 0; k < idx.size(); ++k) state[idx[k] - i0] = hit[k];
        rays += idx.size();
        pack_words(state, m, bits + i0 / 8, 0, (m + 7) / 8);
    });
    return rays;
}

} // namespace clshade::detail
