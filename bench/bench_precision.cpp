// bench_precision.cpp - the "Precision modes ... error against run time" issue: every
// precision mode on the LCG workload (1, 8, 64, 256 lights), a mixed scene (soft spot
// with exponent, 4x4 area light, directional, ranged point lights, exp2 fog) and stiff
// scenes (shininess 1e4 and 1e6, grazing lights, positions offset to 1e6), 1920x1080:
// run time against error vs the double reference, the Pareto front plotted.
//
//   bench_precision [--quick] [--out DIR] [--reps N]
// writes DIR/precision.csv, precision.json, precision.md, precision.gp and the plot
// precision.png (gnuplot, when installed).
#include "bench_util.hpp"
#include "workload.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

struct Case {
    std::string name, kind, description; // kind: lcg / mixed / stiff
    Scene scene;
    const GBuffer* g = nullptr;
};

/// Pixel-light evaluations per pixel without culling: directional, point, spot and
/// every area sample.
int evaluations(const Scene& s) {
    int n = 0;
    for (const Light& l : s.lights) {
        if (l.type == LightType::Area) n += l.samples * l.samples;
        else if (l.type != LightType::Ambient) n += 1;
    }
    return n;
}

Scene mixed_scene() {
    Scene s;
    s.eye = {0, 0, 3};
    s.ambient = dvec3(0.05);
    s.materials = {Material{dvec3(0.1), dvec3(0.7, 0.6, 0.5), dvec3(0.3), 64}};
    // Spot: soft edge (inner 20 < outer 30 degrees) and exponent 2, aimed at (0.3, 0.1, 0).
    s.lights.push_back(Light::spot({0.5, 0.3, 1.5}, {-0.2, -0.2, -1.5}, {3.0, 3.0, 2.5}, 30, 20, 2.0));
    // Area light 0.6 x 0.6 facing down, 4 x 4 samples.
    s.lights.push_back(Light::area({-0.8, 0.4, 1.2}, {0.6, 0, 0}, {0, -0.6, 0}, {2.0, 2.0, 2.0}, 4));
    s.lights.push_back(Light::directional({0.3, -0.5, -1.0}, {0.3, 0.3, 0.35}));
    // Six point lights with a range and a general attenuation.
    std::uint32_t state = 777;
    auto next = [&] {
        state = state * 1664525u + 1013904223u;
        return double(state >> 8) / 16777216.0;
    };
    for (int j = 0; j < 6; ++j) {
        const double x = -1.6 + 3.2 * next(), y = -0.9 + 1.8 * next(), z = 0.3 + 0.6 * next();
        Light l = Light::point({x, y, z}, {0.4, 0.35 + 0.1 * next(), 0.3}, Attenuation{0.2, 0.5, 1.0});
        l.range = 1.0 + 0.5 * next();
        s.lights.push_back(l);
    }
    s.fog.mode = FogMode::Exp2;
    s.fog.density = 0.25;
    s.fog.color = {0.5, 0.6, 0.7};
    return s;
}

/// Eight LCG lights plus a light near the eye (a highlight Phong's R.V = 1 reaches),
/// a grazing point light and a grazing directional light; everything offset by
/// `offset` in x and y.
Scene stiff_scene(double shininess, dvec3 offset) {
    Scene s = lcg_scene(8, shininess);
    s.eye += offset;
    for (Light& l : s.lights) l.position += offset;
    s.lights.push_back(Light::point(offset + dvec3(0.2, 0.1, 2.5), {0.5, 0.5, 0.5}));
    s.lights.push_back(Light::point(offset + dvec3(2.5, 0.0, 0.05), {1.0, 0.9, 0.8}));      // grazing
    s.lights.push_back(Light::directional({-1.0, 0.0, -0.03}, {0.4, 0.4, 0.4}));            // grazing
    return s;
}

GBuffer offset_gbuffer(const GBuffer& g, dvec3 offset) {
    GBuffer o = g;
    for (std::size_t i = 0; i < o.px.size(); ++i) {
        o.px[i] = float(double(g.px[i]) + offset.x);
        o.py[i] = float(double(g.py[i]) + offset.y);
        o.pz[i] = float(double(g.pz[i]) + offset.z);
    }
    return o;
}

struct Point {
    std::string scene, mode;
    double ms, err;
};

/// The Pareto front of one scene: points no other point beats in both time and error.
std::vector<Point> pareto(std::vector<Point> pts) {
    std::sort(pts.begin(), pts.end(), [](const Point& a, const Point& b) {
        return a.ms < b.ms || (a.ms == b.ms && a.err < b.err);
    });
    std::vector<Point> f;
    double best = std::numeric_limits<double>::infinity();
    for (const Point& p : pts)
        if (p.err < best) {
            f.push_back(p);
            best = p.err;
        }
    return f;
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    ensure_dir(args.out);
    const auto t_start = Clock::now();
    const bool quick = args.quick;
    const int reps = args.reps, warmup = 2;
    const int W = 1920, H = 1080;

    Engine engine;
    GBuffer g = height_field(W, H);
    const dvec3 far{1e6, 1e6, 0};
    GBuffer g_far = offset_gbuffer(g, far);
    Image img(W, H);

    std::vector<Case> cases;
    for (int n : quick ? std::vector<int>{1, 64} : std::vector<int>{1, 8, 64, 256})
        cases.push_back({"lcg" + std::to_string(n), "lcg", std::to_string(n) + " LCG point lights, s = 32",
                         lcg_scene(n, 32), &g});
    cases.push_back({"mixed", "mixed",
                     "soft spot (20/30 deg, exponent 2), 4x4 area, directional, 6 ranged points (kc 0.2 kl 0.5 "
                     "kq 1), exp2 fog 0.25, s = 64",
                     mixed_scene(), &g});
    if (!quick)
        cases.push_back({"stiff_s1e4_1e6", "stiff",
                         "s = 1e4, 8 LCG + near-eye + grazing point + grazing directional, all offset (1e6, 1e6, 0)",
                         stiff_scene(1e4, far), &g_far});
    cases.push_back({"stiff_s1e6_1e6", "stiff",
                     "s = 1e6, 8 LCG + near-eye + grazing point + grazing directional, all offset (1e6, 1e6, 0)",
                     stiff_scene(1e6, far), &g_far});
    if (!quick)
        cases.push_back({"stiff_s1e6_0", "stiff", "as stiff_s1e6_1e6 at the origin (no offset)",
                         stiff_scene(1e6, dvec3(0.0)), &g});

    const ShadeStats first = engine.shade(g, cases.front().scene, img, ShadeOptions{});
    Environment env = environment_of(engine, first.build_options);
    env.note = "rel-error floor " + sci(kRelFloor, 0) + "; PSNR on linear clamped to [0,1]";
    std::printf("%s\n", env.line().c_str());
    std::fflush(stdout);

    Table table;
    std::map<std::string, std::vector<Point>> points;
    std::ostringstream md;
    md << "| scene | mode | ms/frame (min) | Mpl/s | max abs | max rel | mean abs | PSNR dB | non-finite | max sRGB8 | target | other load |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Case& c : cases) {
        const int n_eval = evaluations(c.scene);
        const int step = quick ? (n_eval <= 8 ? 1 : 15) : ref_row_step(*c.g, n_eval);
        ReferenceImage ref = reference_rows(*c.g, c.scene, step);
        std::printf("%s: %s (reference %.0f ms on rows 1/%d)\n", c.name.c_str(), c.description.c_str(), ref.ms, step);
        for (Precision p : all_precisions()) {
            ShadeOptions o;
            o.precision = p;
            ShadeTiming t = time_shade(engine, *c.g, c.scene, img, o, warmup, reps);
            ErrorMetrics e = compare(img, ref);
            const std::string mode = to_string(p);
            const double mpl = double(W) * H * n_eval / (t.kernel.median * 1e-3) / 1e6;
            // Targets of the issue: precise <= 1e-5 max rel on the LCG workload and
            // <= 5e-4 otherwise ("ordinary").
            std::string target = "-";
            if (p == Precision::Precise) {
                const double lim = c.kind == "lcg" ? 1e-5 : 5e-4;
                target = std::string(e.max_rel <= lim && e.nonfinite == 0 ? "ok" : "**MISS**") + " (rel <= " +
                         sci(lim, 0) + (c.kind == "stiff" ? ", stiff" : "") + ")";
            }
            table.add(json{{"scene", c.name}, {"kind", c.kind}, {"description", c.description}, {"mode", mode},
                           {"width", W}, {"height", H}, {"evaluations_per_pixel", n_eval},
                           {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)}, {"mpls", mpl},
                           {"error", to_json(e)}, {"ref_row_step", step}, {"target", target},
                           {"lights_per_pixel", t.last.lights_per_pixel}});
            md << "| " << c.name << " | " << mode << " | " << fmt(t.kernel.median, 2) << " (" << fmt(t.kernel.min, 2)
               << ") | " << fmt(mpl, 0) << " | " << sci(e.max_abs) << " | " << sci(e.max_rel) << " | "
               << sci(e.mean_abs) << " | " << fmt(e.psnr_db, 1) << " | " << e.nonfinite << " | " << e.max_srgb8
               << " | " << target << " | " << load_pct(t.kernel.foreign) << " |\n";
            points[c.name].push_back({c.name, mode, t.kernel.median, std::max(e.max_rel, 1e-9)});
            std::printf("  %-7s %8.2f ms (min %.2f, max %.2f) e2e %8.2f  %6.0f Mpl/s  max rel %.2e  max abs %.2e  "
                        "PSNR %.1f  sRGB8 %d  nonfinite %zu  %s\n",
                        mode.c_str(), t.kernel.median, t.kernel.min, t.kernel.max, t.wall.median, mpl, e.max_rel,
                        e.max_abs, e.psnr_db, e.max_srgb8, e.nonfinite, target.c_str());
            std::fflush(stdout);
        }
    }

    // Plot data: one gnuplot index block per scene (points, then the Pareto front).
    {
        std::ofstream pts(args.out + "/precision_points.dat"), front(args.out + "/precision_front.dat");
        pts << "# ms max_rel mode (one block per scene)\n";
        front << "# Pareto front per scene: ms max_rel mode\n";
        for (const Case& c : cases) {
            pts << "# " << c.name << "\n";
            for (const Point& p : points[c.name]) pts << p.ms << " " << p.err << " " << p.mode << "\n";
            pts << "\n\n";
            front << "# " << c.name << "\n";
            for (const Point& p : pareto(points[c.name])) front << p.ms << " " << p.err << " " << p.mode << "\n";
            front << "\n\n";
        }
        std::ofstream gp(args.out + "/precision.gp");
        gp << "# gnuplot precision.gp (run in the results directory): error against run time\n"
           << "set terminal pngcairo size 1400,900 enhanced font 'Sans,10'\n"
           << "set output 'precision.png'\n"
           << "set logscale xy\nset grid\nset format y '10^{%L}'\n"
           << "set xlabel 'ms per frame (kernel median, 1920x1080, " << engine.device().name << ")' noenhanced\n"
           << "set ylabel 'max relative error vs double reference (|a-b|/max(|b|, 1e-3); 0 shown as 1e-9)'\n"
           << "set title 'clshade precision modes: error against run time (lines: Pareto front per scene)'\n"
           << "set key outside right top\n"
           << "plot ";
        for (std::size_t i = 0; i < cases.size(); ++i) {
            const int lc = int(i) + 1;
            if (i) gp << ", \\\n     ";
            gp << "'precision_front.dat' index " << i << " using 1:2 with lines lc " << lc << " lw 2 notitle, "
               << "'precision_points.dat' index " << i << " using 1:2 with points pt 7 ps 1.3 lc " << lc
               << " title '" << cases[i].name << "' noenhanced, "
               << "'precision_points.dat' index " << i << " using 1:2:3 with labels offset char 0.6,0.6 "
               << "left font ',8' tc lt " << lc << " noenhanced notitle";
        }
        gp << "\n";
    }
    bool plotted = false;
    if (!run_capture("command -v gnuplot").empty()) {
        int st = 0;
        run_capture("cd '" + args.out + "' && gnuplot precision.gp 2>&1", &st);
        plotted = st == 0;
    }

    const double total_s = ms_since(t_start) / 1e3;
    std::ostringstream doc;
    doc << "<!-- " << env.line() << " -->\n\n"
        << "### Precision modes: error against run time (1920x1080" << (quick ? ", --quick" : "") << ")\n\n"
        << "ms/frame = kernel median of " << reps << " after " << warmup << " warm-up calls and at least " << kMinWarmupMs << " ms of them, min in brackets "
           "(machine shared: noisy). Mpl/s counts every directional, point, spot and area-sample evaluation, "
           "culling ignored. Other load = CPU time other processes took during the timed runs, as a share of the machine. Errors against `reference::shade_point<double>` on every row, or every 7th row "
           "(all columns) where the scene is heavy; max rel = max |a-b|/max(|b|, 1e-3). Targets: precise "
           "max rel <= 1e-5 on the LCG workload, <= 5e-4 elsewhere.\n\n"
        << "Scenes: ";
    for (const Case& c : cases) doc << "`" << c.name << "` " << c.description << "; ";
    doc << "\n\n" << md.str() << "\n![error vs run time](precision.png)\n\nRun time " << fmt(total_s, 0) << " s.\n";
    std::ofstream(args.out + "/precision.md") << doc.str();
    json extra{{"quick", quick}, {"reps", reps}, {"warmup", warmup}, {"rel_floor", kRelFloor},
               {"plot", plotted ? "precision.png" : "not drawn (gnuplot missing or failed)"}, {"run_s", total_s}};
    table.write_csv(args.out + "/precision.csv", env.line());
    write_json(args.out + "/precision.json", env, extra, table);
    std::printf("\n%s\nwrote %s/precision.{csv,json,md,gp}%s in %.0f s\n", doc.str().c_str(), args.out.c_str(),
                plotted ? " and precision.png" : " (no plot)", total_s);
    return 0;
}
