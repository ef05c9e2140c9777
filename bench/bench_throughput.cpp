// bench_throughput.cpp - the "Throughput" issue: the 1920x1080 height field with N
// LCG point lights (bench/workload.hpp), every precision mode, kernel and end-to-end
// time, error against the double reference, an OpenMP + GLM C++ comparison, the
// scalar reference, scaling with resolution and light count, the 1-light bandwidth
// bound and whether PoCL's code uses zmm registers.
//
//   bench_throughput [--quick] [--out DIR] [--reps N] [--vs-hand] [--vs-s 32,2000] [--vs-lights 1,8,64,256]
// writes DIR/throughput.csv, throughput.json, throughput.md; --vs-hand runs only the
// head-to-head table against the hand-vectorised loop (DIR/throughput_vs_hand.{csv,md});
// --vs-s and --vs-lights choose that table's shininesses and light counts.
#include <cstring>

#include "baseline/omp_glm.hpp"
#include "baseline/simd_loop.hpp"
#include "bench_util.hpp"
#include "workload.hpp"

#ifndef CLSHADE_BENCH_NATIVE_FLAGS
#define CLSHADE_BENCH_NATIVE_FLAGS "?"
#endif

using namespace clshade;
using namespace clshade::bench;

namespace {

/// Flops per pixel-light: the issue's ~68. Counted on the precise kernel's light loop
/// (FMA = 2): camera-relative D 6, d^2 5, 1/sqrt 2, L 3, att 2, n.L 5, diffuse 2+6,
/// |R-V|^2/2 and 1-t 17, integer pow (s = 32) ~7, specular 1+6: ~62; the general pow
/// (log + exp, s = 2000 when not an integer power) adds ~25.
constexpr double kFlopsPerPL = 68.0;
constexpr double kPeakGflops = 463.0;  ///< 2 cores x 2 x 512-bit FMA x ~3.6 GHz
constexpr double kBandwidthGBs = 75.0; ///< the issue's memory bandwidth figure
/// Bytes per pixel a 1-light frame must move: 6 float planes read (P, N) = 24 B,
/// 12 B of RGB written. Not counted: write-allocate reads of the output (another
/// 12 B/px when stores are not streaming), light/material records (cache-resident).
constexpr double kBytesPerPixel = 36.0;

const char* kModeNames[] = {"precise", "native", "half", "oct16"};

int zmm_child(const std::string& mode) {
    Engine engine;
    GBuffer g = height_field(1920, 1080);
    Scene scene = lcg_scene(64, 32);
    ShadeOptions o;
    o.precision = parse_precision(mode);
    Image img(g.width, g.height);
    engine.shade(g, scene, img, o);
    return 0;
}

/// Runs one shade per mode in a child process whose PoCL cache is a fresh temporary
/// directory with the compiler's temporary files kept, then disassembles the
/// shade_deferred .so it leaves.
json zmm_check(const std::vector<std::string>& modes, std::string& text) {
    json out = json::array();
    const std::string exe = self_exe();
    for (const std::string& m : modes) {
        const std::string dir = make_temp_dir("clshade_zmm_");
        json j{{"mode", m}};
        if (dir.empty() || exe.empty()) {
            j["result"] = "skipped (no temp dir or /proc/self/exe)";
            out.push_back(j);
            continue;
        }
        int st = 0;
        run_capture("POCL_CACHE_DIR='" + dir + "' POCL_LEAVE_KERNEL_COMPILER_TEMP_FILES=1 '" + exe +
                        "' --zmm-child " + m + " 2>&1",
                    &st);
        ZmmCount z = count_zmm(dir);
        j["result"] = z.summary();
        j["zmm"] = z.zmm;
        j["ymm"] = z.ymm;
        j["xmm"] = z.xmm;
        j["vector"] = z.vector;
        j["total"] = z.total;
        j["so_files"] = z.files;
        text += "  " + m + ": " + z.summary() + "\n";
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
        out.push_back(j);
    }
    return out;
}

double mpls(int W, int H, int N, double ms) { return double(W) * H * N / (ms * 1e-3) / 1e6; }
double gflops(int W, int H, int N, double ms) { return double(W) * H * N * kFlopsPerPL / (ms * 1e-3) / 1e9; }

/// Scalar single-thread float reference on every `step`-th row, scaled to a frame.
struct ScalarRef {
    double frame_ms = 0, sample_ms_min = 0;
    int step = 1, rows = 0, reps = 0;
};
ScalarRef scalar_reference(const GBuffer& g, const Scene& scene, int step, int reps) {
    ScalarRef r;
    r.step = step;
    std::vector<int> rows;
    for (int y = 0; y < g.height; y += step) rows.push_back(y);
    r.rows = int(rows.size());
    GBuffer sub(g.width, r.rows, false, false);
    for (int k = 0; k < r.rows; ++k)
        for (int x = 0; x < g.width; ++x) {
            const std::size_t s = g.index(x, rows[std::size_t(k)]), d = sub.index(x, k);
            sub.px[d] = g.px[s]; sub.py[d] = g.py[s]; sub.pz[d] = g.pz[s];
            sub.nx[d] = g.nx[s]; sub.ny[d] = g.ny[s]; sub.nz[d] = g.nz[s];
        }
    Stats st = time_fn([&] { volatile float sink = reference::shade_image<float>(sub, scene).rgb[0]; (void)sink; },
                       0, reps);
    r.reps = reps;
    r.frame_ms = st.median * double(g.height) / double(r.rows);
    r.sample_ms_min = st.min;
    return r;
}

/// One config of the head-to-head table: the hand-vectorised loop and clshade's precise
/// kernel, alternating call after call in the same run.
struct VsHand {
    double s = 0;
    int n = 0;
    Stats hand, precise;
    /// CPU time of this process per call (all threads, ms): the work done, which a loaded
    /// machine's time slicing does not inflate as it does wall and kernel times.
    Stats hand_cpu, precise_cpu;
    ErrorMetrics hand_err, precise_err;
    double load = -1;
};

/// Warm-up for one timed call: calls until at least `kVsWarmMs` of them (at least one), so
/// that the other method's idle threads have woken; then one timed call.
constexpr double kVsWarmMs = 25;

VsHand vs_hand(Engine& engine, const GBuffer& g, Image& img, std::vector<float>& cpu_out, double s, int N,
               int rounds, int ref_step) {
    VsHand v;
    v.s = s;
    v.n = N;
    const Scene scene = lcg_scene(N, s);
    ShadeOptions po;
    po.precision = Precision::Precise;
    auto hand_call = [&] {
        const auto t0 = Clock::now();
        simd_loop::shade(g, scene, cpu_out.data());
        return ms_since(t0);
    };
    auto kernel_call = [&](const ShadeOptions& o) { return engine.shade(g, scene, img, o).kernel_ms; };
    auto cpu_ms = [] {
        rusage ru{};
        ::getrusage(RUSAGE_SELF, &ru);
        return 1e3 * double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
               1e-3 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    };
    auto warm_then = [&](const std::function<double()>& call, std::vector<double>& cpu) {
        const auto w0 = Clock::now();
        do call();
        while (ms_since(w0) < kVsWarmMs);
        const double c0 = cpu_ms();
        const double t = call();
        cpu.push_back(cpu_ms() - c0);
        return t;
    };
    std::vector<double> h, p, hc, pc;
    ForeignLoad load;
    for (int r = 0; r < rounds; ++r) {
        h.push_back(warm_then(hand_call, hc));
        p.push_back(warm_then([&] { return kernel_call(po); }, pc));
    }
    v.load = load.fraction();
    v.hand = stats_of(h);
    v.precise = stats_of(p);
    v.hand_cpu = stats_of(hc);
    v.precise_cpu = stats_of(pc);
    const ReferenceImage ref = reference_rows(g, scene, ref_step);
    Image hand_img(g.width, g.height);
    simd_loop::shade(g, scene, cpu_out.data());
    std::copy(cpu_out.begin(), cpu_out.begin() + std::ptrdiff_t(hand_img.rgb.size()), hand_img.rgb.begin());
    v.hand_err = compare(hand_img, ref);
    engine.shade(g, scene, img, po);
    v.precise_err = compare(img, ref);
    return v;
}

/// The head-to-head table (markdown) and its goal lines.
std::string vs_hand_table(const std::vector<VsHand>& rows, int W, int H, Table& table) {
    std::ostringstream md;
    md << "### clshade against the hand-vectorised loop, alternating in one run (1920x1080)\n\n"
       << "Each round times one call of each, in turn: the hand-vectorised loop (`baseline/simd_loop.cpp`, "
          "wall time), then clshade precise (`ShadeStats::kernel_ms`); before each timed call, "
          "untimed calls of the same method until " << kVsWarmMs << " ms have passed (the other "
          "method's threads wake). Median (min) over the rounds; ratio = hand / clshade from the medians "
          "(from the mins in brackets). s = 2000 is not an integer power <= 64: clshade takes its exp/log "
          "pow, the hand loop std::pow (libmvec). Max rel vs the double reference.\n\n"
       << "CPU ms = this process's CPU time per call, all threads (the work, which time slicing on a "
          "loaded machine does not inflate), and its hand/precise ratio.\n\n"
       << "| s | N | rounds | hand ms | precise ms | hand/precise | "
          "precise Mpl/s | CPU ms hand / precise | CPU hand/precise | max rel hand | max rel precise | "
          "other load |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const VsHand& v : rows) {
        auto ms = [](const Stats& st) { return fmt(st.median, 2) + " (" + fmt(st.min, 2) + ")"; };
        auto ratio = [](const Stats& a, const Stats& b) {
            return fmt(a.median / b.median, 2) + "x (" + fmt(a.min / b.min, 2) + "x)";
        };
        md << "| " << v.s << " | " << v.n << " | " << v.hand.n << " | " << ms(v.hand) << " | " << ms(v.precise)
           << " | " << ratio(v.hand, v.precise) << " | " << fmt(mpls(W, H, v.n, v.precise.median), 0) << " | "
           << fmt(v.hand_cpu.median, 1) << " / " << fmt(v.precise_cpu.median, 1) << " | "
           << fmt(v.hand_cpu.median / v.precise_cpu.median, 2) << "x | " << sci(v.hand_err.max_rel) << " | "
           << sci(v.precise_err.max_rel) << " | " << load_pct(v.load) << " |\n";
        table.add(json{{"section", "vs_hand"}, {"width", W}, {"height", H}, {"shininess", v.s}, {"lights", v.n},
                       {"hand_ms", to_json(v.hand)}, {"precise_ms", to_json(v.precise)},
                       {"hand_cpu_ms", to_json(v.hand_cpu)}, {"precise_cpu_ms", to_json(v.precise_cpu)},
                       {"hand_over_precise", v.hand.median / v.precise.median},
                       {"hand_error", to_json(v.hand_err)}, {"precise_error", to_json(v.precise_err)},
                       {"foreign_load", v.load}});
    }
    // The throughput issue's goals, from this table.
    auto find = [&](double s, int n) -> const VsHand* {
        for (const VsHand& v : rows)
            if (v.s == s && v.n == n) return &v;
        return nullptr;
    };
    md << "\nGoals (medians of this table):\n\n";
    auto line = [&](const std::string& what, double got, double goal) {
        md << "- " << what << ": " << fmt(got, 2) << "x (goal >= " << fmt(goal, 2) << "x) "
           << (got >= goal ? "met" : "**missed**") << "\n";
    };
    if (const VsHand* v = find(32, 1)) line("precise at 1 light, over the hand loop", v->hand.median / v->precise.median, 1.5);
    for (int n : {8, 64, 256})
        if (const VsHand* v = find(32, n))
            line("precise at " + std::to_string(n) + " lights, over the hand loop", v->hand.median / v->precise.median, 2.0);
    for (int n : {8, 64, 256}) {
        const VsHand *i = find(32, n), *x = find(2000, n);
        if (i && x)
            line("precise s = 2000 rate over s = 32 rate at " + std::to_string(n) + " lights",
                 i->precise.median / x->precise.median, 0.5);
    }
    return md.str();
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    Args args = parse_args(argc, argv);
    for (std::size_t i = 0; i + 1 < args.rest.size(); ++i)
        if (args.rest[i] == "--zmm-child") return zmm_child(args.rest[i + 1]);
    ensure_dir(args.out);
    const auto t_start = Clock::now();
    const bool quick = args.quick;
    const int reps = args.reps;
    const int warmup = 2; // the first call builds the program and PoCL's work-group function

    // zmm check first, in child processes (nothing else runs meanwhile).
    std::string zmm_text;
    std::vector<std::string> zmm_modes = quick ? std::vector<std::string>{"precise"}
                                               : std::vector<std::string>(std::begin(kModeNames), std::end(kModeNames));
    bool vs_hand_only = false;
    std::vector<double> vs_s = {32, 2000};
    std::vector<int> vs_n = {1, 8, 64, 256};
    auto list_of = [](const std::string& text) {
        std::vector<double> v;
        std::stringstream in(text);
        for (std::string item; std::getline(in, item, ',');) v.push_back(std::stod(item));
        return v;
    };
    for (std::size_t i = 0; i < args.rest.size(); ++i) {
        vs_hand_only = vs_hand_only || args.rest[i] == "--vs-hand";
        if (i + 1 < args.rest.size() && args.rest[i] == "--vs-s") vs_s = list_of(args.rest[i + 1]);
        if (i + 1 < args.rest.size() && args.rest[i] == "--vs-lights") {
            vs_n.clear();
            for (double n : list_of(args.rest[i + 1])) vs_n.push_back(int(n));
        }
    }
    json zmm = vs_hand_only ? json::array() : zmm_check(zmm_modes, zmm_text);

    Engine engine;
    const int W = 1920, H = 1080;
    GBuffer g = height_field(W, H);
    Image img(W, H);
    std::vector<float> cpu_out(3 * padded_pixels(g.pixel_count()));

    // First shade: the build options for the header line.
    const ShadeStats first = engine.shade(g, lcg_scene(1), img, ShadeOptions{});
    Environment env = environment_of(engine, first.build_options);
    env.note = "OpenMP+GLM baseline: project flags, and project flags + " CLSHADE_BENCH_NATIVE_FLAGS
               "; flop count " + fmt(kFlopsPerPL, 0) + "/pixel-light; peak " + fmt(kPeakGflops, 0) +
               " GFLOP/s; rel-error floor " + sci(kRelFloor, 0);
    std::printf("%s\n", env.line().c_str());
    std::printf("%s", zmm_text.c_str());
    std::fflush(stdout);

    Table table;
    std::ostringstream md;
    md << "<!-- " << env.line() << " -->\n\n";

    // ---------------------------------------------------------------- head to head with the hand loop
    {
        std::vector<VsHand> rows;
        for (double s : vs_s)
            for (int N : vs_n) {
                const int rounds = N >= 256 ? 3 : (quick ? 5 : std::max(reps, 7));
                const int step = quick ? (N <= 8 ? 4 : 30) : ref_row_step(g, N, 2.5e7, 15);
                VsHand v = vs_hand(engine, g, img, cpu_out, s, N, rounds, step);
                std::printf("vs hand s=%g N=%d: hand %.2f (min %.2f) precise %.2f (min %.2f) ms: "
                            "hand/precise %.2fx; CPU ms %.1f / %.1f (hand/precise %.2fx); "
                            "max rel hand %.1e precise %.1e; other load %s\n",
                            s, N, v.hand.median, v.hand.min, v.precise.median, v.precise.min,
                            v.hand.median / v.precise.median, v.hand_cpu.median, v.precise_cpu.median,
                            v.hand_cpu.median / v.precise_cpu.median, v.hand_err.max_rel, v.precise_err.max_rel,
                            load_pct(v.load).c_str());
                std::fflush(stdout);
                rows.push_back(v);
            }
        md << vs_hand_table(rows, W, H, table) << "\n";
    }
    if (vs_hand_only) {
        table.write_csv(args.out + "/throughput_vs_hand.csv", env.line());
        std::ofstream(args.out + "/throughput_vs_hand.md") << md.str();
        std::printf("\n%s\nwrote %s/throughput_vs_hand.{csv,md}\n", md.str().c_str(), args.out.c_str());
        return 0;
    }

    // ---------------------------------------------------------------- main table
    const std::vector<double> shininesses = quick ? std::vector<double>{32} : std::vector<double>{32, 2000};
    const std::vector<int> counts = quick ? std::vector<int>{1, 64} : std::vector<int>{1, 8, 64, 256};
    md << "### Throughput, 1920x1080, all precision modes\n\n"
       << "Kernel = `ShadeStats::kernel_ms`, e2e = wall time of `engine.shade(g, scene, img, opts)` "
          "into a reused Image; median of " << reps << " after " << warmup << " warm-up calls and at least " << kMinWarmupMs << " ms of them (min in "
          "brackets). Mpl/s and GFLOP/s (" << kFlopsPerPL << " flop/pixel-light) from the kernel median; "
          "% of " << kPeakGflops << " GFLOP/s peak. Errors vs the double reference on the rows shown "
          "(max rel = max |a-b|/max(|b|, 1e-3)); PSNR on linear values clamped to [0,1].\n\n"
       << "| s | N | mode | kernel ms | e2e ms | e2e/kernel | Mpl/s | GFLOP/s | % peak | max rel | max abs | mean abs | PSNR dB | non-finite | max sRGB8 diff | ref rows | other load |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::map<std::pair<int, std::string>, double> kernel_ms_at, e2e_ms_at; // (N, mode) -> ms, s = 32
    for (double s : shininesses) {
        for (int N : counts) {
            Scene scene = lcg_scene(N, s);
            const int step = quick ? (N <= 8 ? 1 : 15) : ref_row_step(g, N);
            ReferenceImage ref = reference_rows(g, scene, step);
            for (Precision p : all_precisions()) {
                ShadeOptions o;
                o.precision = p;
                ShadeTiming t = time_shade(engine, g, scene, img, o, warmup, reps);
                ErrorMetrics e = compare(img, ref);
                const std::string mode = to_string(p);
                if (s == 32) {
                    kernel_ms_at[{N, mode}] = t.kernel.median;
                    e2e_ms_at[{N, mode}] = t.wall.median;
                }
                json row{{"section", "modes"}, {"width", W}, {"height", H}, {"shininess", s}, {"lights", N},
                         {"mode", mode}, {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)},
                         {"mpls", mpls(W, H, N, t.kernel.median)}, {"e2e_mpls", mpls(W, H, N, t.wall.median)},
                         {"gflops", gflops(W, H, N, t.kernel.median)},
                         {"peak_pct", 100 * gflops(W, H, N, t.kernel.median) / kPeakGflops},
                         {"error", to_json(e)}, {"ref_row_step", step}, {"ref_ms", ref.ms}};
                table.add(row);
                md << "| " << s << " | " << N << " | " << mode << " | " << fmt(t.kernel.median, 2) << " ("
                   << fmt(t.kernel.min, 2) << ") | " << fmt(t.wall.median, 2) << " (" << fmt(t.wall.min, 2)
                   << ") | " << fmt(t.wall.median / t.kernel.median, 2) << " | "
                   << fmt(mpls(W, H, N, t.kernel.median), 0) << " | " << fmt(gflops(W, H, N, t.kernel.median), 1)
                   << " | " << fmt(100 * gflops(W, H, N, t.kernel.median) / kPeakGflops, 1) << " | "
                   << sci(e.max_rel) << " | " << sci(e.max_abs) << " | " << sci(e.mean_abs) << " | "
                   << fmt(e.psnr_db, 1) << " | " << e.nonfinite << " | " << e.max_srgb8 << " | "
                   << (step == 1 ? std::string("all") : "1/" + std::to_string(step)) << " | "
                   << load_pct(t.kernel.foreign) << " |\n";
                std::printf("s=%g N=%d %-7s kernel %8.2f ms (min %.2f, max %.2f) e2e %8.2f ms  %7.0f Mpl/s  "
                            "max rel %.1e  sRGB8 %d  nonfinite %zu  other load %s\n",
                            s, N, mode.c_str(), t.kernel.median, t.kernel.min, t.kernel.max, t.wall.median,
                            mpls(W, H, N, t.kernel.median), e.max_rel, e.max_srgb8, e.nonfinite,
                            load_pct(t.kernel.foreign).c_str());
                std::fflush(stdout);
            }
        }
    }

    // ---------------------------------------------------------------- encoded G-buffer (relighting)
    {
        md << "\n### End-to-end from an EncodedGBuffer (1920x1080, s = 32)\n\n"
           << "Relighting shades one G-buffer many times: `EncodedGBuffer enc(g, mode, eye)` converts it once "
              "(half planes, octahedral normals, or a float copy) and checks its materials and NaN/Inf pixels; "
              "`engine.shade(enc, scene, img, opts)` then only packs the scene and runs the kernel. Encode = "
              "median of 3 constructions; e2e medians as in the main table.\n\n"
           << "| N | mode | encode ms | kernel ms | e2e shade(GBuffer) ms | e2e shade(EncodedGBuffer) ms | "
              "encoded e2e/kernel | other load |\n|---|---|---|---|---|---|---|---|\n";
        for (int N : {1, 64}) {
            if (!kernel_ms_at.count({N, "precise"})) continue;
            Scene scene = lcg_scene(N);
            for (Precision p : all_precisions()) {
                ShadeOptions o;
                o.precision = p;
                std::vector<double> enc_ms;
                for (int i = 0; i < 3; ++i) {
                    const auto t0 = Clock::now();
                    EncodedGBuffer enc(g, p, scene.eye);
                    enc_ms.push_back(ms_since(t0));
                }
                const double encode_ms = stats_of(enc_ms).median;
                const EncodedGBuffer enc(g, p, scene.eye);
                ShadeTiming t = time_shade(engine, enc, scene, img, o, warmup, std::max(reps, 11));
                const std::string mode = to_string(p);
                const double k = t.kernel.median;
                table.add(json{{"section", "encoded"}, {"width", W}, {"height", H}, {"lights", N}, {"mode", mode},
                               {"encode_ms", encode_ms}, {"kernel_ms", to_json(t.kernel)},
                               {"e2e_ms", to_json(t.wall)}, {"e2e_gbuffer_ms", e2e_ms_at[{N, mode}]},
                               {"e2e_over_kernel", t.wall.median / k}});
                md << "| " << N << " | " << mode << " | " << fmt(encode_ms, 1) << " | " << fmt(k, 2) << " | "
                   << fmt(e2e_ms_at[{N, mode}], 2) << " | " << fmt(t.wall.median, 2) << " | "
                   << fmt(t.wall.median / k, 2) << " | " << load_pct(t.kernel.foreign) << " |\n";
                std::printf("encoded N=%d %-7s encode %.1f ms kernel %.2f ms e2e %.2f ms (%.2fx; from GBuffer %.2f ms)\n",
                            N, mode.c_str(), encode_ms, k, t.wall.median, t.wall.median / k, e2e_ms_at[{N, mode}]);
                std::fflush(stdout);
            }
        }
    }

    // ---------------------------------------------------------------- C++ comparison
    md << "\n### clshade vs C++ on the same workload (s = 32, 1920x1080)\n\n"
       << "OpenMP + GLM: `#pragma omp parallel for` over rows, glm::vec3, std::pow, " << omp_threads()
       << " threads; 'generic' = project flags (`" << CLSHADE_BENCH_CXX_FLAGS << "`), 'native' = plus `"
       << CLSHADE_BENCH_NATIVE_FLAGS << "`. Scalar reference = `reference::shade_image<float>`, one thread, "
          "on a row subsample, scaled to a frame. Ratio = C++ time / clshade time (how many times faster "
          "clshade is), clshade = the precise kernel's median. Hand-vectorised = `baseline/simd_loop.cpp`: "
          "structure of arrays, unit N, V and n.V per row, one `#pragma omp simd` loop per light over the row "
          "with six sums, 1/sqrt, integer shininess by repeated squaring, compiled with `"
       << simd_loop::flags() << "`.\n\n"
       << "| N | OpenMP+GLM generic ms (min) | OpenMP+GLM native ms (min) | hand-vectorised ms (min) | scalar ref float ms/frame | clshade precise ms | generic/precise | native/precise | hand/precise | scalar/precise | GLM max rel | hand max rel | other load |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (int N : counts) {
        Scene scene = lcg_scene(N, 32);
        // Estimate the frame time from one run, then 3..7 repetitions (min 3 past 1.5 s/frame).
        auto bench_cpu = [&](auto fn) {
            const auto t0 = Clock::now();
            fn(g, scene, cpu_out.data());
            const double est = ms_since(t0);
            const int r = quick ? 3 : (est > 1500 ? std::max(3, std::min(reps, 5)) : reps);
            return time_fn([&] { fn(g, scene, cpu_out.data()); }, 0, r);
        };
        Stats gen = bench_cpu(omp_glm_generic::shade);
        Stats nat = bench_cpu(omp_glm_native::shade);
        Image glm_img(W, H);
        std::copy(cpu_out.begin(), cpu_out.end(), glm_img.rgb.begin());
        Stats hand = bench_cpu(simd_loop::shade);
        Image hand_img(W, H);
        std::copy(cpu_out.begin(), cpu_out.end(), hand_img.rgb.begin());
        const int step = quick ? 15 : ref_row_step(g, N);
        const auto ref = reference_rows(g, scene, step);
        ErrorMetrics ge = compare(glm_img, ref);
        ErrorMetrics he = compare(hand_img, ref);
        const int sstep = N <= 8 ? 8 : (N <= 64 ? 30 : 90);
        ScalarRef sr = scalar_reference(g, scene, quick ? sstep * 2 : sstep, quick ? 3 : reps);
        const double cp = kernel_ms_at.count({N, "precise"}) ? kernel_ms_at[{N, "precise"}] : 0;
        table.add(json{{"section", "cpp_compare"}, {"width", W}, {"height", H}, {"shininess", 32}, {"lights", N},
                       {"omp_glm_generic_ms", to_json(gen)}, {"omp_glm_native_ms", to_json(nat)},
                       {"scalar_ref_frame_ms", sr.frame_ms}, {"scalar_ref_row_step", sr.step},
                       {"scalar_ref_reps", sr.reps}, {"clshade_precise_kernel_ms", cp},
                       {"ratio_generic_over_precise", gen.median / cp},
                       {"ratio_native_over_precise", nat.median / cp},
                       {"ratio_scalar_over_precise", sr.frame_ms / cp}, {"omp_glm_error", to_json(ge)},
                       {"omp_glm_native_mpls", mpls(W, H, N, nat.median)}, {"hand_ms", to_json(hand)},
                       {"hand_error", to_json(he)}, {"hand_mpls", mpls(W, H, N, hand.median)},
                       {"ratio_hand_over_precise", hand.median / cp},
                       {"hand_flags", simd_loop::flags()}});
        md << "| " << N << " | " << fmt(gen.median, 1) << " (" << fmt(gen.min, 1) << ") | " << fmt(nat.median, 1)
           << " (" << fmt(nat.min, 1) << ") | " << fmt(hand.median, 2) << " (" << fmt(hand.min, 2) << ") | "
           << fmt(sr.frame_ms, 0) << " (rows 1/" << sr.step << ") | "
           << fmt(cp, 2) << " | " << fmt(gen.median / cp, 1) << "x | "
           << fmt(nat.median / cp, 1) << "x | " << fmt(hand.median / cp, 2) << "x | " << fmt(sr.frame_ms / cp, 0) << "x | " << sci(ge.max_rel) << " | " << sci(he.max_rel) << " | "
           << load_pct(std::max({gen.foreign, nat.foreign, hand.foreign})) << " |\n";
        std::printf("C++ N=%d: OpenMP+GLM generic %.1f ms, native %.1f ms, scalar ref %.0f ms/frame; "
                    "clshade precise %.2f ms -> generic/clshade %.1fx native/clshade %.1fx; hand-vectorised %.2f ms "
                    "(%.0f Mpl/s, max rel %.1e) -> hand/clshade %.2fx\n",
                    N, gen.median, nat.median, sr.frame_ms, cp, gen.median / cp, nat.median / cp, hand.median,
                    mpls(W, H, N, hand.median), he.max_rel, hand.median / cp);
        std::fflush(stdout);
    }

    // ---------------------------------------------------------------- bandwidth (1 light)
    {
        Stats probe_g = time_fn([&] { omp_glm_generic::stream_probe(g, cpu_out.data()); }, 2, reps);
        Stats probe_n = time_fn([&] { omp_glm_native::stream_probe(g, cpu_out.data()); }, 2, reps);
        const double bytes = kBytesPerPixel * double(g.pixel_count());
        const double bound_ms = bytes / (kBandwidthGBs * 1e9) * 1e3;
        const double probe = std::min(probe_g.median, probe_n.median);
        md << "\n### 1-light memory bound (1920x1080)\n\n"
           << "Bytes per frame: 6 float planes read (24 B/px) + RGB float written (12 B/px) = "
           << fmt(bytes / 1e6, 1) << " MB (write-allocate reads of the output and the light/material "
              "records not counted). At " << kBandwidthGBs << " GB/s: " << fmt(bound_ms, 3) << " ms. "
              "Kernels shade an EncodedGBuffer (the mode's own storage, no per-frame host work). "
              "Probe = an OpenMP loop with the same traffic and no shading (min of generic/native median): "
           << fmt(probe, 3) << " ms = " << fmt(bytes / (probe * 1e-3) / 1e9, 1) << " GB/s effective.\n\n"
           << "| mode | kernel ms (min) | e2e ms | effective GB/s | kernel / bound | kernel / probe | other load |\n|---|---|---|---|---|---|---|\n";
        for (Precision p : all_precisions()) {
            ShadeOptions o;
            o.precision = p;
            // From an EncodedGBuffer: the same kernel, without half/oct16's per-frame host
            // encoding, during which PoCL's idle workers fall asleep (the next kernel then
            // often starts on one of them).
            const Scene one = lcg_scene(1);
            const EncodedGBuffer enc(g, p, one.eye);
            ShadeTiming t = time_shade(engine, enc, one, img, o, warmup, std::max(reps, 11));
            // Half and oct16 read less: 6 half planes = 12 B/px; oct16 = 3 float + 1 uint + coverage = 20 B/px.
            const double in_b = p == Precision::Half ? 12 : (p == Precision::Oct16 ? 20 : 24);
            const double mode_bytes = (in_b + 12) * double(g.pixel_count());
            const double gbs = mode_bytes / (t.kernel.median * 1e-3) / 1e9;
            table.add(json{{"section", "bandwidth"}, {"width", W}, {"height", H}, {"lights", 1},
                           {"mode", to_string(p)}, {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)},
                           {"bytes_per_frame", mode_bytes}, {"bound_ms_at_75GBs", bound_ms},
                           {"effective_GBs", gbs}, {"kernel_over_bound", t.kernel.median / bound_ms},
                           {"probe_ms", probe}, {"probe_generic_ms", to_json(probe_g)},
                           {"probe_native_ms", to_json(probe_n)}});
            md << "| " << to_string(p) << " | " << fmt(t.kernel.median, 3) << " (" << fmt(t.kernel.min, 3) << ") | "
               << fmt(t.wall.median, 3) << " | " << fmt(gbs, 1) << " | " << fmt(t.kernel.median / bound_ms, 2)
               << "x | " << fmt(t.kernel.median / probe, 2) << "x | " << load_pct(t.kernel.foreign) << " |\n";
            std::printf("1 light %-7s kernel %.3f ms (min %.3f) e2e %.3f ms: %.2fx the %.3f ms bound, %.1f GB/s\n",
                        to_string(p), t.kernel.median, t.kernel.min, t.wall.median, t.kernel.median / bound_ms,
                        bound_ms, gbs);
        }
        std::printf("stream probe: generic %.3f ms, native %.3f ms (%.1f GB/s)\n", probe_g.median, probe_n.median,
                    bytes / (probe * 1e-3) / 1e9);
        std::fflush(stdout);
    }

    // ---------------------------------------------------------------- scaling: resolution
    {
        const std::vector<std::pair<int, int>> sizes = {{1280, 720}, {1920, 1080}, {3840, 2160}};
        md << "\n### Scaling with resolution (64 lights, s = 32)\n\n"
           << "| size | mode | kernel ms (min) | e2e ms | Mpl/s | ns per pixel | other load |\n|---|---|---|---|---|---|---|\n";
        Scene scene = lcg_scene(64, 32);
        for (auto [w, h] : sizes) {
            GBuffer gs = height_field(w, h);
            Image im(w, h);
            for (Precision p : {Precision::Precise}) {
                ShadeOptions o;
                o.precision = p;
                ShadeTiming t = time_shade(engine, gs, scene, im, o, warmup, quick ? 3 : reps);
                table.add(json{{"section", "scale_resolution"}, {"width", w}, {"height", h}, {"lights", 64},
                               {"mode", to_string(p)}, {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)},
                               {"mpls", mpls(w, h, 64, t.kernel.median)}});
                md << "| " << w << "x" << h << " | " << to_string(p) << " | " << fmt(t.kernel.median, 2) << " ("
                   << fmt(t.kernel.min, 2) << ") | " << fmt(t.wall.median, 2) << " | "
                   << fmt(mpls(w, h, 64, t.kernel.median), 0) << " | "
                   << fmt(t.kernel.median * 1e6 / (double(w) * h), 2) << " | " << load_pct(t.kernel.foreign) << " |\n";
                std::printf("%dx%d %-7s kernel %.2f ms e2e %.2f ms %.0f Mpl/s\n", w, h, to_string(p),
                            t.kernel.median, t.wall.median, mpls(w, h, 64, t.kernel.median));
                std::fflush(stdout);
            }
        }
    }

    // ---------------------------------------------------------------- scaling: light count
    {
        std::vector<int> ns;
        for (int n = 1; n <= (quick ? 64 : 1024); n *= (quick ? 4 : 2)) ns.push_back(n);
        md << "\n### Scaling with light count (1920x1080, s = 32)\n\n"
           << "Marginal = (t(N) - t(previous N)) / (W H (N - previous N)): the cost of one more "
              "pixel-light; fit = least squares t = a + b N over all N.\n\n"
           << "| N | precise ms (min) | precise Mpl/s | precise marginal | hand-vectorised ms (min) | hand Mpl/s | hand/precise | other load |\n"
           << "|---|---|---|---|---|---|---|---|\n";
        std::map<std::string, std::vector<double>> tms;
        std::map<std::string, std::vector<double>> tmin, tload;
        for (int n : ns) {
            Scene scene = lcg_scene(n, 32);
            for (Precision p : {Precision::Precise}) {
                ShadeOptions o;
                o.precision = p;
                const double est = n * 1e-3 * 2.07; // ~ms at ~1000 Mpl/s
                const int r = quick ? 3 : (est > 1000 ? 5 : reps);
                ShadeTiming t = time_shade(engine, g, scene, img, o, n >= 256 ? 1 : warmup, r);
                tms[to_string(p)].push_back(t.kernel.median);
                tmin[to_string(p)].push_back(t.kernel.min);
                tload[to_string(p)].push_back(t.kernel.foreign);
                table.add(json{{"section", "scale_lights"}, {"width", W}, {"height", H}, {"lights", n},
                               {"mode", to_string(p)}, {"kernel_ms", to_json(t.kernel)}, {"e2e_ms", to_json(t.wall)},
                               {"mpls", mpls(W, H, n, t.kernel.median)}});
                std::printf("N=%4d %-7s kernel %9.2f ms (min %.2f) %6.0f Mpl/s\n", n, to_string(p), t.kernel.median,
                            t.kernel.min, mpls(W, H, n, t.kernel.median));
                std::fflush(stdout);
            }
            // The hand-vectorised loop at the same N, in the same run.
            const double est = n * 0.85 + 4; // ~ms
            const int r = quick ? 3 : (est > 1000 ? 3 : reps);
            Stats hand = time_fn([&] { simd_loop::shade(g, scene, cpu_out.data()); }, 1, r);
            tms["hand"].push_back(hand.median);
            tmin["hand"].push_back(hand.min);
            tload["hand"].push_back(hand.foreign);
            table.add(json{{"section", "scale_lights"}, {"width", W}, {"height", H}, {"lights", n},
                           {"mode", "hand-vectorised"}, {"ms", to_json(hand)}, {"mpls", mpls(W, H, n, hand.median)}});
            std::printf("N=%4d hand    %9.2f ms (min %.2f) %6.0f Mpl/s\n", n, hand.median, hand.min,
                        mpls(W, H, n, hand.median));
            std::fflush(stdout);
        }
        auto marginal = [&](const std::string& m, std::size_t i) -> std::string {
            if (i == 0) return "-";
            const double dt = tms[m][i] - tms[m][i - 1];
            const double dpl = double(W) * H * (ns[i] - ns[i - 1]);
            return fmt(dt * 1e6 / dpl, 3) + " ns";
        };
        json fits = json::object();
        for (auto& [m, v] : tms) {
            double sx = 0, sy = 0, sxx = 0, sxy = 0;
            const double k = double(v.size());
            for (std::size_t i = 0; i < v.size(); ++i) {
                sx += ns[i]; sy += v[i]; sxx += double(ns[i]) * ns[i]; sxy += ns[i] * v[i];
            }
            const double b = (k * sxy - sx * sy) / (k * sxx - sx * sx), a = (sy - b * sx) / k;
            fits[m] = json{{"intercept_ms", a}, {"ms_per_light", b},
                           {"asymptotic_mpls", double(W) * H / (b * 1e-3) / 1e6}};
        }
        for (std::size_t i = 0; i < ns.size(); ++i)
            md << "| " << ns[i] << " | " << fmt(tms["precise"][i], 2) << " (" << fmt(tmin["precise"][i], 2) << ") | "
               << fmt(mpls(W, H, ns[i], tms["precise"][i]), 0) << " | " << marginal("precise", i) << " | "
               << fmt(tms["hand"][i], 2) << " (" << fmt(tmin["hand"][i], 2) << ") | "
               << fmt(mpls(W, H, ns[i], tms["hand"][i]), 0) << " | " << fmt(tms["hand"][i] / tms["precise"][i], 2)
               << "x | " << load_pct(std::max(tload["precise"][i], tload["hand"][i])) << " |\n";
        {
            std::ofstream dat(args.out + "/throughput_lights.dat");
            dat << "# N precise_ms precise_mpls hand_ms hand_mpls (1920x1080, kernel medians; "
                   "hand = baseline/simd_loop.cpp wall medians, same run)\n";
            for (std::size_t i = 0; i < ns.size(); ++i)
                dat << ns[i] << " " << tms["precise"][i] << " " << mpls(W, H, ns[i], tms["precise"][i]) << " "
                    << tms["hand"][i] << " " << mpls(W, H, ns[i], tms["hand"][i]) << "\n";
            std::ofstream gp(args.out + "/throughput.gp");
            gp << "# gnuplot throughput.gp (run in the results directory): scaling with light count\n"
               << "set terminal pngcairo size 1100,700 font 'Sans,10'\nset output 'throughput_scaling.png'\n"
               << "set logscale x 2\nset logscale y\nset grid\nset key left top\n"
               << "set xlabel 'point lights N (1920x1080, LCG workload, s = 32)'\n"
               << "set ylabel 'kernel ms per frame (median)'\nset y2label 'Mpl/s'\nset y2tics\nset ytics nomirror\n"
               << "set title 'clshade and the hand-vectorised loop: time and throughput against light count' noenhanced\n"
               << "plot 'throughput_lights.dat' using 1:2 with linespoints pt 7 title 'precise ms', "
               << "'' using 1:4 with linespoints pt 9 title 'hand-vectorised C++ ms', "
               << "'' using 1:3 axes x1y2 with lines dt 2 title 'precise Mpl/s', "
               << "'' using 1:5 axes x1y2 with lines dt 4 title 'hand-vectorised Mpl/s'\n";
        }
        if (!run_capture("command -v gnuplot").empty())
            run_capture("cd '" + args.out + "' && gnuplot throughput.gp 2>&1");
        md << "\nFit: ";
        for (auto it = fits.begin(); it != fits.end(); ++it)
            md << it.key() << " t = " << fmt((*it)["intercept_ms"].get<double>(), 2) << " ms + "
               << fmt((*it)["ms_per_light"].get<double>(), 3) << " ms x N (asymptotic "
               << fmt((*it)["asymptotic_mpls"].get<double>(), 0) << " Mpl/s); ";
        md << "\n";
        table.add(json{{"section", "scale_lights_fit"}, {"fit", fits}});
    }

    md << "\n### zmm registers in PoCL's shade_deferred (64 lights, 1080p)\n\n"
       << "Vector instructions = instructions naming an xmm/ymm/zmm register (scalar SSE/AVX "
          "included); objdump -d of the .so PoCL compiled with POCL_LEAVE_KERNEL_COMPILER_TEMP_FILES=1 "
          "into a fresh POCL_CACHE_DIR.\n\n";
    for (const json& z : zmm) md << "- " << z["mode"].get<std::string>() << ": " << z["result"].get<std::string>() << "\n";

    const double total_s = ms_since(t_start) / 1e3;
    md << "\nRun time " << fmt(total_s, 0) << " s" << (quick ? " (--quick)" : "") << ".\n";
    json extra{{"quick", quick}, {"reps", reps}, {"warmup", warmup}, {"flops_per_pixel_light", kFlopsPerPL},
               {"peak_gflops", kPeakGflops}, {"bandwidth_GBs", kBandwidthGBs}, {"bytes_per_pixel", kBytesPerPixel},
               {"rel_floor", kRelFloor}, {"zmm", zmm}, {"run_s", total_s}};
    table.write_csv(args.out + "/throughput.csv", env.line());
    write_json(args.out + "/throughput.json", env, extra, table);
    std::ofstream(args.out + "/throughput.md") << md.str();
    std::printf("\n%s\nwrote %s/throughput.{csv,json,md} in %.0f s\n", md.str().c_str(), args.out.c_str(), total_s);
    return 0;
}
