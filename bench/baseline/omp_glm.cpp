// omp_glm.cpp - see omp_glm.hpp. OMP_GLM_NS names the namespace of this compilation.
#include "omp_glm.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#ifndef OMP_GLM_NS
#error "define OMP_GLM_NS"
#endif

namespace clshade::bench::OMP_GLM_NS {

void shade(const GBuffer& g, const Scene& scene, float* out) {
    struct PointLight {
        glm::vec3 position, color;
    };
    std::vector<PointLight> lights;
    for (const Light& l : scene.lights)
        if (l.type == LightType::Point) lights.push_back({glm::vec3(l.position), glm::vec3(l.color)});
    const Material& m = scene.materials.at(0);
    const glm::vec3 ka(m.ka), kd(m.kd), ks(m.ks), Ia(scene.total_ambient()), E(scene.eye);
    const float s = float(m.shininess);
    const int W = g.width, H = g.height;
    const int nl = int(lights.size());
    const PointLight* lp = lights.data();
#pragma omp parallel for schedule(static)
    for (int y = 0; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(W) + std::size_t(x);
            const glm::vec3 P(g.px[i], g.py[i], g.pz[i]);
            const glm::vec3 n = glm::normalize(glm::vec3(g.nx[i], g.ny[i], g.nz[i]));
            const glm::vec3 V = glm::normalize(E - P);
            glm::vec3 I = ka * Ia;
            for (int j = 0; j < nl; ++j) {
                const glm::vec3 D = lp[j].position - P;
                const float d2 = glm::dot(D, D);
                const glm::vec3 L = D / std::sqrt(d2);
                const float ndl = glm::dot(n, L);
                if (ndl <= 0.0f) continue;
                const glm::vec3 R = 2.0f * ndl * n - L;
                const float spec = std::pow(std::max(glm::dot(R, V), 0.0f), s);
                I += (lp[j].color / d2) * (kd * ndl + ks * spec);
            }
            out[3 * i] = I.x;
            out[3 * i + 1] = I.y;
            out[3 * i + 2] = I.z;
        }
    }
}

void stream_probe(const GBuffer& g, float* out) {
    const std::ptrdiff_t n = std::ptrdiff_t(g.pixel_count());
    const float *px = g.px.data(), *py = g.py.data(), *pz = g.pz.data();
    const float *nx = g.nx.data(), *ny = g.ny.data(), *nz = g.nz.data();
#pragma omp parallel for simd schedule(static)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        out[3 * i] = px[i] + nx[i];
        out[3 * i + 1] = py[i] + ny[i];
        out[3 * i + 2] = pz[i] + nz[i];
    }
}

} // namespace clshade::bench::OMP_GLM_NS
