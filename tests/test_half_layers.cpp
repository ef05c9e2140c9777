// Half split-output layers (LayerFormat::Half): handed from the kernel's buffer to the
// writer as halves, written to a half EXR bit for bit and to a float EXR as their
// exact floats; the grouped layout unpacked without conversion.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <clshade/clshade.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "engine/dispatch.hpp"
#include "engine/layers.hpp"
#include "io_test_util.hpp"

using namespace clshade;
using OIIO::TypeDesc;
using Catch::Matchers::Contains;

namespace {

/// A w x h half layer whose halves run through every kind: zeros, subnormals,
/// normals, the largest, Inf, and a NaN with a payload.
Layer half_layer(const std::string& name, int w, int h) {
    static const std::uint16_t kBits[] = {0x0000, 0x8000, 0x0001, 0x03ff, 0x0400, 0x3c00, 0x3555,
                                          0x7bff, 0xfbff, 0x7c00, 0xfc00, 0x7e01, 0x4248, 0x1234};
    Layer l;
    l.name = name;
    l.format = LayerFormat::Half;
    l.image.width = w;
    l.image.height = h;
    l.half_rgb.assign(3 * padded_pixels(std::size_t(w) * std::size_t(h)), 0);
    for (std::size_t i = 0; i < 3 * l.image.pixel_count(); ++i) l.half_rgb[i] = kBits[i % std::size(kBits)];
    return l;
}

/// Channel `name` of `path`'s first part, every pixel, as `type` (HALF: the stored bits).
template <class T>
std::vector<T> channel(const std::string& path, const std::string& name, TypeDesc type) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    const OIIO::ImageSpec spec = in->spec();
    const int c = spec.channelindex(name);
    REQUIRE(c >= 0);
    std::vector<T> v(std::size_t(spec.width) * std::size_t(spec.height));
    REQUIRE(in->read_image(0, 0, c, c + 1, type, v.data()));
    return v;
}

} // namespace

TEST_CASE("a half layer is written to a half EXR bit for bit, to a float EXR as its exact floats",
          "[outputs][half][unit]") {
    test::TempDir dir;
    const int w = 7, h = 5;
    Image img(w, h);
    for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i) img.rgb[i] = float(i) / 8.0f;
    OutputOptions o;
    o.layers = {half_layer("diffuse", w, h)};
    const Layer& l = o.layers[0];
    CHECK(l.is_half());
    CHECK(std::string(to_string(l.format)) == "half");
    for (bool as_half : {true, false}) {
        o.half = as_half;
        const std::string path = dir.file(as_half ? "h.exr" : "f.exr");
        write_image(path, img, o);
        for (int c = 0; c < 3; ++c) {
            const std::string name = std::string("Relit_diffuse.") + "RGB"[c];
            INFO(path << " " << name);
            std::size_t bad = 0;
            if (as_half) {
                const std::vector<std::uint16_t> got = channel<std::uint16_t>(path, name, TypeDesc::HALF);
                for (std::size_t i = 0; i < got.size(); ++i) bad += got[i] != l.half_rgb[3 * i + std::size_t(c)];
            } else {
                const std::vector<float> got = channel<float>(path, name, TypeDesc::FLOAT);
                for (std::size_t i = 0; i < got.size(); ++i) {
                    Imath::half want;
                    want.setBits(l.half_rgb[3 * i + std::size_t(c)]);
                    const float f = float(want);
                    bad += std::isnan(f) ? !std::isnan(got[i]) : std::memcmp(&f, &got[i], 4) != 0;
                    bad += std::isnan(f) != std::isnan(l.value(i, c)) || (!std::isnan(f) && l.value(i, c) != f);
                }
            }
            CHECK(bad == 0);
        }
    }
    // float_image(): the same values as float, with the layer's windows.
    o.layers[0].image.origin_x = 2;
    const Image f = o.layers[0].float_image();
    REQUIRE(f.rgb.size() >= 3 * f.pixel_count());
    CHECK(f.origin_x == 2);
    CHECK(f.rgb[5] == o.layers[0].value(1, 2));
    // Too few halves for its size: the layer is named.
    o.layers[0].half_rgb.resize(10);
    CHECK_THROWS_WITH(write_image(dir.file("bad.exr"), img, o), Contains("layers[0]"));
    CHECK_FALSE(std::filesystem::exists(dir.file("bad.exr")));
}

TEST_CASE("grouped half layers unpack to interleaved halves, bits unchanged", "[units][aov][half][unit]") {
    // 3 layers of 40 pixels (3 groups of 16, padded), a region of `stride` each, group
    // after group (dispatch.hpp's layout).
    constexpr std::size_t g = detail::kGroup, layers = 3;
    const std::size_t pixels = 40, padded = padded_pixels(pixels), samples = 3 * padded;
    const std::size_t stride = detail::aov_layer_stride(pixels, true);
    std::vector<std::uint16_t> buffer(layers * stride, 0);
    auto bits = [](std::size_t k, std::size_t p, std::size_t c) { return std::uint16_t(k * 4096 + p * 3 + c); };
    for (std::size_t k = 0; k < layers; ++k)
        for (std::size_t p = 0; p < padded; ++p)
            for (std::size_t c = 0; c < 3; ++c) buffer[k * stride + (p / g) * 3 * g + c * g + p % g] = bits(k, p, c);
    for (std::size_t k = 0; k < layers; ++k) {
        std::vector<std::uint16_t> out(samples, 0xffff);
        detail::unpack_grouped_halves(buffer.data(), stride, k, out.data(), samples);
        std::size_t bad = 0;
        for (std::size_t p = 0; p < padded; ++p)
            for (std::size_t c = 0; c < 3; ++c) bad += out[3 * p + c] != bits(k, p, c);
        INFO("layer " << k);
        CHECK(bad == 0);
    }
}
