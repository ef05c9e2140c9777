// The throughput workload of the benchmark issue, exactly, so numbers compare with
// its table: a 1920x1080 height-field G-buffer and N point lights from a 32-bit LCG.
#pragma once
#include <cmath>
#include <cstdint>

#include <clshade/gbuffer.hpp>
#include <clshade/scene.hpp>

namespace clshade::bench {

/// u = ((x+0.5)/W)*2-1, v = ((y+0.5)/H)*2-1, h = 0.25 sin(3u) cos(2v),
/// P = (1.7778u, v, h), unit normal from the analytic derivatives.
inline GBuffer height_field(int W, int H) {
    GBuffer g(W, H, /*with_material=*/false, /*with_coverage=*/false);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double u = ((x + 0.5) / W) * 2 - 1, v = ((y + 0.5) / H) * 2 - 1;
            const double h = 0.25 * std::sin(3 * u) * std::cos(2 * v);
            // P(u,v) = (1.7778u, v, h): dP/du = (1.7778, 0, hu), dP/dv = (0, 1, hv),
            // N = dP/du x dP/dv = (-hu, -1.7778 hv, 1.7778).
            const double hu = 0.75 * std::cos(3 * u) * std::cos(2 * v);
            const double hv = -0.5 * std::sin(3 * u) * std::sin(2 * v);
            double nx = -hu, ny = -1.7778 * hv, nz = 1.7778;
            const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
            const std::size_t i = g.index(x, y);
            g.px[i] = float(1.7778 * u);
            g.py[i] = float(v);
            g.pz[i] = float(h);
            g.nx[i] = float(nx / len);
            g.ny[i] = float(ny / len);
            g.nz[i] = float(nz / len);
        }
    return g;
}

/// Eye (0,0,3); ka 0.1, kd (0.7,0.6,0.5), ks 0.3, shininess s; ambient 1; N point
/// lights: state = state*1664525 + 1013904223 from 12345, r = (state >> 8) / 2^24,
/// drawn x, y, z, R, G, B: position (-2+4r, -1.2+2.4r, 0.2+1.3r), colour
/// (0.3+0.7r) * (2/N); attenuation 1/d^2.
inline Scene lcg_scene(int n_lights, double shininess = 32) {
    Scene s;
    s.eye = {0, 0, 3};
    s.ambient = dvec3(1.0);
    s.materials = {Material{dvec3(0.1), dvec3(0.7, 0.6, 0.5), dvec3(0.3), shininess}};
    std::uint32_t state = 12345;
    auto next = [&] {
        state = state * 1664525u + 1013904223u;
        return double(state >> 8) / 16777216.0;
    };
    for (int j = 0; j < n_lights; ++j) {
        const double x = -2 + 4 * next(), y = -1.2 + 2.4 * next(), z = 0.2 + 1.3 * next();
        const double r = next(), g = next(), b = next();
        const double k = 2.0 / n_lights;
        s.lights.push_back(Light::point({x, y, z}, {(0.3 + 0.7 * r) * k, (0.3 + 0.7 * g) * k, (0.3 + 0.7 * b) * k}));
    }
    return s;
}

} // namespace clshade::bench
