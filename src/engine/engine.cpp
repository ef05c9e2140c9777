// The engine facade: validation, one lock per engine, statistics, the one shade body of
// an image; the work is in device, program_cache, records, features, frame,
// gbuffer_encoding, kernel_args and dispatch (vertices and facets: engine_meshes.cpp).
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <mutex>

#include "engine/engine_impl.hpp"
#include "engine/features.hpp"
#include "engine/frame.hpp"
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

} // namespace


detail::Dispatcher Engine::Impl::open(const EngineOptions& o) {
    detail::SelectedDevice sel = open_device(o);
    const std::string name = sel.info.name;
    try {
        return detail::Dispatcher(std::move(sel), o);
    } catch (const cl::Error& e) {
        throw DeviceError("cannot open OpenCL device '" + name + "': " + detail::describe(e));
    }
}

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
        if (e.frame.pixel_count() == 0) return;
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

/// What every shade of an image validates first.
void validate_shade(const Scene& scene, const ShadeOptions& o) {
    validate(scene);
    validate(o.aovs, scene);
}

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

template <class MakeInputs, class InvalidError>
ShadeStats Engine::Impl::shade_frame(const detail::Frame& frame, const Scene& scene, Image& out,
                                     std::vector<Layer>& aovs, const ShadeOptions& o, MakeInputs&& make_inputs,
                                     InvalidError&& invalid_error) {
    return locked("shading", o.precision, [&](ShadeStats& st) {
        const std::size_t npix = frame.pixel_count();
        if (out.width != frame.width || out.height != frame.height || out.rgb.size() < 3 * padded_pixels(npix))
            out = Image(frame.width, frame.height);
        float* alpha = prepare_alpha(out, frame.has(detail::kAlpha), o, frame.origin_x, frame.origin_y, frame.display);
        prepare_layers(scene, o, frame.width, frame.height);
        if (npix == 0) return fill_layers(scene, o, out, aovs);
        const detail::FrameInputs in = make_inputs();
        const std::size_t invalid =
            dispatcher.run(in, scene, o, out.rgb.data(), out.rgb.size(), st, alpha,
                           o.aovs.any() ? aov_storage.data() : nullptr, aov_storage.size() * sizeof(float), &aov_grouped);
        fill_layers(scene, o, out, aovs);
        if (invalid > 0 && !o.mask_invalid) throw invalid_error();
    });
}

ShadeStats Engine::shade(const GBuffer& gbuffer, const Scene& scene, Image& out, std::vector<Layer>& aovs,
                         const ShadeOptions& options) {
    Impl& im = impl();
    validate_shade(scene, options);
    detail::check_gbuffer(gbuffer);
    const detail::Frame frame = detail::frame_of(gbuffer);
    return im.shade_frame(
        frame, scene, out, aovs, options,
        [&] { return im.dispatcher.inputs_of(gbuffer, scene, options.precision, options.frame_id); },
        [&] { return detail::first_invalid_error(frame); });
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
    validate_shade(scene, options);
    return im.shade_frame(
        e.frame, scene, out, aovs, options, [&] { return im.dispatcher.inputs_of(e, scene, options); },
        [&] { return ValidationError(e.summary.invalid_field, e.summary.invalid_message); });
}

} // namespace clshade
