// The engine facade: validation, one lock per engine, statistics; the work is in
// device, program_cache, records, features, gbuffer_encoding, kernel_args and dispatch.
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <mutex>

#include "engine/dispatch.hpp"
#include "engine/features.hpp"
#include "engine/layers.hpp"

namespace clshade {

static_assert(kPixelPadding == CLS_PIXEL_PADDING, "aligned.hpp and kernels/types.h disagree on the padding");

const char* to_string(Precision p) noexcept {
    switch (p) {
    case Precision::Precise: return "precise";
    case Precision::Native: return "native";
    case Precision::Half: return "half";
    case Precision::Oct16: return "oct16";
    }
    return "?";
}

std::vector<Precision> all_precisions() {
    return {Precision::Precise, Precision::Native, Precision::Half, Precision::Oct16};
}

Precision parse_precision(const std::string& name) {
    for (Precision p : all_precisions())
        if (name == to_string(p)) return p;
    if (name == "fast")
        throw ValidationError("precision", "precision mode 'fast' was removed (it was at most 1.17x faster than "
                                           "precise at 100x the error); expected precise, native, half or oct16");
    throw ValidationError("precision",
                          "unknown precision mode '" + name + "' (expected precise, native, half or oct16)");
}

const char* to_string(ShadowMode m) noexcept { return m == ShadowMode::Exact ? "exact" : "fast"; }

ShadowMode parse_shadow_mode(const std::string& name) {
    if (name == "exact") return ShadowMode::Exact;
    if (name == "fast") return ShadowMode::Fast;
    throw ValidationError("shadows", "unknown shadow mode '" + name + "' (expected exact or fast)");
}

Precision point_precision(Precision p) noexcept {
    return p == Precision::Half || p == Precision::Oct16 ? Precision::Precise : p;
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

detail::SelectedDevice open_device(const EngineOptions& o) {
    if (o.vector_width != 0 && o.vector_width != 1 && o.vector_width != 16)
        throw ValidationError("vector_width", "must be 0 (auto), 1 or 16, got " + std::to_string(o.vector_width));
    if (o.program_cache_capacity == 0) throw ValidationError("program_cache_capacity", "must be at least 1");
    return detail::select_device(o.device);
}

/// The image's alpha plane and windows for a G-buffer with these (docs/model.md section
/// 9): an alpha plane where the input has alpha and the output is premultiplied, none
/// otherwise. Returns the plane to write, or null.
float* prepare_alpha(Image& out, bool has_alpha, const ShadeOptions& o, int origin_x, int origin_y,
                     const Window& display) {
    out.origin_x = origin_x;
    out.origin_y = origin_y;
    out.display = display;
    if (!has_alpha || o.alpha != AlphaOutput::Premultiplied) {
        out.alpha = AlignedVector<float>();
        return nullptr;
    }
    out.alpha.resize(padded_pixels(out.pixel_count()));
    return out.alpha.data();
}

/// A one-row G-buffer of n points (vertices), with a material plane.
GBuffer points_gbuffer(std::size_t n) { return GBuffer(int(n), n > 0 ? 1 : 0, true, false); }

} // namespace

struct Engine::Impl {
    std::mutex mutex; ///< one call at a time: kernels, buffers and the queue are shared
    detail::Dispatcher dispatcher;
    ShadeStats last;
    /// Split outputs land here (one buffer: one kernel argument), then are copied
    /// into the caller's layers.
    AlignedVector<float> aov_storage;
    bool aov_grouped = false; ///< the last dispatch stored its layers grouped (dispatch.hpp)
    void prepare_layers(const Scene& scene, const ShadeOptions& o, int width, int height);
    void fill_layers(const Scene& scene, const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs);

    static detail::Dispatcher open(const EngineOptions& o) {
        detail::SelectedDevice sel = open_device(o);
        const std::string name = sel.info.name;
        try {
            return detail::Dispatcher(std::move(sel), o);
        } catch (const cl::Error& e) {
            throw DeviceError("cannot open OpenCL device '" + name + "': " + detail::describe(e));
        }
    }
    explicit Impl(const EngineOptions& o) : dispatcher(open(o)) {}

    /// Runs `f` under the lock, translating OpenCL errors; records the statistics.
    template <class F>
    ShadeStats locked(const char* what, Precision precision, F&& f) {
        const auto t0 = Clock::now();
        std::lock_guard<std::mutex> lock(mutex);
        ShadeStats st;
        st.precision = precision;
        try {
            f(st);
        } catch (const cl::Error& e) {
            throw DeviceError(std::string(what) + " on '" + dispatcher.info().name + "': " + detail::describe(e));
        }
        st.total_ms = ms_since(t0);
        last = st; // a copy into the same capacity each frame: no allocation
        return st;
    }
};

Engine::Engine(EngineOptions options) : impl_(std::make_unique<Impl>(options)) {}
Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

Engine::Impl& Engine::impl() const {
    if (!impl_) throw Error("clshade::Engine: used after being moved from (assign it a new Engine first)");
    return *impl_;
}

std::vector<DeviceInfo> Engine::list_devices() {
    std::vector<DeviceInfo> out;
    for (const auto& [p, d] : detail::all_devices()) out.push_back(detail::info_of(p, d));
    return out;
}

const DeviceInfo& Engine::device() const { return impl().dispatcher.info(); }

ShadeStats Engine::last_stats() const {
    Impl& im = impl();
    std::lock_guard<std::mutex> lock(im.mutex);
    return im.last;
}

void Engine::wait_for_builds() const { impl().dispatcher.wait_for_builds(); }

ProgramCacheStats Engine::cache_stats() const {
    Impl& im = impl();
    std::lock_guard<std::mutex> lock(im.mutex);
    return im.dispatcher.cache_stats();
}

ShadeStats Engine::prepare(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
    Impl& im = impl();
    validate(scene);
    detail::check_gbuffer(gbuffer);
    return im.locked("preparing", options.precision, [&](ShadeStats& st) {
        if (gbuffer.pixel_count() == 0) return;
        const detail::FrameInputs in = im.dispatcher.inputs_of(gbuffer, scene, options.precision);
        im.dispatcher.prepare(in, scene, options, st);
    });
}

ShadeStats Engine::prepare(const EncodedGBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
    Impl& im = impl();
    validate(scene);
    const EncodedGBuffer::Data& e = *gbuffer.d_;
    return im.locked("preparing", options.precision, [&](ShadeStats& st) {
        if (e.width == 0 || e.height == 0) return;
        im.dispatcher.prepare(im.dispatcher.inputs_of(e, scene, options), scene, options, st);
    });
}

Image Engine::shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options, ShadeStats* stats) {
    detail::check_gbuffer(gbuffer); // before the image is allocated
    Image out(gbuffer.width, gbuffer.height);
    const ShadeStats st = shade(gbuffer, scene, out, options);
    if (stats) *stats = st;
    return out;
}

namespace {

void no_layers(const ShadeOptions& o) {
    if (o.aovs.any())
        throw ValidationError("options.aovs", "split outputs need the Engine::shade() that takes a std::vector<Layer>&");
}

} // namespace

ShadeStats Engine::shade(const GBuffer& gbuffer, const Scene& scene, Image& out, const ShadeOptions& options) {
    no_layers(options);
    std::vector<Layer> none;
    return shade(gbuffer, scene, out, none, options);
}

ShadeStats Engine::shade(const EncodedGBuffer& gbuffer, const Scene& scene, Image& out, const ShadeOptions& options) {
    no_layers(options);
    std::vector<Layer> none;
    return shade(gbuffer, scene, out, none, options);
}

void Engine::Impl::prepare_layers(const Scene& scene, const ShadeOptions& o, int width, int height) {
    detail::prepare_layers(aov_storage, scene, o, width, height);
}

void Engine::Impl::fill_layers(const Scene& scene, const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs) {
    detail::fill_layers(aov_storage, aov_grouped, scene, o, out, aovs);
}

ShadeStats Engine::shade(const GBuffer& gbuffer, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                         const ShadeOptions& options) {
    Impl& im = impl();
    validate(scene);
    validate(options.aovs, scene);
    detail::check_gbuffer(gbuffer);
    return im.locked("shading", options.precision, [&](ShadeStats& st) {
        if (out.width != gbuffer.width || out.height != gbuffer.height ||
            out.rgb.size() < 3 * padded_pixels(gbuffer.pixel_count()))
            out = Image(gbuffer.width, gbuffer.height);
        float* alpha = prepare_alpha(out, gbuffer.has_alpha(), options, gbuffer.origin_x, gbuffer.origin_y,
                                     gbuffer.display);
        im.prepare_layers(scene, options, gbuffer.width, gbuffer.height);
        if (gbuffer.pixel_count() == 0) return im.fill_layers(scene, options, out, aovs);
        const detail::FrameInputs in = im.dispatcher.inputs_of(gbuffer, scene, options.precision, options.frame_id);
        const bool layers = options.aovs.any();
        const std::size_t invalid =
            im.dispatcher.run(in, scene, options, out.rgb.data(), out.rgb.size(), st, alpha,
                              layers ? im.aov_storage.data() : nullptr, im.aov_storage.size() * sizeof(float),
                              &im.aov_grouped);
        im.fill_layers(scene, options, out, aovs);
        if (invalid > 0 && !options.mask_invalid) {
            std::string field, message;
            detail::find_invalid(gbuffer, field, message, true);
            throw ValidationError(field, message);
        }
    });
}

Image Engine::shade(const EncodedGBuffer& gbuffer, const Scene& scene, const ShadeOptions& options,
                    ShadeStats* stats) {
    Image out(gbuffer.width(), gbuffer.height());
    const ShadeStats st = shade(gbuffer, scene, out, options);
    if (stats) *stats = st;
    return out;
}

ShadeStats Engine::shade(const EncodedGBuffer& gbuffer, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                         const ShadeOptions& options) {
    Impl& im = impl();
    const EncodedGBuffer::Data& e = *gbuffer.d_;
    if (options.precision != e.precision)
        throw ValidationError("options.precision", std::string("is '") + to_string(options.precision) +
                                                       "' but the G-buffer was encoded for '" +
                                                       to_string(e.precision) + "'");
    validate(scene);
    validate(options.aovs, scene);
    return im.locked("shading", options.precision, [&](ShadeStats& st) {
        const std::size_t npix = std::size_t(e.width) * std::size_t(e.height);
        if (out.width != e.width || out.height != e.height || out.rgb.size() < 3 * padded_pixels(npix))
            out = Image(e.width, e.height);
        float* alpha = prepare_alpha(out, !e.alpha.empty(), options, e.origin_x, e.origin_y, e.display);
        im.prepare_layers(scene, options, e.width, e.height);
        if (npix == 0) return im.fill_layers(scene, options, out, aovs);
        const detail::FrameInputs in = im.dispatcher.inputs_of(e, scene, options);
        const bool layers = options.aovs.any();
        const std::size_t invalid =
            im.dispatcher.run(in, scene, options, out.rgb.data(), out.rgb.size(), st, alpha,
                              layers ? im.aov_storage.data() : nullptr, im.aov_storage.size() * sizeof(float),
                              &im.aov_grouped);
        im.fill_layers(scene, options, out, aovs);
        if (invalid > 0 && !options.mask_invalid)
            throw ValidationError(e.invalid_field, e.invalid_message);
    });
}

std::vector<float> Engine::shade_vertices(const Mesh& mesh, const Scene& scene, const ShadeOptions& options,
                                          ShadeStats* stats) {
    Impl& im = impl();
    validate(scene);
    const std::size_t n = mesh.positions.size();
    if (mesh.normals.size() != n)
        throw ValidationError("mesh.normals", std::to_string(mesh.normals.size()) + " normals for " +
                                                  std::to_string(n) + " positions");
    GBuffer g = points_gbuffer(n);
    for (std::size_t i = 0; i < n; ++i) {
        g.px[i] = mesh.positions[i].x; g.py[i] = mesh.positions[i].y; g.pz[i] = mesh.positions[i].z;
        g.nx[i] = mesh.normals[i].x; g.ny[i] = mesh.normals[i].y; g.nz[i] = mesh.normals[i].z;
        g.material[i] = mesh.material;
    }
    // With per-triangle materials, a vertex takes the material of its first triangle.
    if (!mesh.triangle_material.empty()) {
        std::vector<bool> set(n, false);
        for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t v = mesh.indices[3 * t + std::size_t(c)];
                if (v < n && !set[v]) { g.material[v] = mesh.triangle_material[t]; set[v] = true; }
            }
    }
    ShadeOptions o = options;
    o.precision = point_precision(options.precision);
    o.aovs = {};
    std::vector<float> out;
    const ShadeStats st = im.locked("vertex shading", o.precision, [&](ShadeStats& s) {
        if (n == 0) return;
        out.resize(3 * padded_pixels(n));
        detail::FrameInputs in = im.dispatcher.inputs_of(g, scene, o.precision);
        in.allow_cull = false;
        if (im.dispatcher.run(in, scene, o, out.data(), out.size(), s) > 0 && !o.mask_invalid) {
            std::string field, message;
            detail::find_invalid(g, field, message, true);
            throw ValidationError(field, message);
        }
        out.resize(3 * n);
    });
    if (stats) *stats = st;
    return out;
}

std::vector<float> Engine::shade_facets(const Mesh& mesh, const Scene& scene, const ShadeOptions& options,
                                        ShadeStats* stats) {
    Impl& im = impl();
    validate(scene);
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangle_count();
    for (std::uint32_t i : mesh.indices)
        if (i >= nv)
            throw ValidationError("mesh.indices", "vertex index " + std::to_string(i) + " out of range (" +
                                                      std::to_string(nv) + " vertices)");
    ShadeOptions o = options;
    o.precision = point_precision(options.precision);
    o.aovs = {};
    std::vector<float> out;
    const ShadeStats st = im.locked("facet shading", o.precision, [&](ShadeStats& s) {
        if (nt == 0) return;
        out.resize(3 * padded_pixels(nt));
        const detail::FrameInputs in = im.dispatcher.facet_inputs(mesh, scene, o, s);
        if (im.dispatcher.run(in, scene, o, out.data(), out.size(), s) > 0 && !o.mask_invalid) {
            std::string field, message;
            detail::find_invalid(im.dispatcher.read_facets(in), field, message, true);
            throw ValidationError(field, message);
        }
        out.resize(3 * nt);
    });
    if (stats) *stats = st;
    return out;
}

} // namespace clshade
