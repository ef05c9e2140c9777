// bench_shots: a 24-frame shot relit with a moving light, in one batch against 24
// single runs (docs/formats.md "Shots: a scene per frame").
//
// A still camera's G-buffer (960 x 540, a floor under a 20,480-triangle proxy) in 24
// files, a scene file per frame: a point light moving on a circle, a sun and a spot that
// stay; the proxy an OBJ file every scene names. `clshade shade --scene
// shot.####.json` shades the 24 frames in one process against 24 `clshade shade` runs of
// one frame each, alternating, `reps` times; every frame's output is checked to be the
// same image both ways. Beside it, in this process: the scene files read as a shot
// (load_shot_scenes: the OBJ read once) against 24 load_scene calls, and per frame of a
// library Batch the shadow planes built of those cast (the static lights' planes kept).
//
//   bench_shots [--quick] [--out DIR] [--tiers]
// --tiers: only the library Batch with build tiers off, on and general-first
// (DIR/shots_tiers.{json,md}).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <clshade/batch.hpp>
#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

constexpr int kFrames = 24;

std::string number(int f) {
    char b[16];
    std::snprintf(b, sizeof b, "%04d", f);
    return b;
}

/// A UV sphere OBJ: radius r at c, `seg` x `rings` quads as triangles.
std::string sphere_obj(double r, double cy, int seg, int rings) {
    std::ostringstream o;
    o.precision(9);
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i < seg; ++i) {
            const double th = M_PI * j / rings, ph = 2 * M_PI * i / seg;
            o << "v " << r * std::sin(th) * std::cos(ph) << " " << cy + r * std::cos(th) << " "
              << r * std::sin(th) * std::sin(ph) << "\n";
        }
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < seg; ++i) {
            const int a = j * seg + i + 1, b = j * seg + (i + 1) % seg + 1, c = a + seg, d = b + seg;
            o << "f " << a << " " << c << " " << b << "\nf " << b << " " << c << " " << d << "\n";
        }
    return o.str();
}

GBuffer floor_gbuffer(int w, int h) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(-4.0 + 8.0 * (x + 0.5) / w);
            g.py[i] = 0.0f;
            g.pz[i] = float(-2.25 + 4.5 * (y + 0.5) / h);
            g.ny[i] = 1.0f;
        }
    return g;
}

std::string scene_of(int f) {
    const double a = 2 * M_PI * f / kFrames;
    std::ostringstream o;
    o.precision(9);
    o << R"({"eye": [0, 6, 0.01], "lights": [)"
      << R"({"type": "point", "name": "key", "position": [)" << 2.5 * std::cos(a) << ", 2.5, " << 2.5 * std::sin(a)
      << R"(], "color": [6, 6, 6]},)"
      << R"({"type": "directional", "name": "sun", "direction": [0.3, -1, 0.2], "color": [0.4, 0.4, 0.4]},)"
      << R"({"type": "spot", "name": "rim", "position": [-2, 3, -1], "direction": [0.6, -1, 0.3], "color": [5, 5, 5],)"
      << R"( "outer_angle": 40, "inner_angle": 30}],)"
      << R"( "materials": [{"ka": [0, 0, 0], "kd": [0.7, 0.6, 0.5], "ks": [0.2, 0.2, 0.2], "shininess": 16}],)"
      << R"( "occluders": [{"obj": "proxy.obj"}]})";
    return o.str();
}

/// The library Batch of the shot with build tiers off, on, and general-first, each in a
/// fresh engine, alternating: every run's scenes carry a count of faint directional
/// lights no earlier run had (a specialised program PoCL has not cached, as a new
/// scene's), while the general program (counts at run time) is cached after the first.
json tier_runs(const std::vector<BatchFrame>& frames, const std::vector<BatchScene>& scenes, int reps,
               std::ostringstream& md) {
    const char* names[] = {"tiers off (blocking)", "tiered", "tiered, general first"};
    std::vector<double> seconds[3], first_ms[3];
    std::vector<std::size_t> general_frames[3];
    int extra = int(std::chrono::system_clock::now().time_since_epoch().count() / 1000000000 % 997);
    for (int r = 0; r < reps; ++r)
        for (int m = 0; m < 3; ++m) {
            std::vector<BatchScene> sc = scenes;
            ++extra;
            for (BatchScene& b : sc)
                for (int k = 0; k < 2 + extra % 13; ++k) // 2..14 faint suns
                    b.scene.lights.push_back(Light::directional({0.1 * (extra % 7), -1, 0.01 * (extra / 13)}, {1e-4, 1e-4, 1e-4}));
            EngineOptions eo;
            eo.tiered = m > 0;
            eo.general_first = m == 2;
            const auto t0 = Clock::now();
            BatchResult res;
            {
                Engine e(eo);
                res = Batch(frames, sc, BatchOptions{}).run(e);
            } // the engine joins its background builds
            seconds[m].push_back(ms_since(t0) / 1e3);
            first_ms[m].push_back(res.records.front().done_ms);
            std::size_t n = 0;
            for (const FrameRecord& fr : res.records) n += fr.stats.tier == ProgramTier::General;
            general_frames[m].push_back(n);
        }
    json rows = json::array();
    md << "\n| library Batch, 24 frames, a new scene structure | median s | min s | first frame done ms | frames by the general program |\n|---|---|---|---|---|\n";
    for (int m = 0; m < 3; ++m) {
        const Stats s = stats_of(seconds[m]), f = stats_of(first_ms[m]);
        rows.push_back({{"mode", names[m]}, {"seconds", to_json(s)}, {"first_frame_done_ms", to_json(f)},
                        {"general_frames", general_frames[m]}});
        md << "| " << names[m] << " | " << fmt(s.median, 2) << " | " << fmt(s.min, 2) << " | " << fmt(f.median, 0)
           << " | " << general_frames[m].back() << " |\n";
    }
    return rows;
}

double run_seconds(const std::string& cmd) {
    const auto t0 = Clock::now();
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("failed: " + cmd);
    return ms_since(t0) / 1e3;
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    const Args args = parse_args(argc, argv);
    ensure_dir(args.out);
    const int reps = args.reps > 0 ? args.reps : args.quick ? 1 : 3;
    const std::string dir = make_temp_dir("bench_shots");
    const int W = 960, H = 540;
    const GBuffer g = floor_gbuffer(W, H);
    std::ofstream(dir + "/proxy.obj") << sphere_obj(0.8, 0.9, 128, 80);
    std::string inputs;
    for (int f = 1; f <= kFrames; ++f) {
        write_gbuffer_exr(dir + "/g." + number(f) + ".exr", g);
        std::ofstream(dir + "/shot." + number(f) + ".json") << scene_of(f);
        inputs += " '" + dir + "/g." + number(f) + ".exr'";
    }
    const std::string cli = std::string("'") + CLSHADE_CLI_PATH + "'";

    // Scene files: as a shot, against one load_scene a frame.
    std::vector<std::string> numbers;
    for (int f = 1; f <= kFrames; ++f) numbers.push_back(std::to_string(f));
    std::vector<double> shot_ms, single_ms;
    ShotScenes shot;
    for (int r = 0; r < std::max(reps, 3); ++r) {
        auto t0 = Clock::now();
        shot = load_shot_scenes(dir + "/shot.####.json", numbers);
        shot_ms.push_back(ms_since(t0));
        t0 = Clock::now();
        for (int f = 1; f <= kFrames; ++f) (void)load_scene(dir + "/shot." + number(f) + ".json");
        single_ms.push_back(ms_since(t0));
    }

    // A library batch of the shot: the shadow planes each frame builds.
    Engine engine;
    std::vector<BatchFrame> frames;
    std::vector<BatchScene> scenes;
    for (int f = 1; f <= kFrames; ++f)
        frames.push_back({std::size_t(f - 1), dir + "/g." + number(f) + ".exr", dir + "/lib." + number(f) + ".exr",
                          shot.of_frame[std::size_t(f - 1)]});
    for (const Scene& s : shot.scenes) scenes.push_back({s, {}});
    const BatchResult lib = Batch(frames, scenes, BatchOptions{}).run(engine);
    std::size_t planes = 0, built = 0;
    std::vector<double> shadow_later;
    for (const FrameRecord& r : lib.records) {
        planes += r.stats.shadow_planes;
        built += r.stats.shadow_planes_built;
        if (r.frame.index > 0) shadow_later.push_back(r.stats.shadow_ms);
    }
    const double shadow_first = lib.records[0].stats.shadow_ms;
    if (std::find(args.rest.begin(), args.rest.end(), "--tiers") != args.rest.end()) {
        std::ostringstream md;
        const json rows = tier_runs(frames, scenes, std::max(reps, 2), md);
        Environment env = environment_of(engine, "");
        env.note = "24 frames 960x540, a moving point light, a sun and a spot, a 20,480-triangle OBJ proxy";
        std::ofstream(args.out + "/shots_tiers.json") << json{{"environment_line", env.line()}, {"rows", rows}}.dump(2) << "\n";
        std::ofstream(args.out + "/shots_tiers.md") << "# bench_shots --tiers\n\n" << env.line() << "\n" << md.str();
        std::cout << md.str();
        return 0;
    }

    // The CLI: one batch against 24 single runs, alternating.
    std::vector<double> batch_s, singles_s;
    const ForeignLoad load;
    for (int r = 0; r < reps; ++r) {
        batch_s.push_back(run_seconds(cli + " shade -q --scene '" + dir + "/shot.####.json'" + inputs + " -o '" + dir +
                                      "/b.####.exr'"));
        double total = 0;
        for (int f = 1; f <= kFrames; ++f)
            total += run_seconds(cli + " shade -q --scene '" + dir + "/shot." + number(f) + ".json' '" + dir + "/g." +
                                 number(f) + ".exr' -o '" + dir + "/s." + number(f) + ".exr'");
        singles_s.push_back(total);
    }
    const double foreign = load.fraction();
    int identical = 0;
    for (int f = 1; f <= kFrames; ++f)
        identical += read_image(dir + "/b." + number(f) + ".exr").rgb == read_image(dir + "/s." + number(f) + ".exr").rgb;

    const Stats bs = stats_of(batch_s), ss = stats_of(singles_s), ls = stats_of(shot_ms), l1 = stats_of(single_ms),
                sl = stats_of(shadow_later);
    Environment env = environment_of(engine, "");
    env.note = "24 frames 960x540, a moving point light, a sun and a spot, a 20,480-triangle OBJ proxy";
    Table table;
    table.add(json{{"what", "clshade shade, the 24-frame shot in one batch"}, {"seconds", to_json(bs)},
                   {"frames_per_second", kFrames / bs.median}});
    table.add(json{{"what", "24 single clshade shade runs"}, {"seconds", to_json(ss)},
                   {"frames_per_second", kFrames / ss.median}});
    table.add(json{{"what", "scene files: load_shot_scenes (OBJ read once)"}, {"ms", to_json(ls)}});
    table.add(json{{"what", "scene files: 24 load_scene"}, {"ms", to_json(l1)}});
    table.add(json{{"what", "library Batch: shadow planes built / used"}, {"built", built}, {"planes", planes},
                   {"shadow_ms_first_frame", shadow_first}, {"shadow_ms_later_frames", to_json(sl)}});
    const json extra{{"identical_frames", identical}, {"frames", kFrames}, {"foreign_load", foreign},
                     {"meshes_built", shot.meshes_built}, {"meshes_reused", shot.meshes_reused}};
    write_json(args.out + "/shots.json", env, extra, table);
    std::ostringstream md;
    md << "# bench_shots\n\n" << env.line() << "\n\n"
       << "| 24-frame shot, moving light | median | min | frames/s | other load |\n|---|---|---|---|---|\n"
       << "| one batch (`--scene shot.####.json`) | " << fmt(bs.median, 2) << " s | " << fmt(bs.min, 2) << " s | "
       << fmt(kFrames / bs.median, 2) << " | " << load_pct(foreign) << " |\n"
       << "| 24 single runs | " << fmt(ss.median, 2) << " s | " << fmt(ss.min, 2) << " s | " << fmt(kFrames / ss.median, 2)
       << " | " << load_pct(foreign) << " |\n\n"
       << "Every frame the same image both ways: " << identical << " of " << kFrames << ".\n\n"
       << "| scene files of the shot | median ms | min ms |\n|---|---|---|\n"
       << "| load_shot_scenes (each mesh built once: " << shot.meshes_built << " built, " << shot.meshes_reused
       << " reused) | " << fmt(ls.median, 1) << " | " << fmt(ls.min, 1) << " |\n"
       << "| 24 load_scene | " << fmt(l1.median, 1) << " | " << fmt(l1.min, 1) << " |\n\n"
       << "Library Batch: " << built << " of " << planes << " shadow planes built (the sun's and the spot's kept from "
       << "frame 1); shadow ms frame 1 " << fmt(shadow_first, 1) << ", later frames median " << fmt(sl.median, 1)
       << ".\n";
    std::ofstream(args.out + "/shots.md") << md.str();
    std::cout << md.str();
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return identical == kFrames ? 0 : 1;
}
