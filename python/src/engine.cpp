// clshade.Engine: device choice, shading with the GIL released, precision modes,
// statistics. The shade options are keywords of every shading call (options.hpp).
#include <algorithm>
#include <chrono>
#include <optional>
#include <tuple>

#include "bindings.hpp"
#include "options.hpp"

#include <cmath>

#include <pybind11/stl.h>

#include <clshade/error.hpp>
#include <clshade/mesh.hpp>
#include <clshade/output.hpp>

namespace clshade::py_binding {

namespace {

py::dict device_dict(const DeviceInfo& d) {
    return py::dict(py::arg("platform") = d.platform, py::arg("name") = d.name, py::arg("version") = d.version,
                    py::arg("compute_units") = d.compute_units, py::arg("is_cpu") = d.is_cpu);
}

/// The items of a comma-separated string (split_list) or of a sequence: strings, and
/// with `lights` light indices into it (each given as its light's name, so that an index
/// never resolves to another light whose name is that number); `field` names the
/// sequence in a TypeError.
std::vector<std::string> list_items(const py::handle& v, const std::string& field, const Scene* lights) {
    const bool ints = lights != nullptr;
    if (py::isinstance<py::str>(v)) return split_list(v.cast<std::string>());
    std::vector<std::string> items;
    for (py::handle item : py::iter(v)) {
        const std::string at = field + "[" + std::to_string(items.size()) + "]";
        if (ints && py::isinstance<py::int_>(item) && !py::isinstance<py::bool_>(item)) {
            int overflow = 0; // 2**70: a ValidationError, not pybind11's cast RuntimeError
            const long long i = PyLong_AsLongLongAndOverflow(item.ptr(), &overflow);
            if (overflow != 0 || (i == -1 && PyErr_Occurred())) {
                PyErr_Clear();
                throw ValidationError(at, "light index " + py::str(item).cast<std::string>() + " is out of range");
            }
            if (i < 0 || std::size_t(i) >= lights->lights.size())
                throw ValidationError(at, "light index " + std::to_string(i) + " is out of range (the scene has " +
                                              std::to_string(lights->lights.size()) + " lights)");
            items.push_back(light_name(*lights, std::size_t(i)));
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
AovRequest aov_request(const py::object& aov, const py::object& which, bool half, const Scene& scene) {
    std::vector<std::string> lights;
    if (!which.is_none()) lights = list_items(which, "aov_lights", &scene);
    AovRequest r;
    if (!aov.is_none() || !which.is_none())
        r = parse_aov_request(aov.is_none() ? std::vector<std::string>() : list_items(aov, "aov", nullptr),
                              which.is_none() ? nullptr : &lights, scene);
    r.half = half;
    return r;
}

/// The layers as a dict name -> H x W x 3 float32 array (each views its Image in place).
py::dict layers_dict(std::vector<Layer>&& layers) {
    py::dict d;
    for (Layer& l : layers) d[py::str(l.name)] = image_to_array(std::move(l.image));
    return d;
}

/// A GBuffer or an EncodedGBuffer, as `gbuffer=` passed it.
struct GBufferArg {
    const GBuffer* plain = nullptr;
    const EncodedGBuffer* encoded = nullptr;
    int width() const { return plain ? plain->width : encoded->width(); }
    int height() const { return plain ? plain->height : encoded->height(); }
};

GBufferArg gbuffer_arg(const py::handle& obj) {
    GBufferArg g;
    if (py::isinstance<GBuffer>(obj)) g.plain = &constructed<GBuffer>(obj, "gbuffer");
    else if (py::isinstance<EncodedGBuffer>(obj)) g.encoded = &constructed<EncodedGBuffer>(obj, "gbuffer");
    else throw py::type_error("gbuffer: expected a clshade.GBuffer or a clshade.EncodedGBuffer");
    return g;
}

ShadeStats run_shade(Engine& engine, const GBufferArg& g, const Scene& scene, Image& image, std::vector<Layer>& layers,
                     const ShadeOptions& options) {
    opencl_guard();
    py::gil_scoped_release release;
    return g.plain ? engine.shade(*g.plain, scene, image, layers, options)
                   : engine.shade(*g.encoded, scene, image, layers, options);
}

/// Engine.shade and Engine.shade_layers: the image (a clshade.Image), and the layers
/// and statistics into `layers`, `stats`.
py::object shade_image(Engine& engine, const py::object& gbuffer, const py::object& scene_obj, const OptionArgs& args,
                       const py::object& out, const py::object& aov, const py::object& aov_lights, bool aov_half,
                       std::vector<Layer>& layers, ShadeStats& stats) {
    const GBufferArg g = gbuffer_arg(gbuffer);
    ShadeOptions options = shade_options(args, g.encoded);
    const Scene scene = scene_from_object(scene_obj);
    options.aovs = aov_request(aov, aov_lights, aov_half, scene);
    if (out.is_none()) {
        Image image;
        stats = run_shade(engine, g, scene, image, layers, options);
        return image_to_array(std::move(image));
    }
    Image* image = image_of_array(out);
    if (!image) throw ValidationError("out", "must be a whole, writeable array returned by an earlier shade()");
    if (image->width != g.width() || image->height != g.height())
        throw ValidationError("out", "is " + std::to_string(image->height) + " x " + std::to_string(image->width) +
                                         ", the G-buffer " + std::to_string(g.height()) + " x " +
                                         std::to_string(g.width()));
    if (!image->alpha.empty())
        throw ValidationError("out", "takes RGB results only (an image without alpha; or pass alpha=\"composite\")");
    stats = run_shade(engine, g, scene, *image, layers, options);
    if (!image->alpha.empty()) {
        image->alpha.clear();
        throw ValidationError("out", "takes RGB results only: with alpha, shade() returns a new image "
                                     "(or pass alpha=\"composite\" for RGB)");
    }
    // The windows follow the G-buffer's: the attributes say so.
    const Window dw = image->data_window(), disp = image->display_window();
    out.attr("data_window") = py::make_tuple(dw.x, dw.y, dw.width, dw.height);
    out.attr("display_window") = py::make_tuple(disp.x, disp.y, disp.width, disp.height);
    return out;
}

ShadeStats prepare(Engine& engine, const py::object& gbuffer, const py::object& scene_obj, const OptionArgs& args) {
    const GBufferArg g = gbuffer_arg(gbuffer);
    const ShadeOptions options = shade_options(args, g.encoded);
    const Scene scene = scene_from_object(scene_obj);
    opencl_guard();
    py::gil_scoped_release release;
    return g.plain ? engine.prepare(*g.plain, scene, options) : engine.prepare(*g.encoded, scene, options);
}

const char* const kShadeDoc = R"doc(
Deferred shading of every pixel of `gbuffer` (a GBuffer or an EncodedGBuffer) under
`scene` (a Scene or a dict). Returns a clshade.Image: an H x W x 3 float32 array (linear
RGB, always three channels) that views the engine's output in place, with `.alpha`
(H x W float32 coverage where the G-buffer has alpha, the RGB then premultiplied; None
otherwise or with alpha="composite", which composites over the scene's background),
`.data_window` and `.display_window` ((x, y, width, height), the G-buffer's). out= an
Image an earlier shade() returned (same size, no alpha): the pixels are written into it
and it is returned. The statistics: engine.last_stats(), or shade_layers().
precision: "precise" (default; an EncodedGBuffer's own mode), "native", "half",
"oct16". shadows: "exact" or "fast" (rays every shadow_stride-th pixel) for scenes with
occluders; frame_id= a non-zero number promises that calls with the same number shade
the same positions, normals and background, so reusing their visibility compares
nothing (0: the points are compared with the last call's). The GIL is released while
the kernel runs.)doc";

const char* const kShadeLayersDoc = R"doc(
shade() and the split outputs of the same kernel pass (docs/model.md "Split outputs"),
and the statistics: returns a ShadeResult (a named tuple image, layers, stats). aov= a
sequence (or a comma-separated string, as `clshade shade --aov`) of "ambient",
"diffuse", "specular", "lights" (a layer per non-ambient light, or those aov_lights=
names by name or index, as --aov-lights) and "light.<name>"; layers is a dict
"ambient", "diffuse", "specular", "light.<name>" -> H x W x 3 float32 array, in that
order ({} without aov=); they add up to the beauty before fog, background 0,
premultiplied by the coverage like the beauty (whose .alpha is theirs). aov_half=True
stores them as half in the kernel (AovRequest::half): what write_image(..., half=True)
writes is then bit-identical, the arrays within 2^-11 relative of the float layers.)doc";

/// A Mesh from numpy: positions and normals V x 3, indices T x 3 (or 3T), any real /
/// integer dtypes (cast by numpy), material an index or triangle_material T indices.
Mesh mesh_from_arrays(const py::object& positions, const py::object& normals, const py::object& indices,
                      long long material, const py::object& triangle_material) {
    auto as = [](const py::object& o, const char* name, auto tag) {
        using T = decltype(tag);
        try {
            return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(o);
        } catch (const py::error_already_set&) {
            throw py::type_error(std::string(name) + ": expected a numeric array");
        }
    };
    const auto p = as(positions, "positions", float());
    const auto n = as(normals, "normals", float());
    // Indices are integers: a float array is taken only where every value is one (the
    // cast to int64 would truncate 1.5 to 1).
    auto integral = [](const py::object& o, const char* name) {
        py::array a = py::array::ensure(o);
        if (a && a.dtype().kind() == 'f') {
            py::module_ np = py::module_::import("numpy");
            if (!np.attr("all")(np.attr("equal")(a, np.attr("floor")(a))).cast<bool>())
                throw ValidationError(name, "must hold integers, got a non-integer value");
        } else if (a && a.dtype().kind() != 'i' && a.dtype().kind() != 'u') {
            throw py::type_error(std::string(name) + ": expected an integer array, got dtype " +
                                 py::str(a.dtype()).cast<std::string>());
        }
    };
    integral(indices, "indices");
    const auto ix = as(indices, "indices", std::int64_t());
    if (!p || p.ndim() != 2 || p.shape(1) != 3) throw ValidationError("positions", "must be a V x 3 array");
    if (!n || n.ndim() != 2 || n.shape(1) != 3 || n.shape(0) != p.shape(0))
        throw ValidationError("normals", "must be a V x 3 array, V as in positions (" + std::to_string(p.shape(0)) + ")");
    if (!ix || ix.size() % 3 != 0) throw ValidationError("indices", "must hold 3 indices a triangle");
    if (material < 0 || material > 0xffffffffll)
        throw ValidationError("material", "is " + std::to_string(material) + "; expected 0 to 2^32 - 1");
    Mesh m;
    m.material = std::uint32_t(material);
    const float* pp = p.data();
    const float* nn = n.data();
    for (py::ssize_t v = 0; v < p.shape(0); ++v) {
        m.positions.emplace_back(pp[3 * v], pp[3 * v + 1], pp[3 * v + 2]);
        m.normals.emplace_back(nn[3 * v], nn[3 * v + 1], nn[3 * v + 2]);
    }
    const std::int64_t* ii = ix.data();
    for (py::ssize_t k = 0; k < ix.size(); ++k) {
        if (ii[k] < 0 || ii[k] >= p.shape(0))
            throw ValidationError("indices", "index " + std::to_string(ii[k]) + " at " + std::to_string(k) +
                                                 " is out of range [0, " + std::to_string(p.shape(0)) + ")");
        m.indices.push_back(std::uint32_t(ii[k]));
    }
    if (!triangle_material.is_none()) {
        integral(triangle_material, "triangle_material");
        const auto tm = as(triangle_material, "triangle_material", std::int64_t());
        if (!tm || std::size_t(tm.size()) != m.triangle_count())
            throw ValidationError("triangle_material", "must hold one index a triangle (" +
                                                           std::to_string(m.triangle_count()) + ")");
        for (py::ssize_t k = 0; k < tm.size(); ++k) {
            if (tm.data()[k] < 0 || tm.data()[k] > 0xffffffffll)
                throw ValidationError("triangle_material", "index " + std::to_string(tm.data()[k]) + " at " +
                                                               std::to_string(k) + " is out of range [0, 2^32)");
            m.triangle_material.push_back(std::uint32_t(tm.data()[k]));
        }
    }
    return m;
}

/// Engine.shade_vertices / shade_facets: an N x 3 float32 array of linear RGB.
template <bool Facets>
py::array shade_mesh(Engine& engine, const py::object& positions, const py::object& normals,
                     const py::object& indices, const py::object& scene_obj, const OptionArgs& args,
                     long long material, const py::object& triangle_material) {
    const Mesh mesh = mesh_from_arrays(positions, normals, indices, material, triangle_material);
    const ShadeOptions options = shade_options(args, nullptr);
    const Scene scene = scene_from_object(scene_obj);
    std::vector<float> rgb;
    opencl_guard();
    {
        py::gil_scoped_release release;
        rgb = Facets ? engine.shade_facets(mesh, scene, options) : engine.shade_vertices(mesh, scene, options);
    }
    py::array_t<float> out({py::ssize_t(rgb.size() / 3), py::ssize_t(3)});
    std::copy(rgb.begin(), rgb.end(), out.mutable_data());
    return std::move(out);
}

const char* const kShadeMeshDoc = R"doc(
The Gouraud and flat frequencies (engine.hpp): shade_vertices evaluates the equation at
every vertex of the mesh (positions, normals: V x 3 world space; indices: T x 3),
shade_facets at every triangle's centroid with its facet normal; each returns an
N x 3 float32 array of linear RGB (N vertices or triangles). material: the mesh's
material index, triangle_material: one per triangle instead. Half and oct16 shade as
precise (point_precision).)doc";

/// Engine.shade_vertices (Facets false) or shade_facets.
template <bool Facets, class Cls>
void def_mesh(Cls& engine, const char* name) {
    def_with_options(
        engine, name,
        [](Engine& e, const py::object& p, const py::object& n, const py::object& i, const py::object& scene,
           CLSHADE_PY_OPTION_PARAMS, long long material, const py::object& tm) {
            return shade_mesh<Facets>(e, p, n, i, scene, CLSHADE_PY_OPTION_VALUES, material, tm);
        },
        std::make_tuple(py::arg("positions"), py::arg("normals"), py::arg("indices"), py::arg("scene")),
        std::make_tuple(py::arg("material") = 0, py::arg("triangle_material") = py::none()), kShadeMeshDoc);
}

} // namespace

ShadeOptions shade_options_from(const py::kwargs& kw) {
    // The keywords of option_args(), with its defaults; anything else but the split
    // outputs' keywords is a TypeError.
    OptionArgs a{py::none(), "specialised", true, 0.0, false, false, "exact", 16, py::int_(0), "premultiplied"};
    for (auto item : kw) {
        const std::string key = item.first.cast<std::string>();
        const py::handle v = item.second;
        if (key == "precision") a.precision = py::reinterpret_borrow<py::object>(v);
        else if (key == "kernel") a.kernel = v.cast<std::string>();
        else if (key == "cull") a.cull = v.cast<bool>();
        else if (key == "cull_threshold") a.cull_threshold = v.cast<double>();
        else if (key == "mask_invalid") a.mask_invalid = v.cast<bool>();
        else if (key == "cull_stats") a.cull_stats = v.cast<bool>();
        else if (key == "shadows") a.shadows = v.cast<std::string>();
        else if (key == "shadow_stride") a.shadow_stride = v.cast<int>();
        else if (key == "frame_id") a.frame_id = py::reinterpret_borrow<py::object>(v);
        else if (key == "alpha") a.alpha = v.cast<std::string>();
        else if (key != "aov" && key != "aov_lights" && key != "aov_half")
            throw py::type_error("unexpected keyword '" + key +
                                 "' (shade options: precision, kernel, cull, cull_threshold, mask_invalid, "
                                 "cull_stats, shadows, shadow_stride, frame_id, alpha; and aov, aov_lights, aov_half)");
    }
    return shade_options(a, nullptr);
}

AovRequest aov_request_from(const py::kwargs& kw, const Scene& scene) {
    auto get = [&](const char* key) { return kw.contains(key) ? py::object(kw[key]) : py::object(py::none()); };
    const bool half = kw.contains("aov_half") && py::cast<bool>(kw["aov_half"]);
    return aov_request(get("aov"), get("aov_lights"), half, scene);
}

Precision precision_from(const py::handle& obj) {
    if (!py::isinstance<py::str>(obj))
        throw py::type_error("precision: expected a string (precise, native, half or oct16)");
    return parse_precision(obj.cast<std::string>());
}

namespace {

/// ShadeStats: what one call did.
void bind_shade_stats(py::module_& m) {
    py::class_<ShadeStats>(m, "ShadeStats", "What one call did (engine.hpp ShadeStats).")
        .def_readonly("kernel_ms", &ShadeStats::kernel_ms, "device time of the shading (and culling) kernels")
        .def_readonly("total_ms", &ShadeStats::total_ms, "wall time of the call, waiting for the engine's lock included")
        .def_readonly("build_ms", &ShadeStats::build_ms, "program build time in this call (0 on a cache hit)")
        .def_readonly("cache_hit", &ShadeStats::cache_hit)
        .def_property_readonly("tier", [](const ShadeStats& s) { return to_string(s.tier); },
                               "the program that shaded: 'specialised', or 'general' while it builds")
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
                            py::arg("tier") = to_string(s.tier),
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
}

/// The Engine's construction, devices, caches and build waits.
void def_engine_basics(py::class_<Engine>& engine) {
    engine.def(py::init([](const std::string& device, const std::string& build_options, const std::string& dump_dir,
                         int vector_width, std::size_t program_cache_capacity, bool tiered) {
                 EngineOptions o;
                 o.device = device;
                 o.build_options = build_options;
                 o.dump_dir = dump_dir;
                 o.vector_width = vector_width;
                 o.program_cache_capacity = program_cache_capacity;
                 o.tiered = tiered;
                 opencl_guard();
                 py::gil_scoped_release release;
                 return std::make_unique<Engine>(o);
             }),
             py::arg("device") = "", py::arg("build_options") = "", py::arg("dump_dir") = "",
             py::arg("vector_width") = 0, py::arg("program_cache_capacity") = 32, py::arg("tiered") = true)
        .def_static("list_devices", [] {
            opencl_guard();
            py::list l;
            for (const DeviceInfo& d : Engine::list_devices()) l.append(device_dict(d));
            return l;
        })
        .def("_constructed",
             [](const py::handle& self) {
                 // Whether __init__ ran: Engine.__new__(Engine) alone leaves no C++ object,
                 // and every other method would read garbage (clshade/__init__.py guards them).
                 auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
                 return inst->get_value_and_holder(py::detail::get_type_info(typeid(Engine))).holder_constructed();
             })
        .def_property_readonly("device", [](const Engine& e) { return device_dict(e.device()); })
        .def("last_stats", &Engine::last_stats)
        .def("cache_stats", [](const Engine& e) {
            const ProgramCacheStats s = e.cache_stats();
            return py::dict(py::arg("builds") = s.builds, py::arg("hits") = s.hits,
                            py::arg("build_ms_total") = s.build_ms_total, py::arg("evictions") = s.evictions,
                            py::arg("entries") = s.entries, py::arg("capacity") = s.capacity,
                            py::arg("background_builds") = s.background_builds);
        })
        .def(
            "wait_for_builds",
            [](const Engine& e) {
                py::gil_scoped_release release;
                e.wait_for_builds();
            },
            "Waits until the programs building in the background (build tiers) are built.");
}

/// The Engine's shading methods (shade, shade_layers, prepare, meshes), each with the
/// shade options.
void def_engine_shading(py::class_<Engine>& engine) {
    def_with_options(
        engine, "shade",
        [](Engine& e, const py::object& gbuffer, const py::object& scene, CLSHADE_PY_OPTION_PARAMS,
           const py::object& out) {
            std::vector<Layer> layers;
            ShadeStats stats;
            return shade_image(e, gbuffer, scene, CLSHADE_PY_OPTION_VALUES, out, py::none(), py::none(), false, layers,
                               stats);
        },
        std::make_tuple(py::arg("gbuffer"), py::arg("scene")), std::make_tuple(py::arg("out") = py::none()),
        kShadeDoc);
    def_with_options(
        engine, "shade_layers",
        [](Engine& e, const py::object& gbuffer, const py::object& scene, CLSHADE_PY_OPTION_PARAMS,
           const py::object& aov, const py::object& aov_lights, bool aov_half) {
            std::vector<Layer> layers;
            ShadeStats stats;
            py::object image = shade_image(e, gbuffer, scene, CLSHADE_PY_OPTION_VALUES, py::none(), aov, aov_lights,
                                           aov_half, layers, stats);
            py::dict d = layers_dict(std::move(layers));
            return py::module_::import("clshade._image").attr("ShadeResult")(image, d, stats);
        },
        std::make_tuple(py::arg("gbuffer"), py::arg("scene")),
        std::make_tuple(py::arg("aov") = py::none(), py::arg("aov_lights") = py::none(), py::arg("aov_half") = false),
        kShadeLayersDoc);
    def_with_options(
        engine, "prepare",
        [](Engine& e, const py::object& gbuffer, const py::object& scene, CLSHADE_PY_OPTION_PARAMS) {
            return prepare(e, gbuffer, scene, CLSHADE_PY_OPTION_VALUES);
        },
        std::make_tuple(py::arg("gbuffer"), py::arg("scene")), std::tuple<>(),
        "Builds (or finds in the cache) the program shade() would use, without shading; "
        "takes shade()'s options and returns ShadeStats (build_ms, cache_hit, build_options).");
    def_mesh<false>(engine, "shade_vertices");
    def_mesh<true>(engine, "shade_facets");
}

} // namespace

void bind_engine(py::module_& m) {
    std::vector<std::string> precisions;
    for (Precision p : all_precisions()) precisions.push_back(to_string(p));
    m.attr("PRECISIONS") = py::tuple(py::cast(precisions));

    bind_shade_stats(m);

    py::class_<Engine> engine(m, "Engine", R"doc(
The OpenCL engine: PoCL's CPU device unless `device` (a case-insensitive substring of
"platform / device") or CLSHADE_DEVICE says otherwise. One Engine may be shared by
threads; its calls are serialised (use one Engine per thread to shade in parallel).)doc");
    def_engine_basics(engine);
    def_engine_shading(engine);
}

} // namespace clshade::py_binding
