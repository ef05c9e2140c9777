// bench_specialise.cpp - the "Leave out what a scene does not need" issue: the
// specialised kernel against the generic one, tiled culling of ranged lights, the
// threshold culling of unranged lights (a precision trade), and program build time
// (cold, from PoCL's disk cache, from the engine's cache). 1920x1080 height field.
//
//   bench_specialise [--quick] [--out DIR] [--reps N]
// writes DIR/specialise.csv, specialise.json, specialise.md.
#include "bench_util.hpp"
#include "workload.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

constexpr int W = 1920, H = 1080;

struct Lcg {
    std::uint32_t state;
    double operator()() {
        state = state * 1664525u + 1013904223u;
        return double(state >> 8) / 16777216.0;
    }
};

/// The height field's surface height at world (x, y) (bench/workload.hpp).
double surface_z(double x, double y) { return 0.25 * std::sin(3 * (x / 1.7778)) * std::cos(2 * y); }

Scene base_scene() {
    Scene s;
    s.eye = {0, 0, 3};
    s.ambient = dvec3(0.1);
    s.materials = {Material{dvec3(0.1), dvec3(0.7, 0.6, 0.5), dvec3(0.3), 32}};
    return s;
}

struct Case {
    std::string name, description;
    Scene scene;
};

std::vector<Case> feature_cases() {
    std::vector<Case> v;
    {
        Scene s = base_scene();
        s.ambient = dvec3(0.2);
        s.lights.push_back(Light::directional({0.3, -0.5, -1.0}, {1.0, 0.95, 0.9}));
        v.push_back({"ambient_dir", "ambient 0.2 + 1 directional", s});
    }
    {
        Scene s = lcg_scene(4, 32);
        s.materials[0].ks = dvec3(0.0);
        v.push_back({"point4_noks", "4 LCG point lights, ks = 0 (no specular)", s});
    }
    {
        Scene s = lcg_scene(8, 32);
        s.lights.push_back(Light::spot({0.5, 0.3, 1.5}, {-0.2, -0.2, -1.5}, {2.0, 2.0, 1.8}, 30, 20, 2.0));
        s.lights.push_back(Light::spot({-0.9, -0.4, 1.2}, {0.3, 0.2, -1.2}, {1.5, 1.7, 2.0}, 25, 25, 0.0));
        s.fog.mode = FogMode::Exp;
        s.fog.density = 0.2;
        s.fog.color = {0.5, 0.6, 0.7};
        v.push_back({"point8_spot2_fog", "8 LCG points + soft spot (20/30 deg, e = 2) + hard spot (25 deg) + exp fog", s});
    }
    {
        Scene s = base_scene();
        s.lights.push_back(Light::area({-0.3, 0.2, 1.2}, {0.8, 0, 0}, {0, -0.8, 0}, {3.0, 3.0, 3.0}, 4));
        v.push_back({"area1", "1 area light 0.8 x 0.8, 4 x 4 samples", s});
    }
    return v;
}

/// n point lights scattered over the G-buffer, 0.02-0.1 above the surface, colour
/// 0.003-0.01, radius 0.05 (so att stays bounded); ranged: range 0.15-0.3.
Scene scattered(int n, bool ranged, double colour_scale = 1.0, std::uint32_t seed = 4242) {
    Scene s = base_scene();
    Lcg r{seed};
    for (int j = 0; j < n; ++j) {
        const double x = -1.7778 + 3.5556 * r(), y = -1.0 + 2.0 * r();
        const double z = surface_z(x, y) + 0.02 + 0.08 * r();
        const double c = (0.003 + 0.007 * r()) * colour_scale;
        Light l = Light::point({x, y, z}, {c, c * (0.8 + 0.2 * r()), c * (0.7 + 0.3 * r())});
        l.radius = 0.05;
        if (ranged) l.range = 0.15 + 0.15 * r();
        s.lights.push_back(l);
    }
    return s;
}

/// Child: a fresh Engine in a process whose POCL_CACHE_DIR is fresh (set by the
/// parent): the truly cold first use, then a repeat (engine cache), then a second
/// fresh Engine (PoCL's disk cache warm, engine cache empty). One JSON line.
int build_child(const std::string& which) {
    const auto t0 = Clock::now();
    Engine a;
    const double ctor_ms = ms_since(t0);
    GBuffer g = height_field(W, H);
    Image img(W, H);
    std::vector<Case> cs = feature_cases();
    ShadeOptions o;
    o.kernel = which == "generic" ? KernelKind::Generic : KernelKind::Specialised;
    const Scene& scene = cs[2].scene; // point8_spot2_fog
    const ShadeStats first = a.shade(g, scene, img, o);
    const ShadeStats second = a.shade(g, scene, img, o);
    const ShadeStats third = a.shade(g, scene, img, o);
    const ProgramCacheStats cs_a = a.cache_stats();
    Engine b;
    const ShadeStats pocl_cached = b.shade(g, scene, img, o);
    json j{{"engine_ctor_ms", ctor_ms},
           {"cold_build_ms", first.build_ms},
           {"cold_total_ms", first.total_ms},
           {"cold_kernel_ms", first.kernel_ms},
           {"cold_cache_hit", first.cache_hit},
           {"hit_build_ms", second.build_ms},
           {"hit_total_ms", std::min(second.total_ms, third.total_ms)},
           {"hit_kernel_ms", std::min(second.kernel_ms, third.kernel_ms)},
           {"hit_cache_hit", second.cache_hit && third.cache_hit},
           {"pocl_cached_build_ms", pocl_cached.build_ms},
           {"pocl_cached_total_ms", pocl_cached.total_ms},
           {"pocl_cached_cache_hit", pocl_cached.cache_hit},
           {"cache_builds", cs_a.builds},
           {"cache_hits", cs_a.hits},
           {"cache_build_ms_total", cs_a.build_ms_total}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    for (std::size_t i = 0; i + 1 < args.rest.size(); ++i)
        if (args.rest[i] == "--build-child") return build_child(args.rest[i + 1]);
    ensure_dir(args.out);
    const auto t_start = Clock::now();
    const bool quick = args.quick;
    const int reps = args.reps, warmup = 2;

    Engine engine;
    GBuffer g = height_field(W, H);
    Image img(W, H), img2(W, H);
    std::vector<Case> cases = feature_cases();
    const ShadeStats first = engine.shade(g, cases[0].scene, img, ShadeOptions{});
    Environment env = environment_of(engine, first.build_options);
    env.note = "specialised vs generic (ShadeOptions.kernel); culling; build time";
    std::printf("%s\n", env.line().c_str());
    std::fflush(stdout);

    Table table;
    std::ostringstream md;
    md << "<!-- " << env.line() << " -->\n\n";

    // ------------------------------------------------------------ specialised vs generic
    md << "### Specialised vs generic kernel (1920x1080)\n\n"
       << "Kernel median of " << reps << " after " << warmup << " warm-up calls and at least " << kMinWarmupMs << " ms of them (min in brackets); speedup = "
          "generic / specialised; diff = max |specialised - generic| over the image.\n\n"
       << "| scene | specialised ms | generic ms | speedup | e2e spec / gen ms | max diff | other load |\n|---|---|---|---|---|---|---|\n";
    for (const Case& c : cases) {
        ShadeOptions os, og;
        og.kernel = KernelKind::Generic;
        ShadeTiming ts = time_shade(engine, g, c.scene, img, os, warmup, reps);
        ShadeTiming tg = time_shade(engine, g, c.scene, img2, og, warmup, reps);
        ErrorMetrics d = compare(img, img2);
        const double sp = tg.kernel.median / ts.kernel.median;
        table.add(json{{"section", "specialise"}, {"scene", c.name}, {"description", c.description},
                       {"specialised_kernel_ms", to_json(ts.kernel)}, {"generic_kernel_ms", to_json(tg.kernel)},
                       {"specialised_e2e_ms", to_json(ts.wall)}, {"generic_e2e_ms", to_json(tg.wall)},
                       {"speedup", sp}, {"max_abs_diff", d.max_abs}, {"max_rel_diff", d.max_rel}});
        md << "| " << c.name << " (" << c.description << ") | " << fmt(ts.kernel.median, 2) << " ("
           << fmt(ts.kernel.min, 2) << ") | " << fmt(tg.kernel.median, 2) << " (" << fmt(tg.kernel.min, 2) << ") | "
           << fmt(sp, 2) << "x | " << fmt(ts.wall.median, 2) << " / " << fmt(tg.wall.median, 2) << " | "
           << sci(d.max_abs) << " | " << load_pct(std::max(ts.kernel.foreign, tg.kernel.foreign)) << " |\n";
        std::printf("%-18s specialised %8.2f ms (min %.2f)  generic %8.2f ms (min %.2f)  speedup %.2fx  diff %.1e\n",
                    c.name.c_str(), ts.kernel.median, ts.kernel.min, tg.kernel.median, tg.kernel.min, sp, d.max_abs);
        std::fflush(stdout);
    }

    // ------------------------------------------------------------ culling (ranged lights)
    md << "\n### Tiled culling of ranged point lights (1920x1080)\n\n"
       << "Lights scattered over the G-buffer 0.02-0.1 above the surface, range 0.15-0.3 "
          "(world units; the image spans 3.56 x 2), radius 0.05. Lights/pixel = "
          "`ShadeStats::lights_per_pixel` with `cull_stats` (culled) or N (unculled). Culling is exact: diff = "
          "max |culled - unculled|.\n\n"
       << "| N | cull ms (min) | no-cull ms (min) | speedup | lights/pixel culled | ns per pixel culled | cull e2e ms | max diff | other load |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    const std::vector<int> cull_ns = quick ? std::vector<int>{16, 256} : std::vector<int>{16, 256, 1024, 4096};
    for (int n : cull_ns) {
        Scene s = scattered(n, true);
        ShadeOptions oc, on;
        on.cull = false;
        ShadeTiming tc = time_shade(engine, g, s, img, oc, warmup, reps);
        const double lpp = tc.last.lights_per_pixel;
        // The unculled frame costs ~N * 2.5 ms here: one warm-up past 256 lights,
        // 5 repetitions past 1024 lights (~10 s a frame here).
        ShadeTiming tn = time_shade(engine, g, s, img2, on, n > 256 ? 1 : warmup, quick ? 3 : (n > 1024 ? 5 : reps));
        ErrorMetrics d = compare(img, img2);
        const double sp = tn.kernel.median / tc.kernel.median;
        table.add(json{{"section", "cull"}, {"lights", n}, {"cull_kernel_ms", to_json(tc.kernel)},
                       {"nocull_kernel_ms", to_json(tn.kernel)}, {"cull_e2e_ms", to_json(tc.wall)},
                       {"nocull_e2e_ms", to_json(tn.wall)}, {"speedup", sp}, {"lights_per_pixel_cull", lpp},
                       {"lights_per_pixel_nocull", tn.last.lights_per_pixel}, {"max_abs_diff", d.max_abs},
                       {"max_rel_diff", d.max_rel}});
        md << "| " << n << " | " << fmt(tc.kernel.median, 2) << " (" << fmt(tc.kernel.min, 2) << ") | "
           << fmt(tn.kernel.median, 1) << " (" << fmt(tn.kernel.min, 1) << ") | " << fmt(sp, 1) << "x | "
           << fmt(lpp, 2) << " | " << fmt(tc.kernel.median * 1e6 / (double(W) * H), 2) << " | "
           << fmt(tc.wall.median, 2) << " | " << sci(d.max_abs) << " | "
           << load_pct(std::max(tc.kernel.foreign, tn.kernel.foreign)) << " |\n";
        std::printf("cull N=%4d: cull %8.2f ms (min %.2f, %.2f lights/px)  no cull %9.2f ms (min %.2f, %.0f/px)  "
                    "%.1fx  diff %.1e\n",
                    n, tc.kernel.median, tc.kernel.min, lpp, tn.kernel.median, tn.kernel.min,
                    tn.last.lights_per_pixel, sp, d.max_abs);
        std::fflush(stdout);
    }

    // ------------------------------------------------------------ threshold culling
    {
        const int n = quick ? 256 : 512;
        // Colour 0.002 each on average (sum ~2, as the LCG workload): the threshold
        // radius sqrt(2 c / t) is ~2 world units at t = 1e-3 and ~0.37 at 3e-2.
        Scene s = scattered(n, false, 0.3);
        const int step = quick ? 30 : 7;
        ReferenceImage ref = reference_rows(g, s, step);
        ShadeOptions off;
        off.cull_threshold = 0;
        ShadeTiming t0 = time_shade(engine, g, s, img2, off, warmup, quick ? 3 : reps);
        ErrorMetrics e0 = compare(img2, ref);
        md << "\n### Threshold culling of unranged lights (" << n << " point lights, no range, 1920x1080)\n\n"
           << "`cull_threshold` t culls a light where max(colour) att(d) 2 < t (a precision trade). "
              "Errors vs the double reference of the unculled scene (rows 1/" << step
           << ", max rel floor 1e-3) and vs the engine's unculled image (all pixels).\n\n"
           << "| threshold | ms (min) | speedup | lights/pixel | max abs vs ref | max rel vs ref | mean abs | PSNR dB | max sRGB8 | max abs vs unculled | other load |\n"
           << "|---|---|---|---|---|---|---|---|---|---|---|\n"
           << "| off | " << fmt(t0.kernel.median, 1) << " (" << fmt(t0.kernel.min, 1) << ") | 1.0x | "
           << fmt(t0.last.lights_per_pixel, 1) << " | " << sci(e0.max_abs) << " | " << sci(e0.max_rel) << " | "
           << sci(e0.mean_abs) << " | " << fmt(e0.psnr_db, 1) << " | " << e0.max_srgb8 << " | 0 | "
           << load_pct(t0.kernel.foreign) << " |\n";
        table.add(json{{"section", "threshold"}, {"lights", n}, {"threshold", 0.0}, {"kernel_ms", to_json(t0.kernel)},
                       {"e2e_ms", to_json(t0.wall)}, {"lights_per_pixel", t0.last.lights_per_pixel},
                       {"error_vs_ref", to_json(e0)}, {"ref_row_step", step}});
        std::printf("threshold off: %.2f ms (min %.2f), %.1f lights/px, max rel vs ref %.1e\n", t0.kernel.median,
                    t0.kernel.min, t0.last.lights_per_pixel, e0.max_rel);
        for (double thr : quick ? std::vector<double>{1e-3, 1e-2} : std::vector<double>{1e-3, 3e-3, 1e-2, 3e-2}) {
            ShadeOptions o;
            o.cull_threshold = thr;
            ShadeTiming t = time_shade(engine, g, s, img, o, warmup, reps);
            ErrorMetrics e = compare(img, ref);
            ErrorMetrics du = compare(img, img2);
            table.add(json{{"section", "threshold"}, {"lights", n}, {"threshold", thr},
                           {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)},
                           {"speedup", t0.kernel.median / t.kernel.median},
                           {"lights_per_pixel", t.last.lights_per_pixel}, {"error_vs_ref", to_json(e)},
                           {"error_vs_unculled", to_json(du)}, {"ref_row_step", step}});
            md << "| " << sci(thr, 0) << " | " << fmt(t.kernel.median, 2) << " (" << fmt(t.kernel.min, 2) << ") | "
               << fmt(t0.kernel.median / t.kernel.median, 1) << "x | " << fmt(t.last.lights_per_pixel, 1) << " | "
               << sci(e.max_abs) << " | " << sci(e.max_rel) << " | " << sci(e.mean_abs) << " | "
               << fmt(e.psnr_db, 1) << " | " << e.max_srgb8 << " | " << sci(du.max_abs) << " | "
               << load_pct(t.kernel.foreign) << " |\n";
            std::printf("threshold %.0e: %.2f ms (min %.2f), %.1f lights/px, max abs vs ref %.1e, max rel %.1e, sRGB8 %d\n",
                        thr, t.kernel.median, t.kernel.min, t.last.lights_per_pixel, e.max_abs, e.max_rel,
                        e.max_srgb8);
            std::fflush(stdout);
        }
    }

    // ------------------------------------------------------------ build time
    {
        const int n_child = quick ? 2 : 7;
        const std::string exe = self_exe();
        md << "\n### Program build time (scene point8_spot2_fog, 1920x1080)\n\n"
           << "Each sample is a child process with a fresh, empty POCL_CACHE_DIR: 'cold' = first use in a "
              "fresh Engine (`build_ms`; first call = its whole `total_ms`, which also includes PoCL's "
              "work-group compile at first enqueue); 'PoCL disk cache' = a second fresh Engine in the same "
              "process (engine cache empty, PoCL's cache warm); 'engine cache' = a repeat call "
              "(`cache_hit`). Median of " << n_child << " children (min in brackets).\n\n"
           << "| kernel | engine ctor ms | cold build_ms | cold first call ms | PoCL-cached build_ms | PoCL-cached first call ms | engine-cache build_ms | cache_hit | steady call ms | cache_stats |\n"
           << "|---|---|---|---|---|---|---|---|---|---|\n";
        for (const std::string which : {"specialised", "generic"}) {
            std::map<std::string, std::vector<double>> v;
            json last;
            bool hit_ok = true;
            int good = 0;
            for (int i = 0; i < n_child && !exe.empty(); ++i) {
                const std::string dir = make_temp_dir("clshade_pocl_cold_");
                if (dir.empty()) break;
                int st = 0;
                const std::string out = run_capture("POCL_CACHE_DIR='" + dir + "' '" + exe + "' --build-child " +
                                                        which + " 2>/dev/null",
                                                    &st);
                std::error_code ec;
                std::filesystem::remove_all(dir, ec);
                json j = json::parse(out.substr(0, out.find('\n')), nullptr, false);
                if (j.is_discarded() || !j.is_object()) continue;
                ++good;
                for (auto it = j.begin(); it != j.end(); ++it)
                    if (it->is_number()) v[it.key()].push_back(it->get<double>());
                hit_ok = hit_ok && j["hit_cache_hit"].get<bool>() && !j["cold_cache_hit"].get<bool>();
                last = j;
            }
            if (good == 0) {
                md << "| " << which << " | (children failed) |||||||||\n";
                continue;
            }
            auto S = [&](const char* k) { return stats_of(v[k]); };
            auto cell = [&](const char* k, int p = 1) {
                Stats s = S(k);
                return fmt(s.median, p) + " (" + fmt(s.min, p) + ")";
            };
            json row{{"section", "build"}, {"kernel", which}, {"children", good}, {"engine_cache_hit_seen", hit_ok}};
            for (auto& [k, vals] : v) row[k] = to_json(stats_of(vals));
            table.add(row);
            md << "| " << which << " | " << cell("engine_ctor_ms") << " | " << cell("cold_build_ms") << " | "
               << cell("cold_total_ms") << " | " << cell("pocl_cached_build_ms") << " | "
               << cell("pocl_cached_total_ms") << " | " << cell("hit_build_ms", 2) << " | "
               << (hit_ok ? "true" : "false") << " | " << cell("hit_total_ms") << " | builds "
               << last["cache_builds"].dump() << ", hits " << last["cache_hits"].dump() << ", build_ms_total "
               << fmt(last["cache_build_ms_total"].get<double>(), 0) << " |\n";
            std::printf("build %-11s: cold build %.0f ms (first call %.0f ms), PoCL-cached build %.0f ms, "
                        "engine cache hit %s (build %.2f ms), steady call %.1f ms\n",
                        which.c_str(), S("cold_build_ms").median, S("cold_total_ms").median,
                        S("pocl_cached_build_ms").median, hit_ok ? "yes" : "NO", S("hit_build_ms").median,
                        S("hit_total_ms").median);
            std::fflush(stdout);
        }
        const ProgramCacheStats cs = engine.cache_stats();
        md << "\nThis run's main Engine: " << cs.builds << " builds, " << cs.hits << " cache hits, "
           << fmt(cs.build_ms_total, 0) << " ms building in all.\n";
        table.add(json{{"section", "cache_stats_main"}, {"builds", cs.builds}, {"hits", cs.hits},
                       {"build_ms_total", cs.build_ms_total}});
    }

    const double total_s = ms_since(t_start) / 1e3;
    md << "\nRun time " << fmt(total_s, 0) << " s" << (quick ? " (--quick)" : "") << ".\n";
    json extra{{"quick", quick}, {"reps", reps}, {"warmup", warmup}, {"run_s", total_s}};
    table.write_csv(args.out + "/specialise.csv", env.line());
    write_json(args.out + "/specialise.json", env, extra, table);
    std::ofstream(args.out + "/specialise.md") << md.str();
    std::printf("\n%s\nwrote %s/specialise.{csv,json,md} in %.0f s\n", md.str().c_str(), args.out.c_str(), total_s);
    return 0;
}
