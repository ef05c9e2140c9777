// clshade against the renderer whose passes it reads: Cycles renders made by Blender 3.4
// (tools/blender/make_fixtures.py; tests/data/blender/<fixture>/), each relit from its
// own passes with the scene tools/blender/export.py wrote for it, compared with Cycles'
// own direct diffuse, DiffDir x DiffCol, read from the same file. No Blender is needed
// here. The bounds (docs/relight-blender.md): the least-squares scale between the two
// within 1%; the median error of covered pixels (alpha 1) within 1e-3 of the peak, of
// edge pixels (0 < alpha < 1) within 5e-3.
#include <catch2/catch.hpp>

#include <clshade/io.hpp>
#include <clshade/scene_io.hpp>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_test_util.hpp"
#include "fixtures.hpp"
#include "io_test_util.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

const std::string kFixtures = std::string(CLSHADE_TEST_DATA_DIR) + "/blender";

/// Cycles' direct diffuse of a render (DiffDir x DiffCol, premultiplied by coverage as
/// both passes are), its alpha (Combined.A), and where Position is (0, 0, 0) (the
/// pixel's first sample missed).
struct CyclesDiffuse {
    int width = 0, height = 0;
    std::vector<float> rgb, alpha;
    std::vector<bool> unwritten;
};

CyclesDiffuse read_cycles(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec& s = in->spec();
    std::vector<float> px(std::size_t(s.image_pixels()) * std::size_t(s.nchannels));
    REQUIRE(in->read_image(0, 0, 0, s.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    auto channel = [&](const std::string& name) {
        const int c = s.channelindex(name);
        INFO(path << ": " << name);
        REQUIRE(c >= 0);
        return std::size_t(c);
    };
    const std::size_t dir[3] = {channel("ViewLayer.DiffDir.R"), channel("ViewLayer.DiffDir.G"),
                                channel("ViewLayer.DiffDir.B")};
    const std::size_t col[3] = {channel("ViewLayer.DiffCol.R"), channel("ViewLayer.DiffCol.G"),
                                channel("ViewLayer.DiffCol.B")};
    const std::size_t a = channel("ViewLayer.Combined.A");
    const std::size_t pos[3] = {channel("ViewLayer.Position.X"), channel("ViewLayer.Position.Y"),
                                channel("ViewLayer.Position.Z")};
    CyclesDiffuse c{s.width, s.height, {}, {}, {}};
    const std::size_t n = std::size_t(s.width) * std::size_t(s.height), nc = std::size_t(s.nchannels);
    c.rgb.resize(3 * n);
    c.alpha.resize(n);
    c.unwritten.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < 3; ++k) c.rgb[3 * i + k] = px[i * nc + dir[k]] * px[i * nc + col[k]];
        c.alpha[i] = px[i * nc + a];
        c.unwritten[i] = px[i * nc + pos[0]] == 0.0f && px[i * nc + pos[1]] == 0.0f && px[i * nc + pos[2]] == 0.0f;
    }
    return c;
}

/// The figures of one frame, relative to the peak of Cycles' direct diffuse: the
/// units, ref ~ scale * got in the least-squares sense over the covered pixels where
/// clshade's image is smooth (the pixel and its 8 neighbours covered and within 5% of
/// each other): silhouettes, shadow edges and creases, which one sample per pixel
/// cannot resolve, would bias the fit low (`scale_all`, over every covered pixel, is
/// reported too); medians over pixels of the largest channel error.
struct Figures {
    double scale = 0, scale_all = 0, peak = 0, covered = 0, edge = 0, edge_written = 0;
    std::size_t fit_pixels = 0, covered_pixels = 0, edge_pixels = 0, edge_unwritten = 0;
};

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

bool smooth(const Image& got, const CyclesDiffuse& ref, std::size_t i, double peak) {
    const int x = int(i % std::size_t(got.width)), y = int(i / std::size_t(got.width));
    if (x == 0 || y == 0 || x + 1 >= got.width || y + 1 >= got.height) return false;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const std::size_t j = std::size_t(y + dy) * std::size_t(got.width) + std::size_t(x + dx);
            if (!(ref.alpha[j] >= 1.0f)) return false;
            for (std::size_t k = 0; k < 3; ++k) {
                const double g = got.rgb[3 * i + k];
                if (std::abs(got.rgb[3 * j + k] - g) > 0.05 * g + 1e-3 * peak) return false;
            }
        }
    return true;
}

Figures figures(const Image& got, const CyclesDiffuse& ref) {
    REQUIRE(got.width == ref.width);
    REQUIRE(got.height == ref.height);
    Figures f;
    for (std::size_t i = 0; i < got.pixel_count(); ++i)
        if (ref.alpha[i] > 0.0f)
            for (std::size_t k = 0; k < 3; ++k) f.peak = std::max(f.peak, double(ref.rgb[3 * i + k]));
    double gg = 0, gr = 0, gg_all = 0, gr_all = 0;
    std::vector<double> covered, edge, edge_written;
    for (std::size_t i = 0; i < got.pixel_count(); ++i) {
        const float c = ref.alpha[i];
        if (!(c > 0.0f)) continue;
        const bool interior = c >= 1.0f, fit = interior && smooth(got, ref, i, f.peak);
        double err = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            const double g = got.rgb[3 * i + k], r = ref.rgb[3 * i + k];
            if (fit) gg += g * g, gr += g * r;
            if (interior) gg_all += g * g, gr_all += g * r;
            err = std::max(err, std::abs(g - r));
        }
        f.fit_pixels += fit;
        (interior ? covered : edge).push_back(err);
        if (!interior && ref.unwritten[i]) ++f.edge_unwritten;
        if (!interior && !ref.unwritten[i]) edge_written.push_back(err);
    }
    f.scale = gg > 0 ? gr / gg : 0;
    f.scale_all = gg_all > 0 ? gr_all / gg_all : 0;
    f.covered_pixels = covered.size();
    f.edge_pixels = edge.size();
    f.covered = median(covered) / f.peak;
    f.edge = median(edge) / f.peak;
    f.edge_written = median(edge_written) / f.peak;
    return f;
}

void report(const std::string& what, const Figures& f) {
    std::printf("blender fixture %-7s scale %.4f (%zu px; all covered %.4f)  covered median %.2e (%zu px)  "
                "edge median %.2e (%zu px; %zu without a position; with one %.2e)  peak %.4g\n",
                what.c_str(), f.scale, f.fit_pixels, f.scale_all, f.covered, f.covered_pixels, f.edge, f.edge_pixels,
                f.edge_unwritten, f.edge_written, f.peak);
    std::fflush(stdout);
}

void check_bounds(const std::string& what, const Figures& f) {
    INFO(what << ": scale " << f.scale << ", covered median " << f.covered << ", edge median " << f.edge);
    CHECK(f.fit_pixels > 500);
    CHECK(f.covered_pixels > 1000);
    CHECK(f.edge_pixels > 100);
    CHECK(std::abs(f.scale - 1.0) <= 0.01);
    CHECK(f.covered <= 1e-3);
    CHECK(f.edge <= 5e-3);
}

std::string frame_file(const std::string& fixture, const char* stem, int frame, const char* ext) {
    char name[64];
    std::snprintf(name, sizeof name, "%s.%04d.%s", stem, frame, ext);
    return kFixtures + "/" + fixture + "/" + name;
}

Figures relight(const std::string& fixture, int frame) {
    const std::string exr = frame_file(fixture, "render", frame, "exr");
    const Scene scene = load_scene(frame_file(fixture, "scene", frame, "json"));
    GBufferReadOptions ro;
    ro.material_count = scene.materials.size();
    const GBuffer g = read_gbuffer_exr(exr, ro);
    const Image got = engine().shade(g, scene);
    REQUIRE(got.alpha.size() >= got.pixel_count()); // premultiplied, as Cycles' passes
    return figures(got, read_cycles(exr));
}

} // namespace

TEST_CASE("relit from Cycles' own passes, clshade equals Cycles' direct diffuse for every light type",
          "[blender-fixtures]") {
    for (const char* fixture : {"point", "spot", "sun", "area"}) {
        const Figures f = relight(fixture, 1);
        report(fixture, f);
        check_bounds(fixture, f);
    }
}

TEST_CASE("an animated Cycles shot (moving light, sphere and camera) relit frame by frame", "[blender-fixtures]") {
    for (int frame = 1; frame <= 3; ++frame) {
        const std::string what = "anim." + std::to_string(frame);
        const Figures f = relight("anim", frame);
        report(what, f);
        check_bounds(what, f);
    }
    // The exporter wrote the moving sphere per frame and the static ground once.
    CHECK(std::filesystem::exists(kFixtures + "/anim/proxy/Sphere.0002.obj"));
    CHECK(std::filesystem::exists(kFixtures + "/anim/proxy/Ground.obj"));
    CHECK_FALSE(std::filesystem::exists(kFixtures + "/anim/proxy/Ground.0002.obj"));
}

TEST_CASE("the animated Cycles shot shades in one batch with a scene per frame, each frame as its own run",
          "[blender-fixtures][cli]") {
    // The walkthrough's command (docs/relight-blender.md): `--scene anim/scene.####.json`,
    // each frame taking its own eye, light and moving sphere proxy.
    TempDir dir;
    const std::string anim = kFixtures + "/anim";
    std::string inputs;
    for (int frame = 1; frame <= 3; ++frame) inputs += " " + q(frame_file("anim", "render", frame, "exr"));
    const Result batch = run(dir, "shade --quiet --scene " + q(anim + "/scene.####.json") + inputs + " -o " +
                                      q(dir.file("relit.####.exr")));
    INFO(batch.err);
    REQUIRE(batch.code == 0);
    for (int frame = 1; frame <= 3; ++frame) {
        char name[32];
        std::snprintf(name, sizeof name, "relit.%04d.exr", frame);
        const Image got = read_image(dir.file(name));
        const std::string what = "batch." + std::to_string(frame);
        const Figures f = figures(got, read_cycles(frame_file("anim", "render", frame, "exr")));
        report(what, f);
        check_bounds(what, f);
        // The same pixels as a run of that frame alone with its own scene file.
        const Result single = run(dir, "shade --quiet --scene " + q(frame_file("anim", "scene", frame, "json")) + " " +
                                           q(frame_file("anim", "render", frame, "exr")) + " -o " +
                                           q(dir.file("single.exr")));
        INFO(single.err);
        REQUIRE(single.code == 0);
        const Image alone = read_image(dir.file("single.exr"));
        REQUIRE(alone.rgb.size() == got.rgb.size());
        CHECK(std::equal(got.rgb.begin(), got.rgb.end(), alone.rgb.begin()));
    }
}
