// bench_knobs.cpp - does a compile-time knob earn its place? The default scene's frame
// (the demo's built-in scene: ray_cast_gbuffer of default_shapes(), default_scene()'s
// lights, shadows and fog) shaded by two engines in one process, A with the library's
// programs and B with extra build options (-DNAME=V: a kernel macro that has an #ifndef
// default), alternating A, B, A, B ... so that the machine's other load hits both alike.
// Each configuration is shaded beauty alone, with diffuse + specular + per-light layers
// in float, and the same in half (AovRequest::half). Reports the kernel time's median,
// min and max of each, B / A of the medians, and the median and quartiles of the ratio
// B / A within each pair (two frames a few hundred ms apart see about the same load).
//
//   bench_knobs --b "-DNT_STORE=0" [--width W --height H] [--reps N] [--out DIR] [--name TAG]
// writes DIR/knobs_TAG.md and knobs_TAG.json.
#include <ctime>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

struct Options {
    std::string b_options, name = "knob";
    int width = 1920, height = 1080;
};

Options parse(const std::vector<std::string>& rest) {
    Options o;
    for (std::size_t i = 0; i + 1 < rest.size(); i += 2) {
        if (rest[i] == "--b") o.b_options = rest[i + 1];
        else if (rest[i] == "--name") o.name = rest[i + 1];
        else if (rest[i] == "--width") o.width = std::atoi(rest[i + 1].c_str());
        else if (rest[i] == "--height") o.height = std::atoi(rest[i + 1].c_str());
        else throw std::runtime_error("bench_knobs: unknown argument " + rest[i]);
    }
    if (o.b_options.empty()) throw std::runtime_error("bench_knobs: --b \"-DNAME=V\" is required");
    return o;
}

struct Row {
    std::string name;
    ShadeOptions opts;
    std::vector<double> a, b, cpu_a, cpu_b; ///< kernel ms; PoCL's workers' CPU ms a call
};

/// CPU time of the other threads of this process (PoCL's workers: the kernel), ms: the
/// process's CPU clock less this thread's. Time-slicing by the other load stretches the
/// kernel's wall time but not this.
double worker_cpu_ms() {
    timespec p{}, t{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &p);
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e3 * (double(p.tv_sec - t.tv_sec) + 1e-9 * double(p.tv_nsec - t.tv_nsec));
}

/// Median and quartiles of b[i] / a[i].
struct PairRatio {
    double median = 0, q1 = 0, q3 = 0;
};
PairRatio pair_ratio(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> q;
    for (std::size_t i = 0; i < a.size(); ++i) q.push_back(b[i] / a[i]);
    std::sort(q.begin(), q.end());
    return {stats_of(q).median, q[q.size() / 4], q[(3 * q.size()) / 4]};
}

} // namespace

int main(int argc, char** argv) try {
    early_environment();
    const Args args = parse_args(argc, argv);
    const Options o = parse(args.rest);
    const int reps = args.reps > 0 ? args.reps : 9;
    EngineOptions ea, eb;
    ea.tiered = eb.tiered = false; // every frame by its specialised program
    eb.build_options = o.b_options;
    Engine a(ea), b(eb);
    const Scene scene = default_scene();
    const GBuffer g = ray_cast_gbuffer(default_shapes(), default_camera(), o.width, o.height);
    std::vector<Row> rows(3);
    rows[0].name = "beauty";
    rows[1].name = "+ diffuse, specular, per-light layers (float)";
    rows[1].opts.aovs.diffuse = rows[1].opts.aovs.specular = true;
    for (std::size_t j = 0; j < scene.lights.size(); ++j)
        if (scene.lights[j].type != LightType::Ambient) rows[1].opts.aovs.lights.push_back(j);
    rows[2].name = "+ the same layers in half";
    rows[2].opts.aovs = rows[1].opts.aovs;
    rows[2].opts.aovs.half = true;
    Image img;
    std::vector<Layer> layers;
    auto shade = [&](Engine& e, const Row& r, std::vector<double>& k, std::vector<double>& cpu) {
        const double c0 = worker_cpu_ms();
        k.push_back((r.opts.aovs.any() ? e.shade(g, scene, img, layers, r.opts) : e.shade(g, scene, img, r.opts)).kernel_ms);
        cpu.push_back(worker_cpu_ms() - c0);
    };
    std::vector<double> scratch, scratch_cpu;
    for (int w = 0; w < 2; ++w) // builds, first touch of every buffer
        for (Row& r : rows) shade(a, r, scratch, scratch_cpu), shade(b, r, scratch, scratch_cpu);
    const std::string prolog_a = a.last_stats().build_options;
    ForeignLoad load;
    for (int i = 0; i < reps; ++i)
        for (Row& r : rows) { // A then B, then B then A: neither always goes first
            if (i % 2 == 0) shade(a, r, r.a, r.cpu_a), shade(b, r, r.b, r.cpu_b);
            else shade(b, r, r.b, r.cpu_b), shade(a, r, r.a, r.cpu_a);
        }
    const double foreign = load.fraction();
    std::ostringstream md;
    md << "| default scene " << o.width << " x " << o.height << ", B: `" << o.b_options << "` (" << reps
       << " alternating pairs; other load " << load_pct(foreign)
       << ") | A kernel ms median (min-max) | B kernel ms median (min-max) | B / A of medians | B / A a pair: median (quartiles) | CPU ms A / B medians | CPU B / A a pair: median (quartiles) |\n|---|---|---|---|---|---|---|\n";
    json out = json::array();
    for (const Row& r : rows) {
        const Stats sa = stats_of(r.a), sb = stats_of(r.b);
        const PairRatio k = pair_ratio(r.a, r.b), c = pair_ratio(r.cpu_a, r.cpu_b);
        const Stats ca = stats_of(r.cpu_a), cb = stats_of(r.cpu_b);
        md << "| " << r.name << " | " << fmt(sa.median) << " (" << fmt(sa.min) << "-" << fmt(sa.max) << ") | "
           << fmt(sb.median) << " (" << fmt(sb.min) << "-" << fmt(sb.max) << ") | " << fmt(sb.median / sa.median, 3)
           << " | " << fmt(k.median, 3) << " (" << fmt(k.q1, 3) << "-" << fmt(k.q3, 3) << ") | " << fmt(ca.median, 1)
           << " / " << fmt(cb.median, 1) << " | " << fmt(c.median, 3) << " (" << fmt(c.q1, 3) << "-" << fmt(c.q3, 3)
           << ") |\n";
        out.push_back(json{{"row", r.name}, {"a_kernel_ms", to_json(sa)}, {"b_kernel_ms", to_json(sb)},
                           {"ratio", sb.median / sa.median},
                           {"pair_ratio", json{{"median", k.median}, {"q1", k.q1}, {"q3", k.q3}}},
                           {"a_cpu_ms", to_json(ca)}, {"b_cpu_ms", to_json(cb)},
                           {"cpu_pair_ratio", json{{"median", c.median}, {"q1", c.q1}, {"q3", c.q3}}}});
    }
    std::cout << md.str();
    ensure_dir(args.out);
    std::ofstream(args.out + "/knobs_" + o.name + ".md") << md.str();
    const json j{{"environment", environment_of(a, o.b_options).to_json()}, {"b_options", o.b_options},
                 {"rows", out}, {"foreign_load", foreign}, {"prolog_a_half_layers", prolog_a}};
    std::ofstream(args.out + "/knobs_" + o.name + ".json") << j.dump(2) << "\n";
    return 0;
} catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
}
