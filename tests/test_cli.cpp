// The clshade binary, run as a user would: shading against the scalar reference, every
// bad input with its message, exit code and no output left behind, batches, shards, and
// the render --gbuffer / shade round trip.
#include <catch2/catch.hpp>

#ifdef CLSHADE_CLI_PATH

#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/reference.hpp>
#include <clshade/scene_io.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <future>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include <nlohmann/json.hpp>
#include <OpenImageIO/imageio.h>

#include "cli_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

using test::q;
using test::Result;
using test::run;

/// Runs several invocations at once (each clshade process spends most of a short run
/// loading its libraries: in parallel the test stays fast).
std::vector<Result> run_all(const test::TempDir& dir, const std::vector<std::string>& args) {
    std::vector<std::future<Result>> futures;
    for (const std::string& a : args) futures.push_back(std::async(std::launch::async, [&dir, a] { return run(dir, a); }));
    std::vector<Result> results;
    for (auto& f : futures) results.push_back(f.get());
    return results;
}

const char* const kScene = R"({
  "eye": [0.2, 0.5, 4],
  "ambient": [0.02, 0.02, 0.03],
  "background": [0.1, 0.2, 0.3],
  "lights": [
    {"type": "directional", "direction": [-1, -1, -1], "color": [0.6, 0.6, 0.6]},
    {"type": "point", "name": "key", "position": [1.5, 2, 2], "color": [6, 5, 4], "range": 12, "radius": 0.1},
    {"type": "spot", "position": [0, 3, 1], "direction": [0, -1, -0.3], "color": [9, 9, 9],
     "outer_angle": 35, "inner_angle": 20, "exponent": 1},
    {"type": "area", "center": [-1, 2.5, 1], "u": [0.5, 0, 0], "v": [0, 0, -0.5], "color": [5, 5, 5], "samples": 2}
  ],
  "materials": [
    {"ka": [0.2, 0.2, 0.2], "kd": [0.7, 0.5, 0.3], "ks": [0.4, 0.4, 0.4], "shininess": 24},
    {"preset": "metal", "color": [0.9, 0.7, 0.3], "shininess": 120}
  ],
  "fog": {"mode": "exp", "density": 0.05, "color": [0.3, 0.3, 0.35]}
})";

/// A hemisphere-ish bump seen from +z: normals vary, two materials, background corners.
GBuffer test_gbuffer(int w, int h, float shift = 0.0f) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            const float u = (float(x) + 0.5f) / float(w) * 2 - 1, v = 1 - (float(y) + 0.5f) / float(h) * 2;
            const float r2 = u * u + v * v;
            if (r2 > 1) continue; // background: zero normal
            const float z = std::sqrt(1 - r2);
            g.px[i] = u + shift, g.py[i] = v, g.pz[i] = z;
            g.nx[i] = u, g.ny[i] = v, g.nz[i] = z;
            g.material[i] = x < w / 2 ? 0u : 1u;
        }
    return g;
}

void check_close_to_reference(const Image& got, const Image& want) {
    REQUIRE(got.width == want.width);
    REQUIRE(got.height == want.height);
    for (std::size_t i = 0; i < 3 * want.pixel_count(); ++i) {
        INFO("pixel " << i / 3 << " channel " << i % 3);
        REQUIRE(got.rgb[i] == Approx(want.rgb[i]).epsilon(1e-4).margin(1e-6));
    }
}

/// Writes the scene and `n` G-buffers frame_0.exr ... into `dir`.
std::vector<std::string> make_frames(const test::TempDir& dir, int n, int w = 24, int h = 16) {
    test::write_file(dir.file("scene.json"), kScene);
    std::vector<std::string> paths;
    for (int k = 0; k < n; ++k) {
        paths.push_back(dir.file("frame_" + std::to_string(k) + ".exr"));
        write_gbuffer_exr(paths.back(), test_gbuffer(w, h, 0.1f * float(k)));
    }
    return paths;
}

std::string join(const std::vector<std::string>& paths) {
    std::string s;
    for (const std::string& p : paths) s += " " + q(p);
    return s;
}

/// Files of a directory that look like temporaries of the atomic writer.
std::vector<std::string> temporaries(const test::TempDir& dir) {
    std::vector<std::string> t;
    for (const std::string& name : dir.entries())
        if (name.find(".tmp-") != std::string::npos) t.push_back(name);
    return t;
}

} // namespace

TEST_CASE("shade: one G-buffer to EXR matches the scalar reference", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> in = make_frames(dir, 1, 40, 30);
    const Scene scene = load_scene(dir.file("scene.json"));
    const Image want = reference::shade_image<double>(read_gbuffer_exr(in[0]), scene);

    const Result r = run(dir, "shade --scene " + q(dir.file("scene.json")) + " " + q(in[0]) + " -o " + q(dir.file("out.exr")));
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.err, Contains("shaded 1 of 1 frame(s)"));
    check_close_to_reference(read_image(dir.file("out.exr")), want);
    CHECK(temporaries(dir).empty());
}

TEST_CASE("shade many into a directory: PNGs match the reference, --json summary", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> in = make_frames(dir, 2);
    fs::create_directory(dir.file("out"));
    const Result r = run(dir, "shade --json --quiet --scene " + q(dir.file("scene.json")) + join(in) + " -o " +
                                  q(dir.file("out/")));
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.err.empty()); // --quiet: nothing but errors
    const nlohmann::json j = nlohmann::json::parse(r.out);
    REQUIRE(j["frames"].size() == 2);
    CHECK(j["kernel"] == "specialised");
    CHECK(j["precision"] == "precise");
    for (int k = 0; k < 2; ++k) {
        const auto& f = j["frames"][k];
        CHECK(f["input"] == in[std::size_t(k)]);
        CHECK(f["output"] == dir.file("out/frame_" + std::to_string(k) + ".png")); // named after the input
        CHECK(f["status"] == "ok");
        CHECK(f["pixels"] == 24 * 16);
        CHECK(f["kernel_ms"].get<double>() > 0);
        CHECK(f["total_ms"].get<double>() >= f["kernel_ms"].get<double>());
        CHECK(f["tier"] == "specialised"); // the CLI's batches wait for their specialised program
        CHECK(f["error"].is_null());
    }
    CHECK(j["totals"]["ok"] == 2);
    CHECK(j["totals"]["failed"] == 0);
    CHECK(j["totals"]["pixels"] == 2 * 24 * 16);

    // PNG: the reference's display form, to within one code value.
    const Image want = reference::shade_image<double>(read_gbuffer_exr(in[1]), load_scene(dir.file("scene.json")));
    int w = 0, h = 0;
    const std::vector<std::uint8_t> png = read_image8(dir.file("out/frame_1.png"), w, h);
    const std::vector<std::uint8_t> ref8 = to_srgb8(want);
    REQUIRE(png.size() == ref8.size());
    for (std::size_t i = 0; i < png.size(); ++i) REQUIRE(std::abs(int(png[i]) - int(ref8[i])) <= 1);
}

TEST_CASE("bad frames: one-line errors naming file and channel, exit 1, no output", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> good = make_frames(dir, 1);
    const std::string scene = dir.file("scene.json");

    // Each kind of bad G-buffer, in one batch with a good frame last.
    const std::string missing = dir.file("missing.exr");
    const std::string text = dir.file("text.exr");
    test::write_file(text, "not an image at all\n");
    GBuffer big = test_gbuffer(64, 64);
    for (std::size_t i = 0; i < big.pixel_count(); ++i) big.px[i] += float(std::sin(double(i))); // incompressible
    write_gbuffer_exr(dir.file("full.exr"), big);
    const std::string truncated = dir.file("truncated.exr");
    const std::string full_bytes = test::read_file(dir.file("full.exr"));
    test::write_file(truncated, full_bytes.substr(0, full_bytes.size() * 2 / 3));
    const std::string no_normals = dir.file("no_normals.exr");
    write_image(no_normals, Image(4, 4)); // an RGB EXR: neither P nor N
    const std::string nan = dir.file("nan.exr");
    GBuffer g = test_gbuffer(24, 16);
    g.ny[g.index(12, 7)] = std::numeric_limits<float>::quiet_NaN();
    g.px[g.index(0, 0)] = std::numeric_limits<float>::infinity(); // background (zero normal): ignored
    write_gbuffer_exr(nan, g);
    const std::string bad_material = dir.file("bad_material.exr");
    g = test_gbuffer(24, 16);
    g.material[g.index(10, 5)] = 2; // the scene has 2 materials
    write_gbuffer_exr(bad_material, g);

    const std::vector<std::string> inputs{missing, text, truncated, no_normals, nan, bad_material, good[0]};
    fs::create_directory(dir.file("out"));
    const Result r = run(dir, "shade --scene " + q(scene) + join(inputs) + " -o " + q(dir.file("out/%d.png")));
    INFO(r.err);
    CHECK(r.code == 1);
    const std::vector<std::string> errors = r.error_lines();
    REQUIRE(errors.size() == 6);
    CHECK_THAT(errors[0], Equals("clshade: error: " + missing + ": no such file"));
    CHECK_THAT(errors[1], StartsWith("clshade: error: " + text + ": "));
    CHECK_THAT(errors[2], StartsWith("clshade: error: " + truncated + ": "));
    CHECK_THAT(errors[3], StartsWith("clshade: error: " + no_normals + ": P.X: missing position channels"));
    CHECK_THAT(errors[4], Equals("clshade: error: " + nan + ": N.Y: NaN at pixel (12, 7)"));
    CHECK_THAT(errors[5], Equals("clshade: error: " + bad_material + ": material: index 2 out of range [0, 2) at pixel (10, 5)"));
    CHECK_THAT(r.err, Contains("shaded 1 of 7 frame(s) (6 failed) in "));
    // Only the good frame (index 6) was written; nothing half-written is left.
    auto out_entries = [&] {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(dir.file("out"))) names.push_back(e.path().filename().string());
        return names;
    };
    CHECK(out_entries() == std::vector<std::string>{"6.png"});

    // --lenient: the bad pixels become background and are reported; the frame is written.
    const Result l = run(dir, "shade --lenient --scene " + q(scene) + " " + q(nan) + " " + q(bad_material) +
                                  " -o " + q(dir.file("out/lenient_%d.exr")));
    INFO(l.err);
    CHECK(l.code == 0);
    CHECK_THAT(l.err, Contains("clshade: warning: " + nan + ": 1 bad pixel(s) shaded as background (first: N.Y NaN at pixel (12, 7))"));
    const Image lenient = read_image(dir.file("out/lenient_0.exr"));
    const float* p = lenient.at(12, 7);
    CHECK(p[0] == 0.1f); // the scene's background colour
    CHECK(p[1] == 0.2f);
    CHECK(p[2] == 0.3f);

    // --fail-fast: stops at the first failure, the rest are skipped.
    const Result f = run(dir, "shade --fail-fast --json --scene " + q(scene) + " " + q(nan) + " " + q(good[0]) +
                                  " -o " + q(dir.file("out/ff_%d.png")));
    CHECK(f.code == 1);
    const nlohmann::json j = nlohmann::json::parse(f.out);
    CHECK(j["frames"][0]["status"] == "failed");
    CHECK_THAT(j["frames"][0]["error"].get<std::string>(), Equals(nan + ": N.Y: NaN at pixel (12, 7)"));
    CHECK(j["frames"][1]["status"] == "skipped");
    CHECK_FALSE(fs::exists(dir.file("out/ff_1.png")));
    CHECK(temporaries(dir).empty());
}

TEST_CASE("scene and usage errors: exit 2 before anything is shaded", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> in = make_frames(dir, 2);
    const std::string out = dir.file("out.png");
    struct Case {
        std::string scene_text; // empty: use the good scene
        std::string args;
        std::string message;
    };
    const std::string scene = dir.file("scene.json"), bad_scene = dir.file("bad.json");
    const Case cases[] = {
        {R"({"eye": [0, 0, 3], "lights": [{"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0],
             "color": [1, 1, 1], "outer_angle": 30, "inner_angle": 40}], "materials": [{"preset": "metal",
             "color": [0.5, 0.5, 0.5], "shininess": 3}]})",
         "", bad_scene + ": lights[0].inner_angle: must not exceed outer_angle 30, got 40"},
        {"{\"eye\": [0, 0, NaN]}", "", bad_scene + ":1:16: invalid JSON: syntax error while parsing value - invalid literal 'NaN' (JSON has no NaN or Infinity)"},
        {"", "--scene " + q(dir.file("nope.json")) + " " + q(in[0]) + " -o " + q(out), dir.file("nope.json") + ": no such file"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(out) + " --shard 2/2",
         "--shard: must be I/N with 0 <= I < N, got 2/2"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(out) + " --shard x", "--shard: must be I/N (0-based shard I of N), got \"x\""},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(out) + " --precision exact",
         "precision: unknown precision mode 'exact' (expected precise, native, half or oct16)"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(out) + " --precision fast",
         "precision: precision mode 'fast' was removed (it was at most 1.17x faster than precise at 100x the "
         "error); expected precise, native, half or oct16"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(out) + " --kernel fast",
         "--kernel: must be \"specialised\" or \"generic\", got \"fast\""},
        {"", "--scene " + q(scene) + join(in) + " -o " + q(out),
         "-o " + out + ": 2 inputs need an output directory or a pattern such as out/%04d.png"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("out.jpg")),
         "-o " + dir.file("out.jpg") + ": unsupported output format \".jpg\" (use .exr for linear float RGB or .png for sRGB 8-bit)"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(in[1] + "/out.png"),
         "-o " + in[1] + "/out.png: cannot create output directory " + in[1] + ": it is a file"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("%s.png")),
         "-o " + dir.file("%s.png") + ": unsupported '%' in an output pattern (use %d or %04d, and %% for a literal %)"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " -o " + q(in[0]), in[0] + ": its output " + in[0] + " would overwrite an input"},
        {"", "--scene " + q(scene) + " " + q(in[0]) + " " + q(in[0]) + " -o " + q(dir.path().string() + "/"),
         "inputs " + in[0] + " and " + in[0] + " would both write " + dir.file("frame_0.png") + "; use a pattern such as out/%04d.png"},
    };
    std::vector<std::string> args;
    for (std::size_t k = 0; k < std::size(cases); ++k) {
        const Case& c = cases[k];
        args.push_back("shade " + c.args);
        if (!c.scene_text.empty()) {
            const std::string file = bad_scene.substr(0, bad_scene.size() - 5) + std::to_string(k) + ".json";
            test::write_file(file, c.scene_text);
            args.back() = "shade --scene " + q(file) + " " + q(in[0]) + " -o " + q(out);
        }
    }
    // CLI11's own usage errors, and --help.
    args.push_back("shade --bogus");
    args.push_back("");
    args.push_back("--help");
    const std::vector<Result> results = run_all(dir, args);
    for (std::size_t k = 0; k < std::size(cases); ++k) {
        const Result& r = results[k];
        std::string message = cases[k].message;
        if (!cases[k].scene_text.empty())
            message.replace(0, bad_scene.size(), bad_scene.substr(0, bad_scene.size() - 5) + std::to_string(k) + ".json");
        INFO(args[k] << "\n" << r.err);
        CHECK(r.code == 2);
        CHECK_THAT(r.err, Equals("clshade: error: " + message + "\n"));
    }
    CHECK_FALSE(fs::exists(out));
    const Result& u = results[std::size(cases)];
    CHECK(u.code == 2);
    CHECK_THAT(u.err, StartsWith("clshade: error: "));
    CHECK(results[std::size(cases) + 1].code == 2); // no subcommand
    const Result& help = results[std::size(cases) + 2];
    CHECK(help.code == 0);
    CHECK_THAT(help.out, Contains("Exit codes:") && Contains("2    bad arguments"));
    CHECK(temporaries(dir).empty());
}

TEST_CASE("an unwritable output fails the frame and never clobbers the old file", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> in = make_frames(dir, 2);
    // Frame 0's output cannot be written (a directory is in the way); frame 1's can.
    fs::create_directory(dir.file("out"));
    fs::create_directory(dir.file("out/0.png"));
    const Result r = run(dir, "shade --quiet --scene " + q(dir.file("scene.json")) + join(in) + " -o " +
                                  q(dir.file("out/%d.png")));
    INFO(r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Equals("clshade: error: " + dir.file("out/0.png") + ": cannot write: is a directory\n"));
    CHECK(fs::is_directory(dir.file("out/0.png")));
    CHECK(fs::is_regular_file(dir.file("out/1.png")));

    // A bad input frame leaves an existing output as it was.
    const std::string out = dir.file("out.png");
    test::write_file(out, "previous contents");
    const std::string bad = dir.file("bad.exr");
    test::write_file(bad, "garbage");
    const Result b = run(dir, "shade --quiet --scene " + q(dir.file("scene.json")) + " " + q(bad) + " -o " + q(out));
    CHECK(b.code == 1);
    CHECK(test::read_file(out) == "previous contents");
    CHECK(temporaries(dir).empty());
}

TEST_CASE("sharding with --shard I/N partitions the frames exactly", "[cli]") {
    test::TempDir dir;
    const std::vector<std::string> in = make_frames(dir, 5, 8, 8);
    fs::create_directory(dir.file("out"));
    const std::string pattern = dir.file("out/f%03d.png");
    std::multiset<std::string> written;
    const std::vector<std::set<std::string>> expected{{"f000.png", "f003.png"}, {"f001.png", "f004.png"}, {"f002.png"}};
    std::vector<std::string> args;
    for (int s = 0; s < 3; ++s)
        args.push_back("shade --json --quiet --shard " + std::to_string(s) + "/3 --scene " + q(dir.file("scene.json")) +
                       join(in) + " -o " + q(pattern));
    const std::vector<Result> results = run_all(dir, args);
    for (int s = 0; s < 3; ++s) {
        const Result& r = results[std::size_t(s)];
        INFO(r.err);
        REQUIRE(r.code == 0);
        std::set<std::string> mine;
        const nlohmann::json j = nlohmann::json::parse(r.out);
        for (const auto& f : j["frames"])
            mine.insert(fs::path(f["output"].get<std::string>()).filename().string());
        CHECK(mine == expected[std::size_t(s)]);
        written.insert(mine.begin(), mine.end());
    }
    // Together: every frame exactly once.
    CHECK(written == std::multiset<std::string>{"f000.png", "f001.png", "f002.png", "f003.png", "f004.png"});
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(dir.file("out"))) files += e.is_regular_file();
    CHECK(files == 5);
}

TEST_CASE("render --gbuffer then shade gives render --shading phong's image, and figures", "[cli]") {
    test::TempDir dir;
    const std::string scene = dir.file("render.json");
    test::write_file(scene, R"({
      "width": 48, "height": 32,
      "camera": {"position": [0, 0.8, 4], "target": [0, 0, 0], "fov": 40},
      "background": [0.05, 0.05, 0.1],
      "lights": [{"type": "point", "position": [2, 3, 3], "color": [20, 20, 20]},
                 {"type": "directional", "direction": [1, -1, -1], "color": [0.3, 0.3, 0.3]}],
      "materials": [{"preset": "plastic", "color": [0.8, 0.3, 0.2], "shininess": 40},
                    {"preset": "metal", "color": [0.9, 0.8, 0.4], "shininess": 200}],
      "meshes": [{"shape": "sphere", "radius": 0.8, "transform": {"translate": [-0.6, 0, 0]}},
                 {"shape": "cube", "size": 0.9, "material": 1, "transform": {"translate": [0.9, 0, 0], "rotate": [20, 30, 0]}}],
      "occluders": [{"shape": "sphere", "radius": 0.8, "transform": {"translate": [-0.6, 0, 0]}},
                 {"shape": "cube", "size": 0.9, "material": 1, "transform": {"translate": [0.9, 0, 0], "rotate": [20, 30, 0]}}]
    })"); // render's meshes cast shadows; shade's come from `occluders`, the same meshes here
    const std::vector<Result> renders = run_all(dir, {
        "render " + q(scene) + " -o " + q(dir.file("phong.exr")) + " --shading phong --samples 1 --gbuffer " + q(dir.file("g.exr")),
        "render " + q(scene) + " -o " + q(dir.file("flat.png")) + " --shading flat --quiet",
        "render " + q(scene) + " -o " + q(dir.file("x.png")) + " --shading toon",
        "render -o " + q(dir.file("x.jpg")),
        "render --quiet --width 32 --height 18 -o " + q(dir.file("default.png")),
        "figures --quick --only fig1_light_directions.png --json -o " + q(dir.file("figs")),
    });
    INFO(renders[0].err);
    REQUIRE(renders[0].code == 0);
    const Result r = run(dir, "shade --scene " + q(scene) + " " + q(dir.file("g.exr")) + " -o " + q(dir.file("shaded.exr")));
    REQUIRE(r.code == 0);
    const Image a = read_image(dir.file("phong.exr")), b = read_image(dir.file("shaded.exr"));
    REQUIRE(a.width == 48);
    REQUIRE(b.width == 48);
    std::size_t lit = 0;
    for (std::size_t i = 0; i < 3 * a.pixel_count(); ++i) {
        REQUIRE(a.rgb[i] == b.rgb[i]);
        lit += a.rgb[i] > 0.2f;
    }
    CHECK(lit > 100); // the meshes are in view

    // Flat shading renders too; bad arguments are usage errors and write nothing.
    CHECK(renders[1].code == 0);
    CHECK(renders[1].err.empty());
    CHECK(fs::is_regular_file(dir.file("flat.png")));
    CHECK(renders[2].code == 2);
    CHECK_THAT(renders[2].err, StartsWith("clshade: error: shading: unknown shading frequency 'toon'"));
    CHECK(renders[3].code == 2);
    CHECK_THAT(renders[3].err, Equals("clshade: error: -o " + dir.file("x.jpg") +
                                      ": unsupported output format \".jpg\" (use .exr for linear float RGB or .png for sRGB 8-bit)\n"));
    CHECK_FALSE(fs::exists(dir.file("x.png")));
    CHECK_FALSE(fs::exists(dir.file("x.jpg")));
    // Without a scene file: the built-in scene, at the size asked for.
    INFO(renders[4].err);
    CHECK(renders[4].code == 0);
    int w = 0, h = 0;
    if (fs::exists(dir.file("default.png"))) read_image8(dir.file("default.png"), w, h);
    CHECK(w == 32);
    CHECK(h == 18);
    // figures: one figure, listed in the JSON summary.
    INFO(renders[5].err);
    REQUIRE(renders[5].code == 0);
    const nlohmann::json figs = nlohmann::json::parse(renders[5].out);
    REQUIRE(figs["files"].size() == 1);
    CHECK(fs::is_regular_file(figs["files"][0].get<std::string>()));
}

TEST_CASE("info lists the devices and the one it would use", "[cli]") {
    test::TempDir dir;
    const Result r = run(dir, "info --json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    const nlohmann::json j = nlohmann::json::parse(r.out);
    REQUIRE(!j["devices"].empty());
    int selected = 0;
    for (const auto& d : j["devices"]) selected += d["selected"].get<bool>();
    CHECK(selected == 1);
    const Result bad = run(dir, "info --device no-such-device-anywhere");
    CHECK(bad.code == 3);
    CHECK_THAT(bad.err, Contains("clshade: error: no OpenCL device matches 'no-such-device-anywhere'"));
}

#endif // CLSHADE_CLI_PATH

TEST_CASE("shade: frame numbers, folders made, codecs, kept channels and split outputs", "[cli][outputs]") {
    test::TempDir dir;
    test::write_file(dir.file("scene.json"), kScene);
    const std::string scene = dir.file("scene.json");
    std::vector<std::string> in;
    for (const char* name : {"shot_0101.exr", "shot_0102.exr"}) {
        in.push_back(dir.file(name));
        write_gbuffer_exr(in.back(), test_gbuffer(24, 16));
    }
    // # is the frame number, %04d the index; missing folders are made.
    Result r = run(dir, "shade --scene " + q(scene) + join(in) + " -o " + q(dir.file("new/deep/relit.####.exr")) +
                            " --half --compression piz --aov diffuse,specular,lights --aov-lights key,0 --layer-model flat");
    INFO(r.err);
    REQUIRE(r.code == 0);
    for (const char* f : {"new/deep/relit.0101.exr", "new/deep/relit.0102.exr"}) {
        INFO(f);
        auto img = OIIO::ImageInput::open(dir.file(f));
        REQUIRE(img);
        const OIIO::ImageSpec& s = img->spec();
        CHECK(s.get_string_attribute("compression") == "piz");
        CHECK(s.format == OIIO::TypeDesc::HALF);
        for (const char* c : {"R", "diffuse.R", "specular.B", "light.key.G", "light.0.R"}) CHECK(s.channelindex(c) >= 0);
    }
    r = run(dir, "shade --scene " + q(scene) + join(in) + " -o " + q(dir.file("idx_%04d_#.png")));
    REQUIRE(r.code == 0);
    CHECK(fs::exists(dir.file("idx_0000_101.png")));
    CHECK(fs::exists(dir.file("idx_0001_102.png")));
    // --keep-channels: the input's channels and the result as relit.*.
    r = run(dir, "shade --scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("kept.exr")) +
                     " --keep-channels --layer-name beauty");
    REQUIRE(r.code == 0);
    {
        auto img = OIIO::ImageInput::open(dir.file("kept.exr"));
        REQUIRE(img);
        for (const char* c : {"P.X", "N.Z", "material", "beauty.R", "beauty.B"}) CHECK(img->spec().channelindex(c) >= 0);
    }
    // Errors before anything is shaded.
    const std::string same = dir.file("shot_101.exr");
    write_gbuffer_exr(same, test_gbuffer(24, 16));
    const std::vector<Result> bad = run_all(dir, {
        "shade --scene " + q(scene) + " " + q(in[0]) + " " + q(same) + " -o " + q(dir.file("c.####.exr")),
        "shade --scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("x.exr")) + " --compression lzw",
        "shade --scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("x.png")) + " --keep-channels",
        "shade --scene " + q(scene) + " " + q(in[0]) + " -o " + q(dir.file("x.exr")) + " --aov lights --aov-lights nope",
        "shade --scene " + q(scene) + " " + q(dir.file("noframe.exr")) + " -o " + q(dir.file("n.#.exr")),
    });
    CHECK(bad[0].error_lines() == std::vector<std::string>{"clshade: error: inputs " + in[0] + " and " + same +
                                                           " would both write " + dir.file("c.0101.exr") +
                                                           " (the same frame number 101)"});
    CHECK_THAT(bad[1].err, Contains("--compression: unknown OpenEXR compression 'lzw' (expected one of none, rle, zips, "
                                    "zip, piz, pxr24, b44, b44a, dwaa, dwab)"));
    CHECK_THAT(bad[2].err, Contains(dir.file("x.png") + ": --keep-channels needs an .exr output"));
    CHECK_THAT(bad[3].err, Contains("--aov-lights: " + scene + " has no light named \"nope\""));
    CHECK_THAT(bad[4].err, Contains("noframe.exr has no frame number (digits) in its file name"));
    for (const Result& b : bad) CHECK(b.code == 2);
    CHECK_FALSE(fs::exists(dir.file("c.0101.exr")));
}

namespace {

/// Every channel of an EXR's first part, as float.
struct ReadBackAll {
    std::vector<std::string> names;
    std::vector<float> px;
    std::size_t pixels = 0;
    std::vector<float> channel(std::size_t c) const {
        std::vector<float> v(pixels);
        for (std::size_t i = 0; i < pixels; ++i) v[i] = px[i * names.size() + c];
        return v;
    }
};

ReadBackAll read_all_channels(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& s = in->spec();
    ReadBackAll r{s.channelnames, {}, std::size_t(s.image_pixels())};
    r.px.resize(r.pixels * r.names.size());
    REQUIRE(in->read_image(0, 0, 0, s.nchannels, OIIO::TypeDesc::FLOAT, r.px.data()));
    return r;
}

} // namespace

TEST_CASE("shade: the reader paused for the kernel or not, kept or not, gives the same files", "[cli]") {
    test::TempDir dir;
    // Frames taller than one strip of rows (256): the reader pauses between strips.
    const std::vector<std::string> in = make_frames(dir, 3, 20, 300);
    const std::string base = "shade --json --quiet --scene " + q(dir.file("scene.json")) + join(in);
    const std::vector<Result> r = run_all(dir, {base + " -o " + q(dir.file("a/%04d.exr")),
                                                base + " -o " + q(dir.file("b/%04d.exr")) + " --read-during-kernel",
                                                base + " -o " + q(dir.file("c/%04d.exr")) + " --keep-channels",
                                                base + " -o " + q(dir.file("d/%04d.exr")) +
                                                    " --keep-channels --read-during-kernel --read-ahead 0"});
    for (const Result& x : r) {
        INFO(x.err);
        REQUIRE(x.code == 0);
        const nlohmann::json j = nlohmann::json::parse(x.out);
        REQUIRE(j["frames"].size() == 3);
        double last = 0;
        for (const auto& f : j["frames"]) { // done_ms: when each frame was done, in order
            CHECK(f["done_ms"].get<double>() >= last);
            CHECK(f["done_ms"].get<double>() >= f["kernel_ms"].get<double>());
            last = f["done_ms"].get<double>();
        }
    }
    for (int k = 0; k < 3; ++k) {
        char name[16];
        std::snprintf(name, sizeof name, "%04d.exr", k);
        // The same pixels (the files' bytes differ where OIIO stamps the time of writing).
        for (const char* pair : {"ab", "cd"}) {
            const ReadBackAll x = read_all_channels(dir.file(std::string(1, pair[0]) + "/" + name));
            const ReadBackAll y = read_all_channels(dir.file(std::string(1, pair[1]) + "/" + name));
            CHECK(x.names == y.names);
            CHECK(x.px == y.px);
        }
        // Kept: the input's channels as they were, and the result beside them.
        const ReadBackAll kept = read_all_channels(dir.file(std::string("c/") + name));
        const ReadBackAll plain = read_all_channels(dir.file(std::string("a/") + name));
        const ReadBackAll input = read_all_channels(in[std::size_t(k)]);
        REQUIRE(kept.names.size() == input.names.size() + 3);
        auto index = [](const ReadBackAll& rb, const std::string& wanted) {
            const auto it = std::find(rb.names.begin(), rb.names.end(), wanted);
            REQUIRE(it != rb.names.end());
            return std::size_t(it - rb.names.begin());
        };
        for (const std::string& n : input.names) {
            INFO(n);
            CHECK(kept.channel(index(kept, n)) == input.channel(index(input, n)));
        }
        for (const char* c : {"R", "G", "B"})
            CHECK(kept.channel(index(kept, std::string("Relit.") + c)) == plain.channel(index(plain, c)));
    }
}
