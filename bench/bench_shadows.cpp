// bench_shadows.cpp - the shadows issue: 1920x1080, the default scene's geometry (three
// spheres on a plane, the spheres as 64 x 32 UV-sphere occluders), 8 point lights.
// Kernel time unshadowed, with exact shadows and with fast shadows at several grid
// strides, the host time to build the visibility input (every light moved, so every
// plane is rebuilt) and to reuse it (nothing changed), and the fast modes' error
// against the exact one: share of pixels whose visibility differs, max and mean
// absolute image error.
//
//   bench_shadows [--quick] [--out DIR] [--reps N]
// writes DIR/shadows.csv, shadows.json, shadows.md.
#include <clshade/defaults.hpp>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

constexpr int W = 1920, H = 1080;

Scene eight_lights(double jitter) {
    Scene s = default_scene();
    s.lights.clear();
    s.fog = Fog{};
    for (int k = 0; k < 8; ++k) {
        const double a = 6.2831853071795862 * k / 8 + 0.3;
        const dvec3 p(2.8 * std::cos(a), 2.2 + 0.6 * std::sin(3 * a) + jitter, 2.8 * std::sin(a));
        s.lights.push_back(Light::point(p, dvec3(1.2 + 0.1 * k, 1.1, 1.0 - 0.05 * k)));
    }
    return s;
}

struct Row {
    std::string mode;
    int stride = 0;
    Stats kernel, build, reuse;
    double rays = 0;
    double differ = 0, max_abs = 0, mean_abs = 0;
};

} // namespace

int main(int argc, char** argv) {
    early_environment();
    const Args args = parse_args(argc, argv);
    Engine engine;
    const GBuffer g = ray_cast_gbuffer(default_shapes(), default_camera(), W, H);
    std::size_t lit = 0;
    for (std::size_t i = 0; i < g.pixel_count(); ++i) lit += !g.is_background(i);
    const DeviceInfo& dev = engine.device();
    std::printf("# bench_shadows: %d x %d (%zu lit), 8 point lights, default scene geometry; device %s / %s; "
                "host flags %s; %d reps\n",
                W, H, lit, dev.platform.c_str(), dev.name.c_str(), CLSHADE_BENCH_CXX_FLAGS, args.reps);

    auto run_mode = [&](const std::string& mode, bool shadows, ShadowMode m, int stride, Image& out) {
        Row r;
        r.mode = mode;
        r.stride = stride;
        ShadeOptions o;
        o.shadows = m;
        o.shadow_stride = std::max(stride, 2);
        Scene base = eight_lights(0);
        if (!shadows)
            for (Light& l : base.lights) l.shadows = false;
        ShadeStats st;
        engine.shade(g, base, out, o); // warm-up: program built, visibility built
        std::vector<double> kernel, build, reuse, rays;
        ForeignLoad load;
        for (int rep = 0; rep < args.reps; ++rep) {
            st = engine.shade(g, base, out, o); // everything reused
            kernel.push_back(st.kernel_ms);
            reuse.push_back(st.shadow_ms);
            if (!shadows) continue;
            Scene moved = eight_lights(1e-7 * (rep + 1)); // every light moved: every plane rebuilt
            Image tmp(W, H);
            const ShadeStats sb = engine.shade(g, moved, tmp, o);
            build.push_back(sb.shadow_ms);
            rays.push_back(double(sb.shadow_rays));
        }
        r.kernel = stats_of(kernel);
        r.kernel.foreign = load.fraction();
        r.reuse = stats_of(reuse);
        r.build = stats_of(build);
        r.rays = rays.empty() ? 0 : stats_of(rays).median;
        engine.shade(g, base, out, o);
        return r;
    };

    std::vector<Row> rows;
    Image unshadowed(W, H), exact(W, H), fast(W, H);
    rows.push_back(run_mode("unshadowed", false, ShadowMode::Exact, 0, unshadowed));
    rows.push_back(run_mode("exact", true, ShadowMode::Exact, 0, exact));
    const std::vector<int> strides = args.quick ? std::vector<int>{4, 16} : std::vector<int>{2, 4, 8, 16, 32};
    for (int s : strides) {
        Row r = run_mode("fast", true, ShadowMode::Fast, s, fast);
        std::size_t differ = 0;
        double max_abs = 0, sum = 0;
        for (std::size_t i = 0; i < g.pixel_count(); ++i) {
            bool d = false;
            for (int c = 0; c < 3; ++c) {
                const double e = std::fabs(double(fast.rgb[3 * i + std::size_t(c)]) - exact.rgb[3 * i + std::size_t(c)]);
                d = d || e > 0;
                max_abs = std::max(max_abs, e);
                sum += e;
            }
            differ += d;
        }
        r.differ = double(differ) / double(lit);
        r.max_abs = max_abs;
        r.mean_abs = sum / (3.0 * double(lit));
        rows.push_back(r);
    }

    // Tables: stdout, CSV, JSON, Markdown.
    std::filesystem::create_directories(args.out);
    std::ofstream csv(args.out + "/shadows.csv"), md(args.out + "/shadows.md");
    csv << "mode,stride,kernel_ms_median,kernel_ms_min,kernel_ms_max,build_ms_median,reuse_ms_median,rays,"
           "pixels_differ_share,max_abs_error,mean_abs_error\n";
    md << "| shadows | kernel ms (median, min-max) | x unshadowed | build ms (all 8 planes) | reuse ms | rays "
          "| pixels whose visibility differs | max abs error | mean abs error |\n|---|---|---|---|---|---|---|---|---|\n";
    json j{{"bench", "shadows"}, {"width", W}, {"height", H}, {"lit_pixels", lit},
           {"device", dev.platform + " / " + dev.name}, {"reps", args.reps}, {"rows", json::array()}};
    const double base_ms = rows[0].kernel.median;
    for (const Row& r : rows) {
        const std::string name = r.mode == "fast" ? "fast, stride " + std::to_string(r.stride) : r.mode;
        std::printf("%-18s kernel %7.2f ms (%5.2fx)  build %8.1f ms  reuse %6.2f ms  rays %10.0f  differ %7.4f%%  "
                    "max %.4g  mean %.3g  (foreign load %s)\n",
                    name.c_str(), r.kernel.median, r.kernel.median / base_ms, r.build.median, r.reuse.median, r.rays,
                    100 * r.differ, r.max_abs, r.mean_abs, load_pct(r.kernel.foreign).c_str());
        csv << r.mode << ',' << r.stride << ',' << r.kernel.median << ',' << r.kernel.min << ',' << r.kernel.max << ','
            << r.build.median << ',' << r.reuse.median << ',' << r.rays << ',' << r.differ << ',' << r.max_abs << ','
            << r.mean_abs << '\n';
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %.2f (%.2f-%.2f) | %.2f | %s | %.2f | %s | %s | %s | %s |\n", name.c_str(),
                      r.kernel.median, r.kernel.min, r.kernel.max, r.kernel.median / base_ms,
                      r.mode == "unshadowed" ? "-" : (std::to_string(int(std::lround(r.build.median)))).c_str(),
                      r.reuse.median, r.mode == "unshadowed" ? "-" : std::to_string(std::llround(r.rays)).c_str(),
                      r.mode == "fast" ? (std::to_string(100 * r.differ).substr(0, 6) + "%").c_str() : "-",
                      r.mode == "fast" ? std::to_string(r.max_abs).c_str() : "-",
                      r.mode == "fast" ? std::to_string(r.mean_abs).c_str() : "-");
        md << line;
        j["rows"].push_back(json{{"mode", r.mode}, {"stride", r.stride}, {"kernel_ms", to_json(r.kernel)},
                                 {"build_ms", to_json(r.build)}, {"reuse_ms", to_json(r.reuse)}, {"rays", r.rays},
                                 {"pixels_differ_share", r.differ}, {"max_abs_error", r.max_abs},
                                 {"mean_abs_error", r.mean_abs}});
    }
    std::ofstream(args.out + "/shadows.json") << j.dump(2) << '\n';
    return 0;
}
