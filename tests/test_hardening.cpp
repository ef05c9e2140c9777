// Hostile and careless inputs to the library (the hardening issue's cases): files that
// are not regular files, headers that claim huge sizes, truncated files, huge and
// malformed scene files, out-of-range material values, tiny directions, multi-part
// and multi-layer G-buffers, and what the atomic writer leaves behind. Every wait is
// bounded, so a regression fails instead of hanging.
#include <catch2/catch.hpp>

#include <clshade/direction.hpp>
#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/scene.hpp>
#include <clshade/scene_io.hpp>
#include <clshade/shapes.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>
#include <vector>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include "io_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using OIIO::TypeDesc;
namespace fs = std::filesystem;

namespace {

/// A scene's required keys but its lights.
const char* const kSceneStart = R"({"eye": [0, 0, 3], "materials": [{"ka": [0.1, 0.1, 0.1], )"
                                R"("kd": [0.5, 0.5, 0.5], "ks": [0.2, 0.2, 0.2], "shininess": 8}], )";

template <class F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const std::exception& e) {
        return e.what();
    }
    return "(no error)";
}

/// Runs `f` (which opens `fifo`) on another thread with a bound: should it block in
/// open() or read(), a writer opened here releases it and the test fails instead of
/// hanging.
std::string bounded_error_on_fifo(const std::string& fifo, std::function<void()> f) {
    auto done = std::async(std::launch::async, [f] { return error_of(f); });
    if (done.wait_for(std::chrono::seconds(10)) == std::future_status::ready) return done.get();
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
    done.wait_for(std::chrono::seconds(10));
    FAIL("blocked on the FIFO " << fifo);
    return {};
}

/// Writes one part per entry (name, channels, all values `v`), float, 4 x 3.
void write_parts(const std::string& path, const std::vector<std::pair<std::string, std::vector<std::string>>>& parts,
                 float v = 1.0f) {
    std::vector<OIIO::ImageSpec> specs;
    for (const auto& [name, channels] : parts) {
        OIIO::ImageSpec spec(4, 3, int(channels.size()), TypeDesc::FLOAT);
        spec.channelnames = channels;
        spec.alpha_channel = -1;
        spec.attribute("oiio:subimagename", name);
        specs.push_back(spec);
    }
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->supports("multiimage"));
    REQUIRE(out->open(path, int(specs.size()), specs.data()));
    for (std::size_t s = 0; s < specs.size(); ++s) {
        if (s > 0) REQUIRE(out->open(path, specs[s], OIIO::ImageOutput::AppendSubimage));
        std::vector<float> data(std::size_t(4 * 3 * specs[s].nchannels), v);
        // Normals (0, 0, 1): N.Z-like channels 1, others v.
        REQUIRE(out->write_image(TypeDesc::FLOAT, data.data()));
    }
    REQUIRE(out->close());
}

/// A small valid G-buffer file whose header is then patched to claim `w` x `h`
/// (dataWindow and displayWindow): a small file that claims huge memory.
std::string write_lying_header(const test::TempDir& dir, int w, int h) {
    const std::string path = dir.file("liar.exr");
    // Big enough to hold the offset table the patched header implies (1024 chunks).
    GBuffer g(128, 128, true, false);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.px[i] = float(std::sin(double(i))), g.nz[i] = 1.0f;
    write_gbuffer_exr(path, g);
    std::string bytes = test::read_file(path);
    for (const char* attr : {"dataWindow", "displayWindow"}) {
        const std::string key = std::string(attr) + '\0' + "box2i" + '\0';
        const std::size_t at = bytes.find(key);
        REQUIRE(at != std::string::npos);
        const std::size_t box = at + key.size() + 4; // after the int32 size
        const std::int32_t v[4] = {0, 0, w - 1, h - 1};
        std::memcpy(&bytes[box], v, sizeof v);
    }
    test::write_file(path, bytes);
    return path;
}

} // namespace

// --- Files that are not regular files ------------------------------------------

TEST_CASE("hardening: a FIFO or a device is refused at once, not waited on", "[hardening][unit]") {
    test::TempDir dir;
    const std::string fifo = dir.file("f.exr");
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    CHECK_THAT(bounded_error_on_fifo(fifo, [&] { read_gbuffer_exr(fifo); }), Contains("not a regular file"));
    CHECK_THAT(error_of([] { read_gbuffer_exr("/dev/zero"); }), Contains("/dev/zero: not a regular file"));

    const std::string scene_fifo = dir.file("s.json");
    REQUIRE(::mkfifo(scene_fifo.c_str(), 0600) == 0);
    CHECK_THAT(bounded_error_on_fifo(scene_fifo, [&] { load_scene(scene_fifo); }), Contains("not a regular file"));
    CHECK_THAT(error_of([] { load_scene("/dev/zero"); }), Contains("/dev/zero: not a regular file"));
    CHECK_THROWS_AS(load_scene("/dev/zero"), IoError);
}

// --- Scene files ------------------------------------------------------------------

TEST_CASE("hardening: the scene file size is capped, settably", "[hardening][unit]") {
    test::TempDir dir;
    std::string text = std::string(kSceneStart) + R"("lights": [)";
    for (int i = 0; i < 100; ++i) text += std::string(i ? "," : "") + R"({"type": "ambient", "color": [0.01, 0.01, 0.01]})";
    text += "]}";
    test::write_file(dir.file("s.json"), text);
    CHECK(load_scene(dir.file("s.json")).lights.size() == 100); // the default limit is far above
    SceneReadOptions small;
    small.max_file_bytes = 1000;
    const std::string e = error_of([&] { load_scene(dir.file("s.json"), small); });
    CHECK_THAT(e, StartsWith(dir.file("s.json") + ": " + std::to_string(text.size()) + " bytes") &&
                      Contains("limit of 1000 bytes"));
    CHECK_THROWS_AS(load_scene(dir.file("s.json"), small), IoError);
    CHECK_THROWS_AS(load_render_scene(dir.file("s.json"), small), IoError);
}

TEST_CASE("hardening: parsing is linear in the number of lights", "[hardening][unit]") {
    auto scene_text = [](int n) {
        std::string t = std::string(kSceneStart) + R"("lights": [)";
        t.reserve(std::size_t(n) * 90);
        for (int i = 0; i < n; ++i)
            t += std::string(i ? "," : "") + R"({"type": "point", "position": [1, 2, )" + std::to_string(i % 97) +
                 R"(], "color": [1, 1, 1]})";
        return t + "]}";
    };
    auto seconds = [](const std::string& text) {
        const auto t0 = std::chrono::steady_clock::now();
        const Scene s = parse_scene(text);
        const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        CHECK(!s.lights.empty());
        return dt;
    };
    const std::string small = scene_text(20000), large = scene_text(200000);
    const double t_small = std::max(seconds(small), 0.02), t_large = seconds(large);
    INFO("20k lights: " << t_small << " s, 200k lights: " << t_large << " s");
    // Linear: about 10 times longer; the old quadratic parser took about 100 times.
    CHECK(t_large < 35 * t_small);
}

TEST_CASE("hardening: NUL bytes and garbage after the object are rejected", "[hardening][unit]") {
    const std::string good = std::string(kSceneStart) + R"("lights": []})";
    CHECK_NOTHROW(parse_scene(good));
    for (const std::string& text : {good + std::string(1, '\0') + "garbage", good + std::string("\0", 1),
                                    std::string(kSceneStart) + std::string("\"lights\": []\0}", 14)}) {
        const std::string e = error_of([&] { parse_scene(text, "s.json"); });
        CHECK_THAT(e, StartsWith("s.json:1:") && Contains("NUL"));
    }
    CHECK_THAT(error_of([&] { parse_scene(good + " garbage", "s.json"); }), StartsWith("s.json:1:"));
}

TEST_CASE("hardening: a huge unknown key or value gives a short message", "[hardening][unit]") {
    const std::string key(1 << 20, 'k');
    const std::string e = error_of([&] { parse_scene(std::string(kSceneStart) + R"("lights": [], ")" + key + R"(": 1})", "s.json"); });
    CHECK_THAT(e, StartsWith("s.json: kkkk") && Contains("unknown key") && Contains("1048576 bytes"));
    CHECK(e.size() < 1000);
    const std::string value(1 << 20, 'v');
    const std::string e2 = error_of([&] { parse_scene(std::string(kSceneStart) + R"("lights": [], "specular": ")" + value + R"("})", "s.json"); });
    CHECK_THAT(e2, StartsWith("s.json: specular: must be one of"));
    CHECK(e2.size() < 1000);
    // A duplicate huge key: still named, still short.
    const std::string e3 = error_of([&] {
        parse_scene(std::string(kSceneStart) + R"("lights": [{")" + key + R"(": 1, ")" + key + R"(": 2}]})", "s.json");
    });
    CHECK_THAT(e3, Contains("lights[0].kkk") && Contains("duplicate key"));
    CHECK(e3.size() < 1000);
}

// --- G-buffer files ---------------------------------------------------------------

TEST_CASE("hardening: a float material of 2^32 is rejected, naming channel and pixel", "[hardening][unit]") {
    test::TempDir dir;
    for (double bad : {4294967296.0, 4294967295.0 /* rounds to 2^32 as float */, 1e20}) {
        OIIO::ImageSpec spec(3, 2, 7, TypeDesc::FLOAT);
        spec.channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"};
        spec.alpha_channel = -1;
        std::vector<float> px(3 * 2 * 7, 0.0f);
        for (int i = 0; i < 6; ++i) px[std::size_t(i * 7 + 5)] = 1.0f; // N = (0, 0, 1)
        px[std::size_t((1 * 3 + 2) * 7 + 6)] = float(bad);             // pixel (2, 1)
        auto out = OIIO::ImageOutput::create(dir.file("m.exr"));
        REQUIRE(out->open(dir.file("m.exr"), spec));
        REQUIRE(out->write_image(TypeDesc::FLOAT, px.data()));
        REQUIRE(out->close());
        const std::string e = error_of([&] { read_gbuffer_exr(dir.file("m.exr")); });
        INFO(bad);
        CHECK_THAT(e, StartsWith(dir.file("m.exr") + ": material: ") && Contains("not a material index") &&
                          Contains("at pixel (2, 1)"));
    }
    // The largest float below 2^32 is a valid (if absurd) index.
    {
        OIIO::ImageSpec spec(1, 1, 7, TypeDesc::FLOAT);
        spec.channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material"};
        spec.alpha_channel = -1;
        const float px[7] = {0, 0, 0, 0, 0, 1, 4294967040.0f};
        auto out = OIIO::ImageOutput::create(dir.file("ok.exr"));
        REQUIRE(out->open(dir.file("ok.exr"), spec));
        REQUIRE(out->write_image(TypeDesc::FLOAT, px));
        REQUIRE(out->close());
        CHECK(read_gbuffer_exr(dir.file("ok.exr")).material[0] == 4294967040u);
    }
}

TEST_CASE("hardening: size limits are checked on the header, before allocating", "[hardening][unit]") {
    test::TempDir dir;
    std::size_t allocations = 0;
    GBufferReadOptions options;
    options.before_allocate = [&](int, int, std::size_t) { ++allocations; };

    SECTION("a small file claiming 16384 x 16384 fails on the default limit at once") {
        const std::string liar = write_lying_header(dir, 16384, 16384);
        CHECK(fs::file_size(liar) < 1000000);
        const auto t0 = std::chrono::steady_clock::now();
        const std::string e = error_of([&] { read_gbuffer_exr(liar, options); });
        CHECK_THAT(e, StartsWith(liar + ": image size 16384 x 16384 (268435456 pixels) is above the limit"));
        CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));
        CHECK(allocations == 0);
    }
    SECTION("with the limit raised, the missing pixels fail before the buffers exist") {
        const std::string liar = write_lying_header(dir, 16384, 16384);
        options.max_pixels = std::uint64_t(1) << 30;
        CHECK_THROWS_AS(read_gbuffer_exr(liar, options), IoError);
        CHECK(allocations == 0);
    }
    SECTION("a truncated file of a size within the limits fails before the buffers exist") {
        GBuffer g(256, 256, true, false);
        for (std::size_t i = 0; i < g.pixel_count(); ++i) g.px[i] = float(std::sin(double(i))), g.nz[i] = 1.0f;
        write_gbuffer_exr(dir.file("full.exr"), g);
        const std::string bytes = test::read_file(dir.file("full.exr"));
        for (double fraction : {0.3, 0.9, 0.99}) {
            test::write_file(dir.file("cut.exr"), bytes.substr(0, std::size_t(double(bytes.size()) * fraction)));
            INFO("kept " << fraction);
            CHECK_THROWS_AS(read_gbuffer_exr(dir.file("cut.exr"), options), IoError);
        }
        CHECK(allocations == 0);
        // The whole file: one allocation of the G-buffer's size.
        std::size_t bytes_seen = 0;
        options.before_allocate = [&](int w, int h, std::size_t b) {
            CHECK(w == 256);
            CHECK(h == 256);
            bytes_seen = b;
        };
        CHECK(read_gbuffer_exr(dir.file("full.exr"), options).width == 256);
        CHECK(bytes_seen == gbuffer_bytes(256, 256, true, false));
    }
    SECTION("settable: pixels and sides") {
        write_gbuffer_exr(dir.file("g.exr"), GBuffer(40, 30, true, false));
        options.max_pixels = 1000;
        CHECK_THAT(error_of([&] { read_gbuffer_exr(dir.file("g.exr"), options); }),
                   Contains("40 x 30 (1200 pixels) is above the limit of 16384 pixels a side and 1000 pixels in all"));
        options.max_pixels = 1200;
        CHECK(read_gbuffer_exr(dir.file("g.exr"), options).width == 40);
        options.max_side = 39;
        CHECK_THROWS_AS(read_gbuffer_exr(dir.file("g.exr"), options), IoError);
    }
}

TEST_CASE("hardening: passes are found across parts, two layers are an error listing them", "[hardening][unit]") {
    test::TempDir dir;
    SECTION("part 0 has only P.X, part 1 the whole G-buffer") {
        write_parts(dir.file("mp.exr"), {{"beauty", {"R", "G", "B", "P.X"}},
                                         {"gbuffer", {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"}}});
        GBufferReadReport rep;
        const GBuffer g = read_gbuffer_exr(dir.file("mp.exr"), {}, &rep);
        CHECK(g.width == 4);
        CHECK(rep.channels[0] == "gbuffer.P.X");
        CHECK(rep.channels[5] == "gbuffer.N.Z");
    }
    SECTION("one pass per part") {
        write_parts(dir.file("pp.exr"), {{"P", {"P.X", "P.Y", "P.Z"}}, {"N", {"N.X", "N.Y", "N.Z"}}});
        GBufferReadReport rep;
        CHECK(read_gbuffer_exr(dir.file("pp.exr"), {}, &rep).height == 3);
        CHECK(rep.channels[0] == "P.X");
        CHECK(rep.channels[3] == "N.X");
    }
    SECTION("a partial position and no complete one still names the missing channel") {
        write_parts(dir.file("partial.exr"), {{"a", {"P.X", "P.Y"}}, {"b", {"N.X", "N.Y", "N.Z"}}});
        CHECK_THAT(error_of([&] { read_gbuffer_exr(dir.file("partial.exr")); }),
                   StartsWith(dir.file("partial.exr") + ": a.P.Z: missing position channel"));
    }
    SECTION("P.* and ViewLayer.Position.* in one part: ambiguous, both layers listed") {
        write_parts(dir.file("two.exr"), {{"", {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "ViewLayer.Position.X",
                                                "ViewLayer.Position.Y", "ViewLayer.Position.Z"}}});
        const std::string e = error_of([&] { read_gbuffer_exr(dir.file("two.exr")); });
        CHECK_THAT(e, Contains("ambiguous position: 2 layers hold one") && Contains("(no layer) (P.X, P.Y, P.Z)") &&
                          Contains("ViewLayer (ViewLayer.Position.X, ViewLayer.Position.Y, ViewLayer.Position.Z)"));
    }
    SECTION("two views in two parts: ambiguous, the parts named as layers") {
        const std::vector<std::string> pn{"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
        write_parts(dir.file("views.exr"), {{"left", pn}, {"right", pn}});
        CHECK_THAT(error_of([&] { read_gbuffer_exr(dir.file("views.exr")); }),
                   Contains("ambiguous position") && Contains("left (left.P.X") && Contains("right (right.P.X"));
    }
}

// --- Directions -------------------------------------------------------------------

TEST_CASE("hardening: directions of any non-zero magnitude normalise", "[hardening][unit]") {
    using glm::dvec3;
    CHECK(unit_direction(dvec3(0, 0, -1e-320)) == dvec3(0, 0, -1));
    CHECK(unit_direction(dvec3(0, 0, -1e-50)) == dvec3(0, 0, -1));
    CHECK(unit_direction(dvec3(3e300, 4e300, 0)).x == Approx(0.6));
    CHECK(unit_direction(dvec3(3e-310, -4e-310, 0)).y == Approx(-0.8));
    CHECK(unit_direction(dvec3(0.0)) == dvec3(0.0));
    CHECK(glm::length(unit_direction(dvec3(1e-320, 1e-320, 1e-320))) == Approx(1.0));
    // Area-light normals: edges of 1e-200 (u x v = 1e-400 underflows unscaled).
    CHECK(unit_normal(dvec3(1e-200, 0, 0), dvec3(0, 0, 1e-200)) == dvec3(0, -1, 0));
    CHECK(unit_normal(dvec3(1e200, 0, 0), dvec3(0, 1e200, 0)) == dvec3(0, 0, 1));
    CHECK(unit_normal(dvec3(1, 0, 0), dvec3(2, 0, 0)) == dvec3(0.0));

    Scene s;
    s.lights = {Light::directional({0, 0, -1e-320}, dvec3(1.0)),
                Light::spot({0, 2, 0}, {0, -1e-320, 0}, dvec3(1.0), 30, 20),
                Light::area({0, 2, 0}, {1e-200, 0, 0}, {0, 0, 1e-200}, dvec3(1.0))};
    CHECK_NOTHROW(validate(s));
    s.lights = {Light::area({0, 2, 0}, {1, 0, 0}, {2, 0, 0}, dvec3(1.0))};
    CHECK_THROWS_AS(validate(s), ValidationError);
}

// --- The atomic writer ------------------------------------------------------------

TEST_CASE("hardening: stale temporaries of dead processes are removed, live ones kept", "[hardening][unit]") {
    test::TempDir dir;
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) ::_exit(0);
    REQUIRE(::waitpid(child, nullptr, 0) == child); // a pid that no longer runs
    const std::string dead = ".out.tmp-" + std::to_string(child) + "-0-123456.png";
    const std::string mine = ".out.tmp-" + std::to_string(::getpid()) + "-0-42.png";
    const std::string other = ".other.tmp-" + std::to_string(child) + "-0-1.png"; // not an output here
    const std::string unrelated = ".out.tmp-notes.png";
    for (const std::string& n : {dead, mine, other, unrelated}) test::write_file(dir.file(n), "");
    CHECK(remove_stale_temporaries({dir.file("out.png"), dir.file("out2.png")}) == 1);
    CHECK(!fs::exists(dir.file(dead)));
    CHECK(fs::exists(dir.file(mine)));
    CHECK(fs::exists(dir.file(other)));
    CHECK(fs::exists(dir.file(unrelated)));
}

TEST_CASE("hardening: replacing an output keeps its mode (and owner where permitted)", "[hardening][unit]") {
    test::TempDir dir;
    const std::string out = dir.file("o.png");
    Image img(4, 4);
    write_image(out, img);
    REQUIRE(::chmod(out.c_str(), 0640) == 0);
    const bool root = ::geteuid() == 0;
    if (root) REQUIRE(::chown(out.c_str(), 12345, 23456) == 0);
    write_image(out, img);
    struct stat st {};
    REQUIRE(::stat(out.c_str(), &st) == 0);
    CHECK((st.st_mode & 07777) == 0640);
    if (root) {
        CHECK(st.st_uid == 12345u);
        CHECK(st.st_gid == 23456u);
    }
    // A new file gets the usual mode.
    write_image(dir.file("new.png"), img);
    REQUIRE(::stat(dir.file("new.png").c_str(), &st) == 0);
    const mode_t mask = ::umask(0);
    ::umask(mask);
    CHECK((st.st_mode & 0777) == (0666 & ~mask));
}

// The engine packs light directions with unit_direction and area normals with
// unit_normal, so any non-zero direction lights as its unit vector does.
#include "fixtures.hpp"

TEST_CASE("hardening: the engine lights with a directional light of 1e-320", "[hardening][engine-normalise]") {
    GBuffer g(1, 1, true, false);
    g.nz[0] = 1.0f;
    Scene s;
    s.lights = {Light::directional({0, 0, -1}, glm::dvec3(1.0))};
    const Image want = test::engine().shade(g, s);
    REQUIRE(want.rgb[0] > 0.1f);
    for (double tiny : {-1e-50, -1e-320}) {
        s.lights = {Light::directional({0, 0, tiny}, glm::dvec3(1.0))};
        const Image got = test::engine().shade(g, s);
        INFO(tiny);
        CHECK(got.rgb[0] == Approx(want.rgb[0]));
        CHECK(reference::shade_image<double>(g, s).rgb[0] == Approx(want.rgb[0])); // the reference too
    }
    s.lights = {Light::area({0, 0, 1}, {1, 0, 0}, {0, 1, 0}, glm::dvec3(1.0), 1)};
    const Image area_want = test::engine().shade(g, s);
    s.lights = {Light::area({0, 0, 1}, {1e-200, 0, 0}, {0, 1e-200, 0}, glm::dvec3(1.0), 1)};
    const Image area_got = test::engine().shade(g, s);
    CHECK(std::isfinite(area_got.rgb[0]));
    CHECK(area_got.rgb[0] == Approx(area_want.rgb[0]).epsilon(0.05));
}

namespace {
/// A G-buffer whose every pixel differs, for the strip tests: position x = i * scale.
GBuffer strip_test_gbuffer(int w, int h, float scale) {
    GBuffer g(w, h, true, true);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        g.px[i] = float(i) * scale, g.py[i] = float(i % 7), g.pz[i] = -float(i);
        g.nx[i] = 0.5f, g.ny[i] = float(i % 3), g.nz[i] = 1.0f;
        g.material[i] = std::uint32_t(i % 5);
        g.coverage[i] = 1.0f;
    }
    return g;
}
} // namespace

TEST_CASE("hardening: tiled and scanline files read alike (reading in strips of rows)", "[hardening][unit]") {
    test::TempDir dir;
    const int w = 150, h = 133; // neither a multiple of the tile size nor of the strip height
    const GBuffer g = strip_test_gbuffer(w, h, 1.0f);
    write_gbuffer_exr(dir.file("scan.exr"), g);
    {
        auto in = OIIO::ImageInput::open(dir.file("scan.exr"));
        REQUIRE(in);
        OIIO::ImageSpec spec = in->spec();
        std::vector<unsigned char> data(spec.image_bytes(true));
        REQUIRE(in->read_image(0, 0, 0, spec.nchannels, TypeDesc::UNKNOWN, data.data()));
        in->close();
        spec.tile_width = 32;
        spec.tile_height = 24;
        auto out = OIIO::ImageOutput::create(dir.file("tiled.exr"));
        REQUIRE(out->open(dir.file("tiled.exr"), spec));
        REQUIRE(out->write_image(TypeDesc::UNKNOWN, data.data()));
        REQUIRE(out->close());
    }
    for (const char* name : {"scan.exr", "tiled.exr"}) {
        INFO(name);
        const GBuffer r = read_gbuffer_exr(dir.file(name), GBufferReadOptions{5});
        REQUIRE(r.width == w);
        REQUIRE(r.height == h);
        bool same = true;
        for (std::size_t i = 0; i < g.pixel_count(); ++i)
            same = same && r.px[i] == g.px[i] && r.py[i] == g.py[i] && r.pz[i] == g.pz[i] && r.ny[i] == g.ny[i] &&
                   r.material[i] == g.material[i] && r.coverage[i] == g.coverage[i];
        CHECK(same);
    }
}

TEST_CASE("hardening: every codec reads in strips of whole chunks as a whole-image read gives", "[hardening][io][unit]") {
    // Strips are 64 rows, or whole chunks (DWAB's are 256 rows): a strip that cut a
    // chunk would decode it twice; each strip reads what OpenImageIO's whole-image read
    // of the same file gives, lossy codecs included.
    test::TempDir dir;
    const int w = 70, h = 133;
    const GBuffer g = strip_test_gbuffer(w, h, 0.37f);
    write_gbuffer_exr(dir.file("src.exr"), g);
    auto in = OIIO::ImageInput::open(dir.file("src.exr"));
    REQUIRE(in);
    const OIIO::ImageSpec src_spec = in->spec();
    std::vector<unsigned char> data(src_spec.image_bytes(true));
    REQUIRE(in->read_image(0, 0, 0, src_spec.nchannels, TypeDesc::UNKNOWN, data.data()));
    in->close();
    const std::pair<const char*, int> codecs[] = {{"none", 3}, {"rle", 3},  {"zips", 3}, {"zip", 3},  {"piz", 3},
                                                  {"pxr24", 3}, {"b44", 3}, {"b44a", 3}, {"dwaa", 3}, {"dwab", 1}};
    for (const auto& [codec, strips] : codecs) {
        INFO(codec);
        const std::string path = dir.file(std::string(codec) + ".exr");
        OIIO::ImageSpec spec = src_spec;
        spec.attribute("compression", codec);
        auto out = OIIO::ImageOutput::create(path);
        REQUIRE(out->open(path, spec));
        REQUIRE(out->write_image(TypeDesc::UNKNOWN, data.data()));
        REQUIRE(out->close());
        // What the file holds, read whole.
        auto whole_in = OIIO::ImageInput::open(path);
        REQUIRE(whole_in);
        const OIIO::ImageSpec& ws = whole_in->spec();
        std::vector<float> whole(std::size_t(ws.width) * std::size_t(ws.height) * std::size_t(ws.nchannels));
        REQUIRE(whole_in->read_image(0, 0, 0, ws.nchannels, TypeDesc::FLOAT, whole.data()));
        const int px_channel = ws.channelindex("P.X") >= 0 ? ws.channelindex("P.X") : ws.channelindex("P.x");
        const int nz_channel = ws.channelindex("N.Z") >= 0 ? ws.channelindex("N.Z") : ws.channelindex("N.z");
        REQUIRE(px_channel >= 0);
        REQUIRE(nz_channel >= 0);
        whole_in->close();
        GBufferReadOptions options{5};
        int calls = 0;
        options.between_strips = [&] { ++calls; };
        const GBuffer r = read_gbuffer_exr(path, options);
        CHECK(calls == strips);
        bool same = true;
        for (std::size_t i = 0; i < r.pixel_count(); ++i)
            same = same && r.px[i] == whole[i * std::size_t(ws.nchannels) + std::size_t(px_channel)] &&
                   r.nz[i] == whole[i * std::size_t(ws.nchannels) + std::size_t(nz_channel)];
        CHECK(same);
    }
}

TEST_CASE("hardening: an EXR header attribute that claims more bytes than the file holds is rejected before OpenEXR allocates", "[hardening][io][unit]") {
    // OpenEXR 3.1 allocates an attribute's declared size before reading it: this 16-byte
    // file (magic, version 2, attribute "a" of type "x" claiming 0x70000000 bytes) made it
    // allocate 1.8 GB (a libFuzzer finding).
    test::TempDir dir;
    const unsigned char bytes[] = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 'a', 0, 'x', 0, 0, 0, 0, 0x70};
    const std::string path = dir.file("lying.exr");
    {
        std::ofstream f(path, std::ios::binary);
        f.write(reinterpret_cast<const char*>(bytes), sizeof bytes);
    }
    CHECK_THROWS_AS(read_gbuffer_exr(path), IoError);
    try {
        read_gbuffer_exr(path);
    } catch (const IoError& e) {
        CHECK_THAT(e.what(), Catch::Matchers::Contains("lying.exr") && Catch::Matchers::Contains("'a'") &&
                                 Catch::Matchers::Contains("declares 1879048192 bytes"));
    }
    // A real file with ordinary attributes still reads.
    GBuffer g(4, 3, true, false);
    g.nz[0] = 1;
    write_gbuffer_exr(dir.file("ok.exr"), g);
    CHECK(read_gbuffer_exr(dir.file("ok.exr")).width == 4);
}

TEST_CASE("hardening: every fuzzed EXR header that made OpenEXR allocate gigabytes is rejected by the header walk", "[hardening][io][unit]") {
    // The libFuzzer findings kept in tests/data/fuzz/regressions/fuzz_gbuffer: attribute
    // values declaring up to 2 GB, and values of fixed-size types (compression, chlist)
    // whose declared size OpenEXR ignores, so that its reading goes on elsewhere.
    int checked = 0;
    for (const auto& e : std::filesystem::directory_iterator(std::string(CLSHADE_TEST_DATA_DIR) + "/fuzz/regressions/fuzz_gbuffer")) {
        const std::string name = e.path().filename().string();
        if (name.find("-openexr-") == std::string::npos) continue;
        INFO(name);
        try {
            read_gbuffer_exr(e.path().string());
            FAIL("read");
        } catch (const IoError& err) {
            CHECK_THAT(err.what(), Catch::Matchers::Contains("OpenEXR header"));
        }
        ++checked;
    }
    CHECK(checked >= 8);
}

TEST_CASE("hardening: the size limits apply to every part's header, before OpenImageIO opens the file", "[hardening][io][unit]") {
    // OpenEXR allocates a part's line buffers for its declared data window when the part
    // is opened (a fuzzed 2097157 x 4 window: 1 GB), so the limits are checked in the
    // header walk, for every part, including one that holds no G-buffer pass.
    test::TempDir dir;
    const std::string path = dir.file("wide-extra-part.exr");
    std::vector<OIIO::ImageSpec> specs{OIIO::ImageSpec(4, 3, 6, TypeDesc::FLOAT), OIIO::ImageSpec(40, 3, 1, TypeDesc::FLOAT)};
    specs[0].channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
    specs[0].attribute("oiio:subimagename", "gbuffer");
    specs[1].channelnames = {"Z"};
    specs[1].attribute("oiio:subimagename", "wide");
    for (OIIO::ImageSpec& s : specs) s.full_width = 40, s.full_height = 3; // one display window for all parts
    {
        auto out = OIIO::ImageOutput::create(path);
        REQUIRE(out);
        const bool opened = out->open(path, 2, specs.data());
        INFO(out->geterror());
        REQUIRE(opened);
        for (std::size_t s = 0; s < specs.size(); ++s) {
            if (s > 0) REQUIRE(out->open(path, specs[s], OIIO::ImageOutput::AppendSubimage));
            std::vector<float> data(std::size_t(specs[s].width * 3 * specs[s].nchannels), 1.0f);
            REQUIRE(out->write_image(TypeDesc::FLOAT, data.data()));
        }
        REQUIRE(out->close());
    }
    GBufferReadOptions options;
    options.max_side = 32;
    CHECK_THAT(error_of([&] { read_gbuffer_exr(path, options); }),
               StartsWith(path + ": image size 40 x 3 (120 pixels) is above the limit of 32 pixels a side"));
    options.max_side = 40;
    CHECK(read_gbuffer_exr(path, options).width == 4);
    // The fuzz finding itself: refused on its header.
    const std::string wide = std::string(CLSHADE_TEST_DATA_DIR) + "/fuzz/regressions/fuzz_gbuffer/oom-wide-window-2097157x4.exr";
    CHECK_THAT(error_of([&] { read_gbuffer_exr(wide); }), Contains("image size 2097157 x 4"));
}

// --- Issue 28: inputs the parsers let through -----------------------------------

namespace {

/// The message of parsing `text` as a render scene (occluders and meshes built).
std::string render_scene_error(const std::string& text, const std::string& base = ".") {
    return error_of([&] { parse_render_scene(text, "s.json", base); });
}

} // namespace

TEST_CASE("issue 28.10: an occluder beyond float range is rejected with the scene, by its key", "[hardening][issue28][unit]") {
    const std::string start = std::string(kSceneStart) + R"("lights": [{"type": "point", "position": [0, 2, 2], "color": [1, 1, 1]}], )";
    CHECK_THAT(render_scene_error(start + R"("occluders": [{"shape": "sphere", "radius": 1e300}]})"),
               StartsWith("s.json: occluders[0].radius: ") && Contains("1e+300"));
    CHECK_THAT(render_scene_error(start + R"("occluders": [{"shape": "cube", "size": 1e39}]})"),
               StartsWith("s.json: occluders[0].size: "));
    CHECK_THAT(render_scene_error(start + R"("occluders": [{"shape": "sphere", "transform": {"translate": [1e39, 0, 0]}}]})"),
               StartsWith("s.json: occluders[0].transform.translate: "));
    CHECK_THAT(render_scene_error(start + R"("occluders": [{"shape": "sphere", "transform": {"scale": 1e38, "translate": [3e38, 0, 0]}}]})"),
               StartsWith("s.json: occluders[0].transform"));
    CHECK_THAT(render_scene_error(start + R"("meshes": [{"shape": "torus", "major_radius": 1e300}]})"),
               StartsWith("s.json: meshes[0].major_radius: "));
    // Within float range but beyond Embree's ray range about the occluders' centre
    // (a ray clipped to them would start outside it): an error too. Within 1e18: fine.
    CHECK_THAT(render_scene_error(start + R"("occluders": [{"shape": "sphere", "radius": 1e30}]})"),
               StartsWith("s.json: occluders: their bounding box reaches 1"));
    CHECK(render_scene_error(start + R"("occluders": [{"shape": "sphere", "radius": 1e18}]})") == "(no error)");
}

TEST_CASE("issue 28.20: an empty light name is rejected (1 to 64 characters)", "[hardening][issue28][unit]") {
    const std::string text = std::string(kSceneStart) +
                             R"("lights": [{"type": "point", "name": "", "position": [0, 2, 2], "color": [1, 1, 1]}]})";
    CHECK_THAT(error_of([&] { parse_scene(text, "s.json"); }), StartsWith("s.json: lights[0].name: ") && Contains("1 to 64"));
}

TEST_CASE("issue 28.11: OBJ values tinyobjloader would misread are errors naming file and line", "[hardening][issue28][unit]") {
    test::TempDir dir;
    auto obj_error = [&](const std::string& body) {
        const std::string path = dir.file("m.obj");
        test::write_file(path, body);
        return error_of([&] { load_obj(path); });
    };
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    CHECK(obj_error(tri + "f 1 2 3\n") == "(no error)");
    CHECK_THAT(obj_error(tri + "f 1 2 4294967299\n"), Contains("m.obj:4: ") && Contains("4294967299"));
    CHECK_THAT(obj_error(tri + "f 1 2 -4294967299\n"), Contains("m.obj:4: "));
    CHECK_THAT(obj_error("v nan -1 1.5\n" + tri + "f 2 3 4\n"), Contains("m.obj:1: ") && Contains("nan"));
    CHECK_THAT(obj_error("v 0 inf 1.5\n" + tri + "f 2 3 4\n"), Contains("m.obj:1: ") && Contains("inf"));
    CHECK_THAT(obj_error("v 0x10 0 0\n" + tri + "f 2 3 4\n"), Contains("m.obj:1: ") && Contains("0x10"));
    CHECK_THAT(obj_error("v 1 2\n" + tri + "f 2 3 4\n"), Contains("m.obj:1: ") && Contains("coordinates, got 2"));
    CHECK_THAT(obj_error("v 1e39 0 0\n" + tri + "f 2 3 4\n"), Contains("m.obj:1: ") && Contains("1e39"));
    CHECK_THAT(obj_error(tri + "vn 0 0 abc\nf 1//1 2//1 3//1\n"), Contains("m.obj:4: "));
    CHECK_THAT(obj_error(tri + "f 1 2 x\n"), Contains("m.obj:4: "));
    CHECK_THAT(obj_error(tri + "f 1 2 9\n"), Contains("m.obj:4: ") && Contains("9"));
    CHECK_THAT(obj_error(tri + "f 1 2 0\n"), Contains("m.obj:4: "));
    // A fourth (w) coordinate, comments, CRLF and line continuations are fine.
    CHECK(obj_error("# c\r\nv 0 0 0 1\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n") == "(no error)");
    CHECK(obj_error(tri + "vt 0.5 0.5\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n") == "(no error)");
    CHECK(obj_error(tri + "f -3 -2 -1\n") == "(no error)");
}

TEST_CASE("issue 28.22: a missing OBJ is 'no such file'", "[hardening][issue28][unit]") {
    CHECK_THAT(error_of([] { load_obj("/nonexistent-dir/m.obj"); }), Contains("no such file"));
}

TEST_CASE("issue 28.11: an OBJ's mtllib is never opened (a FIFO or /dev/zero would block or never end)", "[hardening][issue28][unit]") {
    test::TempDir dir;
    const std::string fifo = dir.file("secret.mtl");
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    const std::string path = dir.file("m.obj");
    test::write_file(path, "mtllib secret.mtl\nmtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
    CHECK(bounded_error_on_fifo(fifo, [&] { load_obj(path); }) == "(no error)");
}

TEST_CASE("issue 28.21: a 2^32 x 2^32 window's pixel count is printed right", "[hardening][issue28][unit]") {
    test::TempDir dir;
    const std::string path = write_lying_header(dir, 4, 4);
    std::string bytes = test::read_file(path);
    for (const char* attr : {"dataWindow", "displayWindow"}) {
        const std::string key = std::string(attr) + '\0' + "box2i" + '\0';
        const std::size_t at = bytes.find(key);
        REQUIRE(at != std::string::npos);
        const std::int32_t v[4] = {INT32_MIN, INT32_MIN, INT32_MAX, INT32_MAX};
        std::memcpy(&bytes[at + key.size() + 4], v, sizeof v);
    }
    test::write_file(path, bytes);
    const std::string e = error_of([&] { read_gbuffer_exr(path); });
    CHECK_THAT(e, Contains("4294967296 x 4294967296 (18446744073709551616 pixels)"));
}

TEST_CASE("issue 28.22: messages say what is there: null, a symlink loop", "[hardening][issue28][unit]") {
    CHECK_THAT(error_of([] { parse_scene(std::string(kSceneStart) + R"("lights": null})", "s.json"); }),
               Contains("lights: must be an array [...], got null") && !Contains("null null"));
    test::TempDir dir;
    fs::create_symlink(dir.file("loop2.exr"), dir.file("loop1.exr"));
    fs::create_symlink(dir.file("loop1.exr"), dir.file("loop2.exr"));
    CHECK_THAT(error_of([&] { read_gbuffer_exr(dir.file("loop1.exr")); }), Contains("symbolic links"));
    CHECK_THAT(error_of([&] { load_obj(dir.file("loop1.exr")); }), Contains("symbolic links"));
}

// --- Issue 28: decided cases --------------------------------------------------------

TEST_CASE("issue 28 decided: integer P/N channels are rejected, not read as [0, 1]", "[hardening][issue28][unit]") {
    test::TempDir dir;
    const std::string path = dir.file("uint.exr");
    OIIO::ImageSpec spec(4, 3, 6, TypeDesc::UINT32);
    spec.channelnames = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, spec));
    std::vector<std::uint32_t> data(4 * 3 * 6, 1000);
    REQUIRE(out->write_image(TypeDesc::UINT32, data.data()));
    REQUIRE(out->close());
    CHECK_THAT(error_of([&] { read_gbuffer_exr(path); }), Contains("P.X: is uint") && Contains("half or float"));
}

TEST_CASE("issue 28 decided: angle without axis rotates about y, the default axis", "[hardening][issue28][unit]") {
    const std::string start = std::string(kSceneStart) + R"("lights": [], )";
    const RenderScene a = parse_render_scene(start + R"("meshes": [{"shape": "cube", "transform": {"angle": 90}}]})", "s.json");
    const RenderScene b =
        parse_render_scene(start + R"("meshes": [{"shape": "cube", "transform": {"axis": [0, 1, 0], "angle": 90}}]})", "s.json");
    const RenderScene c = parse_render_scene(start + R"("meshes": [{"shape": "cube"}]})", "s.json");
    REQUIRE(a.meshes.size() == 1);
    CHECK(a.meshes[0].positions == b.meshes[0].positions);
    CHECK(a.meshes[0].positions != c.meshes[0].positions);
}
