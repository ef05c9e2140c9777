// bench_tiers.cpp - build tiers (EngineOptions::tiered): in a warm process, the time
// from a structural scene change (a light type added, fog on, shadows on) to its first
// image at 960 x 540 (the default scene's G-buffer, as `clshade demo` renders it), with
// tiers and without, the specialised program's build time beside it, and the
// specialised path's frame time (it must not drop).
//
//   bench_tiers [--quick] [--out DIR] [--reps N] [--name NAME]
// writes DIR/NAME.json and DIR/NAME.md (NAME: tiers). Run it with POCL_CACHE_DIR set to a
// new directory for the cold case (no program on disk), and again with the same one for
// the warm case (every specialised program on disk from the first run).
#include <clshade/defaults.hpp>
#include <clshade/render.hpp>

#include "bench_util.hpp"

using namespace clshade;
using namespace clshade::bench;

namespace {

/// The starting scene: the default scene's ambient and point light, no fog, no shadows.
Scene base_scene(const Scene& full) {
    Scene s = full;
    s.lights.clear();
    for (const Light& l : full.lights)
        if (l.type == LightType::Ambient || l.type == LightType::Point) s.lights.push_back(l);
    for (Light& l : s.lights) l.shadows = false;
    s.fog = Fog{};
    return s;
}

/// The default scene's first light of type `t`, with shadows off (as the base's).
Light light_of(const Scene& full, LightType t) {
    for (const Light& l : full.lights)
        if (l.type == t) {
            Light c = l;
            c.shadows = false;
            return c;
        }
    return full.lights.front();
}

struct Change {
    std::string name;
    Scene scene;
};

std::vector<Change> changes(const Scene& full) {
    const Scene base = base_scene(full);
    std::vector<Change> out;
    for (auto [name, t] : {std::pair{"spot light added", LightType::Spot},
                           std::pair{"directional light added", LightType::Directional},
                           std::pair{"area light added", LightType::Area}}) {
        Change c{name, base};
        c.scene.lights.push_back(light_of(full, t));
        out.push_back(c);
    }
    Change fog{"fog on", base};
    fog.scene.fog = full.fog;
    out.push_back(fog);
    Change shadows{"shadows on", base};
    for (Light& l : shadows.scene.lights) l.shadows = true;
    out.push_back(shadows);
    return out;
}

/// One shade call: its wall time and statistics.
struct Call {
    double ms = 0;
    ShadeStats st;
};
Call shade_once(Engine& e, const GBuffer& g, const Scene& s, const ShadeOptions& o) {
    Image img;
    const auto t0 = Clock::now();
    Call c;
    c.st = e.shade(g, s, img, o);
    c.ms = ms_since(t0);
    return c;
}

/// The specialised path's frame time on `s`: median wall and kernel time of `reps` calls.
std::pair<Stats, Stats> frame_time(Engine& e, const GBuffer& g, const Scene& s, const ShadeOptions& o, int reps) {
    std::vector<double> wall, kernel;
    for (int i = 0; i < 3; ++i) shade_once(e, g, s, o); // warm-up
    for (int i = 0; i < reps; ++i) {
        const Call c = shade_once(e, g, s, o);
        wall.push_back(c.ms);
        kernel.push_back(c.st.kernel_ms);
    }
    return {stats_of(wall), stats_of(kernel)};
}

} // namespace

int main(int argc, char** argv) {
    early_environment();
    const Args args = parse_args(argc, argv);
    std::string name = "tiers";
    for (std::size_t i = 0; i + 1 < args.rest.size(); ++i)
        if (args.rest[i] == "--name") name = args.rest[i + 1];
    const char* pocl_cache = std::getenv("POCL_CACHE_DIR");
    ensure_dir(args.out);
    const RenderScene rs = default_render_scene(960, 540);
    Scene full = rs.scene;
    full.occluders.insert(full.occluders.end(), rs.meshes.begin(), rs.meshes.end());
    GBuffer g;
    {
        Engine raster;
        RenderOptions ro;
        render(raster, rs, ro, &g);
    }
    ShadeOptions o;
    o.alpha = AlphaOutput::Composite; // as render() shades its opaque image
    const Scene base = base_scene(full);
    const std::vector<Change> cs = changes(full);

    json rows = json::array();
    std::ostringstream md;
    md << "| change | tiers: first image ms | its tier | blocking: first image ms | specialised build ms | "
          "specialised frame ms | shadow ms |\n|---|---|---|---|---|---|---|\n";
    std::string env_line, build_options;
    for (const Change& c : cs) {
        // Each change in a fresh warm process state: the base scene shaded, the general
        // program built (a lighter's session after its first frame).
        double first_tiered = 0, first_blocking = 0, build_ms = 0, frame_ms = 0, shadow_ms = 0;
        std::string tier;
        {
            Engine e; // tiered (the default)
            shade_once(e, g, base, o);
            e.wait_for_builds();
            shade_once(e, g, base, o);
            const double built0 = e.cache_stats().build_ms_total;
            const Call first = shade_once(e, g, c.scene, o);
            first_tiered = first.ms;
            shadow_ms = first.st.shadow_ms;
            tier = to_string(first.st.tier);
            e.wait_for_builds();
            build_ms = e.cache_stats().build_ms_total - built0;
            frame_ms = frame_time(e, g, c.scene, o, args.reps).first.median;
            env_line = environment_of(e, "").line();
            build_options = first.st.build_options;
        }
        {
            EngineOptions eo;
            eo.tiered = false;
            // Another build option: programs of their own in PoCL's disk cache, so that
            // the tiered engine's background builds do not warm the blocking one's.
            eo.build_options = "-DCLSHADE_BENCH_BLOCKING=1";
            Engine e(eo);
            shade_once(e, g, base, o);
            first_blocking = shade_once(e, g, c.scene, o).ms;
        }
        rows.push_back({{"change", c.name}, {"tiered_first_image_ms", first_tiered}, {"tier", tier},
                        {"blocking_first_image_ms", first_blocking}, {"specialised_build_ms", build_ms},
                        {"specialised_frame_ms", frame_ms}, {"shadow_ms", shadow_ms}});
        md << "| " << c.name << " | " << fmt(first_tiered, 1) << " | " << tier << " | " << fmt(first_blocking, 1)
           << " | " << fmt(build_ms, 0) << " | " << fmt(frame_ms, 1) << " | " << fmt(shadow_ms, 1) << " |\n";
        std::printf("%-24s tiers %8.1f ms (%s)  blocking %8.1f ms  build %7.0f ms  frame %6.1f ms\n", c.name.c_str(),
                    first_tiered, tier.c_str(), first_blocking, build_ms, frame_ms);
        std::fflush(stdout);
    }
    // The specialised path's steady frame on the default scene (every light, fog, shadows).
    Engine e;
    const auto [wall, kernel] = frame_time(e, g, full, o, args.reps);
    md << "\nThe default scene (every light type, fog, shadows), specialised program: frame "
       << fmt(wall.median, 1) << " ms wall, " << fmt(kernel.median, 2) << " ms kernel (median of " << args.reps
       << ").\n";
    json j{{"environment_line", env_line},
           {"width", g.width},
           {"height", g.height},
           {"rows", rows},
           {"default_scene_frame_ms", to_json(wall)},
           {"default_scene_kernel_ms", to_json(kernel)}};
    j["pocl_cache_dir"] = pocl_cache ? pocl_cache : "";
    std::ofstream(args.out + "/" + name + ".json") << j.dump(2) << "\n";
    std::ofstream(args.out + "/" + name + ".md")
        << "# Build tiers: the first image after a structural change\n\n" << env_line << "\n\nPOCL_CACHE_DIR: "
        << (pocl_cache ? pocl_cache : "(default)") << ". Each change from the base scene (the default scene's "
        << "ambient and point light, no fog, no shadows) in a warm engine: the base shaded, the general program "
        << "built (wait_for_builds). First image: the wall time of the shade() call after the change (tiers: by the "
        << "general program; blocking: EngineOptions::tiered false, its own programs); specialised build: until the "
        << "background build (and first launch) was done; frame: the specialised program's, median.\n\n"
        << md.str();
    std::printf("%s", md.str().c_str());
    return 0;
}
