// Internal to the shadow builder (src/engine/shadows/): where a light adds nothing
// whatever the visibility (ShadowBuilder::Impl::idle), tested per point by the exact and
// the fast mode; inline, as they call it in their loops.
#pragma once
#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/shadows/impl.hpp"

namespace clshade::detail {

inline bool ShadowBuilder::Impl::idle(std::size_t i, const ShadowTarget& t) const {
    if (!normals) return false;
    const float* r = pn.data() + 6 * i;
    const glm::dvec3 P(r[0], r[1], r[2]);
    const glm::dvec3 N(r[3], r[4], r[5]);
    const glm::dvec3 D = t.directional ? t.target : t.target - P; // directional: L itself
    const double d2 = glm::dot(D, D), n2 = glm::dot(N, N), nd = glm::dot(N, D);
    if (!std::isfinite(d2) || !std::isfinite(n2) || !std::isfinite(nd) || n2 == 0) return false;
    if (d2 == 0) return true; // the light on the point: it adds nothing
    constexpr double kBand = 1e-24; // (1e-12)^2: a sign this far from 0 is the reference's
    auto clear = [&](double v, double scale2) { return v * v > kBand * scale2; };
    // n.L <= 0: a back-facing light.
    if (clear(nd, n2 * d2) ? nd < 0
                           : glm::dot(glm::normalize(N), t.directional ? D : D / glm::length(D)) <= 0)
        return true;
    if (t.directional) return false;
    double d = -1; // |D|, as the reference forms it, when needed
    auto length = [&] { return d >= 0 ? d : (d = glm::length(D)); };
    if (t.range > 0 && d2 >= 0.25 * t.range * t.range) { // the window reaches 0 at the range
        const double q = length() / t.range;
        const double w = std::clamp(1.0 - q * q * q * q, 0.0, 1.0);
        if (w * w == 0) return true;
    }
    if (t.spot) { // c = -L . axis: nothing where c <= cos theta_o, or c <= 0 with an exponent
        const double c = -glm::dot(D / length(), t.axis);
        if (c <= t.cos_outer || (t.exponent != 0 && c <= 0)) return true;
    }
    if (t.emitter) { // behind the emitter: m . (-L) <= 0
        const double e = -glm::dot(t.emitter_normal, D);
        if (clear(e, d2) ? e < 0 : glm::dot(t.emitter_normal, -(D / length())) <= 0) return true;
    }
    return false;
}

} // namespace clshade::detail
