// G-buffer and image files: docs/formats.md's channel names, half and float, uint materials,
// masks, bad pixels (strict and lenient), broken files, and atomic image writes.
#include <catch2/catch.hpp>

#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <sys/resource.h>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include "io_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;
using OIIO::TypeDesc;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

/// One channel of a hand-made EXR: name, stored type, a value per pixel.
struct Chan {
    std::string name;
    TypeDesc type;
    std::vector<double> values;
};

/// Writes an EXR with exactly these channels (any names, per-channel types), with
/// `compression` (empty: OpenImageIO's default).
void write_exr(const std::string& path, int w, int h, const std::vector<Chan>& chans,
               const std::string& compression = "") {
    OIIO::ImageSpec spec(w, h, 0, TypeDesc::FLOAT);
    if (!compression.empty()) spec.attribute("compression", compression);
    for (const Chan& c : chans) {
        spec.channelnames.push_back(c.name);
        spec.channelformats.push_back(c.type);
    }
    spec.nchannels = int(chans.size());
    spec.alpha_channel = -1;
    const std::size_t n = std::size_t(w) * h, bytes = spec.pixel_bytes(true);
    std::vector<unsigned char> data(n * bytes);
    for (std::size_t i = 0; i < n; ++i) {
        unsigned char* p = data.data() + i * bytes;
        for (const Chan& c : chans) {
            REQUIRE(c.values.size() == n);
            if (c.type == TypeDesc::HALF) {
                Imath::half v(float(c.values[i]));
                std::memcpy(p, &v, 2), p += 2;
            } else if (c.type == TypeDesc::UINT32) {
                std::uint32_t v = std::uint32_t(c.values[i]);
                std::memcpy(p, &v, 4), p += 4;
            } else {
                float v = float(c.values[i]);
                std::memcpy(p, &v, 4), p += 4;
            }
        }
    }
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, spec));
    REQUIRE(out->write_image(TypeDesc::UNKNOWN, data.data()));
    REQUIRE(out->close());
}

/// A w x h G-buffer with distinct values: P = (x, y, x*y + 0.5), N = (0, 0, 1),
/// material = (x + y) % 3, no background.
GBuffer sample_gbuffer(int w, int h, bool with_material, bool with_coverage) {
    GBuffer g(w, h, with_material, with_coverage);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            std::size_t i = g.index(x, y);
            g.px[i] = float(x) + 0.25f, g.py[i] = float(y) - 0.5f, g.pz[i] = float(x * y) + 0.5f;
            g.nx[i] = 0.1f * float(x), g.ny[i] = -0.2f * float(y), g.nz[i] = 1.0f;
            if (with_material) g.material[i] = std::uint32_t((x + y) % 3);
            if (with_coverage) g.coverage[i] = 1.0f;
        }
    return g;
}

/// Channel values of a G-buffer, for write_exr with other names.
std::vector<double> values(const AlignedVector<float>& a, std::size_t n) { return {a.begin(), a.begin() + long(n)}; }

std::vector<Chan> pn_channels(const GBuffer& g, const std::string& p, const std::string& nrm,
                              const char* const comp[3], TypeDesc type) {
    const std::size_t n = g.pixel_count();
    return {{p + comp[0], type, values(g.px, n)},   {p + comp[1], type, values(g.py, n)},
            {p + comp[2], type, values(g.pz, n)},   {nrm + comp[0], type, values(g.nx, n)},
            {nrm + comp[1], type, values(g.ny, n)}, {nrm + comp[2], type, values(g.nz, n)}};
}

void require_same_pixels(const GBuffer& a, const GBuffer& b, bool half = false) {
    REQUIRE(a.width == b.width);
    REQUIRE(a.height == b.height);
    for (std::size_t i = 0; i < a.pixel_count(); ++i) {
        auto same = [&](float x, float y) { return half ? float(Imath::half(x)) == y : x == y; };
        REQUIRE(same(a.px[i], b.px[i]));
        REQUIRE(same(a.py[i], b.py[i]));
        REQUIRE(same(a.pz[i], b.pz[i]));
        REQUIRE(same(a.nx[i], b.nx[i]));
        REQUIRE(same(a.ny[i], b.ny[i]));
        REQUIRE(same(a.nz[i], b.nz[i]));
    }
}

std::string error_of(const std::string& path, const GBufferReadOptions& options = {}) {
    try {
        read_gbuffer_exr(path, options);
    } catch (const Error& e) {
        return e.what();
    }
    return "(no error)";
}

const char* const kXYZ[3] = {".X", ".Y", ".Z"};

} // namespace

TEST_CASE("write_gbuffer_exr / read_gbuffer_exr round-trip, float and half", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const GBuffer g = sample_gbuffer(7, 5, true, true);

    SECTION("float, uint material, mask") {
        const std::string path = dir.file("g.exr");
        write_gbuffer_exr(path, g);
        GBufferReadReport report;
        const GBuffer r = read_gbuffer_exr(path, {}, &report);
        require_same_pixels(g, r);
        REQUIRE(r.material.size() >= r.pixel_count());
        REQUIRE(r.coverage.size() >= r.pixel_count());
        for (std::size_t i = 0; i < r.pixel_count(); ++i) {
            CHECK(r.material[i] == g.material[i]);
            CHECK(r.coverage[i] == 1.0f);
        }
        CHECK(report.channels == std::vector<std::string>{"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "material", "mask", ""});
        CHECK_FALSE(report.half);
        CHECK(report.bad_pixels == 0);
        // The arrays are padded, the padding background.
        CHECK(r.px.size() == padded_pixels(r.pixel_count()));
        CHECK(r.is_background(r.px.size() - 1));
    }
    SECTION("half positions and normals") {
        const std::string path = dir.file("h.exr");
        write_gbuffer_exr(path, g, GBufferWriteOptions{true});
        GBufferReadReport report;
        const GBuffer r = read_gbuffer_exr(path, {}, &report);
        CHECK(report.half);
        require_same_pixels(g, r, /*half=*/true);
    }
    SECTION("without material or mask") {
        const GBuffer plain = sample_gbuffer(3, 2, false, false);
        const std::string path = dir.file("p.exr");
        write_gbuffer_exr(path, plain);
        const GBuffer r = read_gbuffer_exr(path);
        require_same_pixels(plain, r);
        CHECK(r.material.empty());
        CHECK(r.coverage.empty());
        CHECK(r.material_at(0) == 0u);
    }
}

TEST_CASE("a 32-bit unsigned material channel is read natively", "[gbuffer_io][unit]") {
    test::TempDir dir;
    GBuffer g = sample_gbuffer(2, 1, true, false);
    g.material[1] = 16777217u; // 2^24 + 1: not representable as a float
    const std::string path = dir.file("m.exr");
    write_gbuffer_exr(path, g);
    const GBuffer r = read_gbuffer_exr(path);
    CHECK(r.material[1] == 16777217u);
    CHECK_THAT(error_of(path, GBufferReadOptions{3}),
               Equals(path + ": material: index 16777217 out of range [0, 3) at pixel (1, 0)"));
}

TEST_CASE("channel names: P.x / P.R styles and Blender's passes", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const GBuffer g = sample_gbuffer(4, 3, false, false);
    const std::size_t n = g.pixel_count();
    const char* const lower[3] = {".x", ".y", ".z"};
    const char* const rgb[3] = {".R", ".G", ".B"};

    SECTION("lower case, float") {
        write_exr(dir.file("a.exr"), 4, 3, pn_channels(g, "P", "N", lower, TypeDesc::FLOAT));
        GBufferReadReport rep;
        require_same_pixels(g, read_gbuffer_exr(dir.file("a.exr"), {}, &rep));
        CHECK(rep.channels[0] == "P.x");
        CHECK(rep.channels[5] == "N.z");
    }
    SECTION("R/G/B components, half") {
        write_exr(dir.file("b.exr"), 4, 3, pn_channels(g, "P", "N", rgb, TypeDesc::HALF));
        GBufferReadReport rep;
        require_same_pixels(g, read_gbuffer_exr(dir.file("b.exr"), {}, &rep), true);
        CHECK(rep.half);
        CHECK(rep.channels[3] == "N.R");
    }
    SECTION("Blender: ViewLayer.Position.X and ViewLayer.Normal.X, among other passes") {
        std::vector<Chan> ch = pn_channels(g, "ViewLayer.Position", "ViewLayer.Normal", kXYZ, TypeDesc::FLOAT);
        for (const char* c : {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Depth.Z"})
            ch.push_back({c, TypeDesc::HALF, std::vector<double>(n, 0.5)});
        ch.push_back({"ViewLayer.IndexMA.X", TypeDesc::FLOAT, std::vector<double>(n, 1.0)});
        ch.push_back({"A", TypeDesc::FLOAT, std::vector<double>(n, 1.0)});
        write_exr(dir.file("blender.exr"), 4, 3, ch);
        GBufferReadReport rep;
        const GBuffer r = read_gbuffer_exr(dir.file("blender.exr"), GBufferReadOptions{2}, &rep);
        require_same_pixels(g, r);
        CHECK(rep.channels == std::vector<std::string>{"ViewLayer.Position.X", "ViewLayer.Position.Y",
                                                       "ViewLayer.Position.Z", "ViewLayer.Normal.X",
                                                       "ViewLayer.Normal.Y", "ViewLayer.Normal.Z",
                                                       "ViewLayer.IndexMA.X", "", "A"});
        CHECK(r.material_at(0) == 1u);
        CHECK(r.coverage.empty()); // A is alpha, not a mask
        CHECK(r.has_alpha());
    }
    SECTION("integer-valued float and half material channels") {
        for (TypeDesc t : {TypeDesc(TypeDesc::FLOAT), TypeDesc(TypeDesc::HALF)}) {
            std::vector<Chan> ch = pn_channels(g, "P", "N", kXYZ, TypeDesc::FLOAT);
            std::vector<double> m(n);
            for (std::size_t i = 0; i < n; ++i) m[i] = double(i % 4);
            ch.push_back({"material", t, m});
            write_exr(dir.file("m.exr"), 4, 3, ch);
            const GBuffer r = read_gbuffer_exr(dir.file("m.exr"), GBufferReadOptions{4});
            for (std::size_t i = 0; i < n; ++i) CHECK(r.material[i] == std::uint32_t(i % 4));
        }
    }
}

TEST_CASE("missing channels are named", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const std::size_t n = 4;
    const std::vector<double> one(n, 1.0);
    write_exr(dir.file("rgb.exr"), 2, 2, {{"R", TypeDesc::HALF, one}, {"G", TypeDesc::HALF, one}, {"B", TypeDesc::HALF, one}});
    CHECK_THAT(error_of(dir.file("rgb.exr")),
               StartsWith(dir.file("rgb.exr") + ": P.X: missing position channels (looked for P.X/Y/Z") &&
                   Contains("the file has R, G, B)"));

    write_exr(dir.file("partial.exr"), 2, 2,
              {{"P.X", TypeDesc::FLOAT, one}, {"P.Y", TypeDesc::FLOAT, one}, {"N.X", TypeDesc::FLOAT, one},
               {"N.Y", TypeDesc::FLOAT, one}, {"N.Z", TypeDesc::FLOAT, one}});
    CHECK_THAT(error_of(dir.file("partial.exr")), StartsWith(dir.file("partial.exr") + ": P.Z: missing position channel"));

    write_exr(dir.file("nonormal.exr"), 2, 2,
              {{"P.X", TypeDesc::FLOAT, one}, {"P.Y", TypeDesc::FLOAT, one}, {"P.Z", TypeDesc::FLOAT, one}});
    CHECK_THAT(error_of(dir.file("nonormal.exr")),
               StartsWith(dir.file("nonormal.exr") + ": N.X: missing normal channels"));
    try {
        read_gbuffer_exr(dir.file("nonormal.exr"));
    } catch (const FileValidationError& e) {
        CHECK(e.path() == "N.X");
        CHECK(e.file() == dir.file("nonormal.exr"));
    }
}

TEST_CASE("background pixels are ignored, bad foreground pixels reported at (x, y)", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const std::string path = dir.file("g.exr");

    SECTION("without a mask, a zero normal is background: Inf/NaN there is fine") {
        GBuffer g = sample_gbuffer(5, 4, false, false);
        const std::size_t bg = g.index(2, 1);
        g.nx[bg] = g.ny[bg] = g.nz[bg] = 0.0f;
        g.px[bg] = kInf, g.py[bg] = -kInf, g.pz[bg] = kNaN;
        write_gbuffer_exr(path, g);
        const GBuffer r = read_gbuffer_exr(path);
        CHECK(r.is_background(bg));
        CHECK_FALSE(r.is_background(g.index(1, 1)));
    }
    SECTION("with a mask, coverage 0 is background whatever its values") {
        GBuffer g = sample_gbuffer(5, 4, true, true);
        const std::size_t bg = g.index(4, 3);
        g.coverage[bg] = 0.0f;
        g.nx[bg] = kNaN, g.px[bg] = kInf;
        g.material[bg] = 99; // out of range, but background
        write_gbuffer_exr(path, g);
        const GBuffer r = read_gbuffer_exr(path, GBufferReadOptions{3});
        CHECK(r.is_background(bg));
    }
    SECTION("NaN in a foreground pixel: the first one in scanline order is named") {
        GBuffer g = sample_gbuffer(5, 4, false, false);
        g.ny[g.index(1, 2)] = kNaN;
        g.ny[g.index(3, 1)] = kNaN; // earlier in scanline order
        g.pz[g.index(4, 3)] = kInf;
        write_gbuffer_exr(path, g);
        CHECK_THAT(error_of(path),
                   Equals(path + ": N.Y: NaN at pixel (3, 1) (first of 3 bad pixels in scanline order)"));
        g.ny[g.index(1, 2)] = g.ny[g.index(3, 1)] = 0.0f;
        write_gbuffer_exr(path, g);
        CHECK_THAT(error_of(path), Equals(path + ": P.Z: +Inf at pixel (4, 3)"));
        try {
            read_gbuffer_exr(path);
        } catch (const FileValidationError& e) {
            CHECK(e.path() == "P.Z"); // a ValidationError naming the channel
        }
    }
    SECTION("NaN in a half channel, and a NaN mask") {
        GBuffer g = sample_gbuffer(3, 3, false, true);
        g.px[g.index(0, 2)] = kNaN;
        write_gbuffer_exr(path, g, GBufferWriteOptions{true});
        CHECK_THAT(error_of(path), Equals(path + ": P.X: NaN at pixel (0, 2)"));
        g.px[g.index(0, 2)] = 0.0f;
        g.coverage[g.index(1, 0)] = kNaN;
        write_gbuffer_exr(path, g);
        CHECK_THAT(error_of(path), Equals(path + ": mask: NaN at pixel (1, 0)"));
    }
    SECTION("material index out of range, and non-integer indices") {
        GBuffer g = sample_gbuffer(4, 2, true, false); // materials 0..2
        write_gbuffer_exr(path, g);
        CHECK_NOTHROW(read_gbuffer_exr(path, GBufferReadOptions{3}));
        CHECK_THAT(error_of(path, GBufferReadOptions{2}),
                   Equals(path + ": material: index 2 out of range [0, 2) at pixel (2, 0) "
                                 "(first of 2 bad pixels in scanline order)"));
        CHECK_NOTHROW(read_gbuffer_exr(path)); // material_count 0: not checked

        std::vector<Chan> ch = pn_channels(g, "P", "N", kXYZ, TypeDesc::FLOAT);
        std::vector<double> m(g.pixel_count(), 0.0);
        m[g.index(1, 1)] = 1.5;
        ch.push_back({"material", TypeDesc::FLOAT, m});
        write_exr(path, 4, 2, ch);
        CHECK_THAT(error_of(path), Equals(path + ": material: 1.5 is not a material index (a non-negative integer) at pixel (1, 1)"));
        m[g.index(1, 1)] = -1.0;
        ch.back().values = m;
        write_exr(path, 4, 2, ch);
        CHECK_THAT(error_of(path), Contains("material: -1 is not a material index"));
    }
    SECTION("denormal normals are not zero") {
        GBuffer g = sample_gbuffer(2, 1, false, false);
        g.nx[0] = std::numeric_limits<float>::denorm_min(), g.ny[0] = 0.0f, g.nz[0] = 0.0f;
        write_gbuffer_exr(path, g);
        const GBuffer r = read_gbuffer_exr(path);
        CHECK(r.nx[0] == std::numeric_limits<float>::denorm_min());
        CHECK_FALSE(r.is_background(0));
        // The smallest half subnormal, 2^-24, stays a non-zero float too.
        g.nx[0] = std::ldexp(1.0f, -24);
        write_gbuffer_exr(path, g, GBufferWriteOptions{true});
        const GBuffer h = read_gbuffer_exr(path);
        CHECK(h.nx[0] == std::ldexp(1.0f, -24));
        CHECK_FALSE(h.is_background(0));
    }
}

TEST_CASE("lenient mode turns bad pixels into background and lists them", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const std::string path = dir.file("g.exr");
    GBuffer g = sample_gbuffer(6, 4, true, false);
    g.nz[g.index(5, 0)] = kNaN;
    g.px[g.index(0, 3)] = -kInf;
    g.material[g.index(2, 2)] = 7;
    write_gbuffer_exr(path, g);

    GBufferReadOptions options{3, true};
    GBufferReadReport rep;
    const GBuffer r = read_gbuffer_exr(path, options, &rep);
    CHECK(rep.bad_pixels == 3);
    REQUIRE(rep.issues.size() == 3);
    CHECK(rep.issues[0].x == 5);
    CHECK(rep.issues[0].y == 0);
    CHECK(rep.issues[0].channel == "N.Z");
    CHECK(rep.issues[0].what == "NaN");
    CHECK(rep.issues[1].channel == "material");
    CHECK(rep.issues[1].what == "index 7 out of range [0, 3)");
    CHECK(rep.issues[2].channel == "P.X");
    CHECK(rep.issues[2].what == "-Inf");
    for (const GBufferIssue& issue : rep.issues) {
        const std::size_t i = r.index(issue.x, issue.y);
        CHECK(r.is_background(i));
        CHECK(std::isfinite(r.px[i]));
        CHECK(r.material[i] == 0u);
    }
    // Every other pixel is as written.
    std::size_t foreground = 0;
    for (std::size_t i = 0; i < r.pixel_count(); ++i)
        if (!r.is_background(i)) {
            ++foreground;
            CHECK(r.px[i] == g.px[i]);
            CHECK(r.material[i] == g.material[i]);
        }
    CHECK(foreground == r.pixel_count() - 3);
}

TEST_CASE("missing, truncated and non-EXR files are IoErrors naming the file", "[gbuffer_io][unit]") {
    test::TempDir dir;
    CHECK_THROWS_AS(read_gbuffer_exr(dir.file("none.exr")), IoError);
    CHECK_THAT(error_of(dir.file("none.exr")), Equals(dir.file("none.exr") + ": no such file"));
    CHECK_THAT(error_of(dir.path().string()), Contains("is a directory"));

    test::write_file(dir.file("text.exr"), "this is not an image\n");
    CHECK_THROWS_AS(read_gbuffer_exr(dir.file("text.exr")), IoError);
    CHECK_THAT(error_of(dir.file("text.exr")), StartsWith(dir.file("text.exr") + ": "));

    // A PNG named .exr.
    Image img(4, 4);
    write_image(dir.file("img.png"), img);
    std::filesystem::copy_file(dir.file("img.png"), dir.file("png.exr"));
    CHECK_THAT(error_of(dir.file("png.exr")), Equals(dir.file("png.exr") + ": not an OpenEXR file (it reads as png)"));

    // A valid EXR cut short: the header survives, the pixels do not.
    GBuffer g = sample_gbuffer(64, 64, true, false);
    for (std::size_t i = 0; i < g.pixel_count(); ++i) g.px[i] = float(std::sin(double(i))); // not compressible
    write_gbuffer_exr(dir.file("full.exr"), g);
    const std::string bytes = test::read_file(dir.file("full.exr"));
    for (double fraction : {0.5, 0.9}) {
        test::write_file(dir.file("cut.exr"), bytes.substr(0, std::size_t(double(bytes.size()) * fraction)));
        INFO("kept " << fraction);
        CHECK_THROWS_AS(read_gbuffer_exr(dir.file("cut.exr")), IoError);
        CHECK_THAT(error_of(dir.file("cut.exr")), StartsWith(dir.file("cut.exr") + ": "));
    }
    test::write_file(dir.file("header.exr"), bytes.substr(0, 40));
    CHECK_THROWS_AS(read_gbuffer_exr(dir.file("header.exr")), IoError);
}

// --- Images -------------------------------------------------------------------------

namespace {

Image gradient(int w, int h) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = img.at(x, y);
            p[0] = float(x) / float(w - 1);
            p[1] = float(y) / float(h - 1) * 2.0f; // above 1: clamped in PNG
            p[2] = 0.001f * float(x + y);
        }
    return img;
}

} // namespace

TEST_CASE("write_image: EXR is linear float, PNG clamped sRGB 8-bit", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const Image img = gradient(9, 5);
    write_image(dir.file("a.exr"), img);
    const Image e = read_image(dir.file("a.exr"));
    REQUIRE(e.width == 9);
    REQUIRE(e.height == 5);
    for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i) CHECK(e.rgb[i] == img.rgb[i]);

    write_image(dir.file("a.png"), img);
    int w = 0, h = 0;
    const std::vector<std::uint8_t> bytes = read_image8(dir.file("a.png"), w, h);
    CHECK(w == 9);
    CHECK(h == 5);
    CHECK(bytes == to_srgb8(img));
    // Read back as linear: within 8-bit quantisation of the clamped original.
    const Image p = read_image(dir.file("a.png"));
    for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i)
        CHECK(p.rgb[i] == Approx(std::min(img.rgb[i], 1.0f)).margin(0.01));

    write_image(dir.file("upper.EXR"), img); // the extension is case-insensitive
    CHECK(read_image(dir.file("upper.EXR")).width == 9);
    CHECK_THROWS_AS(write_image(dir.file("a.jpg"), img), ValidationError);
    CHECK(dir.entries() == std::vector<std::string>{"a.exr", "a.png", "upper.EXR"});
}

TEST_CASE("write_image is atomic: a failed write keeps the old file, leaves no temp", "[gbuffer_io][unit]") {
    test::TempDir dir;
    const std::string path = dir.file("out.exr");
    write_image(path, gradient(4, 4));
    const std::string before = test::read_file(path);

    SECTION("the directory does not exist") {
        CHECK_THROWS_WITH(write_image(dir.file("no/such/dir/x.png"), gradient(4, 4)),
                          StartsWith(dir.file("no/such/dir/x.png") + ": cannot write"));
    }
    SECTION("a name at the file system's length limit still works") {
        const std::string long_name = dir.file(std::string(251, 'n') + ".png");
        write_image(long_name, gradient(4, 4));
        CHECK(std::filesystem::is_regular_file(long_name));
        std::filesystem::remove(long_name);
    }
    SECTION("the target is a directory") {
        std::filesystem::create_directory(dir.file("sub.png"));
        CHECK_THROWS_WITH(write_image(dir.file("sub.png"), gradient(4, 4)),
                          Equals(dir.file("sub.png") + ": cannot write: is a directory"));
    }
    SECTION("the disk fills up in the middle of the write") {
        // Simulated with a file size limit: writes past it fail with EFBIG.
        Image big(256, 256);
        for (std::size_t i = 0; i < big.rgb.size(); ++i) big.rgb[i] = float(std::sin(double(i) * 0.37));
        struct rlimit old_limit {};
        REQUIRE(getrlimit(RLIMIT_FSIZE, &old_limit) == 0);
        auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
        struct rlimit small = old_limit;
        small.rlim_cur = 64 * 1024;
        REQUIRE(setrlimit(RLIMIT_FSIZE, &small) == 0);
        std::string error;
        try {
            write_image(path, big);
        } catch (const IoError& e) {
            error = e.what();
        }
        setrlimit(RLIMIT_FSIZE, &old_limit);
        std::signal(SIGXFSZ, old_handler);
        CHECK_THAT(error, StartsWith(path + ": cannot write"));
        CHECK(test::read_file(path) == before);
        // The same for PNG (smaller: 8-bit data compresses well).
        const std::string png = dir.file("out.png");
        small.rlim_cur = 4 * 1024;
        REQUIRE(setrlimit(RLIMIT_FSIZE, &small) == 0);
        std::signal(SIGXFSZ, SIG_IGN);
        error.clear();
        try {
            write_image(png, big);
        } catch (const IoError& e) {
            error = e.what();
        }
        setrlimit(RLIMIT_FSIZE, &old_limit);
        std::signal(SIGXFSZ, old_handler);
        CHECK_THAT(error, StartsWith(png + ": cannot write"));
        CHECK_FALSE(std::filesystem::exists(png));
    }
    CHECK(test::read_file(path) == before);
    std::vector<std::string> entries = dir.entries();
    entries.erase(std::remove(entries.begin(), entries.end(), "sub.png"), entries.end());
    CHECK(entries == std::vector<std::string>{"out.exr"}); // no temporary left behind
}

TEST_CASE("lossy codecs on data passes: the read names the channels and the codec", "[gbuffer_io][lossy][unit]") {
    test::TempDir dir;
    const GBuffer g = sample_gbuffer(40, 36, false, false);
    const std::size_t n = g.pixel_count();
    std::vector<Chan> chans = pn_channels(g, "P", "N", kXYZ, TypeDesc::FLOAT);
    chans.push_back({"A", TypeDesc::FLOAT, std::vector<double>(n, 1.0)});
    chans.push_back({"kd.R", TypeDesc::FLOAT, std::vector<double>(n, 0.5)});
    chans.push_back({"kd.G", TypeDesc::FLOAT, std::vector<double>(n, 0.5)});
    chans.push_back({"kd.B", TypeDesc::FLOAT, std::vector<double>(n, 0.5)});
    struct Case {
        const char* codec;
        TypeDesc type;
        std::vector<std::string> lossy; ///< the data channels it quantises
    };
    const Case cases[] = {
        // DWA: *.R/G/B/Y, float too (not X, Z, nor alpha).
        {"dwaa", TypeDesc::FLOAT, {"P.Y", "N.Y", "kd.R", "kd.G", "kd.B"}},
        {"dwab", TypeDesc::HALF, {"P.Y", "N.Y", "kd.R", "kd.G", "kd.B"}},
        // B44: every half channel, float ones stored exactly.
        {"b44", TypeDesc::HALF, {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "kd.R", "kd.G", "kd.B"}},
        {"b44a", TypeDesc::FLOAT, {}},
        {"zip", TypeDesc::HALF, {}},
        {"piz", TypeDesc::FLOAT, {}},
    };
    for (const Case& c : cases) {
        INFO(c.codec << " " << c.type.c_str());
        std::vector<Chan> typed = chans;
        for (Chan& ch : typed) ch.type = c.type;
        const std::string path = dir.file(std::string("g_") + c.codec + ".exr");
        write_exr(path, g.width, g.height, typed, c.codec);
        GBufferReadReport rep;
        read_gbuffer_exr(path, {}, &rep);
        if (c.lossy.empty()) {
            CHECK(rep.lossy.empty());
            continue;
        }
        REQUIRE(rep.lossy.size() == 1);
        CHECK(rep.lossy[0].codec == c.codec);
        CHECK(rep.lossy[0].part == 0);
        CHECK_THAT(rep.lossy[0].channels, Equals(c.lossy));
        const std::string w = rep.lossy[0].warning(path);
        CHECK_THAT(w, StartsWith(path + ": " + c.lossy[0] + ", ") && Contains(std::string("lossy ") + c.codec + " codec") &&
                          Contains("kd.B"));
    }
}
