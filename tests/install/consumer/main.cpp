// A program built against an installed clshade (scripts/check_install.sh), through the
// CMake package and through pkg-config, static and shared. It uses only the umbrella
// header, and what a relighting tool does: writes a G-buffer EXR of a 32 x 32 sphere,
// reads it back, shades it, writes the result as EXR and PNG, reads the EXR back, and
// checks it against the engine's image (bit for bit) and a pixel against the
// reference. So OpenCL, the kernels, OpenImageIO and Imath all link and run outside the
// source tree. Usage: consumer [DIR] (default: the current directory).
#include <clshade/clshade.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

int main(int argc, char** argv) try {
    using namespace clshade;
    const std::string dir = argc > 1 ? argv[1] : ".";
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
    const std::string gb_path = dir + "/consumer_gbuffer.exr", out_exr = dir + "/consumer_out.exr",
                      out_png = dir + "/consumer_out.png";
    write_gbuffer_exr(gb_path, g);
    const GBuffer in = read_gbuffer_exr(gb_path);

    Scene scene;
    scene.materials = {Material::plastic({0.8, 0.3, 0.2}, 32)};
    scene.lights = {Light::point({2, 2, 2}, {6, 6, 6})};
    Engine engine;
    const Image img = engine.shade(in, scene);
    write_image(out_exr, img);
    write_image(out_png, img);
    const Image back = read_image(out_exr);
    if (back.width != img.width || back.height != img.height) {
        std::fprintf(stderr, "consumer: %s is %d x %d, shaded %d x %d\n", out_exr.c_str(), back.width, back.height,
                     img.width, img.height);
        return 1;
    }
    for (int y = 0; y < img.height; ++y)
        if (std::memcmp(back.at(0, y), img.at(0, y), sizeof(float) * 3 * std::size_t(img.width)) != 0) {
            std::fprintf(stderr, "consumer: %s row %d differs from the shaded image\n", out_exr.c_str(), y);
            return 1;
        }
    const Image ref = reference::shade_image<double>(g, scene);
    const float* a = img.at(16, 16);
    const float* b = ref.at(16, 16);
    const double err = std::fabs(a[0] - b[0]) / std::fmax(std::fabs(b[0]), 1e-3);
    std::printf("clshade %s on %s: read %s, wrote %s and %s; pixel (16, 16) = %.6f, reference %.6f, "
                "rel error %.2e\n",
                version(), engine.device().name.c_str(), gb_path.c_str(), out_exr.c_str(), out_png.c_str(), a[0], b[0],
                err);
    return err < 1e-5 && a[0] > 0 ? 0 : 1;
} catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
}
