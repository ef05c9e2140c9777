// Shots (docs/formats.md "Shots: a scene per frame"): frame patterns in --scene and in
// occluder OBJ paths, meshes built once, a scene's shadow_bias and the proxy-edge acne
// it removes, clshade::Batch's callbacks and stop, and a shot shaded in one batch
// against single runs.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <clshade/batch.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/reference.hpp>
#include <clshade/scene_io.hpp>

#include "cli_test_util.hpp"
#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;
using Catch::Matchers::Contains;

namespace {

/// An axis-aligned cube OBJ of side 1 centred at (cx, 0, 0).
std::string cube_obj(double cx) {
    std::string s;
    for (int i = 0; i < 8; ++i)
        s += "v " + std::to_string(cx + ((i & 1) ? 0.5 : -0.5)) + " " + ((i & 2) ? "0.5" : "-0.5") + " " +
             ((i & 4) ? "0.5" : "-0.5") + "\n";
    const int f[12][3] = {{1, 3, 2}, {2, 3, 4}, {5, 6, 7}, {6, 8, 7}, {1, 2, 5}, {2, 6, 5},
                          {3, 7, 4}, {4, 7, 8}, {1, 5, 3}, {3, 5, 7}, {2, 4, 6}, {4, 8, 6}};
    for (const auto& t : f) s += "f " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
    return s;
}

/// A scene file: a point light at `light`, a floor-facing sun, the occluders given.
std::string shot_scene(const std::string& light, const std::string& occluders, const std::string& extra = "") {
    return R"({"eye": [0, 1, 4], "lights": [{"type": "point", "name": "key", "position": )" + light +
           R"(, "color": [3, 3, 3]}, {"type": "directional", "direction": [0, -1, -0.3], "color": [0.3, 0.3, 0.3]}],
 "materials": [{"ka": [0, 0, 0], "kd": [0.7, 0.6, 0.5], "ks": [0.2, 0.2, 0.2], "shininess": 16}],
 "occluders": )" + occluders + extra + "}";
}

/// A floor (y = -0.5) under the occluders, seen from above: w x h points over
/// [-2, 2] x [-1.5, 1.5], normal +y.
GBuffer floor_gbuffer(int w, int h, double shift) {
    GBuffer g(w, h, true, false);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t i = g.index(x, y);
            g.px[i] = float(-2.0 + 4.0 * (x + 0.5) / w + shift);
            g.py[i] = -0.5f;
            g.pz[i] = float(-1.5 + 3.0 * (y + 0.5) / h);
            g.nx[i] = 0, g.ny[i] = 1, g.nz[i] = 0;
            g.material[i] = 0;
        }
    return g;
}

/// The proxy-edge G-buffer: points along the cube's (side 1, at the origin) convex edge
/// y = z = 0.5, w columns along x. Row 0 lies on the top face, row 2 on the front face,
/// row 1 is what a pixel filter gives at the edge: the mean of a top point and a front
/// point `d` from the edge (inside the cube by d / 2 in y and z) and the mean normal.
GBuffer edge_gbuffer(int w, double d) {
    GBuffer g(w, 3, true, false);
    for (int x = 0; x < w; ++x) {
        const float X = float(-0.45 + 0.9 * (x + 0.5) / w);
        const float top[6] = {X, 0.5f, float(0.5 - d), 0, 1, 0};
        const float front[6] = {X, float(0.5 - d), 0.5f, 0, 0, 1};
        const float mean[6] = {X, float(0.5 - d / 2), float(0.5 - d / 2), 0, 0.70710678f, 0.70710678f};
        const float* rows[3] = {top, mean, front};
        for (int y = 0; y < 3; ++y) {
            const std::size_t i = g.index(x, y);
            g.px[i] = rows[y][0], g.py[i] = rows[y][1], g.pz[i] = rows[y][2];
            g.nx[i] = rows[y][3], g.ny[i] = rows[y][4], g.nz[i] = rows[y][5];
            g.material[i] = 0;
        }
    }
    return g;
}

Scene edge_scene(double bias) {
    Scene s = parse_scene(R"({"eye": [0, 3, 3], "lights": [{"type": "point", "position": [0.3, 3, 2.5], "color": [4, 4, 4]},
        {"type": "directional", "direction": [-0.2, -1, -0.8], "color": [0.5, 0.5, 0.5]}],
        "materials": [{"ka": [0, 0, 0], "kd": [0.8, 0.8, 0.8], "ks": [0, 0, 0], "shininess": 1}],
        "occluders": [{"shape": "cube", "size": 1}]})");
    s.shadow_bias = bias;
    return s;
}

/// Pixels of row `row` whose light is wrongly hidden: darker than the same point
/// shaded without occluders (both lights face every point of the G-buffer).
int acne(const GBuffer& g, const Scene& s, int row, ShadowMode mode) {
    Scene open = s;
    open.occluders.clear();
    Image lit, bare;
    ShadeOptions o;
    o.shadows = mode;
    o.shadow_stride = 2;
    engine().shade(g, s, lit, o);
    engine().shade(g, open, bare, o);
    int dark = 0;
    for (int x = 0; x < g.width; ++x) {
        const std::size_t i = 3 * g.index(x, row);
        if (lit.rgb[i] < 0.999f * bare.rgb[i]) ++dark;
    }
    return dark;
}

} // namespace

TEST_CASE("shadow_bias: a positive distance, read, validated, written back", "[shots][scene_io][unit]") {
    const std::string base = R"({"eye": [0, 0, 3], "lights": [], "materials": [{"ka": [0, 0, 0], "kd": [1, 1, 1], "ks": [0, 0, 0], "shininess": 1}])";
    const Scene s = parse_scene(base + R"(, "shadow_bias": 0.02})", "s.json");
    CHECK(s.shadow_bias == 0.02);
    CHECK(parse_scene(base + "}").shadow_bias == 0.0);
    CHECK(scenes_equal(parse_scene(scene_to_json(s)), s));
    for (const char* bad : {"0", "-0.5", "1e31", "\"big\"", "[0.1]"}) {
        INFO(bad);
        try {
            parse_scene(base + R"(, "shadow_bias": )" + bad + "}", "s.json");
            FAIL("accepted");
        } catch (const ValidationError& e) {
            CHECK_THAT(std::string(e.what()), Contains("s.json") && Contains("shadow_bias"));
        }
    }
    Scene neg = s;
    neg.shadow_bias = -1;
    CHECK_THROWS_AS(validate(neg), ValidationError);
    neg.shadow_bias = std::nan("");
    CHECK_THROWS_AS(validate(neg), ValidationError);
}

TEST_CASE("proxy acne: edge points averaged into a cube are shadowed without shadow_bias, lit with it",
          "[shots][shadows]") {
    // 64 columns along the edge; the filter's samples 0.01 from the edge (a pixel's
    // footprint of 0.02), so the mean lies 0.005 inside the cube in y and z.
    const GBuffer g = edge_gbuffer(64, 0.01);
    for (ShadowMode mode : {ShadowMode::Exact, ShadowMode::Fast}) {
        INFO(to_string(mode));
        const int before = acne(g, edge_scene(0), 1, mode);
        const int after = acne(g, edge_scene(0.02), 1, mode);
        // Measured: exact, every edge pixel dark before (64 of 64), none after; the face
        // rows are lit either way. (Fast, this 3-row frame's grid corners lie on the lit
        // face rows, so the cells between them take their value: 0 before.)
        if (mode == ShadowMode::Exact) CHECK(before == 64);
        CHECK(after == 0);
        CHECK(acne(g, edge_scene(0), 0, mode) == 0);
        CHECK(acne(g, edge_scene(0.02), 2, mode) == 0);
    }
    // The reference agrees: shadow_origin moves the edge point out along its normal.
    const Scene s = edge_scene(0.02);
    const Image ref = reference::shade_image<double>(g, s);
    Image img;
    engine().shade(g, s, img);
    for (std::size_t i = 0; i < 3 * g.pixel_count(); ++i) CHECK(std::fabs(img.rgb[i] - ref.rgb[i]) <= 1e-4f * (1 + ref.rgb[i]));
    const Image ref0 = reference::shade_image<double>(g, edge_scene(0));
    int dark = 0;
    for (int x = 0; x < g.width; ++x) dark += ref0.rgb[3 * g.index(x, 1)] < 0.999f * ref.rgb[3 * g.index(x, 1)];
    CHECK(dark == 64);
}

TEST_CASE("load_shot_scenes: a file per frame, obj paths with #, each mesh built once, holes found first",
          "[shots][scene_io][unit]") {
    TempDir dir;
    for (int f = 1; f <= 3; ++f) write_file(dir.file("cube." + std::string("000") + std::to_string(f) + ".obj"), cube_obj(0.3 * f));
    write_file(dir.file("still.obj"), cube_obj(0));
    for (int f = 1; f <= 3; ++f)
        write_file(dir.file("s.00" + std::to_string(f) + ".json"),
                   shot_scene("[" + std::to_string(f) + ", 2, 1]", R"([{"obj": "still.obj"}, {"obj": "cube.####.obj"}])"));
    const ShotScenes shot = load_shot_scenes(dir.file("s.###.json"), {"1", "2", "3", "2"});
    REQUIRE(shot.scenes.size() == 3);
    CHECK(shot.of_frame == std::vector<std::size_t>{0, 1, 2, 1});
    CHECK(shot.files[3] == dir.file("s.002.json"));
    CHECK(shot.files_read == 3);
    CHECK(shot.meshes_built == 4); // still.obj once, a cube per frame
    CHECK(shot.meshes_reused == 2);
    CHECK(shot.scenes[2].lights[0].position.x == 3);
    CHECK(shot.scenes[2].occluders[1].positions[0].x == float(0.9 - 0.5));
    // One scene file for the shot, its obj per frame: a scene per frame from one read.
    const ShotScenes one = load_shot_scenes(dir.file("s.001.json"), {"1", "2", "3"});
    CHECK(one.files_read == 1);
    REQUIRE(one.scenes.size() == 3);
    CHECK(one.scenes[1].occluders[1].positions[0].x == float(0.6 - 0.5));
    try {
        load_shot_scenes(dir.file("s.###.json"), {"1", "7", "2"});
        FAIL("a missing frame was accepted");
    } catch (const IoError& e) {
        CHECK_THAT(std::string(e.what()), Contains("s.007.json") && Contains("frame 7"));
    }
}

TEST_CASE("Batch: callbacks in order, a stop after the first frame skips the rest", "[shots][batch]") {
    TempDir dir;
    std::vector<BatchFrame> frames;
    for (int k = 0; k < 3; ++k) {
        write_gbuffer_exr(dir.file("g" + std::to_string(k) + ".exr"), floor_gbuffer(16, 8, 0.1 * k));
        frames.push_back({std::size_t(k), dir.file("g" + std::to_string(k) + ".exr"), dir.file("o" + std::to_string(k) + ".png"), 0});
    }
    const Scene scene = parse_scene(shot_scene("[0, 2, 1]", "[]"));
    CHECK_THROWS_AS(Batch(frames, {}, BatchOptions{}), ValidationError); // frame 0's scene 0: none
    const Batch batch(frames, {BatchScene{scene, {}}}, BatchOptions{});
    std::vector<std::string> events;
    BatchCallbacks cb;
    cb.engine_ready = [&](const DeviceInfo&) { events.push_back("ready"); };
    cb.frame_started = [&](const FrameRecord& r) { events.push_back("start " + std::to_string(r.frame.index)); };
    cb.frame_done = [&](const FrameRecord& r) { events.push_back("done " + std::to_string(r.frame.index)); };
    cb.stop = [&] { return events.size() >= 3; };
    const BatchResult r = batch.run(engine(), cb);
    CHECK(events == std::vector<std::string>{"ready", "start 0", "done 0"});
    CHECK(r.stopped);
    CHECK((r.ok == 1 && r.skipped == 2 && r.failed == 0));
    CHECK(r.records[1].status == FrameStatus::Skipped);
    CHECK(std::filesystem::exists(frames[0].output));
    CHECK(!std::filesystem::exists(frames[1].output));
}

TEST_CASE("shade: a shot with per-frame scenes, a moving occluder and an animated light in one batch "
          "equals single runs; a missing frame's scene stops it before anything is written",
          "[shots][cli]") {
    TempDir dir;
    const int frames = 3;
    std::string inputs;
    for (int f = 1; f <= frames; ++f) {
        const std::string n = "000" + std::to_string(f);
        write_gbuffer_exr(dir.file("g." + n + ".exr"), floor_gbuffer(48, 32, 0.05 * f));
        write_file(dir.file("proxy." + n + ".obj"), cube_obj(-0.6 + 0.4 * f)); // the moving object
        write_file(dir.file("shot." + n + ".json"),
                   shot_scene("[" + std::to_string(0.5 * f - 1) + ", 2, 0.5]", // the animated light
                              R"([{"obj": "proxy.####.obj", "transform": {"scale": 0.5}}, {"shape": "sphere", "radius": 0.3,
                                  "transform": {"translate": [1.2, 0, 0]}}])",
                              f == 2 ? R"(, "shadow_bias": 0.001)" : ""));
        inputs += " " + q(dir.file("g." + n + ".exr"));
    }
    const Result batch = run(dir, "shade -q --scene " + q(dir.file("shot.####.json")) + inputs + " -o " +
                                      q(dir.file("b.####.png")));
    REQUIRE(batch.code == 0);
    const Result exr = run(dir, "shade -q --scene " + q(dir.file("shot.####.json")) + inputs + " -o " +
                                    q(dir.file("b.####.exr")) + " --aov lights");
    REQUIRE(exr.code == 0);
    std::vector<std::string> pngs;
    for (int f = 1; f <= frames; ++f) {
        const std::string n = "000" + std::to_string(f);
        const Result one = run(dir, "shade -q --scene " + q(dir.file("shot." + n + ".json")) + " " +
                                        q(dir.file("g." + n + ".exr")) + " -o " + q(dir.file("s." + n + ".png")));
        REQUIRE(one.code == 0);
        REQUIRE(run(dir, "shade -q --scene " + q(dir.file("shot." + n + ".json")) + " " + q(dir.file("g." + n + ".exr")) +
                             " -o " + q(dir.file("s." + n + ".exr")) + " --aov lights")
                    .code == 0);
        INFO(n);
        pngs.push_back(read_file(dir.file("b." + n + ".png")));
        CHECK(pngs.back() == read_file(dir.file("s." + n + ".png"))); // byte for byte
        const Image a = read_image(dir.file("b." + n + ".exr")), b = read_image(dir.file("s." + n + ".exr"));
        CHECK(a.rgb == b.rgb);
    }
    // The light and the occluder move: no two frames alike.
    CHECK(pngs[0] != pngs[1]);
    CHECK(pngs[1] != pngs[2]);

    // A hole in the shot: exit 2 naming the file and the frame, nothing written.
    write_gbuffer_exr(dir.file("g.0009.exr"), floor_gbuffer(8, 8, 0));
    TempDir out;
    const Result hole = run(dir, "shade --scene " + q(dir.file("shot.####.json")) + inputs + " " +
                                     q(dir.file("g.0009.exr")) + " -o " + q(out.file("x/r.####.png")));
    CHECK(hole.code == 2);
    CHECK_THAT(hole.err, Contains("shot.0009.json") && Contains("frame 9"));
    CHECK(!std::filesystem::exists(out.file("x")));
    // An input without a frame number for the scene's #.
    write_gbuffer_exr(dir.file("plain.exr"), floor_gbuffer(8, 8, 0));
    const Result nonum = run(dir, "shade --scene " + q(dir.file("shot.####.json")) + " " + q(dir.file("plain.exr")) +
                                      " -o " + q(out.file("y.png")));
    CHECK(nonum.code == 2);
    CHECK_THAT(nonum.err, Contains("plain.exr") && Contains("frame number"));
}
