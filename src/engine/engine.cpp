// The engine facade: validation, one lock per engine, statistics, the one shade body of
// an image; the work is in device, program_cache, records, features, frame,
// gbuffer_encoding, kernel_args and dispatch (vertices and facets: engine_meshes.cpp).
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <mutex>

#include <cstring>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "engine/engine_impl.hpp"
#include "engine/features.hpp"
#include "engine/frame.hpp"
#include "engine/half.hpp"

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
    const std::size_t n = o.aovs.count();
    const std::size_t stride = detail::aov_layer_stride(std::size_t(width) * std::size_t(height), o.aovs.half);
    // Halves: two to a float of the buffer (the stride is even). The buffer is kept
    // across frames (no allocation or page faults once it has its size).
    aov_storage.resize(o.aovs.half ? (n * stride + 1) / 2 : n * stride);
    (void)scene;
}

namespace {

using detail::half_to_float;

/// Half bits to float, exactly. F16C where the CPU has it (every x86-64 since 2012:
/// the conversion runs at the speed of memory), bit by bit otherwise. (No Imath here:
/// the engine does not link it, and a static build's pkg-config file does not list it.)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
__attribute__((target("avx,f16c"))) void halves_to_floats_f16c(const std::uint16_t* src, float* dst, std::size_t n) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8)
        _mm256_storeu_ps(dst + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i))));
    for (; i < n; ++i) dst[i] = half_to_float(src[i]);
}
#endif

/// One grouped group (dispatch.hpp): kGroup reds, greens and blues to interleaved RGB.
void interleave_group(const float* src, float* dst) {
    constexpr std::size_t g = detail::kGroup;
    for (std::size_t i = 0; i < g; ++i) {
        dst[3 * i] = src[i];
        dst[3 * i + 1] = src[g + i];
        dst[3 * i + 2] = src[2 * g + i];
    }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// The same with AVX-512: the kernel's interleave (deferred.cl cls_store_rgb), two
/// two-source permutes a vector; halves converted on the way (F16C's AVX-512 form).
__attribute__((target("avx512f"))) void unpack_grouped_avx512(const void* src, bool half, std::size_t step,
                                                               float* dst, std::size_t groups) {
    static_assert(detail::kGroup == 16, "a group is one 16-float vector a channel");
    const __m512i a0 = _mm512_setr_epi32(0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5);
    const __m512i b0 = _mm512_setr_epi32(0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15);
    const __m512i a1 = _mm512_setr_epi32(21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26);
    const __m512i b1 = _mm512_setr_epi32(0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15);
    const __m512i a2 = _mm512_setr_epi32(0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0);
    const __m512i b2 = _mm512_setr_epi32(26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31);
    for (std::size_t b = 0; b < groups; ++b, dst += 48) {
        __m512 r, g, bl;
        if (half) { // (the masked form: GCC 12 warns of the plain one's undefined source)
            const auto* h = static_cast<const std::uint16_t*>(src) + b * step;
            r = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h)));
            g = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h + 16)));
            bl = _mm512_mask_cvtph_ps(_mm512_setzero_ps(), __mmask16(0xFFFF), _mm256_loadu_si256(reinterpret_cast<const __m256i*>(h + 32)));
        } else {
            const float* f = static_cast<const float*>(src) + b * step;
            r = _mm512_loadu_ps(f);
            g = _mm512_loadu_ps(f + 16);
            bl = _mm512_loadu_ps(f + 32);
        }
        _mm512_storeu_ps(dst, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a0, g), b0, bl));
        _mm512_storeu_ps(dst + 16, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a1, g), b1, bl));
        _mm512_storeu_ps(dst + 32, _mm512_permutex2var_ps(_mm512_permutex2var_ps(r, a2, g), b2, bl));
    }
}
#endif

} // namespace

void detail::unpack_grouped_layer(const void* buffer, bool half, std::size_t stride, std::size_t layers,
                                  std::size_t k, float* dst, std::size_t floats) {
    constexpr std::size_t g = 3 * kGroup;
    // A region a layer; `step` is the distance between a layer's groups, in elements.
    (void)layers;
    const std::size_t first = k * stride, step = g;
    const std::size_t groups = floats / g; // floats: 3 x padded pixels, whole groups
    const auto* h = static_cast<const std::uint16_t*>(buffer) + first;
    const float* f = static_cast<const float*>(buffer) + first;
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    static const bool avx512 = __builtin_cpu_supports("avx512f");
    if (avx512) return unpack_grouped_avx512(half ? static_cast<const void*>(h) : f, half, step, dst, groups);
#endif
    float tmp[g];
    for (std::size_t b = 0; b < groups; ++b, dst += g) {
        if (half) halves_to_floats(h + b * step, tmp, g);
        else std::copy_n(f + b * step, g, tmp);
        interleave_group(tmp, dst);
    }
}

void detail::halves_to_floats(const std::uint16_t* src, float* dst, std::size_t n, bool allow_f16c) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    static const bool f16c = detail::cpu_has_f16c(); // clang 14 (the fuzz build) knows no "f16c"
    if (f16c && allow_f16c) return halves_to_floats_f16c(src, dst, n);
#endif
    (void)allow_f16c;
    for (std::size_t i = 0; i < n; ++i) dst[i] = half_to_float(src[i]);
}

void Engine::Impl::fill_layers(const Scene& scene, const ShadeOptions& o, const Image& out, std::vector<Layer>& aovs) {
    const std::vector<std::string> names = aov_layer_names(scene, o.aovs);
    aovs.resize(names.size());
    const std::size_t floats = 3 * padded_pixels(out.pixel_count());
    const std::size_t stride = detail::aov_layer_stride(out.pixel_count(), o.aovs.half);
    for (std::size_t k = 0; k < names.size(); ++k) {
        Layer& l = aovs[k];
        l.name = names[k];
        if (l.image.width != out.width || l.image.height != out.height || l.image.rgb.size() < floats)
            l.image = Image(out.width, out.height);
        l.image.alpha.clear();
        l.image.origin_x = out.origin_x;
        l.image.origin_y = out.origin_y;
        l.image.display = out.display;
        if (aov_storage.empty()) continue;
        if (aov_grouped)
            detail::unpack_grouped_layer(aov_storage.data(), o.aovs.half, stride, names.size(), k, l.image.rgb.data(),
                                         floats);
        else if (o.aovs.half)
            detail::halves_to_floats(reinterpret_cast<const std::uint16_t*>(aov_storage.data()) + k * stride, l.image.rgb.data(),
                             floats);
        else
            std::copy_n(aov_storage.data() + k * stride, floats, l.image.rgb.data());
    }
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
