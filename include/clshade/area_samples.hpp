// clshade/area_samples.hpp - the samples of a rectangular area light (docs/model.md
// section 6), one definition for the record packer (src/engine/records.cpp), the shadow
// caster (src/engine/shadows/) and the scalar reference (reference.hpp).
//
// The rectangle (centre C, full edge vectors U, W) is split into k x k equal cells;
// sample (a, b) is shaded at the centre of its cell and carries colour / k^2; the emitter
// normal is m = normalize(U x W). Its visibility is tested towards a point of its cell
// jittered per shaded point (area_visibility_point): stratified, so the penumbra is
// noise rather than k^2 bands, and a function of integers only, so it is the same in
// every run, at any thread count, on any device.
#pragma once
#include <cstdint>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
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

/// Calls f(S, a, b) for each sample's shading point S = C + fu U + fw W, fu = (a + 1/2)
/// / k - 1/2 and fw = (b + 1/2) / k - 1/2, for a = 0..k-1 (outer) and b = 0..k-1 (inner).
template <class T, class F>
void for_each_area_sample(const Light& light, F&& f) {
    using V = glm::vec<3, T, glm::defaultp>;
    const V C(light.position), U(light.u), W(light.v);
    const int k = light.samples;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) {
            const T fu = (T(a) + T(0.5)) / T(k) - T(0.5);
            const T fw = (T(b) + T(0.5)) / T(k) - T(0.5);
            f(V(C + fu * U + fw * W), a, b);
        }
}

/// One sample's cell, what its visibility points depend on: the light's C, U, W and k,
/// the cell (a, b), and the light's index in the scene (two lights' patterns differ).
struct AreaSampleCell {
    glm::dvec3 centre{0.0}, u{0.0}, w{0.0};
    int k = 1, a = 0, b = 0;
    std::uint32_t light = 0;
};

inline AreaSampleCell area_sample_cell(const Light& light, std::uint32_t light_index, int a, int b) {
    return AreaSampleCell{light.position, light.u, light.v, light.samples, a, b, light_index};
}

/// splitmix64's finaliser: a bijection of 64-bit integers whose every output bit depends
/// on every input bit.
inline std::uint64_t area_hash(std::uint64_t x) {
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// The jitter (ju, jw) of sample s = a k + b of light `light` at point (x, y): each a
/// multiple of 2^-24 in [0, 1), from the hash of the four integers (exact in double).
inline glm::dvec2 area_sample_jitter(std::uint32_t x, std::uint32_t y, std::uint32_t light, std::uint32_t s) {
    const std::uint64_t h = area_hash(area_hash((std::uint64_t(x) << 32) | y) ^ ((std::uint64_t(light) << 32) | s));
    return {double(h >> 40) * 0x1p-24, double((h >> 16) & 0xffffffu) * 0x1p-24};
}

/// The point that sample `c` is tested for visibility towards from shaded point (x, y)
/// (pixel (x, y) of a G-buffer, (i, 0) for the i-th of a row of vertices or facets):
/// S = C + fu U + fw W with fu = (a + ju) / k - 1/2, fw = (b + jw) / k - 1/2, (ju, jw)
/// = area_sample_jitter(x, y, light, a k + b). In double, the same for every caller.
inline glm::dvec3 area_visibility_point(const AreaSampleCell& c, std::uint32_t x, std::uint32_t y) {
    const glm::dvec2 j = area_sample_jitter(x, y, c.light, std::uint32_t(c.a * c.k + c.b));
    const double fu = (double(c.a) + j.x) / double(c.k) - 0.5;
    const double fw = (double(c.b) + j.y) / double(c.k) - 0.5;
    return c.centre + fu * c.u + fw * c.w;
}

} // namespace clshade
