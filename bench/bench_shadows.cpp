// bench_shadows.cpp - the shadows issue: 1920x1080, the default scene's geometry (three
// spheres on a plane, the spheres as 64 x 32 UV-sphere occluders), 8 point lights.
// Kernel time unshadowed, with exact shadows and with fast shadows at several grid
// strides, the host time to build the visibility input (every light moved, so every
// plane is rebuilt) and to reuse it (nothing changed), all in the same run, and the
// fast modes' error against the exact one: share of pixels whose visibility differs,
// max and mean absolute image error. The goal (the issue): the fast build within one
// frame's kernel, the same lights unshadowed; every row times that kernel in its own
// loop, a call beside each of its calls, and takes its ratios from it (the machine's
// speed drifts over a run: a baseline measured once, first, skewed the later rows). The G-buffer is one frame with an
// identity (ShadeOptions::frame_id), as a relighting batch's is; one more line
// measures the reuse without it (the points compared with the last call's).
//
//   bench_shadows [--quick] [--out DIR] [--reps N]
// writes DIR/shadows.csv, shadows.json, shadows.md, shadows.gp and the plot
// shadows.png (error against build time; gnuplot, when installed).
#include <clshade/defaults.hpp>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

constexpr int W = 1920, H = 1080;

struct Row {
    std::string mode;
    int stride = 0;
    Stats kernel, build, reuse;
    Stats unshadowed; ///< the same lights unshadowed, measured in this row's own loop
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
        o.frame_id = 1; // the one G-buffer of this bench
        Scene base = default_scene_eight_lights(0);
        if (!shadows)
            for (Light& l : base.lights) l.shadows = false;
        ShadeStats st;
        engine.shade(g, base, out, o); // warm-up: program built, visibility built
        Scene off = base; // the baseline: the same lights unshadowed, in the same loop
        for (Light& l : off.lights) l.shadows = false;
        Image tmp(W, H);
        engine.shade(g, off, tmp, o);
        std::vector<double> kernel, build, reuse, rays, unshadowed;
        ForeignLoad load;
        for (int rep = 0; rep < args.reps; ++rep) {
            st = engine.shade(g, base, out, o); // everything reused
            kernel.push_back(st.kernel_ms);
            reuse.push_back(st.shadow_ms);
            unshadowed.push_back(shadows ? engine.shade(g, off, tmp, o).kernel_ms : st.kernel_ms);
            if (!shadows) continue;
            Scene moved = default_scene_eight_lights(1e-7 * (rep + 1)); // every light moved: every plane rebuilt
            const ShadeStats sb = engine.shade(g, moved, tmp, o);
            build.push_back(sb.shadow_ms);
            rays.push_back(double(sb.shadow_rays));
        }
        r.kernel = stats_of(kernel);
        r.unshadowed = stats_of(unshadowed);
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
    const std::vector<int> strides =
        args.quick ? std::vector<int>{4, 16, 32} : std::vector<int>{2, 4, 8, 16, 32, 64};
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
    // Reuse without a frame id (ShadeOptions::frame_id 0): the points are compared with
    // the last call's, every call.
    Stats compared;
    {
        ShadeOptions o;
        o.shadows = ShadowMode::Fast;
        Scene base = default_scene_eight_lights(0);
        engine.shade(g, base, fast, o);
        std::vector<double> v;
        for (int rep = 0; rep < args.reps; ++rep) v.push_back(engine.shade(g, base, fast, o).shadow_ms);
        compared = stats_of(v);
    }

    // Tables: stdout, CSV, JSON, Markdown.
    std::filesystem::create_directories(args.out);
    std::ofstream csv(args.out + "/shadows.csv"), md(args.out + "/shadows.md");
    csv << "mode,stride,kernel_ms_median,kernel_ms_min,kernel_ms_max,unshadowed_kernel_ms_median,build_ms_median,"
           "build_ms_min,reuse_ms_median,rays,"
           "pixels_differ_share,max_abs_error,mean_abs_error,foreign_load\n";
    md << "| shadows | kernel ms median (min) | unshadowed kernel ms, same loop (median) | x unshadowed | build ms "
          "median (min), all 8 planes | build / unshadowed kernel | reuse ms | rays | pixels whose visibility differs | "
          "max abs error | mean abs error | other load |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    json j{{"bench", "shadows"}, {"width", W}, {"height", H}, {"lit_pixels", lit},
           {"device", dev.platform + " / " + dev.name}, {"reps", args.reps}, {"rows", json::array()}};
    // The plot's dashed line: the unshadowed kernel timed in the default stride's loop.
    double base_ms = rows[0].kernel.median;
    for (const Row& r : rows)
        if (r.mode == "fast" && r.stride == ShadeOptions{}.shadow_stride) base_ms = r.unshadowed.median;
    auto fmt2 = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.2f", v);
        return std::string(b);
    };
    auto fmt_g = [](double v) {
        char b[32];
        std::snprintf(b, sizeof b, "%.3g", v);
        return std::string(b);
    };
    for (const Row& r : rows) {
        const std::string name = r.mode == "fast" ? "fast, stride " + std::to_string(r.stride) +
                                                        (r.stride == ShadeOptions{}.shadow_stride ? " (default)" : "")
                                                  : r.mode;
        const bool shadowed = r.mode != "unshadowed", is_fast = r.mode == "fast";
        const double row_base = r.unshadowed.median; // the row's own unshadowed kernel
        std::printf("%-18s kernel %7.2f ms (min %7.2f, %5.2fx)  build %8.2f ms (min %8.2f, %5.2fx the unshadowed kernel, "
                    "%.2f ms in the same loop)  reuse %6.2f ms  rays %9.0f  differ %8.4f%%  max %.4g  mean %.3g  (other "
                    "load %s)\n",
                    name.c_str(), r.kernel.median, r.kernel.min, r.kernel.median / row_base, r.build.median, r.build.min,
                    r.build.median / row_base, row_base, r.reuse.median, r.rays, 100 * r.differ, r.max_abs, r.mean_abs,
                    load_pct(r.kernel.foreign).c_str());
        csv << r.mode << ',' << r.stride << ',' << r.kernel.median << ',' << r.kernel.min << ',' << r.kernel.max << ','
            << r.unshadowed.median << ',' << r.build.median << ',' << r.build.min << ',' << r.reuse.median << ',' << r.rays << ',' << r.differ << ','
            << r.max_abs << ',' << r.mean_abs << ',' << r.kernel.foreign << '\n';
        md << "| " << name << " | " << fmt2(r.kernel.median) << " (" << fmt2(r.kernel.min) << ") | "
           << fmt2(row_base) << " | " << fmt2(r.kernel.median / row_base) << " | "
           << (shadowed ? fmt2(r.build.median) + " (" + fmt2(r.build.min) + ")" : "-") << " | "
           << (shadowed ? fmt2(r.build.median / row_base) : "-") << " | " << fmt2(r.reuse.median) << " | "
           << (shadowed ? std::to_string(std::llround(r.rays)) : "-") << " | "
           << (is_fast ? fmt_g(100 * r.differ) + "%" : "-") << " | " << (is_fast ? fmt_g(r.max_abs) : "-") << " | "
           << (is_fast ? fmt_g(r.mean_abs) : "-") << " | " << load_pct(r.kernel.foreign) << " |\n";
        j["rows"].push_back(json{{"mode", r.mode}, {"stride", r.stride}, {"kernel_ms", to_json(r.kernel)},
                                 {"unshadowed_kernel_ms", to_json(r.unshadowed)},
                                 {"build_ms", to_json(r.build)}, {"reuse_ms", to_json(r.reuse)}, {"rays", r.rays},
                                 {"pixels_differ_share", r.differ}, {"max_abs_error", r.max_abs},
                                 {"mean_abs_error", r.mean_abs}});
    }
    std::printf("reuse without a frame id (points compared): %.2f ms (min %.2f)\n", compared.median, compared.min);
    md << "\nReuse without a frame id (ShadeOptions::frame_id 0: the points compared with the last call's): "
       << fmt2(compared.median) << " ms (min " << fmt2(compared.min) << ").\n";
    j["reuse_compared_ms"] = to_json(compared);
    // The plot: each fast stride's error against its build time, exact at the floor.
    {
        std::ofstream dat(args.out + "/shadows_points.dat");
        dat << "# build_ms_median share_differ max_abs mean_abs label (errors of 0 drawn at 1e-9)\n";
        for (const Row& r : rows) {
            if (r.mode == "unshadowed") continue;
            const std::string label = r.mode == "fast" ? "s=" + std::to_string(r.stride) : "exact";
            auto floor0 = [](double v) { return v > 0 ? v : 1e-9; };
            dat << r.build.median << ' ' << floor0(r.differ) << ' ' << floor0(r.max_abs) << ' ' << floor0(r.mean_abs)
                << ' ' << label << '\n';
        }
        // The x range holds every point and the dashed kernel line, with a margin (log axis).
        double lo = base_ms, hi = base_ms;
        for (const Row& r : rows)
            if (r.mode != "unshadowed") {
                lo = std::min(lo, r.build.median);
                hi = std::max(hi, r.build.median);
            }
        std::ofstream gp(args.out + "/shadows.gp");
        gp << "# gnuplot shadows.gp (run in the results directory): fast shadows' error against build time\n"
           << "set terminal pngcairo size 1200,800 enhanced font 'Sans,10'\n"
           << "set output 'shadows.png'\n"
           << "set logscale xy\nset grid\nset format y '10^{%L}'\nset yrange [5e-10:2]\n"
           << "set xrange [" << lo / 1.5 << ":" << hi * 1.5 << "]\n"
           << "set xlabel 'ms to build the visibility of 8 point lights at 1920x1080 (median; s = fast grid stride)'\n"
           << "set ylabel 'error against exact visibility (0 drawn at 1e-9)'\n"
           << "set title 'clshade shadows: error against build time (the unshadowed kernel beside the default stride: "
           << fmt2(base_ms) << " ms, dashed)'\n"
           << "set key top right\n"
           << "set arrow from " << base_ms << ", graph 0 to " << base_ms << ", graph 1 nohead dt 2 lc rgb 'gray40'\n"
           << "plot 'shadows_points.dat' using 1:2 with linespoints pt 7 ps 1.3 lc 1 title 'share of pixels whose "
              "visibility differs', \\\n"
           << "     '' using 1:3 with linespoints pt 5 ps 1.2 lc 2 title 'max abs image error', \\\n"
           << "     '' using 1:4 with linespoints pt 9 ps 1.3 lc 3 title 'mean abs image error', \\\n"
           << "     '' using 1:2:5 with labels offset char 0.8,0.8 left font ',9' notitle\n";
    }
    bool plotted = false;
    if (!run_capture("command -v gnuplot").empty()) {
        int status = 0;
        run_capture("cd '" + args.out + "' && gnuplot shadows.gp 2>&1", &status);
        plotted = status == 0;
    }
    j["plot"] = plotted ? "shadows.png" : "not drawn (gnuplot missing or failed)";
    std::ofstream(args.out + "/shadows.json") << j.dump(2) << '\n';
    return 0;
}
