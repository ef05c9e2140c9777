// bench_penumbra: the area light's penumbra against the converged one (docs/picture.md,
// "Penumbrae"). The default scene lit by its area light alone (no ambient, no fog), one
// sample per pixel at 240 x 135; the converged image is k = 64 (read from --converged
// PATH when that file exists, else rendered and written there, so a build with another
// sample pattern is measured against the same converged image). Per k: over the
// penumbra pixels (0.02 < visibility < 0.98 at k = 64, visibility = shadowed / open),
// the RMS, max and mean of the linear red channel's error; the RMS of the error
// box-filtered over 9 x 9 pixels (within the penumbra), which keeps bands wider than the
// box and averages noise away; the banded RMS: the error's mean over the pixels of each
// of 32 bins of converged visibility, RMS over the pixels (a grid's error is a staircase
// in the visibility, the same wherever the penumbra runs; noise averages out of a bin);
// and the RMS of the open (unshadowed) image's error over the lit pixels,
// what the fixed shading positions cost. At 240 x 135 a band of the 4 x 4 grid is about a
// pixel wide; the same measures are also taken at the demo's 960 x 540, on the window
// x in [400, 800), y in [300, 440) of its G-buffer (the floor's penumbrae right of the
// red and under the gold sphere), shaded alone (converged: k = 64, rendered each run).
// Writes OUT/penumbra_LABEL.json and OUT/penumbra.md (a row per label found).
//
//   bench_penumbra [--out DIR] [--label NAME] [--converged PATH]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <clshade/defaults.hpp>
#include <clshade/engine.hpp>
#include <clshade/io.hpp>
#include <clshade/render.hpp>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

constexpr int kBox = 4; // the low-pass filter: (2 kBox + 1)^2 pixels
constexpr int kCropX = 400, kCropY = 300, kCropW = 400, kCropH = 140;

Image draw(Engine& engine, const RenderScene& base, int k, bool shadows) {
    RenderScene r = base;
    r.scene.lights[0].samples = k;
    RenderOptions o;
    o.samples = 1;
    o.mesh_shadows = shadows;
    if (!shadows) r.scene.occluders.clear();
    return render(engine, r, o);
}

/// Window [x0, x0 + w) x [y0, y0 + h) of g (positions, normals, materials).
GBuffer window(const GBuffer& g, int x0, int y0, int w, int h) {
    GBuffer c(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x0 + x, y0 + y), j = c.index(x, y);
            c.px[j] = g.px[i], c.py[j] = g.py[i], c.pz[j] = g.pz[i];
            c.nx[j] = g.nx[i], c.ny[j] = g.ny[i], c.nz[j] = g.nz[i];
            c.material[j] = g.material_at(i);
        }
    return c;
}

json measure(const Image& img, const Image& open_img, const Image& conv, const Image& open_conv) {
    const int kW = img.width, kH = img.height;
    const std::size_t n = std::size_t(kW) * std::size_t(kH);
    std::vector<double> err(n, 0.0);
    std::vector<std::uint8_t> pen(n, 0);
    constexpr int kBins = 32;
    std::vector<double> bin_sum(kBins, 0.0), bin_n(kBins, 0.0);
    std::vector<int> bin_of(n, 0);
    double sum2 = 0, sum = 0, mx = 0, open2 = 0;
    std::size_t np = 0, nlit = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double o = open_conv.rgb[3 * i], c = conv.rgb[3 * i];
        if (o > 1e-4) {
            const double d = open_img.rgb[3 * i] - o;
            open2 += d * d;
            ++nlit;
        }
        if (!(o > 1e-4)) continue;
        const double vis = c / o;
        if (vis < 0.02 || vis > 0.98) continue;
        pen[i] = 1;
        err[i] = img.rgb[3 * i] - c;
        bin_of[i] = std::min(kBins - 1, int((vis - 0.02) / 0.96 * kBins));
        bin_sum[std::size_t(bin_of[i])] += err[i];
        bin_n[std::size_t(bin_of[i])] += 1;
        sum2 += err[i] * err[i];
        sum += err[i];
        mx = std::max(mx, std::fabs(err[i]));
        ++np;
    }
    double low2 = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (!pen[std::size_t(y) * std::size_t(kW) + std::size_t(x)]) continue;
            double s = 0;
            int m = 0;
            for (int dy = -kBox; dy <= kBox; ++dy)
                for (int dx = -kBox; dx <= kBox; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= kW || yy >= kH) continue;
                    const std::size_t j = std::size_t(yy) * std::size_t(kW) + std::size_t(xx);
                    if (pen[j]) s += err[j], ++m;
                }
            low2 += (s / m) * (s / m);
        }
    double banded2 = 0;
    for (int b = 0; b < kBins; ++b)
        if (bin_n[std::size_t(b)] > 0) banded2 += bin_sum[std::size_t(b)] * bin_sum[std::size_t(b)] / bin_n[std::size_t(b)];
    return json{{"penumbra_pixels", np},
                {"banded_rms", std::sqrt(banded2 / double(np))},
                {"rms", std::sqrt(sum2 / double(np))},
                {"max", mx},
                {"mean", sum / double(np)},
                {"lowpass_rms", std::sqrt(low2 / double(np))},
                {"open_rms", std::sqrt(open2 / double(nlit))}};
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    std::string label = "after", converged = args.out + "/penumbra_converged_k64.exr";
    for (std::size_t i = 0; i + 1 < args.rest.size(); ++i) {
        if (args.rest[i] == "--label") label = args.rest[i + 1];
        if (args.rest[i] == "--converged") converged = args.rest[i + 1];
    }
    ensure_dir(args.out);
    Engine engine;
    constexpr int kW = 240, kH = 135;
    RenderScene rs = default_render_scene(kW, kH);
    Light area;
    for (const Light& l : rs.scene.lights)
        if (l.type == LightType::Area) area = l;
    rs.scene.lights = {area};
    rs.scene.ambient = {0, 0, 0};
    rs.scene.fog = Fog{};

    Image conv;
    if (std::filesystem::exists(converged)) {
        conv = read_image(converged);
    } else {
        conv = draw(engine, rs, 64, true);
        write_image(converged, conv);
    }
    const Image open_conv = draw(engine, rs, 64, false);
    json rows = json::array();
    for (int k : {4, 8, 16}) {
        const auto t0 = Clock::now();
        const Image img = draw(engine, rs, k, true);
        const double ms = ms_since(t0);
        json r = measure(img, draw(engine, rs, k, false), conv, open_conv);
        r["k"] = k;
        r["label"] = label;
        r["render_ms"] = ms;
        std::printf("%s k = %2d: RMS %.5f, max %.4f, mean %+.6f, low-pass RMS %.5f, banded RMS %.5f (over %zu penumbra "
                    "pixels); open RMS %.2e\n",
                    label.c_str(), k, r["rms"].get<double>(), r["max"].get<double>(), r["mean"].get<double>(),
                    r["lowpass_rms"].get<double>(), r["banded_rms"].get<double>(), r["penumbra_pixels"].get<std::size_t>(),
                    r["open_rms"].get<double>());
        r["size"] = "240 x 135";
        rows.push_back(r);
    }

    // The demo's resolution: a window of its G-buffer, shaded alone.
    RenderScene big = default_render_scene(960, 540);
    big.scene.lights = rs.scene.lights;
    big.scene.ambient = {0, 0, 0};
    big.scene.fog = Fog{};
    GBuffer full;
    RenderOptions ro;
    ro.samples = 1;
    render(engine, big, ro, &full);
    const GBuffer win = window(full, kCropX, kCropY, kCropW, kCropH);
    Scene lit = big.scene, open_scene = big.scene;
    lit.occluders.insert(lit.occluders.end(), big.meshes.begin(), big.meshes.end());
    auto shade_k = [&](const Scene& s, int k) {
        Scene q = s;
        q.lights[0].samples = k;
        return engine.shade(win, q);
    };
    const Image wconv = shade_k(lit, 64), wopen = shade_k(open_scene, 64);
    for (int k : {4, 8}) {
        json r = measure(shade_k(lit, k), shade_k(open_scene, k), wconv, wopen);
        r["k"] = k;
        r["label"] = label;
        r["size"] = "960 x 540 window";
        std::printf("%s k = %2d, 960 x 540 window: RMS %.5f, max %.4f, mean %+.6f, low-pass RMS %.5f, banded RMS %.5f "
                    "(over %zu penumbra pixels)\n",
                    label.c_str(), k, r["rms"].get<double>(), r["max"].get<double>(), r["mean"].get<double>(),
                    r["lowpass_rms"].get<double>(), r["banded_rms"].get<double>(),
                    r["penumbra_pixels"].get<std::size_t>());
        rows.push_back(r);
    }
    const Environment env = environment_of(engine, "");
    json j{{"environment_line", env.line()}, {"label", label}, {"converged", converged}, {"rows", rows}};
    std::ofstream(args.out + "/penumbra_" + label + ".json") << j.dump(2) << "\n";

    // The table: every label's rows found in OUT.
    std::ofstream md(args.out + "/penumbra.md");
    md << "Penumbra error against k = 64, default scene lit by its area light alone, 1 sample per pixel, linear "
          "red; `bench_penumbra`. 240 x 135: against the grid's k = 64 (bench/results/penumbra_converged_k64.exr); "
          "960 x 540 window: against k = 64 of the same pattern.\n\n"
       << "| pattern | size | k | RMS | max | mean | low-pass RMS (9 x 9) | banded RMS (32 visibility bins) | open RMS (lit pixels) |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& e : std::filesystem::directory_iterator(args.out)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("penumbra_", 0) != 0 || e.path().extension() != ".json") continue;
        json f = json::parse(std::ifstream(e.path()));
        md << "<!-- " << f["environment_line"].get<std::string>() << " -->\n";
        for (const json& r : f["rows"])
            md << "| " << r["label"].get<std::string>() << " | " << r["size"].get<std::string>() << " | "
               << r["k"].get<int>() << " | "
               << fmt(r["rms"].get<double>(), 5) << " | " << fmt(r["max"].get<double>(), 4) << " | "
               << sci(r["mean"].get<double>(), 2) << " | " << fmt(r["lowpass_rms"].get<double>(), 5) << " | "
               << fmt(r["banded_rms"].get<double>(), 5) << " | "
               << (r.contains("open_rms") && r["size"] == "240 x 135" ? sci(r["open_rms"].get<double>(), 2) : "-")
               << " |\n";
    }
    return 0;
}
