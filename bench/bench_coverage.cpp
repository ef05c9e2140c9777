// bench_coverage - what alpha and the colour passes cost (issue: "relight real renders"):
// at 1920x1080, 64 LCG point lights (bench/workload.hpp), the plain kernel against the
// same G-buffer with an alpha plane (edges at 0.5 coverage, premultiplied) and per-pixel
// DiffCol/GlossCol, in the same run, in every precision mode; goal: within 10%.
//
//   bench_coverage [--quick] [--out DIR] [--reps N]
#include <cstdio>
#include <fstream>
#include <sstream>

#include "bench_util.hpp"
#include "workload.hpp"

using namespace clshade;
using namespace clshade::bench;

int main(int argc, char** argv) {
    early_environment();
    const Args args = parse_args(argc, argv);
    ensure_dir(args.out);
    const int W = 1920, H = 1080, reps = args.reps, warmup = 2;
    const GBuffer plain = height_field(W, H);
    // The same surface with alpha (every 7th pixel at coverage 0.5, its normal and
    // colour passes premultiplied; the rest 1) and per-pixel colours.
    GBuffer full = plain;
    full.add_alpha();
    full.add_kd();
    full.add_ks();
    for (std::size_t i = 0; i < full.pixel_count(); ++i) {
        const float c = plain.is_background(i) ? 0.0f : (i % 7 == 0 ? 0.5f : 1.0f);
        full.alpha[i] = c;
        for (auto* a : {&full.nx, &full.ny, &full.nz}) (*a)[i] *= c; // positions as stored
        full.kd_r[i] = 0.7f * c, full.kd_g[i] = 0.5f * c, full.kd_b[i] = float(i % 5) * 0.1f * c;
        full.ks_r[i] = full.ks_g[i] = full.ks_b[i] = 0.3f * c;
    }
    const Scene scene = lcg_scene(64);

    Engine engine;
    Image img(W, H);
    const ShadeStats first = engine.shade(plain, scene, img, ShadeOptions{});
    Environment env = environment_of(engine, first.build_options);
    env.note = "alpha + DiffCol/GlossCol against the plain kernel, 64 lights";
    std::printf("%s\n", env.line().c_str());
    std::vector<Precision> modes = args.quick ? std::vector<Precision>{Precision::Precise} : all_precisions();

    Table table;
    std::ostringstream md;
    md << "<!-- " << env.line() << " -->\n\n"
       << "### Alpha and colour passes (1920x1080, 64 point lights)\n\nKernel median of " << reps
       << " (min in brackets), same run; half and oct16 from an EncodedGBuffer. Goal: ratio <= 1.10.\n\n"
       << "| mode | plain ms | alpha + DiffCol/GlossCol ms | ratio | composite ms | ratio | other load |\n"
       << "|---|---|---|---|---|---|---|\n";
    for (Precision p : modes) {
        ShadeOptions o;
        o.precision = p;
        ShadeOptions oc = o;
        oc.alpha = AlphaOutput::Composite;
        const EncodedGBuffer ep(plain, p, scene.eye), ef(full, p, scene.eye);
        const ShadeTiming tp = time_shade(engine, ep, scene, img, o, warmup, reps);
        const ShadeTiming tf = time_shade(engine, ef, scene, img, o, warmup, reps);
        const ShadeTiming tc = time_shade(engine, ef, scene, img, oc, warmup, reps);
        const double r = tf.kernel.median / tp.kernel.median, rc = tc.kernel.median / tp.kernel.median;
        std::printf("%-8s plain %.2f ms, alpha+colours %.2f ms (x%.3f), composite %.2f ms (x%.3f)\n", to_string(p),
                    tp.kernel.median, tf.kernel.median, r, tc.kernel.median, rc);
        std::fflush(stdout);
        md << "| " << to_string(p) << " | " << fmt(tp.kernel.median, 2) << " (" << fmt(tp.kernel.min, 2) << ") | "
           << fmt(tf.kernel.median, 2) << " (" << fmt(tf.kernel.min, 2) << ") | " << fmt(r, 3) << (r <= 1.10 ? "" : " **MISS**")
           << " | " << fmt(tc.kernel.median, 2) << " | " << fmt(rc, 3) << " | "
           << load_pct(std::max(tp.kernel.foreign, tf.kernel.foreign)) << " |\n";
        table.add(json{{"mode", to_string(p)}, {"plain", to_json(tp.kernel)}, {"alpha_colours", to_json(tf.kernel)},
                       {"composite", to_json(tc.kernel)}, {"ratio", r}, {"ratio_composite", rc}});
    }
    std::ofstream(args.out + "/coverage.md") << md.str();
    table.write_csv(args.out + "/coverage.csv", env.line());
    std::printf("%s", md.str().c_str());
    return 0;
}
