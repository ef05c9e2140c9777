// The README's library example: shade an analytic sphere G-buffer with one point
// light and compare a pixel against the double-precision reference; then relight it
// from an encoded (half) G-buffer.
#include <clshade/clshade.hpp>

#include <cmath>
#include <cstdio>

int main() {
    using namespace clshade;
    // A 64 x 64 G-buffer of the unit sphere seen from +z (orthographic).
    GBuffer g(64, 64);
    for (int y = 0; y < g.height; ++y)
        for (int x = 0; x < g.width; ++x) {
            const double u = (x + 0.5) / 32 - 1, v = 1 - (y + 0.5) / 32, r2 = u * u + v * v;
            if (r2 >= 1) continue; // background: the normal stays zero
            const std::size_t i = g.index(x, y);
            const float z = float(std::sqrt(1 - r2));
            g.px[i] = g.nx[i] = float(u);
            g.py[i] = g.ny[i] = float(v);
            g.pz[i] = g.nz[i] = z;
        }

    Scene scene;
    scene.eye = {0, 0, 3};
    scene.ambient = {0.1, 0.1, 0.1};
    scene.materials = {Material::plastic({0.8, 0.3, 0.2}, 32)};
    scene.lights = {Light::point({2, 2, 2}, {6, 6, 6})};

    Engine engine; // PoCL's CPU device unless CLSHADE_DEVICE says otherwise
    ShadeStats stats;
    Image img = engine.shade(g, scene, ShadeOptions{}, &stats);

    const Image ref = reference::shade_image<double>(g, scene);
    const float* a = img.at(40, 20);
    const float* b = ref.at(40, 20);
    std::printf("%s: pixel (40,20) = %.6f %.6f %.6f (reference %.6f %.6f %.6f), kernel %.3f ms\n",
                engine.device().name.c_str(), a[0], a[1], a[2], b[0], b[1], b[2],
                stats.kernel_ms);
    if (!(std::fabs(a[0] - b[0]) <= 1e-4f * std::fabs(b[0]))) return 1;

    // Relighting: encode the G-buffer once, then shade it under other lights.
    const EncodedGBuffer enc(g, Precision::Half, scene.eye);
    ShadeOptions opts;
    opts.precision = Precision::Half; // must match the encoding
    for (double x : {-2.0, 0.0, 2.0}) {
        scene.lights = {Light::point({x, 2, 2}, {6, 6, 6})};
        engine.shade(enc, scene, img, opts);
        std::printf("light at x = %+.0f: pixel (40,20) red %.4f\n", x, img.at(40, 20)[0]);
    }
    return 0;
}
