// Writes tiny G-buffer seeds for fuzz_gbuffer with the library's own writer: float and
// half, with and without material and mask, a background pixel, a bad value, 1 x 1.
//   clshade_fuzz_seeds tests/data/fuzz/gbuffer
#include <clshade/gbuffer.hpp>
#include <clshade/io.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

using namespace clshade;

namespace {

GBuffer make(int w, int h, bool material, bool coverage) {
    GBuffer g(w, h, material, coverage);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(x) - 0.5f * float(w);
            g.py[i] = float(y) - 0.5f * float(h);
            g.pz[i] = -1.0f;
            g.nx[i] = 0.0f;
            g.ny[i] = 0.0f;
            g.nz[i] = 1.0f;
            if (material) g.material[i] = std::uint32_t((x + y) % 2);
            if (coverage) g.coverage[i] = (x + y) % 3 ? 1.0f : 0.0f;
        }
    return g;
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s <output dir>\n", argv[0]);
        return 2;
    }
    const std::string dir = argv[1];
    try {
        write_gbuffer_exr(dir + "/float_4x3.exr", make(4, 3, false, false));
        write_gbuffer_exr(dir + "/half_4x3.exr", make(4, 3, false, false), {true});
        write_gbuffer_exr(dir + "/material_mask_5x4.exr", make(5, 4, true, true));
        write_gbuffer_exr(dir + "/half_material_3x3.exr", make(3, 3, true, false), {true});
        write_gbuffer_exr(dir + "/one_pixel.exr", make(1, 1, true, true));
        GBuffer bg = make(4, 2, false, false);
        bg.nx[0] = bg.ny[0] = bg.nz[0] = 0.0f; // background by zero normal
        bg.px[0] = std::numeric_limits<float>::infinity();
        write_gbuffer_exr(dir + "/background_inf_4x2.exr", bg);
        GBuffer bad = make(3, 2, true, false);
        bad.ny[4] = std::numeric_limits<float>::quiet_NaN();
        bad.material[2] = 7;
        write_gbuffer_exr(dir + "/bad_pixels_3x2.exr", bad);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
