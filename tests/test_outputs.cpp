// Output files read back with OpenImageIO: every codec in half and float, RGBA and
// both windows, PNG previews (straight alpha, exposure), kept input channels bit for
// bit with their header attributes and windows, multi-part in and out.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <clshade/clshade.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

#include "cli_test_util.hpp"
#include "io_test_util.hpp"

using namespace clshade;
using OIIO::TypeDesc;
using Catch::Matchers::Contains;

namespace {

/// A w x h image with values in [0, 4), alpha in [0, 1] (premultiplied), windows set.
Image test_image(int w, int h, bool alpha) {
    Image img(w, h);
    for (std::size_t i = 0; i < 3 * img.pixel_count(); ++i) img.rgb[i] = float((i * 37) % 101) / 25.0f;
    if (alpha) {
        img.alpha.assign(padded_pixels(img.pixel_count()), 0.0f);
        for (std::size_t i = 0; i < img.pixel_count(); ++i) {
            img.alpha[i] = float(i % 5) / 4.0f;
            for (int c = 0; c < 3; ++c) img.rgb[3 * i + std::size_t(c)] *= img.alpha[i];
        }
    }
    img.origin_x = -3;
    img.origin_y = 5;
    img.display = Window{-8, 0, w + 20, h + 12};
    return img;
}

struct ReadBack {
    std::vector<OIIO::ImageSpec> parts;
    std::vector<std::vector<float>> pixels; ///< per part, as float
};

ReadBack read_all(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    ReadBack r;
    for (int s = 0; in->seek_subimage(s, 0); ++s) {
        r.parts.push_back(in->spec());
        std::vector<float> px(std::size_t(in->spec().image_pixels()) * std::size_t(in->spec().nchannels));
        REQUIRE(in->read_image(s, 0, 0, in->spec().nchannels, TypeDesc::FLOAT, px.data()));
        r.pixels.push_back(std::move(px));
    }
    return r;
}

/// Bytes of one channel of a part, as stored (its own type).
std::vector<unsigned char> channel_bytes(const std::string& path, int part, const std::string& name) {
    auto in = OIIO::ImageInput::open(path);
    REQUIRE(in);
    REQUIRE(in->seek_subimage(part, 0));
    const OIIO::ImageSpec spec = in->spec();
    const int c = spec.channelindex(name);
    INFO(path << " part " << part << " channel " << name);
    REQUIRE(c >= 0);
    const TypeDesc t = spec.channelformat(c);
    std::vector<unsigned char> b(std::size_t(spec.image_pixels()) * t.size());
    REQUIRE(in->read_image(part, 0, c, c + 1, t, b.data()));
    return b;
}

/// A Blender-style multi-layer input: 20 channels (half, float and uint), header
/// attributes, a data window inside a larger display window.
std::string write_blender_like(const test::TempDir& dir, const std::string& name, int w, int h, bool two_parts) {
    const std::string path = dir.file(name);
    const std::vector<std::string> names = {
        "ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
        "ViewLayer.Depth.Z", "ViewLayer.Position.X", "ViewLayer.Position.Y", "ViewLayer.Position.Z",
        "ViewLayer.Normal.X", "ViewLayer.Normal.Y", "ViewLayer.Normal.Z", "ViewLayer.DiffCol.R",
        "ViewLayer.DiffCol.G", "ViewLayer.DiffCol.B", "ViewLayer.GlossCol.R", "ViewLayer.GlossCol.G",
        "ViewLayer.GlossCol.B", "ViewLayer.Emit.R", "ViewLayer.Emit.G", "ViewLayer.IndexMA.X"};
    OIIO::ImageSpec spec(w, h, int(names.size()), TypeDesc::HALF);
    spec.channelnames = names;
    std::vector<TypeDesc> formats(names.size(), TypeDesc::HALF);
    for (int c = 5; c < 11; ++c) formats[std::size_t(c)] = TypeDesc::FLOAT;
    formats.back() = TypeDesc::UINT32;
    spec.channelformats = formats;
    spec.x = 4, spec.y = -2, spec.full_x = 0, spec.full_y = -6, spec.full_width = w + 10, spec.full_height = h + 8;
    spec.attribute("compression", "piz");
    spec.attribute("renderer", "Blender 4.1");
    spec.attribute("frame", 101);
    const float m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.5f, -2, 7, 1};
    spec.attribute("worldToCamera", TypeDesc::TypeMatrix44, m);
    const std::size_t px = spec.pixel_bytes(true);
    std::vector<unsigned char> data(std::size_t(w) * std::size_t(h) * px);
    std::uint32_t seed = 12345;
    for (std::size_t i = 0; i < std::size_t(w) * std::size_t(h); ++i) {
        unsigned char* p = data.data() + i * px;
        for (std::size_t c = 0; c < names.size(); ++c) {
            seed = seed * 1664525u + 1013904223u;
            float v = float(seed >> 8) / float(1 << 24) * 3.0f - 1.0f;
            if (c >= 11 && c <= 16) v = std::fabs(v); // DiffCol, GlossCol: a colour is never negative
            if (formats[c] == TypeDesc::HALF) {
                const Imath::half hv(v);
                std::memcpy(p, &hv, 2);
                p += 2;
            } else if (formats[c] == TypeDesc::FLOAT) {
                std::memcpy(p, &v, 4);
                p += 4;
            } else {
                const std::uint32_t u = seed % 3;
                std::memcpy(p, &u, 4);
                p += 4;
            }
        }
    }
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    if (!two_parts) {
        REQUIRE(out->open(path, spec));
        REQUIRE(out->write_image(TypeDesc::UNKNOWN, data.data()));
    } else {
        OIIO::ImageSpec specs[2] = {spec, OIIO::ImageSpec(w, h, 3, TypeDesc::FLOAT)};
        specs[0].attribute("oiio:subimagename", "ViewLayer");
        specs[1].channelnames = {"Shadow.R", "Shadow.G", "Shadow.B"};
        specs[1].x = spec.x, specs[1].y = spec.y;
        specs[1].full_x = spec.full_x, specs[1].full_y = spec.full_y;
        specs[1].full_width = spec.full_width, specs[1].full_height = spec.full_height;
        specs[1].attribute("oiio:subimagename", "Extra");
        std::vector<float> extra(std::size_t(w) * std::size_t(h) * 3);
        for (std::size_t i = 0; i < extra.size(); ++i) extra[i] = float(i % 7) * 0.125f;
        REQUIRE(out->open(path, 2, specs));
        REQUIRE(out->write_image(TypeDesc::UNKNOWN, data.data()));
        REQUIRE(out->open(path, specs[1], OIIO::ImageOutput::AppendSubimage));
        REQUIRE(out->write_image(TypeDesc::FLOAT, extra.data()));
    }
    REQUIRE(out->close());
    return path;
}

} // namespace

TEST_CASE("every codec, half and float, RGBA with both windows, read back", "[outputs][unit]") {
    test::TempDir dir;
    const Image img = test_image(37, 21, true);
    for (Compression c : all_compressions())
        for (bool as_half : {false, true}) {
            OutputOptions o;
            o.compression = c;
            o.half = as_half;
            const std::string path = dir.file(std::string("c_") + to_string(c) + (as_half ? "_h" : "_f") + ".exr");
            write_image(path, img, o);
            const ReadBack r = read_all(path);
            REQUIRE(r.parts.size() == 1);
            const OIIO::ImageSpec& s = r.parts[0];
            INFO(path);
            CHECK(s.get_string_attribute("compression") == to_string(c));
            REQUIRE(s.nchannels == 4);
            CHECK(s.channelnames == std::vector<std::string>{"R", "G", "B", "A"});
            CHECK(s.alpha_channel == 3);
            CHECK(s.format == (as_half ? TypeDesc::HALF : TypeDesc::FLOAT));
            CHECK((s.x == -3 && s.y == 5 && s.width == 37 && s.height == 21));
            CHECK((s.full_x == -8 && s.full_y == 0 && s.full_width == 57 && s.full_height == 33));
            const bool exact = is_lossless(c, as_half);
            double worst = 0, total = 0;
            for (std::size_t i = 0; i < img.pixel_count(); ++i)
                for (int ch = 0; ch < 4; ++ch) {
                    const float v = ch < 3 ? img.rgb[3 * i + std::size_t(ch)] : img.alpha[i];
                    const float want = as_half ? float(Imath::half(v)) : v;
                    const float got = r.pixels[0][4 * i + std::size_t(ch)];
                    if (exact) REQUIRE(got == want);
                    REQUIRE(std::isfinite(got));
                    worst = std::max(worst, double(std::fabs(got - want)));
                    total += double(std::fabs(got - want));
                }
            CHECK(worst == (exact ? 0.0 : worst));
            // Lossy codecs: close on average over values up to 4 (b44 packs 4 x 4 blocks
            // of this noise-like pattern into 14 bytes, dwa quantises in frequency).
            const bool b44 = c == Compression::B44 || c == Compression::B44a;
            CHECK(total / double(4 * img.pixel_count()) <= (b44 ? 0.15 : 0.05));
        }
}

TEST_CASE("layers are written beside R,G,B; PNG and bad names are errors", "[outputs][unit]") {
    test::TempDir dir;
    const Image img = test_image(9, 7, false);
    OutputOptions o;
    o.layer_model = LayerModel::Flat;
    o.layers = {{"diffuse", test_image(9, 7, false)}, {"light.key", test_image(9, 7, false)}};
    o.layers[1].image.rgb[5] = 42.0f;
    write_image(dir.file("l.exr"), img, o);
    const ReadBack r = read_all(dir.file("l.exr"));
    REQUIRE(r.parts[0].nchannels == 9);
    const int k = r.parts[0].channelindex("light.key.B");
    REQUIRE(k >= 0);
    CHECK(r.pixels[0][std::size_t(9 + k)] == 42.0f); // pixel 1, channel B of layer light.key
    // The default model: passes beside R G B (Blender: the unnamed layer's Combined).
    o.layer_model.reset();
    write_image(dir.file("v.exr"), img, o);
    const ReadBack v = read_all(dir.file("v.exr"));
    CHECK(v.parts[0].channelnames == std::vector<std::string>{"R", "G", "B", "Relit_diffuse.R", "Relit_diffuse.G",
                                                              "Relit_diffuse.B", "Relit_key.R", "Relit_key.G",
                                                              "Relit_key.B"});
    CHECK(v.pixels[0][std::size_t(9 + v.parts[0].channelindex("Relit_key.B"))] == 42.0f);
    CHECK_THROWS_WITH(write_image(dir.file("l.png"), img, o), Contains("layers and kept channels need .exr"));
    CHECK_THROWS_WITH(parse_compression("lzw"),
                      "compression: unknown OpenEXR compression 'lzw' (expected one of none, rle, zips, zip, piz, "
                      "pxr24, b44, b44a, dwaa, dwab)");
    o.layers[1].image = Image(3, 3);
    CHECK_THROWS_WITH(write_image(dir.file("m.exr"), img, o), Contains("layers[1]: layer 'light.key' is 3 x 3"));
    CHECK_FALSE(std::filesystem::exists(dir.file("m.exr")));
}

TEST_CASE("PNG previews: straight alpha over the display window, exposure", "[outputs][unit]") {
    test::TempDir dir;
    Image img(2, 1);
    img.alpha = AlignedVector<float>(padded_pixels(2), 0.0f);
    img.rgb[0] = img.rgb[1] = img.rgb[2] = 0.25f; // premultiplied by alpha 0.5: colour 0.5
    img.alpha[0] = 0.5f;
    img.rgb[3] = 0.1f; // alpha 0: transparent, whatever rgb says
    img.origin_x = 1;
    img.display = Window{0, 0, 4, 2};
    write_image(dir.file("a.png"), img);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1); // the bytes as stored
    auto in = OIIO::ImageInput::open(dir.file("a.png"), &config);
    REQUIRE(in);
    REQUIRE(in->spec().nchannels == 4);
    REQUIRE((in->spec().width == 4 && in->spec().height == 2));
    std::vector<std::uint8_t> px(4 * 2 * 4);
    REQUIRE(in->read_image(0, 0, 0, 4, TypeDesc::UINT8, px.data()));
    const std::uint8_t* p1 = &px[4 * 1]; // frame pixel (1, 0) = data pixel (0, 0)
    CHECK(int(p1[0]) == int(srgb_encode8(0.5f)));
    CHECK(int(p1[3]) == 128);
    CHECK(int(px[4 * 2 + 3]) == 0);  // alpha 0
    CHECK(int(px[0 * 4 + 3]) == 0);  // outside the data window: transparent
    CHECK(int(px[4 * 5 + 3]) == 0);
    in->close();

    Image rgb(1, 1);
    rgb.rgb[0] = rgb.rgb[1] = rgb.rgb[2] = 0.2f;
    OutputOptions o;
    o.exposure = 1.0;
    write_image(dir.file("e.png"), rgb, o);
    int w = 0, h = 0;
    const std::vector<std::uint8_t> e = read_image8(dir.file("e.png"), w, h);
    CHECK(int(e[0]) == int(srgb_encode8(0.4f)));
}

TEST_CASE("kept channels: bit-identical, header attributes and windows kept; multi-part", "[outputs][unit]") {
    test::TempDir dir;
    const int w = 23, h = 13;
    for (bool two_parts : {true, false}) {
        const std::string in = write_blender_like(dir, two_parts ? "mp.exr" : "sp.exr", w, h, two_parts);
        const auto kept = read_input_channels(in);
        CHECK(kept->parts() == (two_parts ? 2 : 1));
        Image img = test_image(w, h, true);
        for (Compression c : {Compression::None, Compression::Zip, Compression::Piz, Compression::Rle,
                              Compression::Zips, Compression::Dwaa})
            for (bool as_half : {false, true}) {
                OutputOptions o;
                o.keep = kept;
                o.half = as_half;
                o.compression = c;
                o.layers = {{"diffuse", test_image(w, h, false)}};
                const std::string out = dir.file(std::string("k") + (two_parts ? "m_" : "s_") + to_string(c) +
                                                 (as_half ? "h" : "f") + ".exr");
                write_image(out, img, o);
                INFO(out);
                const ReadBack r = read_all(out);
                REQUIRE(int(r.parts.size()) == (two_parts ? 3 : c == Compression::Dwaa ? 2 : 1));
                const OIIO::ImageSpec& s0 = r.parts[0];
                CHECK(s0.get_string_attribute("renderer") == "Blender 4.1");
                CHECK(s0.get_int_attribute("frame") == 101);
                const OIIO::ParamValue* m = s0.find_attribute("worldToCamera");
                REQUIRE(m);
                CHECK(static_cast<const float*>(m->data())[13] == -2.0f);
                CHECK((s0.x == 4 && s0.y == -2 && s0.width == w && s0.height == h));
                CHECK((s0.full_x == 0 && s0.full_y == -6 && s0.full_width == w + 10 && s0.full_height == h + 8));
                // Every input channel as it was, types included: with a lossy codec too
                // (the kept parts are then written with zip).
                for (const std::string& name : kept->channel_names()) {
                    const int part = name.rfind("Shadow", 0) == 0 ? 1 : 0;
                    INFO(name);
                    CHECK(channel_bytes(out, part, name) == channel_bytes(in, part, name));
                }
                // The result: in the same part (single-part, lossless) or a part of its
                // own, as passes of the input's view layer.
                const bool own_part = two_parts || c == Compression::Dwaa;
                const int rp = two_parts ? 2 : c == Compression::Dwaa ? 1 : 0;
                const OIIO::ImageSpec& sr = r.parts[std::size_t(rp)];
                if (own_part) {
                    CHECK(sr.get_string_attribute("oiio:subimagename") == "ViewLayer.Relit");
                    CHECK((sr.x == 4 && sr.y == -2 && sr.full_width == w + 10));
                    CHECK(sr.get_int_attribute("frame") == 101);
                    CHECK(sr.get_string_attribute("compression") == to_string(c));
                    CHECK(r.parts[0].get_string_attribute("compression") == (c == Compression::Dwaa ? "zip" : to_string(c)));
                } else {
                    CHECK(sr.nchannels == 20 + 4 + 3);
                }
                const int a = sr.channelindex("ViewLayer.Relit.A"), g = sr.channelindex("ViewLayer.Relit.G");
                REQUIRE((a >= 0 && g >= 0 && sr.channelindex("ViewLayer.Relit_diffuse.B") >= 0));
                CHECK(sr.channelformat(a) == (as_half ? TypeDesc::HALF : TypeDesc::FLOAT));
                if (is_lossless(c, as_half)) {
                    const std::size_t i = 17;
                    const float* px = &r.pixels[std::size_t(rp)][i * std::size_t(sr.nchannels)];
                    CHECK(px[a] == (as_half ? float(Imath::half(img.alpha[i])) : img.alpha[i]));
                    CHECK(px[g] == (as_half ? float(Imath::half(img.rgb[3 * i + 1])) : img.rgb[3 * i + 1]));
                }
            }
        OutputOptions o;
        o.keep = kept;
        CHECK_THROWS_WITH(write_image(dir.file("bad.exr"), Image(5, 5), o), Contains("but the data window of"));
    }
    CHECK_THROWS_WITH(read_input_channels(dir.file("none.exr")), Contains("none.exr: no such file"));
}

TEST_CASE("one decode: read_gbuffer_exr keeping the channels gives read_input_channels' and the same G-buffer",
          "[outputs][gbuffer_io][unit]") {
    test::TempDir dir;
    const int w = 23, h = 300; // more than one strip of rows (64 rows, whole chunks)
    for (bool two_parts : {false, true}) {
        INFO((two_parts ? "two parts" : "one part"));
        const std::string in = write_blender_like(dir, two_parts ? "mp.exr" : "sp.exr", w, h, two_parts);
        GBufferReadReport plain_rep, kept_rep;
        const GBuffer plain = read_gbuffer_exr(in, {}, &plain_rep);
        std::shared_ptr<const InputChannels> kept;
        std::size_t announced = 0;
        int strips = 0;
        GBufferReadOptions o;
        o.before_allocate = [&](int, int, std::size_t bytes) { announced = bytes; };
        o.between_strips = [&] { ++strips; };
        const GBuffer g = read_gbuffer_exr(in, o, &kept_rep, &kept);
        REQUIRE(kept);
        CHECK(strips == (two_parts ? 10 : 5)); // each part once per strip: 5 strips of 64 rows
        CHECK(announced > gbuffer_bytes(w, h, true, false, 7));
        // The G-buffer: bit for bit the one read without keeping.
        REQUIRE(g.has_alpha());
        REQUIRE(g.has_kd());
        REQUIRE(g.has_ks());
        CHECK((g.origin_x == plain.origin_x && g.origin_y == plain.origin_y && g.display == plain.display));
        auto same = [&](const AlignedVector<float>& a, const AlignedVector<float>& b) {
            return std::memcmp(a.data(), b.data(), g.pixel_count() * sizeof(float)) == 0;
        };
        CHECK(same(g.px, plain.px));
        CHECK(same(g.py, plain.py));
        CHECK(same(g.pz, plain.pz));
        CHECK(same(g.nx, plain.nx));
        CHECK(same(g.ny, plain.ny));
        CHECK(same(g.nz, plain.nz));
        CHECK(same(g.alpha, plain.alpha));
        CHECK(same(g.kd_r, plain.kd_r));
        CHECK(same(g.ks_b, plain.ks_b));
        CHECK(std::memcmp(g.material.data(), plain.material.data(), g.pixel_count() * 4) == 0);
        CHECK(kept_rep.taken.size() == plain_rep.taken.size());
        // The channels kept: those read_input_channels gives, as stored.
        const auto alone = read_input_channels(in);
        CHECK(kept->channel_names() == alone->channel_names());
        CHECK(kept->parts() == alone->parts());
        CHECK(kept->data_window() == alone->data_window());
        CHECK(kept->display_window() == alone->display_window());
        Image img = test_image(w, h, true);
        OutputOptions oa, ob;
        oa.compression = ob.compression = Compression::None;
        oa.keep = kept;
        ob.keep = alone;
        write_image(dir.file("a.exr"), img, oa);
        write_image(dir.file("b.exr"), img, ob);
        for (const std::string& name : alone->channel_names()) {
            INFO(name);
            const int part = name.rfind("Shadow", 0) == 0 ? 1 : 0;
            CHECK(channel_bytes(dir.file("a.exr"), part, name) == channel_bytes(in, part, name));
            CHECK(channel_bytes(dir.file("a.exr"), part, name) == channel_bytes(dir.file("b.exr"), part, name));
        }
    }
}

namespace {

/// Channel names of every part of `path`, part by part.
std::vector<std::vector<std::string>> part_channels(const std::string& path) {
    std::vector<std::vector<std::string>> v;
    for (const OIIO::ImageSpec& s : read_all(path).parts) v.push_back(s.channelnames);
    return v;
}

bool has(const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); }

} // namespace

TEST_CASE("layer models: the result and split outputs as passes of the input's view layer, or flat",
          "[outputs][layers][unit]") {
    test::TempDir dir;
    const int w = 23, h = 13;
    const std::vector<std::string> aovs = {"diffuse", "light.key"};
    // The names, without writing: kept (view layer given, or found in the input) and not.
    OutputOptions o;
    CHECK(output_channel_names(o, true, aovs) ==
          std::vector<std::string>{"R", "G", "B", "A", "Relit_diffuse.R", "Relit_diffuse.G", "Relit_diffuse.B",
                                   "Relit_key.R", "Relit_key.G", "Relit_key.B"});
    o.layer_model = LayerModel::Flat;
    CHECK(output_channel_names(o, false, aovs) == std::vector<std::string>{"R", "G", "B", "diffuse.R", "diffuse.G",
                                                                           "diffuse.B", "light.key.R", "light.key.G",
                                                                           "light.key.B"});
    for (bool two_parts : {false, true}) {
        INFO((two_parts ? "two parts" : "one part"));
        const std::string in = write_blender_like(dir, two_parts ? "mp.exr" : "sp.exr", w, h, two_parts);
        const Image img = test_image(w, h, true);
        OutputOptions k;
        k.keep = read_input_channels(in); // the view layer: the one holding Position
        k.layers = {{"diffuse", test_image(w, h, false)}, {"light.key", test_image(w, h, false)}};
        CHECK(output_channel_names(k, true, aovs) ==
              std::vector<std::string>{"ViewLayer.Relit.R", "ViewLayer.Relit.G", "ViewLayer.Relit.B",
                                       "ViewLayer.Relit.A", "ViewLayer.Relit_diffuse.R", "ViewLayer.Relit_diffuse.G",
                                       "ViewLayer.Relit_diffuse.B", "ViewLayer.Relit_key.R", "ViewLayer.Relit_key.G",
                                       "ViewLayer.Relit_key.B"});
        write_image(dir.file("vl.exr"), img, k);
        const auto parts = part_channels(dir.file("vl.exr"));
        REQUIRE(parts.size() == (two_parts ? 3u : 1u));
        const std::vector<std::string>& result = parts.back();
        for (const char* c : {"ViewLayer.Relit.R", "ViewLayer.Relit.A", "ViewLayer.Relit_diffuse.G", "ViewLayer.Relit_key.B"})
            CHECK(has(result, c));
        CHECK_FALSE(has(result, "relit.R"));
        if (two_parts) CHECK(read_all(dir.file("vl.exr")).parts[2].get_string_attribute("oiio:subimagename") ==
                             "ViewLayer.Relit");
        // A view layer named by the caller (the reader's report), and a result name.
        k.view_layer = "";
        k.layer_name = "Lit";
        write_image(dir.file("named.exr"), img, k);
        CHECK(has(part_channels(dir.file("named.exr")).back(), "Lit_key.R"));
        CHECK(has(part_channels(dir.file("named.exr")).back(), "Lit.A"));
        // Flat: the layers of their own, as before.
        k.view_layer.reset();
        k.layer_name.clear();
        k.layer_model = LayerModel::Flat;
        write_image(dir.file("flat.exr"), img, k);
        for (const char* c : {"relit.R", "relit.A", "diffuse.G", "light.key.B"})
            CHECK(has(part_channels(dir.file("flat.exr")).back(), c));
    }
    // Two names that would be one pass, and a pass name Blender would drop: errors that
    // name the field, nothing written.
    OutputOptions bad;
    CHECK_THROWS_WITH(validate(bad, dir.file("x.exr"), {"diffuse", "light.diffuse"}, false),
                      Contains("layers[1]: ") && Contains("both be written as layer Relit_diffuse"));
    bad.layer_name = std::string(60, 'a');
    CHECK_THROWS_WITH(validate(bad, dir.file("x.exr"), {"light.key"}, false),
                      Contains("layers[0]: ") && Contains("Blender drops a pass name longer than 63"));
    bad.layer_name = "a.b";
    CHECK_THROWS_WITH(validate(bad, dir.file("x.exr"), {}, true), Contains("layer_name: 'a.b' must be 1 to 63"));
    CHECK_THROWS_WITH(parse_layer_model("nuke"), Contains("expected view-layer or flat"));
}

TEST_CASE("the input's header attributes are kept in every EXR output", "[outputs][layers][unit]") {
    test::TempDir dir;
    const int w = 23, h = 13;
    for (bool two_parts : {false, true}) {
        INFO((two_parts ? "two parts" : "one part"));
        const std::string in = write_blender_like(dir, two_parts ? "mp.exr" : "sp.exr", w, h, two_parts);
        GBufferReadReport rep;
        read_gbuffer_exr(in, {}, &rep);
        REQUIRE(rep.header);
        const std::vector<std::string> names = rep.header->names();
        CHECK(has(names, "frame"));
        CHECK(has(names, "worldToCamera"));
        CHECK_FALSE(has(names, "compression")); // the output's own
        CHECK_FALSE(has(names, "oiio:subimages"));
        CHECK(rep.layer == "ViewLayer");
        OutputOptions o;
        o.header = rep.header;
        o.compression = Compression::Piz;
        o.layers = {{"diffuse", test_image(w, h, false)}};
        for (const char* out : {"plain.exr", "half.exr"}) {
            o.half = std::string(out) == "half.exr";
            write_image(dir.file(out), test_image(w, h, true), o);
            const ReadBack r = read_all(dir.file(out));
            REQUIRE(r.parts.size() == 1);
            const OIIO::ImageSpec& s = r.parts[0];
            CHECK(s.get_string_attribute("renderer") == "Blender 4.1");
            CHECK(s.get_int_attribute("frame") == 101);
            const OIIO::ParamValue* m = s.find_attribute("worldToCamera");
            REQUIRE(m);
            CHECK(static_cast<const float*>(m->data())[14] == 7.0f);
            CHECK(s.get_string_attribute("compression") == "piz");
            CHECK((s.x == -3 && s.y == 5 && s.width == w)); // the image's windows, not the input's
            CHECK(s.channelnames[3] == "A");
        }
        // read_input_header gives the same attributes.
        CHECK(read_input_header(in)->names() == names);
    }
    CHECK_THROWS_WITH(read_input_header(dir.file("sp.exr"), 3), Contains("no part 3"));
}

TEST_CASE("kept data passes are not re-encoded lossily unless asked", "[outputs][layers][unit]") {
    test::TempDir dir;
    const int w = 40, h = 36;
    const std::string in = write_blender_like(dir, "sp.exr", w, h, false);
    const auto kept = read_input_channels(in);
    const Image img = test_image(w, h, true);
    for (Compression c : {Compression::Dwaa, Compression::Dwab, Compression::B44, Compression::B44a,
                          Compression::Pxr24}) {
        INFO(to_string(c));
        OutputOptions o;
        o.keep = kept;
        o.compression = c;
        o.layers = {{"diffuse", test_image(w, h, false)}};
        write_image(dir.file("k.exr"), img, o);
        const ReadBack r = read_all(dir.file("k.exr"));
        // The kept channels: a zip part of their own, bit for bit (Position.Y is what
        // DWAA quantises even in float); the result: the codec asked for.
        REQUIRE(r.parts.size() == 2);
        CHECK(r.parts[0].get_string_attribute("compression") == "zip");
        CHECK(r.parts[0].get_string_attribute("oiio:subimagename") == "ViewLayer");
        CHECK(r.parts[0].get_int_attribute("frame") == 101);
        CHECK(r.parts[1].get_string_attribute("compression") == to_string(c));
        CHECK(r.parts[1].get_int_attribute("frame") == 101);
        CHECK(r.parts[1].channelnames[0] == "ViewLayer.Relit.R");
        for (const std::string& name : kept->channel_names()) {
            INFO(name);
            CHECK(channel_bytes(dir.file("k.exr"), 0, name) == channel_bytes(in, 0, name));
        }
    }
    // Asked for (--lossy-data): one part, every channel through DWAA: Position.Y changes.
    OutputOptions o;
    o.keep = kept;
    o.compression = Compression::Dwaa;
    o.lossy_data = true;
    write_image(dir.file("lossy.exr"), img, o);
    REQUIRE(read_all(dir.file("lossy.exr")).parts.size() == 1);
    CHECK(channel_bytes(dir.file("lossy.exr"), 0, "ViewLayer.Position.Y") != channel_bytes(in, 0, "ViewLayer.Position.Y"));
    CHECK(channel_bytes(dir.file("lossy.exr"), 0, "ViewLayer.Position.X") == channel_bytes(in, 0, "ViewLayer.Position.X"));
    // A lossless codec: one part, as before.
    o.lossy_data = false;
    o.compression = Compression::Zip;
    write_image(dir.file("zip.exr"), img, o);
    CHECK(read_all(dir.file("zip.exr")).parts.size() == 1);
    o.keep.reset();
    o.lossy_data = true;
    CHECK_THROWS_WITH(write_image(dir.file("no.exr"), img, o), Contains("--lossy-data needs --keep-channels"));
}

TEST_CASE("options that apply to the other format are errors; a used layer name is an error (issue 28 items 12, 19)",
          "[outputs][layers][unit]") {
    test::TempDir dir;
    const Image img = test_image(5, 4, false);
    const std::string png = dir.file("x.png"), exr = dir.file("x.exr");
    auto with = [](auto set) {
        OutputOptions o;
        set(o);
        return o;
    };
    CHECK_THROWS_WITH(write_image(png, img, with([](OutputOptions& o) { o.compression = Compression::Zip; })),
                      Contains("compression: ") && Contains("--compression needs an .exr output"));
    CHECK_THROWS_WITH(write_image(png, img, with([](OutputOptions& o) { o.half = true; })), Contains("half: "));
    CHECK_THROWS_WITH(write_image(png, img, with([](OutputOptions& o) { o.layer_model = LayerModel::Flat; })),
                      Contains("layer_model: "));
    CHECK_THROWS_WITH(write_image(png, img, with([](OutputOptions& o) { o.layer_name = "Lit"; })),
                      Contains("layer_name: "));
    CHECK_THROWS_WITH(write_image(exr, img, with([](OutputOptions& o) { o.exposure = 1; })),
                      Contains("exposure: ") && Contains("--exposure applies to .png outputs only"));
    CHECK_THROWS_WITH(write_image(png, img, with([](OutputOptions& o) { o.exposure = 100; })),
                      Contains("exposure: must be a number of stops in [-64, 64], got 100"));
    CHECK_THROWS_WITH(write_image(exr, img, with([](OutputOptions& o) { o.layer_name = "Lit"; })),
                      Contains("--layer-name 'Lit' names nothing"));
    CHECK_FALSE(std::filesystem::exists(png));
    CHECK_FALSE(std::filesystem::exists(exr));
    // Each where it belongs.
    write_image(png, img, with([](OutputOptions& o) { o.exposure = 1; }));
    write_image(exr, img, with([](OutputOptions& o) { o.compression = Compression::Piz; }));

    // Item 12: `--layer-name P` beside P.X P.Y P.Z would merge the result into the position.
    const std::string g = dir.file("g.exr");
    GBuffer gb(5, 4);
    write_gbuffer_exr(g, gb);
    for (LayerModel m : {LayerModel::Flat, LayerModel::ViewLayer}) {
        const std::string k = dir.file(std::string("k_") + to_string(m) + ".exr");
        OutputOptions o;
        o.keep = read_input_channels(g);
        o.layer_model = m;
        o.layer_name = "P";
        CHECK_THROWS_WITH(write_image(k, img, o),
                          Contains("layer_name: ") && Contains("would be written as layer P, which") &&
                              Contains("(P.X, P.Y, P.Z)"));
        CHECK_THROWS_WITH(validate(o, k, {}, true), Contains("(P.X, P.Y, P.Z)"));
        CHECK_FALSE(std::filesystem::exists(k));
        o.layer_name = "N";
        o.layers = {{"diffuse", test_image(5, 4, false)}};
        CHECK_THROWS_WITH(write_image(k, img, o), Contains("(N.X, N.Y, N.Z)"));
        o.layer_name.clear();
        o.layers.clear();
        write_image(k, img, o);
    }
}

#ifdef CLSHADE_CLI_PATH

namespace {

const char* const kLayerScene = R"({
  "eye": [0, 0, 5],
  "lights": [
    {"type": "point", "name": "key", "position": [1, 2, 4], "color": [5, 5, 5]},
    {"type": "directional", "name": "diffuse", "direction": [0, 0, -1], "color": [0.3, 0.3, 0.3]}
  ],
  "materials": [{"ka": [0.1, 0.1, 0.1], "kd": [0.7, 0.6, 0.5], "ks": [0.3, 0.3, 0.3], "shininess": 20}]
})";

/// A small render as Blender writes it: one part, layer ViewLayer, a frame and a camera.
void write_view_layer_gbuffer(const std::string& path, int w, int h) {
    const std::vector<std::string> names = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B",
                                            "ViewLayer.Combined.A", "ViewLayer.Normal.X",   "ViewLayer.Normal.Y",
                                            "ViewLayer.Normal.Z",   "ViewLayer.Position.X", "ViewLayer.Position.Y",
                                            "ViewLayer.Position.Z"};
    OIIO::ImageSpec spec(w, h, int(names.size()), TypeDesc::FLOAT);
    spec.channelnames = names;
    spec.attribute("Camera", "Camera.001");
    spec.attribute("frame", 7);
    const float m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -5, 1};
    spec.attribute("worldToCamera", TypeDesc::TypeMatrix44, m);
    std::vector<float> px(std::size_t(w) * std::size_t(h) * names.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = &px[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * names.size()];
            p[0] = p[1] = p[2] = 0.5f, p[3] = 1;
            p[4] = 0, p[5] = 0.3f, p[6] = 1;
            p[7] = float(x) / float(w) - 0.5f, p[8] = 0.5f - float(y) / float(h), p[9] = 0;
        }
    auto out = OIIO::ImageOutput::create(path);
    REQUIRE(out);
    REQUIRE(out->open(path, spec));
    REQUIRE(out->write_image(TypeDesc::FLOAT, px.data()));
    REQUIRE(out->close());
}

} // namespace

TEST_CASE("shade: outputs in the view layer, header kept, lossless kept data, options checked before shading",
          "[cli][outputs][layers]") {
    using test::q;
    test::TempDir dir;
    test::write_file(dir.file("scene.json"), kLayerScene);
    const std::string in = dir.file("render_0007.exr");
    write_view_layer_gbuffer(in, 16, 12);
    const std::string base = "shade -q --scene " + q(dir.file("scene.json")) + " " + q(in) + " -o ";
    // Errors before anything is shaded (exit 2, no output, no frame line).
    struct Bad {
        std::string args, message;
    };
    const std::vector<Bad> bad = {
        // issue 28 item 23: a --layer-name that an --aov layer takes
        {q(dir.file("b1.exr")) + " --keep-channels --layer-model flat --layer-name diffuse --aov diffuse",
         "layer_name: " + dir.file("b1.exr") + ": split output 'diffuse' and the result (--layer-name diffuse) would "
                                               "both be written as layer diffuse"},
        // ... and a light whose pass another split output takes
        {q(dir.file("b2.exr")) + " --aov diffuse,lights", "would both be written as layer Relit_diffuse"},
        // item 19: an option of the other format
        {q(dir.file("b3.png")) + " --compression dwaa", "--compression needs an .exr output"},
        {q(dir.file("b4.exr")) + " --exposure 1", "--exposure applies to .png outputs only"},
        {q(dir.file("b5.png")) + " --layer-name Lit", "--layer-name needs an .exr output"},
        {q(dir.file("b6.exr")) + " --lossy-data --compression dwaa", "--lossy-data needs --keep-channels"},
        {q(dir.file("new/b8.png")) + " --half", "--half needs an .exr output"}, // no folder made either
    };
    for (const Bad& b : bad) {
        INFO(b.args);
        const test::Result e = test::run(dir, base + b.args);
        CHECK(e.code == 2);
        CHECK_THAT(e.err, Contains(b.message));
    }
    for (const char* f : {"b1.exr", "b2.exr", "b3.png", "b4.exr", "b5.png", "b6.exr", "new"})
        CHECK_FALSE(std::filesystem::exists(dir.file(f)));
    // item 12, through the CLI: the frame fails, nothing written.
    const test::Result e = test::run(dir, base + q(dir.file("b7.exr")) + " --keep-channels --layer-name Position");
    CHECK(e.code == 1);
    CHECK_THAT(e.err, Contains("which " + in + " has already (ViewLayer.Position.X, ViewLayer.Position.Y, "
                                               "ViewLayer.Position.Z)"));
    CHECK_FALSE(std::filesystem::exists(dir.file("b7.exr")));
    // The default: passes of ViewLayer beside the render's (Blender's Image node shows
    // them as sockets beside Combined), the header kept; DWAA for the result only.
    test::Result r = test::run(dir, base + q(dir.file("kept.exr")) + " --keep-channels --aov lights --aov-lights key "
                                           "--compression dwaa");
    INFO(r.err);
    REQUIRE(r.code == 0);
    const ReadBack k = read_all(dir.file("kept.exr"));
    REQUIRE(k.parts.size() == 2);
    CHECK(k.parts[1].channelnames == std::vector<std::string>{"ViewLayer.Relit.R", "ViewLayer.Relit.G",
                                                              "ViewLayer.Relit.B", "ViewLayer.Relit.A",
                                                              "ViewLayer.Relit_key.R", "ViewLayer.Relit_key.G",
                                                              "ViewLayer.Relit_key.B"});
    CHECK(channel_bytes(dir.file("kept.exr"), 0, "ViewLayer.Position.Y") == channel_bytes(in, 0, "ViewLayer.Position.Y"));
    // Without --keep-channels: R G B A and the passes beside them, and the header.
    r = test::run(dir, base + q(dir.file("plain.exr")) + " --aov diffuse,lights --aov-lights key");
    REQUIRE(r.code == 0);
    const ReadBack p = read_all(dir.file("plain.exr"));
    CHECK(p.parts[0].channelnames ==
          std::vector<std::string>{"R", "G", "B", "A", "Relit_diffuse.R", "Relit_diffuse.G", "Relit_diffuse.B",
                                   "Relit_key.R", "Relit_key.G", "Relit_key.B"}); // light "diffuse" not asked for
    CHECK(p.parts[0].get_int_attribute("frame") == 7);
    CHECK(p.parts[0].get_string_attribute("Camera") == "Camera.001");
    CHECK(p.parts[0].find_attribute("worldToCamera"));
    // Flat, as before.
    r = test::run(dir, base + q(dir.file("flat.exr")) + " --keep-channels --layer-model flat --aov diffuse");
    REQUIRE(r.code == 0);
    CHECK(has(read_all(dir.file("flat.exr")).parts[0].channelnames, "relit.A"));
    CHECK(has(read_all(dir.file("flat.exr")).parts[0].channelnames, "diffuse.R"));

}
#endif
