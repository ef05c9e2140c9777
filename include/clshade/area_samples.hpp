// clshade/area_samples.hpp - the sample grid of a rectangular area light (docs/model.md
// section 6), one definition for the record packer (src/engine/records.cpp) and the
// scalar reference (reference.hpp).
//
// The rectangle (centre C, full edge vectors U, W) is split into k x k equal cells;
// sample (a, b) sits at the centre of its cell and carries colour / k^2; the emitter
// normal is m = normalize(U x W).
#pragma once
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <clshade/direction.hpp>
#include <clshade/scene.hpp>

namespace clshade {

/// m = normalize(U x W) (unit_normal), the side the emitter lights (one-sided, Lambertian).
template <class T>
glm::vec<3, T, glm::defaultp> area_emitter_normal(const Light& light) {
    using V = glm::vec<3, T, glm::defaultp>;
    return V(unit_normal(light.u, light.v)); // in double, robust for tiny and huge edges
}

/// The colour each of the k x k samples carries: colour / k^2.
template <class T>
glm::vec<3, T, glm::defaultp> area_sample_color(const Light& light) {
    using V = glm::vec<3, T, glm::defaultp>;
    const int k = light.samples;
    return V(light.color) / T(k * k);
}

/// Calls f(S) for each sample point S = C + fu U + fw W, fu = (a + 1/2) / k - 1/2 and
/// fw = (b + 1/2) / k - 1/2, for a = 0..k-1 (outer) and b = 0..k-1 (inner).
template <class T, class F>
void for_each_area_sample(const Light& light, F&& f) {
    using V = glm::vec<3, T, glm::defaultp>;
    const V C(light.position), U(light.u), W(light.v);
    const int k = light.samples;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
            const T fu = (T(a) + T(0.5)) / T(k) - T(0.5);
            const T fw = (T(b) + T(0.5)) / T(k) - T(0.5);
            f(V(C + fu * U + fw * W));
        }
}

} // namespace clshade
