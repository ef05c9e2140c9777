// clshade.Engine: device choice, shading with the GIL released, precision modes,
// statistics. The keyword options of shade() and prepare() are read by one function,
// shade_options(), which is where new ShadeOptions fields are bound.
#include <algorithm>
#include <chrono>
#include <optional>

#include "bindings.hpp"

#include <pybind11/stl.h>

#include <clshade/error.hpp>
#include <clshade/output.hpp>

namespace clshade::py_binding {

namespace {

py::dict device_dict(const DeviceInfo& d) {
    return py::dict(py::arg("platform") = d.platform, py::arg("name") = d.name, py::arg("version") = d.version,
                    py::arg("compute_units") = d.compute_units, py::arg("is_cpu") = d.is_cpu);
}

/// The ShadeOptions named by shade()'s and prepare()'s keywords; `encoded` (may be
/// null) supplies the default precision. Unknown keywords are a TypeError.
ShadeOptions shade_options(const py::kwargs& kw, const EncodedGBuffer* encoded) {
    ShadeOptions o;
    if (encoded) o.precision = encoded->precision();
    for (auto item : kw) {
        const std::string key = item.first.cast<std::string>();
        const py::handle v = item.second;
        if (key == "precision") {
            if (!v.is_none()) o.precision = precision_from(v);
        } else if (key == "kernel") {
            o.kernel = parse_kernel_kind(v.cast<std::string>());
        } else if (key == "cull") {
            o.cull = v.cast<bool>();
        } else if (key == "cull_threshold") {
            o.cull_threshold = v.cast<double>();
        } else if (key == "mask_invalid") {
            o.mask_invalid = v.cast<bool>();
        } else if (key == "cull_stats") {
            o.cull_stats = v.cast<bool>();
        } else if (key == "shadows") {
            o.shadows = parse_shadow_mode(v.cast<std::string>());
        } else if (key == "shadow_stride") {
            o.shadow_stride = v.cast<int>();
        } else if (key == "frame_id") {
            const long long id = v.cast<long long>();
            if (id < 0) throw ValidationError("frame_id", "is " + std::to_string(id) + "; expected 0 or more");
            o.frame_id = std::uint64_t(id);
        } else if (key == "alpha") {
            o.alpha = parse_alpha_output(v.cast<std::string>());
        } else if (key != "out" && key != "return_stats" && key != "aov" && key != "aov_lights" &&
                   key != "aov_half") {
            throw py::type_error("unexpected keyword '" + key +
                                 "' (shade options: precision, kernel, cull, cull_threshold, mask_invalid, "
                                 "cull_stats, shadows, shadow_stride, frame_id, alpha; shade() also takes out, return_stats, "
                                 "aov, aov_lights and aov_half)");
        }
    }
    return o;
}

/// The items of a comma-separated string (split_list) or of a sequence: strings, and
/// with `ints` light indices (written as decimal strings, which parse_aov_request reads
/// as indices); `field` names the sequence in a TypeError.
std::vector<std::string> list_items(const py::handle& v, const std::string& field, bool ints) {
    if (py::isinstance<py::str>(v)) return split_list(v.cast<std::string>());
    std::vector<std::string> items;
    for (py::handle item : py::iter(v)) {
        const std::string at = field + "[" + std::to_string(items.size()) + "]";
        if (ints && py::isinstance<py::int_>(item) && !py::isinstance<py::bool_>(item)) {
            const long long i = item.cast<long long>();
            if (i < 0) throw ValidationError(at, "light index " + std::to_string(i) + " is out of range");
            items.push_back(std::to_string(i));
        } else if (py::isinstance<py::str>(item)) {
            items.push_back(item.cast<std::string>());
        } else {
            throw py::type_error(at + (ints ? ": expected a light name or index" : ": expected a layer name (a string)"));
        }
    }
    return items;
}

/// The split outputs (AovRequest) asked for by aov= (parse_aov_request's items: a
/// sequence or a comma-separated string, as `--aov`), aov_lights= (with "lights": the
/// lights to split out, by name or index, as `--aov-lights`) and aov_half=.
AovRequest aov_request(const py::kwargs& kw, const Scene& scene) {
    const py::object aov = kw.contains("aov") ? py::object(kw["aov"]) : py::object(py::none());
    const py::object which = kw.contains("aov_lights") ? py::object(kw["aov_lights"]) : py::object(py::none());
    std::vector<std::string> lights;
    if (!which.is_none()) lights = list_items(which, "aov_lights", true);
    AovRequest r;
    if (!aov.is_none() || !which.is_none())
        r = parse_aov_request(aov.is_none() ? std::vector<std::string>() : list_items(aov, "aov", false),
                              which.is_none() ? nullptr : &lights, scene);
    if (kw.contains("aov_half")) r.half = py::cast<bool>(kw["aov_half"]);
    return r;
}

/// The layers as a dict name -> H x W x 3 float32 array (each views its Image in place).
py::dict layers_dict(std::vector<Layer>&& layers) {
    py::dict d;
    for (Layer& l : layers) d[py::str(l.name)] = image_to_array(std::move(l.image));
    return d;
}

py::object kw_get(const py::kwargs& kw, const char* key) {
    return kw.contains(key) ? py::object(kw[key]) : py::object(py::none());
}

/// Engine.shade for a GBuffer or an EncodedGBuffer `G`.
template <class G>
py::object shade(Engine& engine, const G& g, const py::object& scene_obj, const py::kwargs& kw) {
    const EncodedGBuffer* encoded = nullptr;
    if constexpr (std::is_same_v<G, EncodedGBuffer>) encoded = &g;
    ShadeOptions options = shade_options(kw, encoded);
    const Scene scene = scene_from_object(scene_obj);
    options.aovs = aov_request(kw, scene);
    const bool split = !kw_get(kw, "aov").is_none();
    std::vector<Layer> layers;
    const py::object out = kw_get(kw, "out");
    const bool want_stats = kw_get(kw, "return_stats").is_none() ? false : kw_get(kw, "return_stats").cast<bool>();
    ShadeStats stats;
    py::object result;
    if (!out.is_none()) {
        Image* image = image_of_array(out);
        if (!image)
            throw ValidationError("out", "must be a whole, writeable array returned by an earlier shade()");
        int w = 0, h = 0;
        if constexpr (std::is_same_v<G, EncodedGBuffer>) {
            w = g.width();
            h = g.height();
        } else {
            w = g.width;
            h = g.height;
        }
        if (image->width != w || image->height != h)
            throw ValidationError("out", "is " + std::to_string(image->height) + " x " + std::to_string(image->width) +
                                             ", the G-buffer " + std::to_string(h) + " x " + std::to_string(w));
        {
            py::gil_scoped_release release;
            stats = engine.shade(g, scene, *image, layers, options);
        }
        if (!image->alpha.empty())
            throw ValidationError("out", "takes RGB results only: with alpha, shade() returns a new H x W x 4 array "
                                         "(or pass alpha=\"composite\" for RGB)");
        result = out;
    } else {
        Image image;
        {
            py::gil_scoped_release release;
            stats = engine.shade(g, scene, image, layers, options);
        }
        result = image_to_array(std::move(image));
    }
    if (split) {
        py::dict d = layers_dict(std::move(layers));
        if (want_stats) return py::make_tuple(result, d, stats);
        return py::make_tuple(result, d);
    }
    if (want_stats) return py::make_tuple(result, stats);
    return result;
}

template <class G>
ShadeStats prepare(Engine& engine, const G& g, const py::object& scene_obj, const py::kwargs& kw) {
    const EncodedGBuffer* encoded = nullptr;
    if constexpr (std::is_same_v<G, EncodedGBuffer>) encoded = &g;
    const ShadeOptions options = shade_options(kw, encoded);
    const Scene scene = scene_from_object(scene_obj);
    py::gil_scoped_release release;
    return engine.prepare(g, scene, options);
}

const char* const kShadeDoc = R"doc(
shade(gbuffer, scene, *, precision=None, kernel="specialised", cull=True,
      cull_threshold=0.0, mask_invalid=False, cull_stats=False, shadows="exact",
      shadow_stride=16, frame_id=0, alpha="premultiplied", out=None,
      return_stats=False, aov=None, aov_lights=None, aov_half=False)

Deferred shading of every pixel of `gbuffer` (a GBuffer or an EncodedGBuffer) under
`scene` (a Scene or a dict). Returns an H x W x 3 float32 array (linear RGB) that views
the engine's output in place; with out= (an array an earlier shade() returned, same
size) the pixels are written into it and it is returned. return_stats=True returns
(array, ShadeStats). precision: "precise" (default; an EncodedGBuffer's own mode),
"native", "half", "oct16" ("fast" was removed: a ValueError). shadows: "exact" or "fast"
(rays every shadow_stride-th pixel) for scenes with occluders; frame_id= a non-zero
number promises that calls with the same number shade the same positions, normals and
background, so reusing their visibility compares nothing (0: the points are compared
with the last call's). With a G-buffer that has alpha the
result is H x W x 4, premultiplied RGBA; alpha="composite" gives H x W x 3 composited
over the scene's background instead. The GIL is released while the kernel runs.

Split outputs (docs/model.md "Split outputs"), from the same kernel pass: aov= a
sequence (or a comma-separated string, as `clshade shade --aov`) of "ambient",
"diffuse", "specular", "lights" (a layer per non-ambient light, or those aov_lights=
names by name or index, as --aov-lights) and "light.<name>". Then shade() returns
(array, layers) (or (array, layers, ShadeStats)), layers a dict "ambient", "diffuse",
"specular", "light.<name>" -> H x W x 3 float32 array, in that order; they add up to
the beauty before fog, background 0, premultiplied by the coverage like the beauty
(the beauty's array carries the alpha). aov_half=True stores them as half in the kernel
(half the bytes; AovRequest::half): what write_image(..., half=True) writes is then
bit-identical, the arrays within 2^-11 relative of the float layers.)doc";

} // namespace

Precision precision_from(const py::handle& obj) {
    if (!py::isinstance<py::str>(obj))
        throw py::type_error("precision: expected a string (precise, native, half or oct16)");
    return parse_precision(obj.cast<std::string>());
}

void bind_engine(py::module_& m) {
    std::vector<std::string> precisions;
    for (Precision p : all_precisions()) precisions.push_back(to_string(p));
    m.attr("PRECISIONS") = py::tuple(py::cast(precisions));

    py::class_<ShadeStats>(m, "ShadeStats", "What one call did (engine.hpp ShadeStats).")
        .def_readonly("kernel_ms", &ShadeStats::kernel_ms, "device time of the shading (and culling) kernels")
        .def_readonly("total_ms", &ShadeStats::total_ms, "wall time of the call, waiting for the engine's lock included")
        .def_readonly("build_ms", &ShadeStats::build_ms, "program build time in this call (0 on a cache hit)")
        .def_readonly("cache_hit", &ShadeStats::cache_hit)
        .def_readonly("lights_per_pixel", &ShadeStats::lights_per_pixel)
        .def_readonly("invalid_pixels", &ShadeStats::invalid_pixels)
        .def_readonly("build_options", &ShadeStats::build_options)
        .def_readonly("shadow_ms", &ShadeStats::shadow_ms, "host time building visibility (0 when reused)")
        .def_readonly("shadow_planes", &ShadeStats::shadow_planes, "visibility planes the frame read")
        .def_readonly("shadow_planes_built", &ShadeStats::shadow_planes_built, "of those, computed in this call")
        .def_readonly("shadow_rays", &ShadeStats::shadow_rays, "shadow rays cast in this call")
        .def_property_readonly("precision", [](const ShadeStats& s) { return to_string(s.precision); })
        .def("to_dict", [](const ShadeStats& s) {
            return py::dict(py::arg("kernel_ms") = s.kernel_ms, py::arg("total_ms") = s.total_ms,
                            py::arg("build_ms") = s.build_ms, py::arg("cache_hit") = s.cache_hit,
                            py::arg("lights_per_pixel") = s.lights_per_pixel,
                            py::arg("invalid_pixels") = s.invalid_pixels,
                            py::arg("build_options") = s.build_options,
                            py::arg("precision") = to_string(s.precision), py::arg("shadow_ms") = s.shadow_ms,
                            py::arg("shadow_planes") = s.shadow_planes,
                            py::arg("shadow_planes_built") = s.shadow_planes_built,
                            py::arg("shadow_rays") = s.shadow_rays);
        })
        .def("__repr__", [](const ShadeStats& s) {
            return "<clshade.ShadeStats kernel_ms=" + std::to_string(s.kernel_ms) +
                   " total_ms=" + std::to_string(s.total_ms) + " precision=" + to_string(s.precision) + ">";
        });

    py::class_<Engine>(m, "Engine", R"doc(
The OpenCL engine: PoCL's CPU device unless `device` (a case-insensitive substring of
"platform / device") or CLSHADE_DEVICE says otherwise. One Engine may be shared by
threads; its calls are serialised (use one Engine per thread to shade in parallel).)doc")
        .def(py::init([](const std::string& device, const std::string& build_options, const std::string& dump_dir,
                         int vector_width, std::size_t program_cache_capacity) {
                 EngineOptions o;
                 o.device = device;
                 o.build_options = build_options;
                 o.dump_dir = dump_dir;
                 o.vector_width = vector_width;
                 o.program_cache_capacity = program_cache_capacity;
                 py::gil_scoped_release release;
                 return std::make_unique<Engine>(o);
             }),
             py::arg("device") = "", py::arg("build_options") = "", py::arg("dump_dir") = "",
             py::arg("vector_width") = 0, py::arg("program_cache_capacity") = 32)
        .def_static("list_devices", [] {
            py::list l;
            for (const DeviceInfo& d : Engine::list_devices()) l.append(device_dict(d));
            return l;
        })
        .def_property_readonly("device", [](const Engine& e) { return device_dict(e.device()); })
        .def("shade", &shade<GBuffer>, py::arg("gbuffer"), py::arg("scene"), kShadeDoc)
        .def("shade", &shade<EncodedGBuffer>, py::arg("gbuffer"), py::arg("scene"))
        .def("prepare", &prepare<GBuffer>, py::arg("gbuffer"), py::arg("scene"),
             "Builds (or finds in the cache) the program shade() would use, without shading; "
             "takes shade()'s options and returns ShadeStats (build_ms, cache_hit, build_options).")
        .def("prepare", &prepare<EncodedGBuffer>, py::arg("gbuffer"), py::arg("scene"))
        .def("last_stats", &Engine::last_stats)
        .def("cache_stats", [](const Engine& e) {
            const ProgramCacheStats s = e.cache_stats();
            return py::dict(py::arg("builds") = s.builds, py::arg("hits") = s.hits,
                            py::arg("build_ms_total") = s.build_ms_total, py::arg("evictions") = s.evictions,
                            py::arg("entries") = s.entries, py::arg("capacity") = s.capacity);
        });
}

} // namespace clshade::py_binding
