// G-buffer files at the edges the red team found: a colour pass holding negatives (a
// lossy codec's rounding) is a bad pixel of that channel (named, and --lenient shades
// it as background), and a channel the G-buffer reads that two parts both hold is an
// error naming it, not the first part's taken silently.
#include <catch2/catch.hpp>

#include <clshade/error.hpp>
#include <clshade/io.hpp>

#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "io_test_util.hpp"

using namespace clshade;
using Catch::Matchers::Contains;
using OIIO::TypeDesc;

namespace {

/// One float part: these channels, each a function of the pixel index.
struct Part {
    std::string name; ///< the part's name (multi-part files)
    std::vector<std::string> channels;
    float (*value)(const std::string& channel, std::size_t i);
};

float plain(const std::string& c, std::size_t) {
    if (c.find("Normal.Z") != std::string::npos || c.find("Combined.A") != std::string::npos) return 1.0f;
    if (c.find("DiffCol") != std::string::npos) return 0.5f;
    return 0.0f;
}

void write_parts(const std::string& path, int w, int h, const std::vector<Part>& parts) {
    std::vector<OIIO::ImageSpec> specs;
    for (const Part& p : parts) {
        OIIO::ImageSpec spec(w, h, int(p.channels.size()), TypeDesc::FLOAT);
        spec.channelnames = p.channels;
        spec.alpha_channel = -1;
        if (parts.size() > 1) spec.attribute("oiio:subimagename", p.name);
        specs.push_back(spec);
    }
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, int(specs.size()), specs.data()));
    for (std::size_t k = 0; k < parts.size(); ++k) {
        if (k > 0) REQUIRE(out->open(path, specs[k], OIIO::ImageOutput::AppendSubimage));
        const std::size_t n = std::size_t(w) * h, nc = parts[k].channels.size();
        std::vector<float> data(n * nc);
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < nc; ++c) data[i * nc + c] = parts[k].value(parts[k].channels[c], i);
        REQUIRE(out->write_image(TypeDesc::FLOAT, data.data()));
    }
    REQUIRE(out->close());
}

const std::vector<std::string> kBlender = {
    "ViewLayer.Combined.A", "ViewLayer.DiffCol.R", "ViewLayer.DiffCol.G", "ViewLayer.DiffCol.B",
    "ViewLayer.Normal.X",   "ViewLayer.Normal.Y",  "ViewLayer.Normal.Z",  "ViewLayer.Position.X",
    "ViewLayer.Position.Y", "ViewLayer.Position.Z"};

} // namespace

TEST_CASE("red team: a negative colour pass value is a bad pixel of its channel", "[unit][gbuffer_io]") {
    test::TempDir dir;
    const std::string path = dir.file("b44.exr");
    // What B44 on half DiffCol gives near black: -1.06e-5 at one covered pixel.
    write_parts(path, 6, 4,
                {{"", kBlender, [](const std::string& c, std::size_t i) {
                      return c == "ViewLayer.DiffCol.G" && i == 9 ? -1.06e-5f : plain(c, i);
                  }}});
    try {
        (void)read_gbuffer_exr(path);
        FAIL("no error");
    } catch (const FileValidationError& e) {
        CHECK_THAT(std::string(e.what()), Contains("ViewLayer.DiffCol.G") && Contains("negative") &&
                                              Contains("at pixel (3, 1)"));
    }
    GBufferReadOptions lenient;
    lenient.lenient = true;
    GBufferReadReport report;
    const GBuffer g = read_gbuffer_exr(path, lenient, &report);
    CHECK(report.bad_pixels == 1);
    REQUIRE(report.issues.size() == 1);
    CHECK(report.issues[0].channel == "ViewLayer.DiffCol.G");
    CHECK(g.alpha[g.index(3, 1)] == 0.0f); // shaded as background
    // -0 is not negative.
    write_parts(path, 6, 4, {{"", kBlender, [](const std::string& c, std::size_t i) {
                                  return c == "ViewLayer.DiffCol.G" && i == 9 ? -0.0f : plain(c, i);
                              }}});
    CHECK_NOTHROW(read_gbuffer_exr(path));
}

TEST_CASE("red team: a G-buffer channel held by two parts is an error naming it", "[unit][gbuffer_io]") {
    test::TempDir dir;
    const std::string path = dir.file("twice.exr");
    write_parts(path, 4, 3, {{"subimage00", kBlender, plain}, {"subimage01", kBlender, plain}});
    try {
        (void)read_gbuffer_exr(path);
        FAIL("no error");
    } catch (const FileValidationError& e) {
        CHECK_THAT(std::string(e.what()), Contains("ViewLayer.Position.X") && Contains("parts 0 and 1"));
    }
    // A channel the G-buffer does not read may be in both (it is kept as it is).
    write_parts(path, 4, 3,
                {{"a", kBlender, plain}, {"b", {"ViewLayer.Depth.Z"}, plain}, {"c", {"ViewLayer.Depth.Z"}, plain}});
    CHECK_NOTHROW(read_gbuffer_exr(path));
}
