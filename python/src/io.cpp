// Files: EXR G-buffers (read with the CLI's options: lenient, size limits, material
// count; written float or half) and images (.exr linear float or half with the CLI's
// output options: codec, split-output layers, kept input channels; .png sRGB 8-bit
// after an exposure), and the layers of an EXR read back.
#include <array>
#include <map>

#include "bindings.hpp"

#include <cmath>
#include <sstream>

#include <pybind11/stl.h>

#include <OpenImageIO/imageio.h>

#include <clshade/error.hpp>
#include <clshade/io.hpp>
#include <clshade/output.hpp>

namespace clshade::py_binding {

namespace {

py::dict report_dict(const GBufferReadReport& r) {
    py::list issues;
    for (const GBufferIssue& i : r.issues)
        issues.append(py::dict(py::arg("x") = i.x, py::arg("y") = i.y, py::arg("channel") = i.channel,
                               py::arg("what") = i.what));
    py::list lossy;
    for (const GBufferLossyChannels& l : r.lossy)
        lossy.append(py::dict(py::arg("codec") = l.codec, py::arg("part") = l.part, py::arg("channels") = l.channels));
    return py::dict(py::arg("channels") = r.channels, py::arg("half") = r.half, py::arg("bad_pixels") = r.bad_pixels,
                    py::arg("issues") = issues, py::arg("layer") = r.layer,
                    py::arg("header") = r.header ? r.header->names() : std::vector<std::string>{},
                    py::arg("positions") = to_string(r.positions),
                    py::arg("positions_estimated") = r.repair.estimated,
                    py::arg("positions_left_out") = r.repair.left_out, py::arg("lossy") = lossy);
}

/// The Image to write for `rgb`: an array shade() returned is copied with its windows
/// (into `held`, which the caller keeps), any other H x W x 3 (RGB) or H x W x 4 (RGB
/// premultiplied, then alpha) array converted.
const Image& image_for(const py::handle& rgb, const char* name, Image& held) {
    if (Image* image = image_of_array(rgb)) return *image;
    held = array_to_image(rgb, name);
    return held;
}

/// OutputOptions from write_image's keywords (the CLI's --half, --compression,
/// --exposure, --aov layers, --keep-channels, --layer-name).
std::string format_number(double x) {
    std::ostringstream o;
    o << x;
    return o.str();
}

OutputOptions output_options(bool half, const py::object& compression, double exposure, const py::object& layers,
                             const py::object& keep, const std::string& layer_name, const py::object& layer_model,
                             const py::object& view_layer, const py::object& header, bool lossy_data) {
    OutputOptions o;
    o.half = half;
    if (!compression.is_none()) o.compression = parse_compression(compression.cast<std::string>());
    if (!std::isfinite(exposure) || std::fabs(exposure) > 64) // as the CLI's --exposure
        throw ValidationError("exposure", "must be a number of stops in [-64, 64], got " + format_number(exposure));
    o.exposure = exposure;
    o.layer_name = layer_name;
    if (!layer_model.is_none()) o.layer_model = parse_layer_model(layer_model.cast<std::string>());
    if (!view_layer.is_none()) o.view_layer = view_layer.cast<std::string>();
    o.lossy_data = lossy_data;
    if (!header.is_none()) {
        const std::string path = header.cast<std::string>();
        py::gil_scoped_release release;
        o.header = read_input_header(path);
    }
    if (!layers.is_none()) {
        std::vector<std::pair<py::object, py::object>> items;
        if (py::isinstance<py::dict>(layers)) {
            for (auto item : py::reinterpret_borrow<py::dict>(layers))
                items.emplace_back(py::reinterpret_borrow<py::object>(item.first),
                                   py::reinterpret_borrow<py::object>(item.second));
        } else {
            for (py::handle item : py::iter(layers)) {
                const py::tuple t = py::reinterpret_borrow<py::object>(item).cast<py::tuple>();
                if (t.size() != 2) throw py::type_error("layers: expected a dict or (name, array) pairs");
                items.emplace_back(t[0], t[1]);
            }
        }
        for (std::size_t k = 0; k < items.size(); ++k) {
            const std::string field = "layers['" + py::str(items[k].first).cast<std::string>() + "']";
            o.layers.push_back(layer_from_array(items[k].first.cast<std::string>(), items[k].second, field.c_str()));
        }
    }
    if (!keep.is_none()) {
        if (py::isinstance<py::str>(keep)) {
            const std::string path = keep.cast<std::string>();
            py::gil_scoped_release release;
            o.keep = read_input_channels(path);
        } else {
            o.keep = keep.cast<std::shared_ptr<const InputChannels>>();
        }
    }
    return o;
}

/// Every layer of an image file as float32 arrays: channels `<layer>.R/G/B` (and
/// `.A`) give "<layer>" -> H x W x 3 (4), the unprefixed R, G, B (A) give "".
py::dict read_layers(const std::string& path) {
    struct Read {
        OIIO::ImageSpec spec;
        std::vector<float> px;
    } r;
    {
        py::gil_scoped_release release;
        auto in = OIIO::ImageInput::open(path);
        if (!in) throw IoError(path + ": cannot open (" + OIIO::geterror() + ")");
        r.spec = in->spec();
        r.px.resize(std::size_t(r.spec.image_pixels()) * std::size_t(r.spec.nchannels));
        if (!in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, r.px.data()))
            throw IoError(path + ": cannot read (" + in->geterror() + ")");
    }
    const int nc = r.spec.nchannels;
    std::vector<std::string> order;
    std::map<std::string, std::array<int, 4>> layers; // R, G, B, A channel indices
    for (int c = 0; c < nc; ++c) {
        const std::string& n = r.spec.channelnames[std::size_t(c)];
        const std::size_t dot = n.rfind('.');
        const std::string layer = dot == std::string::npos ? "" : n.substr(0, dot);
        const std::string comp = dot == std::string::npos ? n : n.substr(dot + 1);
        const int slot = comp == "R" ? 0 : comp == "G" ? 1 : comp == "B" ? 2 : comp == "A" ? 3 : -1;
        if (slot < 0) continue;
        auto it = layers.find(layer);
        if (it == layers.end()) {
            it = layers.emplace(layer, std::array<int, 4>{-1, -1, -1, -1}).first;
            order.push_back(layer);
        }
        it->second[std::size_t(slot)] = c;
    }
    py::dict d;
    const py::ssize_t h = r.spec.height, w = r.spec.width;
    for (const std::string& name : order) {
        const std::array<int, 4>& ch = layers[name];
        if (ch[0] < 0 || ch[1] < 0 || ch[2] < 0) continue; // not an RGB layer
        const py::ssize_t n = ch[3] >= 0 ? 4 : 3;
        py::array_t<float> a({h, w, n});
        float* o = a.mutable_data();
        for (std::size_t i = 0; i < std::size_t(h * w); ++i)
            for (py::ssize_t k = 0; k < n; ++k) o[i * std::size_t(n) + std::size_t(k)] = r.px[i * std::size_t(nc) + std::size_t(ch[std::size_t(k)])];
        d[py::str(name)] = a;
    }
    return d;
}

} // namespace

namespace {

const char* const kReadGBufferDoc = R"doc(Reads an OpenEXR G-buffer (docs/formats.md's channels) as `clshade shade` does:
layer= the layer to read ("ViewLayer" for ViewLayer.Position.X, or a part's name; as
--layer; "" the only layer that holds a position: with several the error lists them);
lenient=True (--lenient) makes bad pixels background instead of an error; max_side and
max_pixels are --max-side and --max-pixels; material_count checks material indices;
positions="stored" (default: from one sample, as Cycles writes them; unwritten edge
positions estimated from a neighbour) or "filtered" (premultiplied by alpha) is
--positions. return_report=True returns (GBuffer, report dict: channels, half,
bad_pixels, issues, layer: the view layer read, header: the header attributes an output
keeps, positions, positions_estimated, positions_left_out, lossy: the parts whose lossy
codec quantised position, normal or colour channels).)doc";

const char* const kWriteImageDoc = R"doc(Writes an H x W x 3 linear RGB array (a clshade.Image: with its .alpha, RGBA, and its
windows), or H x W x 4 (RGB premultiplied, then alpha), with the options of `clshade shade` (OutputOptions):
.exr linear float (half=True: half, --half), compression one of COMPRESSIONS
(--compression; None: "zip"), layers a dict name -> H x W x 3 array (shade()'s split
outputs, --aov), keep an input EXR's path or InputChannels (every channel and attribute
of the input beside the result, --keep-channels), layer_model "view-layer" (None, the
default: the result and layers as passes of the input's view layer, <view>.Relit.R/G/B(/A)
and <view>.Relit_diffuse.R/G/B, Relit_key for light.key; without keep R,G,B(,A) and
Relit_diffuse.R/G/B) or "flat" (relit.R/G/B(/A), diffuse.R/G/B, light.key.R/G/B;
--layer-model), layer_name the result's name (--layer-name; "": Relit, or relit when
flat), view_layer the input's view layer (the read report's "layer"; None: the layer of
keep holding a position), header an input EXR's path whose header attributes (frame,
camera, renderer metadata) the output keeps, lossy_data=True lets a lossy codec
re-encode the kept channels (--lossy-data); a display format (.png, .tif, .jpg, .dpx,
clshade.OUTPUT_EXTENSIONS) scaled by 2^exposure (--exposure), clamped and encoded with
the sRGB curve, or with config= (an OpenColorIO config file, --ocio-config; "": $OCIO,
else none) through the view transform of display= and view= (--display, --view; "":
the config's defaults) with look= (--look) from input_space= (--input-space; "": the
scene_linear role), at bits= per channel (--bits; 0: 8, DPX 10; PNG and TIFF take 16)
and quality= for JPEG (--quality, 1 to 100; 0: 95), compression= a TIFF codec for .tif
(none, lzw, zip, packbits); straight alpha where the format has alpha. By the
extension; an option of another format is an error. An array shade() returned is written in place
(with its windows); any other (float or integer dtype, any strides) is copied once, as
are the layers. Whole or not at all.
A bad option is a ValidationError naming it (compression: the value and the codecs).)doc";

/// InputChannels, read_input_channels and read_layers: an input's channels as stored.
void bind_input_channels(py::module_& m) {
    py::class_<InputChannels, std::shared_ptr<InputChannels>>(m, "InputChannels", R"doc(
Every channel, part and header attribute of an OpenEXR input, as stored, read once by
read_input_channels(path) to be written again beside a result (write_image's keep=, the
CLI's --keep-channels).)doc")
        .def_property_readonly("path", &InputChannels::path)
        .def_property_readonly("parts", &InputChannels::parts)
        .def_property_readonly("channel_names", &InputChannels::channel_names)
        .def("data_window", [](const InputChannels& c, int part) {
                 const Window w = c.data_window(part);
                 return py::make_tuple(w.x, w.y, w.width, w.height);
             }, py::arg("part") = 0, "(x, y, width, height) of part `part`'s data window")
        .def("display_window", [](const InputChannels& c, int part) {
                 const Window w = c.display_window(part);
                 return py::make_tuple(w.x, w.y, w.width, w.height);
             }, py::arg("part") = 0, "(x, y, width, height) of part `part`'s display window");
    m.def(
        "read_input_channels",
        [](const std::string& path) {
            std::shared_ptr<const InputChannels> c;
            {
                py::gil_scoped_release release;
                c = read_input_channels(path);
            }
            return std::const_pointer_cast<InputChannels>(c);
        },
        py::arg("path"), "Reads every part and channel of an OpenEXR file natively (for write_image's keep=).");
    m.def("read_layers", &read_layers, py::arg("path"),
          R"doc(Every RGB(A) layer of an image file as float32 arrays: a dict "<layer>" -> H x W x 3
(x 4 with an A channel) for channels <layer>.R/G/B(/A), "" for the unprefixed R, G, B(, A).
For checking what write_image (or `clshade shade --aov`) wrote.)doc");
}

/// read_gbuffer and write_gbuffer.
void bind_gbuffer_files(py::module_& m) {
    m.def(
        "read_gbuffer",
        [](const std::string& path, const std::string& layer, std::size_t material_count, bool lenient, int max_side,
           std::uint64_t max_pixels, bool return_report, const std::string& positions) -> py::object {
            GBufferReadOptions o;
            o.layer = layer;
            o.material_count = material_count;
            o.lenient = lenient;
            // As --max-side and --max-pixels: at least 1 (0 would turn the limit off).
            if (max_side < 1) throw ValidationError("max_side", "must be at least 1, got " + std::to_string(max_side));
            if (max_pixels < 1) throw ValidationError("max_pixels", "must be at least 1, got 0");
            o.positions = parse_positions(positions);
            o.max_side = max_side;
            o.max_pixels = max_pixels;
            GBufferReadReport report;
            std::shared_ptr<GBuffer> g;
            try {
                py::gil_scoped_release release;
                g = std::make_shared<GBuffer>(read_gbuffer_exr(path, o, &report));
            } catch (const FileValidationError& e) {
                // The reader names the CLI's flag; here it is a keyword.
                std::string message = e.message();
                const std::string flag = "--layer NAME, GBufferReadOptions::layer";
                const std::size_t at = message.find(flag);
                if (at == std::string::npos) throw;
                message.replace(at, flag.size(), "read_gbuffer(path, layer=\"NAME\")");
                throw FileValidationError(e.file(), e.path(), message);
            }
            if (return_report) return py::make_tuple(g, report_dict(report));
            return py::cast(g);
        },
        py::arg("path"), py::kw_only(), py::arg("layer") = "", py::arg("material_count") = 0, py::arg("lenient") = false,
        py::arg("max_side") = GBufferReadOptions::kDefaultMaxSide,
        py::arg("max_pixels") = GBufferReadOptions::kDefaultMaxPixels, py::arg("return_report") = false,
        py::arg("positions") = "stored",
        kReadGBufferDoc);
    m.def(
        "write_gbuffer",
        [](const std::string& path, const GBuffer& g, bool half) {
            GBufferWriteOptions o;
            o.half = half;
            py::gil_scoped_release release;
            write_gbuffer_exr(path, g, o);
        },
        py::arg("path"), py::arg("gbuffer"), py::kw_only(), py::arg("half") = false,
        "Writes P, N (float, or half with half=True), material and mask channels; whole or not at all.");
}

/// write_image, read_image and to_srgb8.
void bind_image_files(py::module_& m) {
    m.def(
        "write_image",
        [](const std::string& path, const py::object& rgb, bool half, const py::object& compression,
           double exposure, const py::object& layers, const py::object& keep, const std::string& layer_name,
           const py::object& layer_model, const py::object& view_layer, const py::object& header, bool lossy_data,
           int bits, int quality, const std::string& config, const std::string& display, const std::string& view,
           const std::string& look, const std::string& input_space) {
            const OutputFormat* format = output_format_of(path);
            const bool tiff = format && format->name == "tiff";
            OutputOptions o = output_options(half, tiff ? py::none() : compression, exposure, layers, keep,
                                             layer_name, layer_model, view_layer, header, lossy_data);
            if (tiff && !compression.is_none()) o.tiff_compression = compression.cast<std::string>();
            o.bits = bits;
            o.quality = quality;
            o.ocio_config = config;
            o.display = display;
            o.view = view;
            o.look = look;
            o.input_space = input_space;
            Image held;
            const Image& image = image_for(rgb, "rgb", held); // an array shade() returned: no copy
            py::gil_scoped_release release;
            write_image(path, image, o);
        },
        py::arg("path"), py::arg("rgb"), py::kw_only(), py::arg("half") = false, py::arg("compression") = py::none(),
        py::arg("exposure") = 0.0, py::arg("layers") = py::none(), py::arg("keep") = py::none(),
        py::arg("layer_name") = "", py::arg("layer_model") = py::none(), py::arg("view_layer") = py::none(),
        py::arg("header") = py::none(), py::arg("lossy_data") = false, py::arg("bits") = 0, py::arg("quality") = 0,
        py::arg("config") = "", py::arg("display") = "", py::arg("view") = "", py::arg("look") = "",
        py::arg("input_space") = "",
        kWriteImageDoc);
    m.def(
        "read_image",
        [](const std::string& path) {
            Image image;
            {
                py::gil_scoped_release release;
                image = read_image(path);
            }
            return image_to_array(std::move(image));
        },
        py::arg("path"), "Reads an image as H x W x 3 linear float32 (8-bit files decoded from sRGB).");
    m.def(
        "to_srgb8",
        [](const py::object& rgb) {
            Image image = array_to_image(rgb, "rgb");
            std::vector<std::uint8_t> bytes = to_srgb8(image);
            py::array_t<std::uint8_t> out({py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(3)});
            std::copy(bytes.begin(), bytes.end(), out.mutable_data());
            return out;
        },
        py::arg("rgb"), "docs/model.md's display form: clamp to [0, 1], sRGB encode, round to 8 bits.");
}

} // namespace

void bind_io(py::module_& m) {
    std::vector<std::string> codecs;
    for (Compression c : all_compressions()) codecs.push_back(to_string(c));
    m.attr("COMPRESSIONS") = py::tuple(py::cast(codecs));
    std::vector<std::string> extensions; // what write_image writes, by extension
    for (const OutputFormat& f : output_formats()) extensions.insert(extensions.end(), f.extensions.begin(), f.extensions.end());
    m.attr("OUTPUT_EXTENSIONS") = py::tuple(py::cast(extensions));

    bind_input_channels(m);
    bind_gbuffer_files(m);
    bind_image_files(m);
}

} // namespace clshade::py_binding
