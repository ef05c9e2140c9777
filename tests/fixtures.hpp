// Shared test fixtures: one engine per test process, G-buffer builders, and the
// floating-point comparison of support/image_compare.hpp (respects zero, NaN and Inf;
// shared with the benchmarks).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include <clshade/clshade.hpp>
#include <clshade/defaults.hpp>

#include "support/image_compare.hpp"

namespace clshade::test {

/// The engine every test in this process shares (so programs are built once). Without
/// build tiers: its tests read the build options and cache statistics of the programs
/// their options ask for (test_tiers.cpp tests the tiers, whose images are the same bits).
inline Engine& engine() {
    static Engine e([] {
        EngineOptions o;
        o.tiered = false;
        return o;
    }());
    return e;
}

/// Errors of an image against the reference (support/image_compare.hpp):
/// compare(got, want, floor = 1e-3) with `want` usually reference::shade_image<double>,
/// the double reference rounded to float.
using testsupport::compare;
using testsupport::ErrorMetrics;

/// A G-buffer of the unit sphere at the origin seen from +z, orthographic over
/// [-1.25, 1.25]^2: positions and unit normals on the sphere, the rest background.
inline GBuffer sphere_gbuffer(int w, int h) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double u = ((x + 0.5) / w * 2 - 1) * 1.25, v = (1 - (y + 0.5) / h * 2) * 1.25;
            const double r2 = u * u + v * v;
            if (r2 >= 1) continue;
            const std::size_t i = g.index(x, y);
            const double z = std::sqrt(1 - r2);
            g.px[i] = g.nx[i] = float(u);
            g.py[i] = g.ny[i] = float(v);
            g.pz[i] = g.nz[i] = float(z);
        }
    return g;
}

/// Random positions in a box and random normals, some facing away from the eye and
/// the lights, some pixels background, random material indices.
inline GBuffer random_gbuffer(std::uint32_t seed, int w, int h, std::uint32_t n_materials,
                              bool with_coverage = true) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> pos(-2.0f, 2.0f), dir(-1.0f, 1.0f), unit(0.0f, 1.0f);
    GBuffer g(w, h, true, with_coverage);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        g.px[i] = pos(rng); g.py[i] = pos(rng); g.pz[i] = pos(rng) * 0.5f;
        float nx = dir(rng), ny = dir(rng), nz = dir(rng);
        if (nx == 0 && ny == 0 && nz == 0) nz = 1;
        const float len = 0.2f + 3.0f * unit(rng); // normals need not be unit length
        g.nx[i] = nx * len; g.ny[i] = ny * len; g.nz[i] = nz * len;
        g.material[i] = std::uint32_t(rng() % n_materials);
        const float bg = unit(rng);
        if (with_coverage) g.coverage[i] = bg < 0.1f ? 0.0f : 1.0f;
        else if (bg < 0.1f) g.nx[i] = g.ny[i] = g.nz[i] = 0.0f;
    }
    return g;
}

/// A random scene: `n` lights of mixed types, random materials, optional fog.
inline Scene random_scene(std::uint32_t seed, int n_lights, int n_materials, bool fog = true) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    auto v3 = [&](double lo, double hi) {
        return dvec3(lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng), lo + (hi - lo) * u(rng));
    };
    Scene s;
    s.eye = {0.3, 0.2, 4.0};
    s.ambient = v3(0.0, 0.2);
    s.background = v3(0.0, 0.3);
    s.specular = (seed & 1) ? SpecularModel::BlinnPhong : SpecularModel::Phong;
    for (int j = 0; j < n_lights; ++j) {
        const dvec3 c = v3(0.1, 2.0);
        Attenuation att{u(rng) < 0.5 ? 0.0 : 0.5 * u(rng), u(rng) < 0.5 ? 0.0 : 0.5 * u(rng), 0.2 + u(rng)};
        switch (rng() % 5) {
        case 0: s.lights.push_back(Light::ambient(c * 0.1)); break;
        case 1: s.lights.push_back(Light::directional(v3(-1, 1), c * 0.5)); break;
        case 2: {
            Light l = Light::point(v3(-3, 3) + dvec3(0, 0, 1.5), c * 3.0, att);
            if (u(rng) < 0.4) l.radius = 0.3 * u(rng);
            if (u(rng) < 0.4) l.range = 1.0 + 5.0 * u(rng);
            s.lights.push_back(l);
            break;
        }
        case 3: {
            const double outer = 10 + 80 * u(rng);
            Light l = Light::spot(v3(-3, 3) + dvec3(0, 0, 2), v3(-1, 1) - dvec3(0, 0, 1), c * 5.0,
                                  outer, u(rng) < 0.3 ? outer : outer * u(rng), u(rng) < 0.5 ? 0.0 : 3 * u(rng), att);
            s.lights.push_back(l);
            break;
        }
        default: {
            Light l = Light::area(v3(-2, 2) + dvec3(0, 0, 2.5), v3(-1, 1), v3(-1, 1), c * 6.0,
                                  1 + int(rng() % 3), att);
            s.lights.push_back(l);
            break;
        }
        }
    }
    s.materials.clear();
    for (int m = 0; m < n_materials; ++m) {
        Material mat{v3(0, 1), v3(0, 1), v3(0, 1), 0};
        const double r = u(rng);
        mat.shininess = r < 0.15 ? 0.0 : r < 0.3 ? 1.0 : r < 0.8 ? 1 + 200 * u(rng) : 2000 * u(rng);
        s.materials.push_back(mat);
    }
    if (fog) s.fog = Fog{FogMode(1 + rng() % 3), 2.0, 9.0, 0.15, v3(0, 1)};
    return s;
}

/// Precise-mode tolerance: relative 1e-4 with an absolute floor of 1e-3 (values below
/// the floor are compared absolutely); bench_precision's target off the LCG workload is 5e-4.
inline constexpr double kPreciseRel = 1e-4;

/// Ordinary-case tolerance of each precision mode (relative, floor 1e-3), from the
/// precision table of docs/performance.md; `precise` is the precise mode's own
/// (kPreciseRel where a test holds it to the precision benchmark's bound, 1e-3 for the
/// stability cases).
inline double mode_tolerance(Precision p, double precise = kPreciseRel) {
    switch (p) {
    case Precision::Precise: return precise;
    case Precision::Native: return 2e-3;
    case Precision::Half: return 2e-2;
    case Precision::Oct16: return 5e-3;
    }
    return 0;
}

} // namespace clshade::test
