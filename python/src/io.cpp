// Files: EXR G-buffers (read with the CLI's options: lenient, size limits, material
// count; written float or half) and images (.exr linear float, .png sRGB 8-bit).
#include "bindings.hpp"

#include <pybind11/stl.h>

#include <clshade/io.hpp>

namespace clshade::py_binding {

namespace {

py::dict report_dict(const GBufferReadReport& r) {
    py::list issues;
    for (const GBufferIssue& i : r.issues)
        issues.append(py::dict(py::arg("x") = i.x, py::arg("y") = i.y, py::arg("channel") = i.channel,
                               py::arg("what") = i.what));
    return py::dict(py::arg("channels") = r.channels, py::arg("half") = r.half, py::arg("bad_pixels") = r.bad_pixels,
                    py::arg("issues") = issues);
}

} // namespace

void bind_io(py::module_& m) {
    m.def(
        "read_gbuffer",
        [](const std::string& path, std::size_t material_count, bool lenient, int max_side, std::uint64_t max_pixels,
           bool return_report) -> py::object {
            GBufferReadOptions o;
            o.material_count = material_count;
            o.lenient = lenient;
            o.max_side = max_side;
            o.max_pixels = max_pixels;
            GBufferReadReport report;
            std::shared_ptr<GBuffer> g;
            {
                py::gil_scoped_release release;
                g = std::make_shared<GBuffer>(read_gbuffer_exr(path, o, &report));
            }
            if (return_report) return py::make_tuple(g, report_dict(report));
            return py::cast(g);
        },
        py::arg("path"), py::kw_only(), py::arg("material_count") = 0, py::arg("lenient") = false,
        py::arg("max_side") = GBufferReadOptions::kDefaultMaxSide,
        py::arg("max_pixels") = GBufferReadOptions::kDefaultMaxPixels, py::arg("return_report") = false,
        R"doc(Reads an OpenEXR G-buffer (docs/formats.md's channels) as `clshade shade` does:
lenient=True (--lenient) makes bad pixels background instead of an error; max_side and
max_pixels are --max-side and --max-pixels; material_count checks material indices.
return_report=True returns (GBuffer, report dict: channels, half, bad_pixels, issues).)doc");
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
    m.def(
        "write_image",
        [](const std::string& path, const py::object& rgb) {
            if (Image* image = image_of_array(rgb)) { // an array shade() returned: no copy
                py::gil_scoped_release release;
                write_image(path, *image);
                return;
            }
            const Image image = array_to_image(rgb, "rgb");
            py::gil_scoped_release release;
            write_image(path, image);
        },
        py::arg("path"), py::arg("rgb"),
        R"doc(Writes an H x W x 3 linear RGB array: .exr as linear float, .png clamped, sRGB
encoded, 8-bit (by the extension). An array shade() returned is written in place; any
other (float or integer dtype, any strides) is copied once. Whole or not at all.)doc");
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

} // namespace clshade::py_binding
