// Display outputs: any format OpenImageIO writes (PNG, TIFF, JPEG, DPX) by extension,
// their options (bits, quality, compression) and errors, and the OpenColorIO view
// transform (a config written here, checked by hand and against ocioconvert).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include <clshade/clshade.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "cli_test_util.hpp"
#include "fixtures.hpp"
#include "io_test_util.hpp"

using namespace clshade;
using OIIO::TypeDesc;
using Catch::Matchers::Contains;
using test::q;

namespace {

/// tests/data/ocio/config.ocio. Display "test": view "gamma" encodes with x^(1/2.2),
/// view "raw" passes linear on; display "other": view "raw"; look "double" doubles the
/// linear values; colour space "half" holds half the reference (so an input in it is
/// doubled on the way in).
const std::string kConfig = std::string(CLSHADE_TEST_DATA_DIR) + "/ocio/config.ocio";

/// One row of grey values (linear).
Image grey_row(const std::vector<float>& values) {
    Image img(int(values.size()), 1);
    for (std::size_t i = 0; i < values.size(); ++i)
        for (int c = 0; c < 3; ++c) img.rgb[3 * i + std::size_t(c)] = values[i];
    return img;
}

/// The samples of `path` as stored (integer codes), channel `c` of each pixel.
std::vector<unsigned> codes(const std::string& path, int c, TypeDesc type = TypeDesc::UINT8) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    REQUIRE(in);
    const OIIO::ImageSpec& s = in->spec();
    std::vector<unsigned> out;
    if (type == TypeDesc::UINT8) {
        std::vector<std::uint8_t> px(s.image_pixels() * std::size_t(s.nchannels));
        REQUIRE(in->read_image(0, 0, 0, s.nchannels, type, px.data()));
        for (std::size_t i = 0; i < s.image_pixels(); ++i) out.push_back(px[i * std::size_t(s.nchannels) + std::size_t(c)]);
    } else {
        std::vector<std::uint16_t> px(s.image_pixels() * std::size_t(s.nchannels));
        REQUIRE(in->read_image(0, 0, 0, s.nchannels, type, px.data()));
        for (std::size_t i = 0; i < s.image_pixels(); ++i) out.push_back(px[i * std::size_t(s.nchannels) + std::size_t(c)]);
    }
    return out;
}

std::vector<float> floats(const std::string& path, int& nch) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    nch = in->spec().nchannels;
    std::vector<float> px(in->spec().image_pixels() * std::size_t(nch));
    REQUIRE(in->read_image(0, 0, 0, nch, TypeDesc::FLOAT, px.data()));
    return px;
}

unsigned gamma_code(double v, double maxcode = 255) {
    return unsigned(std::lround(std::pow(std::clamp(v, 0.0, 1.0), 1 / 2.2) * maxcode));
}

/// $OCIO unset for the test's duration (restored after).
struct NoOcioEnv {
    std::string saved;
    bool had;
    NoOcioEnv() : had(std::getenv("OCIO") != nullptr) {
        if (had) saved = std::getenv("OCIO");
        ::unsetenv("OCIO");
    }
    ~NoOcioEnv() {
        if (had) ::setenv("OCIO", saved.c_str(), 1);
    }
};

std::string error_of(const std::string& path, const Image& img, const OutputOptions& o) {
    try {
        write_image(path, img, o);
    } catch (const ValidationError& e) {
        CHECK_FALSE(std::filesystem::exists(path));
        return e.what();
    }
    return "(no error)";
}

} // namespace

TEST_CASE("the formats by extension: TIFF 16-bit, JPEG, DPX 10-bit round trips", "[outputs][display][unit]") {
    NoOcioEnv no_env;
    test::TempDir dir;
    const std::vector<float> v = {0.0f, 0.001f, 0.05f, 0.18f, 0.5f, 0.9f, 1.0f, 3.0f};
    const Image img = grey_row(v);
    for (const char* ext : {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".dpx", ".PNG", ".TIF"})
        CHECK(output_format_of(std::string("x") + ext) != nullptr);
    CHECK(output_format_of("x.exr")->bits.empty());
    CHECK(output_format_of("x.xyz") == nullptr);

    // TIFF 16-bit: the sRGB curve at 16 bits, exactly; read_image decodes it within a
    // quantisation step.
    OutputOptions o16;
    o16.bits = 16;
    write_image(dir.file("a.tif"), img, o16);
    const std::vector<unsigned> t = codes(dir.file("a.tif"), 0, TypeDesc::UINT16);
    REQUIRE(t.size() == v.size());
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(t[i] == unsigned(std::lround(srgb_encode(v[i]) * 65535.0)));
    const Image back = read_image(dir.file("a.tif"));
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(back.rgb[3 * i] == Approx(std::min(v[i], 1.0f)).margin(2e-5).epsilon(1e-4));
    // The default: 8 bits, the PNG's bytes.
    write_image(dir.file("a8.tif"), img);
    write_image(dir.file("a8.png"), img);
    CHECK(codes(dir.file("a8.tif"), 0) == codes(dir.file("a8.png"), 0));
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(codes(dir.file("a8.png"), 0)[i] == srgb_encode8(v[i]));

    // JPEG: lossy, within a few codes of the sRGB bytes on a flat grey row.
    OutputOptions jq;
    jq.quality = 100;
    write_image(dir.file("a.jpg"), img, jq);
    const std::vector<unsigned> j = codes(dir.file("a.jpg"), 1);
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(std::abs(int(j[i]) - int(srgb_encode8(v[i]))) <= 3);
    // A lower quality gives a smaller file of a busier image.
    Image busy(64, 64);
    for (std::size_t i = 0; i < busy.rgb.size(); ++i) busy.rgb[i] = float((i * 7919) % 97) / 97.0f;
    OutputOptions low;
    low.quality = 20;
    write_image(dir.file("busy20.jpg"), busy, low);
    write_image(dir.file("busy95.jpg"), busy);
    CHECK(std::filesystem::file_size(dir.file("busy20.jpg")) < std::filesystem::file_size(dir.file("busy95.jpg")));

    // DPX: 10 bits by default.
    write_image(dir.file("a.dpx"), img);
    {
        auto in = OIIO::ImageInput::open(dir.file("a.dpx"));
        REQUIRE(in);
        CHECK(in->spec().get_int_attribute("oiio:BitsPerSample") == 10);
    }
    const std::vector<unsigned> d = codes(dir.file("a.dpx"), 2, TypeDesc::UINT16);
    for (std::size_t i = 0; i < v.size(); ++i) CHECK((d[i] >> 6) == unsigned(std::lround(srgb_encode(v[i]) * 1023.0)));
}

TEST_CASE("display outputs keep straight alpha where the format has it; JPEG the colour over black",
          "[outputs][display][unit]") {
    NoOcioEnv no_env;
    test::TempDir dir;
    Image img(2, 1);
    img.alpha = AlignedVector<float>(padded_pixels(2), 0.0f);
    img.rgb[0] = img.rgb[1] = img.rgb[2] = 0.25f; // premultiplied by alpha 0.5: colour 0.5
    img.alpha[0] = 0.5f;
    img.alpha[1] = 1.0f;
    OutputOptions o16;
    o16.bits = 16;
    write_image(dir.file("a.tif"), img, o16);
    CHECK(codes(dir.file("a.tif"), 0, TypeDesc::UINT16)[0] == unsigned(std::lround(srgb_encode(0.5f) * 65535.0)));
    CHECK(codes(dir.file("a.tif"), 3, TypeDesc::UINT16)[0] == 32768u);
    write_image(dir.file("a.jpg"), img);
    int nch = 0;
    floats(dir.file("a.jpg"), nch);
    CHECK(nch == 3);
}

TEST_CASE("options that do not apply to the output format are errors", "[outputs][display][unit]") {
    NoOcioEnv no_env;
    test::TempDir dir;
    const Image img = grey_row({0.5f});
    struct Bad {
        std::string file;
        OutputOptions o;
        std::string message;
    };
    std::vector<Bad> bad;
    auto add = [&](const std::string& file, auto set, const std::string& message) {
        OutputOptions o;
        set(o);
        bad.push_back({file, o, message});
    };
    add("a.png", [](OutputOptions& o) { o.bits = 12; }, "bits: " + dir.file("a.png") + ": --bits 12: a png output takes 8 or 16");
    add("a.jpg", [](OutputOptions& o) { o.bits = 16; }, "--bits 16: a jpeg output takes 8 bits");
    add("a.tif", [](OutputOptions& o) { o.bits = 32; }, "a tiff output takes 8 or 16 bits per channel (float: write .exr)");
    add("a.png", [](OutputOptions& o) { o.quality = 90; }, "quality: " + dir.file("a.png") + ": --quality applies to .jpg");
    add("a.jpg", [](OutputOptions& o) { o.quality = 101; }, "--quality must be 1 to 100, got 101");
    add("a.png", [](OutputOptions& o) { o.compression = Compression::Zip; }, "--compression needs an .exr output");
    add("a.png", [](OutputOptions& o) { o.tiff_compression = "lzw"; }, "--compression lzw needs a .tif or .exr output");
    add("a.tif", [](OutputOptions& o) { o.tiff_compression = "jpeg2"; }, "unknown TIFF compression 'jpeg2' (expected one of none, lzw, zip, packbits)");
    add("a.exr", [](OutputOptions& o) { o.bits = 16; }, "bits: " + dir.file("a.exr") + ": --bits applies to display outputs only");
    add("a.exr", [](OutputOptions& o) { o.quality = 90; }, "--quality applies to display outputs only");
    add("a.exr", [](OutputOptions& o) { o.exposure = 1; }, "--exposure applies to display outputs only");
    add("a.exr", [](OutputOptions& o) { o.display = "sRGB"; }, "display: " + dir.file("a.exr") + ": --display sRGB applies to display outputs only");
    add("a.exr", [](OutputOptions& o) { o.ocio_config = "c.ocio"; }, "--ocio-config c.ocio applies to display outputs only");
    add("a.xyz", [](OutputOptions&) {}, "unsupported image format \".xyz\" (use .exr for linear float, or a display format: .png, .tif");
    add("a.jpg", [](OutputOptions& o) { o.half = true; }, "--half needs an .exr output");
    for (const Bad& b : bad) {
        INFO(b.file << " " << b.message);
        CHECK_THAT(error_of(dir.file(b.file), img, b.o), Contains(b.message));
    }
    OutputOptions lzw;
    lzw.tiff_compression = "lzw";
    write_image(dir.file("lzw.tif"), img, lzw);
    auto in = OIIO::ImageInput::open(dir.file("lzw.tif"));
    REQUIRE(in);
    CHECK(in->spec().get_string_attribute("compression") == "lzw");
}

TEST_CASE("OpenColorIO: a view transform by hand, the config's defaults, looks, input spaces and errors",
          "[outputs][display][ocio][unit]") {
    NoOcioEnv no_env;
    test::TempDir dir;
    const std::string config = kConfig;
    const std::vector<float> v = {0.0f, 0.05f, 0.25f, 0.5f, 1.0f, 2.0f};
    const Image img = grey_row(v);
    OutputOptions o;
    o.ocio_config = config; // default display "test", its default view "gamma"
    write_image(dir.file("gamma.png"), img, o);
    const std::vector<unsigned> g = codes(dir.file("gamma.png"), 0);
    REQUIRE(g.size() == v.size());
    CHECK(g == std::vector<unsigned>{0, 65, 136, 186, 255, 255}); // round(255 v^(1/2.2)), clamped
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(g[i] == gamma_code(v[i]));
    {
        auto in = OIIO::ImageInput::open(dir.file("gamma.png"));
        REQUIRE(in);
        CHECK(in->spec().get_string_attribute("ImageDescription") ==
              "OpenColorIO: display \"test\", view \"gamma\", look \"\", from \"linear\" (config " + config + ")");
    }
    // The look, an input space holding half the reference and an exposure of one stop
    // each double the values on the way in.
    OutputOptions look = o, half = o, stop = o, raw = o;
    look.look = "double";
    half.input_space = "half";
    stop.exposure = 1;
    raw.display = "other";
    for (const OutputOptions* p : {&look, &half, &stop}) {
        write_image(dir.file("x.png"), img, *p);
        const std::vector<unsigned> c = codes(dir.file("x.png"), 0);
        for (std::size_t i = 0; i < v.size(); ++i) CHECK(c[i] == gamma_code(2.0 * v[i]));
    }
    write_image(dir.file("raw.png"), img, raw); // display "other": its one view, "raw"
    const std::vector<unsigned> r = codes(dir.file("raw.png"), 0);
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(r[i] == unsigned(std::lround(std::min(v[i], 1.0f) * 255)));
    // 16 bits, DPX 10 bits.
    OutputOptions o16 = o;
    o16.bits = 16;
    write_image(dir.file("gamma.tif"), img, o16);
    const std::vector<unsigned> t = codes(dir.file("gamma.tif"), 0, TypeDesc::UINT16);
    for (std::size_t i = 0; i < v.size(); ++i) CHECK(std::abs(int(t[i]) - int(gamma_code(v[i], 65535))) <= 1);
    // $OCIO stands for the option.
    ::setenv("OCIO", config.c_str(), 1);
    write_image(dir.file("env.png"), img);
    ::unsetenv("OCIO");
    CHECK(test::read_file(dir.file("env.png")) == test::read_file(dir.file("gamma.png")));

    // Errors name the option and the value, and list what there is.
    struct Bad {
        std::function<void(OutputOptions&)> set;
        std::string message;
    };
    const std::vector<Bad> bad = {
        {[](OutputOptions& b) { b.display = "sRGB"; }, "display: " + dir.file("e.png") + ": --display: unknown display 'sRGB' in the OpenColorIO config " + config + " (its displays: test, other)"},
        {[](OutputOptions& b) { b.view = "Filmic"; }, "view: " + dir.file("e.png") + ": --view: unknown view 'Filmic' of display 'test' in the OpenColorIO config " + config + " (its views: gamma, raw)"},
        {[](OutputOptions& b) { b.look = "double, +bright"; }, "look: " + dir.file("e.png") + ": --look: unknown look 'bright' in the OpenColorIO config " + config + " (its looks: double)"},
        {[](OutputOptions& b) { b.input_space = "ACEScg"; }, "input_space: " + dir.file("e.png") + ": --input-space: unknown colour space 'ACEScg' in the OpenColorIO config " + config + " (its colour spaces: linear, gamma22, half)"},
        {[&](OutputOptions& b) { b.ocio_config = dir.file("missing.ocio"); }, "ocio_config: " + dir.file("e.png") + ": --ocio-config " + dir.file("missing.ocio") + ": no such OpenColorIO config file"},
        {[&](OutputOptions& b) { b.ocio_config = dir.file("gamma.png"); }, "--ocio-config " + dir.file("gamma.png") + ": not a readable OpenColorIO config: "},
        {[](OutputOptions& b) { b.ocio_config.clear(), b.display = "test"; }, "display: " + dir.file("e.png") + ": --display test needs an OpenColorIO config (--ocio-config FILE or $OCIO)"},
    };
    for (const Bad& b : bad) {
        OutputOptions e = o;
        b.set(e);
        INFO(b.message);
        CHECK_THAT(error_of(dir.file("e.png"), img, e), Contains(b.message));
        CHECK_THROWS_AS(validate(e, dir.file("e.png")), ValidationError);
    }
    ::setenv("OCIO", dir.file("none.ocio").c_str(), 1);
    CHECK_THAT(error_of(dir.file("e.png"), img, OutputOptions{}), Contains("$OCIO=" + dir.file("none.ocio") + ": no such OpenColorIO config file"));
    write_image(dir.file("e.exr"), img); // an EXR takes no view: $OCIO does not matter
    ::unsetenv("OCIO");
}

TEST_CASE("OpenColorIO: clshade's view output matches ocioconvert's on the same pixels", "[outputs][display][ocio][unit]") {
    NoOcioEnv no_env;
    test::TempDir dir;
    const std::string config = kConfig;
    Image img(16, 4);
    for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i) img.rgb[i] = float(i % 48) / 40.0f + (i % 3) * 0.01f;
    write_image(dir.file("in.exr"), img);
    OutputOptions o;
    o.ocio_config = config;
    o.look = "double";
    o.bits = 16;
    write_image(dir.file("clshade.tif"), img, o);
    int nch = 0;
    const std::vector<float> ours = floats(dir.file("clshade.tif"), nch);
    REQUIRE(nch == 3);
    // By hand: 2 v through x^(1/2.2), at 16 bits.
    for (std::size_t i = 0; i < ours.size(); ++i)
        CHECK(ours[i] == Approx(std::pow(std::min(2.0 * img.rgb[i], 1.0), 1 / 2.2)).margin(1.0 / 65535));
    if (std::system("command -v ocioconvert > /dev/null 2>&1") != 0) {
        WARN("ocioconvert is not installed (opencolorio-tools): the comparison with it is skipped");
        return;
    }
    // ocioconvert applies the view's own looks: a view of no look, the same transform.
    o.look.clear();
    write_image(dir.file("clshade.tif"), img, o);
    const std::vector<float> plain = floats(dir.file("clshade.tif"), nch);
    const std::string cmd = "OCIO=" + q(config) + " ocioconvert --view " + q(dir.file("in.exr")) + " linear " +
                            q(dir.file("ocio.tif")) + " test gamma > " + q(dir.file("log")) + " 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const std::vector<float> theirs = floats(dir.file("ocio.tif"), nch);
    REQUIRE(theirs.size() == plain.size());
    double worst = 0;
    for (std::size_t i = 0; i < plain.size(); ++i)
        worst = std::max(worst, std::fabs(double(plain[i]) - std::clamp(double(theirs[i]), 0.0, 1.0)));
    CHECK(worst <= 0.5 / 65535 + 1e-6); // ours rounded to 16 bits, theirs float
}

TEST_CASE("the CLI: --display/--view/--look/--bits/--quality, errors before shading (exit 2)", "[outputs][display][cli]") {
    test::TempDir dir;
    const std::string config = kConfig;
    test::write_file(dir.file("scene.json"), R"({"eye": [0, 0, 3], "lights": [{"type": "point", "position": [2, 2, 2],
      "color": [6, 6, 6]}], "materials": [{"preset": "plastic", "color": [0.8, 0.5, 0.3], "shininess": 20}]})");
    write_gbuffer_exr(dir.file("g.exr"), test::sphere_gbuffer(24, 16));
    const std::string base = "shade -q --scene " + q(dir.file("scene.json")) + " " + q(dir.file("g.exr")) + " -o ";
    const std::string env = "unset OCIO;";
    struct Bad {
        std::string args, message;
    };
    const std::vector<Bad> bad = {
        {q(dir.file("b1.png")) + " --ocio-config " + q(config) + " --display sRGB", "--display: unknown display 'sRGB'"},
        {q(dir.file("b2.png")) + " --ocio-config " + q(config) + " --view Filmic", "--view: unknown view 'Filmic' of display 'test'"},
        {q(dir.file("b3.png")) + " --ocio-config " + q(config) + " --look bright", "--look: unknown look 'bright'"},
        {q(dir.file("b4.png")) + " --ocio-config " + q(config) + " --input-space ACES", "--input-space: unknown colour space 'ACES'"},
        {q(dir.file("b5.png")) + " --ocio-config " + q(dir.file("nope.ocio")), "--ocio-config " + dir.file("nope.ocio") + ": no such OpenColorIO config file"},
        {q(dir.file("b6.exr")) + " --display test", "--display test applies to display outputs only"},
        {q(dir.file("b7.png")) + " --quality 80", "--quality applies to .jpg"},
        {q(dir.file("b8.jpg")) + " --bits 16", "--bits 16: a jpeg output takes 8 bits"},
        {q(dir.file("b9.png")) + " --compression lzw", "--compression: unknown OpenEXR compression 'lzw'"},
        {q(dir.file("b10.xyz")), "unsupported output format \".xyz\" (use .exr for linear float RGB, or a display format: .png, .tif"},
    };
    for (const Bad& b : bad) {
        INFO(b.args);
        const test::Result e = test::run(dir, base + b.args, 240, env);
        CHECK(e.code == 2);
        CHECK_THAT(e.err, Contains(b.message));
    }
    for (const char* f : {"b1.png", "b2.png", "b3.png", "b4.png", "b5.png", "b6.exr", "b7.png", "b8.jpg", "b9.png"})
        CHECK_FALSE(std::filesystem::exists(dir.file(f)));
    // The view output is the library's of the same image (the EXR of the same run).
    test::Result r = test::run(dir, base + q(dir.file("v.tif")) + " --ocio-config " + q(config) + " --look double --bits 16", 240, env);
    REQUIRE(r.code == 0);
    r = test::run(dir, base + q(dir.file("v.exr")), 240, env);
    REQUIRE(r.code == 0);
    OutputOptions o;
    o.ocio_config = config;
    o.look = "double";
    o.bits = 16;
    const Image linear = read_image(dir.file("v.exr"));
    write_image(dir.file("lib.tif"), linear, o);
    CHECK(codes(dir.file("v.tif"), 0, TypeDesc::UINT16) == codes(dir.file("lib.tif"), 0, TypeDesc::UINT16));
    // Without any OpenColorIO option or $OCIO: the fixed sRGB curve, as before.
    r = test::run(dir, base + q(dir.file("plain.png")), 240, env);
    REQUIRE(r.code == 0);
    write_image(dir.file("lib.png"), linear);
    CHECK(test::read_file(dir.file("plain.png")) == test::read_file(dir.file("lib.png")));
    // --format for a directory output takes the other extensions.
    r = test::run(dir, base + q(dir.file("out/")) + " --format jpg --quality 90", 240, env);
    REQUIRE(r.code == 0);
    CHECK(std::filesystem::exists(dir.file("out/g.jpg")));
}
