// Shades a 32 x 32 sphere with an installed clshade and checks a pixel against the
// reference: the installed headers, library and kernels work outside the source tree.
#include <clshade/clshade.hpp>
#include <clshade/version.hpp>

#include <cmath>
#include <cstdio>

int main() {
    using namespace clshade;
    GBuffer g(32, 32);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const double u = (x + 0.5) / 16 - 1, v = 1 - (y + 0.5) / 16, r2 = u * u + v * v;
            if (r2 >= 1) continue;
            const std::size_t i = g.index(x, y);
            g.px[i] = g.nx[i] = float(u);
            g.py[i] = g.ny[i] = float(v);
            g.pz[i] = g.nz[i] = float(std::sqrt(1 - r2));
        }
    Scene scene;
    scene.materials = {Material::plastic({0.8, 0.3, 0.2}, 32)};
    scene.lights = {Light::point({2, 2, 2}, {6, 6, 6})};
    Engine engine;
    const Image img = engine.shade(g, scene);
    const Image ref = reference::shade_image<double>(g, scene);
    const float* a = img.at(16, 16);
    const float* b = ref.at(16, 16);
    const double err = std::fabs(a[0] - b[0]) / std::fmax(std::fabs(b[0]), 1e-3);
    std::printf("clshade %s on %s: pixel (16, 16) = %.6f, reference %.6f, rel error %.2e\n", version(),
                engine.device().name.c_str(), a[0], b[0], err);
    return err < 1e-5 && a[0] > 0 ? 0 : 1;
}
