// The OpenCL engine: device choice, the program cache, record packing and dispatch.
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <thread>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include <glm/geometric.hpp>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "engine/features.hpp"
#include "engine/kernel_source.hpp"
#include "engine/opencl.hpp"
#include "types.h"

namespace clshade {

// The records crossing to the kernels: one definition (kernels/types.h), checked here.
static_assert(sizeof(cls_dir_light) == 8 * 4);
static_assert(sizeof(cls_pos_light) == 24 * 4);
static_assert(offsetof(cls_pos_light, ax) == 14 * 4);
static_assert(offsetof(cls_pos_light, cull_radius) == 20 * 4);
static_assert(sizeof(cls_material) == 12 * 4);
static_assert(offsetof(cls_material, shininess) == 9 * 4);
static_assert(sizeof(cls_frame) == 24 * 4);
static_assert(offsetof(cls_frame, fog_mode) == 23 * 4);
static_assert(offsetof(cls_frame, width) == 14 * 4);
static_assert(offsetof(cls_frame, cull_words) == 22 * 4);

const char* to_string(Precision p) noexcept {
    switch (p) {
    case Precision::Precise: return "precise";
    case Precision::Native: return "native";
    case Precision::Fast: return "fast";
    case Precision::Half: return "half";
    case Precision::Oct16: return "oct16";
    }
    return "?";
}

std::vector<Precision> all_precisions() {
    return {Precision::Precise, Precision::Native, Precision::Fast, Precision::Half, Precision::Oct16};
}

Precision parse_precision(const std::string& name) {
    for (Precision p : all_precisions())
        if (name == to_string(p)) return p;
    throw ValidationError("precision", "unknown precision mode '" + name +
                                           "' (expected precise, native, fast, half or oct16)");
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string env(const char* name) {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
}

const char* kNoPlatform =
    "no OpenCL platform found: install an OpenCL driver, e.g. PoCL's CPU device "
    "(Debian: apt-get install pocl-opencl-icd)";

/// A double as a float pair hi + lo (about 48 significant bits). The volatile keeps
/// the rounding to float: GCC 12 at -O2 was seen to vectorise three of these calls and
/// fold (double)(float)x back to x, which made every lo part 0.
void split(double x, float& hi, float& lo) {
    volatile float h = float(x);
    hi = h;
    lo = float(x - double(h));
}

float to_float_sat(double x) {
    const double big = std::numeric_limits<float>::max();
    if (!(x < big)) return std::numeric_limits<float>::max();
    return float(std::max(x, 0.0));
}

/// f(begin, end) over [0, n) in contiguous blocks on every hardware thread.
template <class F>
void parallel_for(std::size_t n, F&& f) {
    const std::size_t threads = std::max(1u, std::thread::hardware_concurrency());
    if (threads == 1 || n < 65536) {
        f(std::size_t(0), n);
        return;
    }
    std::vector<std::thread> pool;
    const std::size_t block = (n + threads - 1) / threads;
    for (std::size_t t = 1; t < threads; ++t) {
        const std::size_t lo = std::min(n, t * block), hi = std::min(n, lo + block);
        pool.emplace_back([&f, lo, hi] { f(lo, hi); });
    }
    f(std::size_t(0), std::min(n, block));
    for (std::thread& t : pool) t.join();
}

struct Selected {
    cl::Platform platform;
    cl::Device device;
    DeviceInfo info;
};

DeviceInfo info_of(const cl::Platform& p, const cl::Device& d) {
    DeviceInfo i;
    i.platform = p.getInfo<CL_PLATFORM_NAME>();
    i.name = d.getInfo<CL_DEVICE_NAME>();
    i.version = d.getInfo<CL_DEVICE_VERSION>();
    i.compute_units = int(d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>());
    i.is_cpu = (d.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
    return i;
}

std::vector<std::pair<cl::Platform, cl::Device>> all_devices() {
    std::vector<cl::Platform> platforms;
    try {
        cl::Platform::get(&platforms);
    } catch (const cl::Error&) {
        throw DeviceError(kNoPlatform);
    }
    if (platforms.empty()) throw DeviceError(kNoPlatform);
    std::vector<std::pair<cl::Platform, cl::Device>> out;
    for (const cl::Platform& p : platforms) {
        std::vector<cl::Device> devs;
        try {
            p.getDevices(CL_DEVICE_TYPE_ALL, &devs);
        } catch (const cl::Error&) {
            continue; // a platform without devices
        }
        for (const cl::Device& d : devs) out.emplace_back(p, d);
    }
    if (out.empty()) throw DeviceError("OpenCL platforms found, but no device on any of them");
    return out;
}

Selected select_device(const std::string& wanted_arg) {
    const auto devices = all_devices();
    std::string wanted = wanted_arg.empty() ? env("CLSHADE_DEVICE") : wanted_arg;
    if (!wanted.empty()) {
        std::string names;
        for (const auto& [p, d] : devices) {
            DeviceInfo i = info_of(p, d);
            const std::string full = i.platform + " / " + i.name;
            if (lower(full).find(lower(wanted)) != std::string::npos) return {p, d, i};
            names += "\n  " + full;
        }
        throw DeviceError("no OpenCL device matches '" + wanted + "'; devices seen:" + names);
    }
    for (const auto& [p, d] : devices) {
        DeviceInfo i = info_of(p, d);
        if (lower(i.platform).find("portable computing language") != std::string::npos && i.is_cpu)
            return {p, d, i};
    }
    return {devices.front().first, devices.front().second, info_of(devices.front().first, devices.front().second)};
}

/// A cl::Buffer over caller memory (CL_MEM_USE_HOST_PTR: no copy on a CPU device),
/// re-created only when the pointer or size changes.
struct HostBuffer {
    const void* ptr = nullptr;
    std::size_t bytes = 0;
    cl_mem_flags flags = 0;
    cl::Buffer buf;
    const cl::Buffer& wrap(const cl::Context& ctx, cl_mem_flags f, const void* p, std::size_t n) {
        if (p != ptr || n != bytes || f != flags || buf() == nullptr) {
            buf = cl::Buffer(ctx, f | CL_MEM_USE_HOST_PTR, n, const_cast<void*>(p));
            ptr = p;
            bytes = n;
            flags = f;
        }
        return buf;
    }
};

/// A device buffer that grows, never shrinks: no per-frame allocation. It remembers what
/// it holds, so records that did not change since the last frame are not sent again.
struct GrowBuffer {
    std::size_t bytes = 0;
    cl::Buffer buf;
    std::vector<unsigned char> held; ///< the bytes last written
    const cl::Buffer& ensure(const cl::Context& ctx, cl_mem_flags f, std::size_t n) {
        n = std::max<std::size_t>(n, 64);
        if (n > bytes) {
            buf = cl::Buffer(ctx, f, n);
            bytes = n;
            held.clear();
        }
        return buf;
    }
    /// Writes `n` bytes at offset 0 unless the buffer already holds exactly them.
    void write(const cl::CommandQueue& q, const void* data, std::size_t n) {
        const auto* p = static_cast<const unsigned char*>(data);
        if (n == 0 || (held.size() == n && std::memcmp(held.data(), p, n) == 0)) return;
        q.enqueueWriteBuffer(buf, CL_TRUE, 0, n, data); // blocking: `data` may be a temporary
        held.assign(p, p + n);
    }
};

struct Program {
    cl::Program program;
    cl::Kernel shade, cull, facets;
    std::string options;
};

/// Everything one dispatch needs, packed from the scene (host side, in double).
struct Packed {
    std::vector<cls_dir_light> dirs;
    std::vector<cls_pos_light> points, spots, areas;
    std::vector<cls_material> materials;
    cls_frame frame{};
    detail::Features features;
};

/// Radius beyond which a light's largest contribution colour * att(d) * 2 (kd + ks
/// <= 2) is below `threshold`; 0 for "unbounded".
double threshold_radius(const Light& l, double threshold) {
    const double cmax = std::max({l.color.x, l.color.y, l.color.z});
    if (cmax <= 0) return 1e-30; // contributes nothing anywhere
    const double target = threshold / (2.0 * cmax); // att(d) <= target
    const double kc = l.attenuation.kc, kl = l.attenuation.kl, kq = l.attenuation.kq;
    const double need = 1.0 / target; // kc + kl d + kq d^2 >= need
    if (kc >= need) return 1e-30;
    double d;
    if (kq > 0) d = (-kl + std::sqrt(kl * kl + 4 * kq * (need - kc))) / (2 * kq);
    else d = (need - kc) / kl;
    return std::max(d, l.radius); // inside the radius att is flat
}

cls_pos_light pack_positional(const Light& l, const glm::dvec3& S, const glm::dvec3& color,
                              const glm::dvec3& origin, const ShadeOptions& o) {
    cls_pos_light r{};
    split(S.x - origin.x, r.sx, r.slx);
    split(S.y - origin.y, r.sy, r.sly);
    split(S.z - origin.z, r.sz, r.slz);
    r.r = to_float_sat(color.x);
    r.g = to_float_sat(color.y);
    r.b = to_float_sat(color.z);
    r.kc = float(l.attenuation.kc);
    r.kl = float(l.attenuation.kl);
    r.kq = float(l.attenuation.kq);
    r.radius = float(l.radius);
    r.inv_range2 = l.range ? float(1.0 / (*l.range * *l.range)) : 0.0f;
    double cull = l.range ? *l.range : 0.0;
    if (o.cull_threshold > 0 && l.type != LightType::Area) {
        const double t = threshold_radius(l, o.cull_threshold);
        cull = cull > 0 ? std::min(cull, t) : t;
    }
    r.cull_radius = float(cull);
    r.exponent = 0;
    return r;
}

/// `origin`: what the G-buffer's positions are relative to (half: the eye it was encoded
/// for; otherwise world space, 0).
Packed pack(const Scene& scene, const ShadeOptions& o, bool has_coverage, bool has_material_plane,
            bool uniform_material, std::uint32_t uniform_index, bool allow_cull,
            const glm::dvec3& origin = glm::dvec3(0.0)) {
    Packed pk;
    detail::Features& ft = pk.features;
    // The generic kernel gathers materials per pixel, unless there is no material plane
    // to gather from (then every pixel has material 0). A coverage plane is data, not a
    // feature: both kernels must know whether it is there.
    if (o.kernel == KernelKind::Generic) uniform_material = !has_material_plane;
    ft.coverage = has_coverage;
    ft.math_mode = detail::math_code(o.precision);
    ft.gb_format = detail::gb_code(o.precision);
    // Half positions are camera-relative (half's range ends at 65504); the others are
    // world space and the hi/lo pairs do the extended-precision subtraction.

    for (const Light& l : scene.lights) {
        switch (l.type) {
        case LightType::Ambient: break;
        case LightType::Directional: {
            cls_dir_light d{};
            const glm::dvec3 L = -glm::normalize(l.direction);
            d.lx = float(L.x); d.ly = float(L.y); d.lz = float(L.z);
            d.r = to_float_sat(l.color.x); d.g = to_float_sat(l.color.y); d.b = to_float_sat(l.color.z);
            pk.dirs.push_back(d);
            break;
        }
        case LightType::Point: pk.points.push_back(pack_positional(l, l.position, l.color, origin, o)); break;
        case LightType::Spot: {
            cls_pos_light r = pack_positional(l, l.position, l.color, origin, o);
            const glm::dvec3 axis = glm::normalize(l.direction);
            r.ax = float(axis.x); r.ay = float(axis.y); r.az = float(axis.z);
            const double rad = 3.14159265358979323846 / 180.0;
            const double co = std::cos(l.outer_angle * rad), ci = std::cos(l.inner_angle * rad);
            r.cos_outer = float(co);
            const float span = float(ci) - float(co);
            r.inv_cos_span = (l.inner_angle < l.outer_angle && span > 0) ? float(1.0 / (ci - co)) : 0.0f;
            r.exponent = float(l.exponent);
            pk.spots.push_back(r);
            break;
        }
        case LightType::Area: {
            const glm::dvec3 m = glm::normalize(glm::cross(l.u, l.v));
            const int k = l.samples;
            const glm::dvec3 c = l.color / double(k * k);
            for (int a = 0; a < k; ++a)
                for (int b = 0; b < k; ++b) {
                    const double fu = (a + 0.5) / k - 0.5, fw = (b + 0.5) / k - 0.5;
                    const glm::dvec3 S = l.position + fu * l.u + fw * l.v;
                    cls_pos_light r = pack_positional(l, S, c, origin, o);
                    r.ax = float(m.x); r.ay = float(m.y); r.az = float(m.z);
                    pk.areas.push_back(r);
                }
            break;
        }
        }
    }

    const glm::dvec3 Ia = scene.total_ambient();
    auto pack_material = [&](const Material& m) {
        cls_material r{};
        r.ka_ia_r = to_float_sat(m.ka.x * Ia.x);
        r.ka_ia_g = to_float_sat(m.ka.y * Ia.y);
        r.ka_ia_b = to_float_sat(m.ka.z * Ia.z);
        r.kd_r = float(m.kd.x); r.kd_g = float(m.kd.y); r.kd_b = float(m.kd.z);
        r.ks_r = float(m.ks.x); r.ks_g = float(m.ks.y); r.ks_b = float(m.ks.z);
        r.shininess = float(m.shininess);
        return r;
    };
    if (uniform_material) pk.materials.push_back(pack_material(scene.materials.at(uniform_index)));
    else
        for (const Material& m : scene.materials) pk.materials.push_back(pack_material(m));

    cls_frame& f = pk.frame;
    split(scene.eye.x - origin.x, f.ex, f.elx);
    split(scene.eye.y - origin.y, f.ey, f.ely);
    split(scene.eye.z - origin.z, f.ez, f.elz);
    f.bg_r = to_float_sat(scene.background.x);
    f.bg_g = to_float_sat(scene.background.y);
    f.bg_b = to_float_sat(scene.background.z);
    f.fog_r = to_float_sat(scene.fog.color.x);
    f.fog_g = to_float_sat(scene.fog.color.y);
    f.fog_b = to_float_sat(scene.fog.color.z);
    if (scene.fog.mode == FogMode::Linear) {
        f.fog_a = float(scene.fog.end);
        const double span = scene.fog.end - scene.fog.start;
        f.fog_b2 = span > 0 ? float(1.0 / span) : 0.0f;
        if (!(f.fog_b2 < std::numeric_limits<float>::infinity())) f.fog_b2 = 0.0f;
    } else {
        f.fog_a = float(scene.fog.density);
    }
    f.n_dir = cls_uint(pk.dirs.size());
    f.n_point = cls_uint(pk.points.size());
    f.n_spot = cls_uint(pk.spots.size());
    f.n_area = cls_uint(pk.areas.size());
    f.n_materials = cls_uint(pk.materials.size());
    f.fog_mode = cls_uint(detail::fog_code(scene.fog.mode));

    // The feature set: what this scene needs, nothing more.
    if (o.kernel == KernelKind::Specialised) {
        auto count = [](std::size_t n) { return n <= std::size_t(detail::kMaxCompiledCount) ? int(n) : -1; };
        ft.n_dir = count(pk.dirs.size());
        ft.n_point = count(pk.points.size());
        ft.n_spot = count(pk.spots.size());
        ft.n_area = count(pk.areas.size());
        ft.specular = false;
        for (const cls_material& m : pk.materials)
            ft.specular = ft.specular || m.ks_r > 0 || m.ks_g > 0 || m.ks_b > 0;
        ft.blinn = scene.specular == SpecularModel::BlinnPhong;
        if (uniform_material && ft.specular) {
            const double sh = scene.materials.at(uniform_index).shininess;
            if (sh >= 1 && sh <= 64 && sh == std::floor(sh)) ft.spec_int = int(sh);
        }
        ft.att_general = false;
        ft.range = false;
        ft.spot_soft = false;
        ft.spot_exponent = false;
        for (const Light& l : scene.lights) {
            if (l.type == LightType::Ambient || l.type == LightType::Directional) continue;
            ft.att_general = ft.att_general || !(l.attenuation == Attenuation{}) || l.radius > 0;
            ft.range = ft.range || l.range.has_value();
            if (l.type == LightType::Spot) {
                ft.spot_soft = ft.spot_soft || l.inner_angle < l.outer_angle;
                ft.spot_exponent = ft.spot_exponent || l.exponent != 0;
            }
        }
        ft.fog_mode = detail::fog_code(scene.fog.mode);
        ft.uniform_material = uniform_material;
        ft.coverage = has_coverage;
    } else {
        ft.blinn = scene.specular == SpecularModel::BlinnPhong; // a model, not a feature
        ft.uniform_material = uniform_material;                 // only without a material plane
    }
    if (allow_cull && o.cull) {
        for (const auto* v : {&pk.points, &pk.spots})
            for (const cls_pos_light& l : *v) ft.cull = ft.cull || l.cull_radius > 0;
    }
    if (ft.cull) {
        // The culled loop walks a bit mask: counts come from the frame.
        ft.n_point = -1;
        ft.n_spot = -1;
        f.cull_words = cls_uint((pk.points.size() + pk.spots.size() + 31) / 32);
    }
    return pk;
}

std::uint16_t float_to_half(float f) {
    // Round-to-nearest-even float -> IEEE half, saturating to +-65504 (finite input
    // stays finite), denormals kept.
    std::uint32_t x;
    std::memcpy(&x, &f, 4);
    const std::uint32_t sign = (x >> 16) & 0x8000u;
    x &= 0x7fffffffu;
    if (x > 0x7f800000u) return std::uint16_t(sign | 0x7e00u);  // NaN stays NaN (the kernel masks it)
    if (x == 0x7f800000u) return std::uint16_t(sign | 0x7c00u); // Inf stays Inf
    if (x >= 0x477fe000u) return std::uint16_t(sign | 0x7bffu); // finite beyond 65504 saturates
    if (x < 0x38800000u) {                                     // below half's normal range
        if (x < 0x33000000u) return std::uint16_t(sign);       // rounds to 0
        const std::uint32_t e = x >> 23, m = (x & 0x7fffffu) | 0x800000u;
        const std::uint32_t shift = 126 - e; // 14..24
        std::uint32_t h = m >> shift;
        const std::uint32_t rem = m & ((1u << shift) - 1u), half = 1u << (shift - 1);
        if (rem > half || (rem == half && (h & 1u))) ++h;
        return std::uint16_t(sign | h);
    }
    std::uint32_t h = ((x - 0x38000000u) >> 13);
    const std::uint32_t rem = x & 0x1fffu;
    if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;
    return std::uint16_t(sign | h);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx,f16c"))) void floats_to_halves_f16c(const float* in, std::uint16_t* out, std::size_t n) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m128i h = _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), h);
    }
    for (; i < n; ++i) out[i] = float_to_half(in[i]);
}
#endif

/// Round-to-nearest-even float -> half for n values: the F16C instruction where the CPU
/// has it (it rounds finite values beyond 65504 to Inf: those are clamped first), else
/// the portable bit manipulation.
void floats_to_halves(float* in, std::uint16_t* out, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
    static const bool f16c = __builtin_cpu_supports("f16c") && __builtin_cpu_supports("avx");
    if (f16c) {
        for (std::size_t i = 0; i < n; ++i) // finite input must stay finite (docs/model.md)
            if (std::fabs(in[i]) > 65504.0f && std::fabs(in[i]) <= std::numeric_limits<float>::max())
                in[i] = std::copysign(65504.0f, in[i]);
        floats_to_halves_f16c(in, out, n);
        return;
    }
#endif
    for (std::size_t i = 0; i < n; ++i) out[i] = float_to_half(in[i]);
}

/// Octahedral encoding of a normal (any length, not zero) into 2 x 16 bits.
std::uint32_t oct_encode(float x, float y, float z) {
    const float s = std::fabs(x) + std::fabs(y) + std::fabs(z);
    float u = x / s, v = y / s;
    if (z < 0) {
        const float ou = (1 - std::fabs(v)) * (u >= 0 ? 1.f : -1.f);
        const float ov = (1 - std::fabs(u)) * (v >= 0 ? 1.f : -1.f);
        u = ou;
        v = ov;
    }
    auto q = [](float t) {
        return std::uint32_t(std::lround(std::clamp((t + 1.0f) * 0.5f, 0.0f, 1.0f) * 65535.0f));
    };
    return q(u) | (q(v) << 16);
}

/// Half G-buffer: positions relative to `eye` (half's range ends at 65504) and unit
/// normals (normalised in double first, so any length keeps its direction), both
/// cores, one pass.
void encode_half(const GBuffer& g, const glm::dvec3& eye, std::size_t padded,
                 std::array<AlignedVector<std::uint16_t>, 6>& half_planes) {
    for (auto& h : half_planes) h.resize(padded);
    parallel_for(padded, [&](std::size_t lo, std::size_t hi) {
        constexpr std::size_t kBlock = 1024;
        alignas(64) float tmp[6][kBlock];
        for (std::size_t b = lo; b < hi; b += kBlock) {
            const std::size_t n = std::min(kBlock, hi - b);
            for (std::size_t i = 0; i < n; ++i) { // vectorised by the compiler
                const std::size_t j = b + i;
                tmp[0][i] = float(double(g.px[j]) - eye.x);
                tmp[1][i] = float(double(g.py[j]) - eye.y);
                tmp[2][i] = float(double(g.pz[j]) - eye.z);
                const double x = g.nx[j], y = g.ny[j], z = g.nz[j];
                const double m = std::max(std::fabs(x), std::max(std::fabs(y), std::fabs(z)));
                // In double, dividing by the largest component first: any length,
                // 1e-30 or 1e30 or denormal, keeps its direction; then normalise.
                const bool keep = m > 0 && m <= std::numeric_limits<double>::max();
                const double k = keep ? 1.0 / m : 1.0;
                const double ux = x * k, uy = y * k, uz = z * k;
                const double inv = 1.0 / std::sqrt(std::max(ux * ux + uy * uy + uz * uz, 1e-30));
                tmp[3][i] = keep ? float(ux * inv) : float(x); // zero and non-finite stay
                tmp[4][i] = keep ? float(uy * inv) : float(y);
                tmp[5][i] = keep ? float(uz * inv) : float(z);
            }
            for (int c = 0; c < 6; ++c) floats_to_halves(tmp[c], half_planes[std::size_t(c)].data() + b, n);
        }
    });
}

/// Octahedral normals and an explicit coverage plane; returns how many lit pixels
/// had a NaN/Inf normal (those become background, counted).
std::size_t encode_oct(const GBuffer& g, std::size_t padded, AlignedVector<std::uint32_t>& oct_plane,
                       AlignedVector<float>& cov_plane) {
    oct_plane.resize(padded);
    cov_plane.resize(padded);
    const std::size_t npix = g.pixel_count();
    std::atomic<std::size_t> bad{0};
    parallel_for(padded, [&](std::size_t lo, std::size_t hi) {
        std::size_t local_bad = 0;
        for (std::size_t i = lo; i < hi; ++i) {
            bool bg = i >= npix || g.is_background(i);
            if (!bg && !(std::isfinite(g.nx[i]) && std::isfinite(g.ny[i]) && std::isfinite(g.nz[i]))) {
                ++local_bad;
                bg = true;
            }
            oct_plane[i] = bg ? 0u : oct_encode(g.nx[i], g.ny[i], g.nz[i]);
            cov_plane[i] = bg ? 0.0f : 1.0f;
        }
        bad += local_bad;
    });
    return bad;
}

/// Lit pixels with a NaN/Inf input; the first (scanline order) as an error's field and
/// message. With `first_only`, stops there (and returns 1).
std::size_t find_invalid(const GBuffer& g, std::string& field, std::string& message, bool first_only) {
    const AlignedVector<float>* planes[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    const char* names[6] = {"P.x", "P.y", "P.z", "N.x", "N.y", "N.z"};
    std::size_t count = 0;
    for (std::size_t i = 0; i < g.pixel_count(); ++i) {
        if (g.is_background(i)) continue;
        for (int c = 0; c < 6; ++c) {
            const float v = (*planes[c])[i];
            if (std::isfinite(v)) continue;
            if (count++ == 0) {
                std::ostringstream o;
                o << v << " at pixel (" << i % std::size_t(g.width) << ", " << i / std::size_t(g.width)
                  << ") (the first in scanline order; ShadeOptions::mask_invalid shades such pixels as background)";
                field = std::string("gbuffer.") + names[c];
                message = o.str();
                if (first_only) return 1;
            }
            break;
        }
    }
    if (count == 0) {
        field = "gbuffer";
        message = "non-finite values at lit pixels";
    }
    return count;
}

/// What one deferred dispatch reads, in the kernel's storage format: host memory that
/// a CPU device uses in place.
struct DispatchInputs {
    int width = 0, height = 0;
    int gb_format = 0;                 ///< 0 float, 1 half, 2 float positions + oct16 normals
    const void* planes[6] = {};        ///< px py pz nx ny nz (oct16: nx is the packed plane)
    std::size_t plane_bytes = 0;       ///< bytes of each plane, padded
    const std::uint32_t* material = nullptr; ///< null: every pixel has material 0
    bool uniform_material = true;
    std::uint32_t first_material = 0;
    const float* coverage = nullptr;   ///< null: none
    glm::dvec3 origin{0.0};            ///< positions are relative to it (half)
    std::size_t host_invalid = 0;      ///< lit pixels the encoding made background (oct16)
};

ValidationError material_error(std::uint32_t index, std::size_t pixel, int width, std::size_t count) {
    const std::size_t w = std::size_t(std::max(width, 1));
    return ValidationError("material", "index " + std::to_string(index) + " at pixel (" + std::to_string(pixel % w) +
                                           ", " + std::to_string(pixel / w) + ") is out of range: the scene has " +
                                           std::to_string(count) + " materials");
}

} // namespace

struct EncodedGBuffer::Data {
    int width = 0, height = 0;
    Precision precision = Precision::Precise;
    dvec3 origin{0.0};
    std::array<AlignedVector<float>, 6> float_planes;          ///< float formats (oct16: positions)
    std::array<AlignedVector<std::uint16_t>, 6> half_planes;   ///< half
    AlignedVector<std::uint32_t> oct_plane;                    ///< oct16 normals
    AlignedVector<float> coverage;                             ///< oct16: always; else as given
    AlignedVector<std::uint32_t> material;                     ///< empty: all 0
    bool uniform_material = true;
    std::uint32_t first_material = 0;
    bool has_lit_material = false;       ///< some lit pixel has a material index
    std::uint32_t max_lit_material = 0;  ///< the largest index at a lit pixel
    std::size_t max_lit_material_pixel = 0;
    std::size_t host_invalid = 0;        ///< oct16: NaN/Inf normals made background
    std::size_t invalid_pixels = 0;      ///< lit pixels with NaN/Inf input
    std::string invalid_field, invalid_message; ///< the first of them, as an error
};

struct Engine::Impl {
    EngineOptions options;
    Selected sel;
    cl::Context context;
    cl::CommandQueue queue;
    std::map<std::string, std::shared_ptr<Program>> cache;
    ProgramCacheStats cache_stats;
    ShadeStats last;
    std::array<HostBuffer, 8> inputs;
    HostBuffer output;
    GrowBuffer dirs, points, spots, areas, materials, masks, dummy_material;
    std::array<GrowBuffer, 6> facet_pts;
    GrowBuffer facet_idx;
    GrowBuffer invalid_counter;
    cls_uint invalid_total = 0; ///< the counter's value after the last dispatch
    // Compressed G-buffers are encoded into these (engine-owned, reused).
    std::array<AlignedVector<std::uint16_t>, 6> half_planes;
    AlignedVector<std::uint32_t> oct_plane;
    AlignedVector<float> cov_plane;

    explicit Impl(EngineOptions o) : options(std::move(o)) {
        if (options.vector_width != 0 && options.vector_width != 1 && options.vector_width != 16)
            throw ValidationError("vector_width", "must be 0 (auto), 1 or 16, got " + std::to_string(options.vector_width));
        sel = select_device(options.device);
        try {
            context = cl::Context(sel.device);
            queue = cl::CommandQueue(context, sel.device, CL_QUEUE_PROFILING_ENABLE);
        } catch (const cl::Error& e) {
            throw DeviceError("cannot open OpenCL device '" + sel.info.name + "': " + detail::describe(e));
        }
    }

    int vector_width() const {
        if (options.vector_width == 1 || options.vector_width == 16) return options.vector_width;
        return sel.info.is_cpu ? 16 : 1;
    }

    void set_shape(detail::Features& ft) const {
        ft.vw = vector_width();
        ft.pixvec = ft.vw >= 16 ? 2 : 1;
    }

    std::shared_ptr<Program> program_for(detail::Features ft, double& build_ms, bool& hit) {
        set_shape(ft);
        std::string opts = "-cl-std=CL1.2 " + ft.math_options();
        if (!options.build_options.empty()) opts += " " + options.build_options;
        const std::string env_opts = env("CLSHADE_BUILD_OPTIONS");
        if (!env_opts.empty()) opts += " " + env_opts;
        const std::string prolog = "/* clshade specialised program */\n" + ft.defines();
        const std::string key = prolog + "|" + opts;
        if (auto it = cache.find(key); it != cache.end()) {
            ++cache_stats.hits;
            hit = true;
            build_ms = 0;
            return it->second;
        }
        hit = false;
        const auto t0 = Clock::now();
        const std::string source =
            detail::assemble_source(prolog, {"deferred.cl", "cull.cl", "vertex.cl"});
        auto prog = std::make_shared<Program>();
        prog->options = opts;
        std::string log;
        try {
            prog->program = cl::Program(context, source);
            try {
                prog->program.build({sel.device}, opts.c_str());
            } catch (const cl::Error&) {
                log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(sel.device);
                dump(key, source, opts, log);
                throw BuildError("clshade: kernel program failed to build on '" + sel.info.name + "'",
                                 log, opts);
            }
            log = prog->program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(sel.device);
            prog->shade = cl::Kernel(prog->program, "shade_deferred");
            prog->cull = cl::Kernel(prog->program, "cull_tiles");
            prog->facets = cl::Kernel(prog->program, "facet_points");
        } catch (const cl::Error& e) {
            throw DeviceError("building the kernel program: " + detail::describe(e));
        }
        dump(key, source, opts, log);
        build_ms = ms_since(t0);
        ++cache_stats.builds;
        cache_stats.build_ms_total += build_ms;
        cache.emplace(key, prog);
        return prog;
    }

    void dump(const std::string& key, const std::string& source, const std::string& opts,
              const std::string& log) const {
        const std::string dir = options.dump_dir.empty() ? env("CLSHADE_DUMP_DIR") : options.dump_dir;
        if (dir.empty()) return;
        std::ostringstream name;
        name << dir << "/clshade_" << std::hex << std::hash<std::string>{}(key);
        std::ofstream(name.str() + ".cl") << source;
        std::ofstream(name.str() + ".options") << opts << '\n';
        std::ofstream(name.str() + ".log") << log;
    }

    template <class T>
    const cl::Buffer& upload(GrowBuffer& b, const std::vector<T>& v) {
        const cl::Buffer& buf = b.ensure(context, CL_MEM_READ_ONLY, v.size() * sizeof(T));
        b.write(queue, v.data(), v.size() * sizeof(T));
        return buf;
    }

    /// The first lit pixel with a NaN/Inf input, as an error (only runs when the kernel
    /// counted some: the common case pays nothing).
    [[noreturn]] static void report_invalid(const GBuffer& g) {
        std::string field, message;
        find_invalid(g, field, message, true);
        throw ValidationError(field, message);
    }

    /// One deferred dispatch over an SoA point set (a G-buffer, vertices or facets).
    /// `out` receives 3 floats per point (padded).
    void dispatch(const GBuffer& g, const Scene& scene, const ShadeOptions& o, float* out,
                  std::size_t out_floats, bool allow_cull, double& kernel_ms) {
        const std::size_t npix = g.pixel_count();
        const std::size_t padded = padded_pixels(npix);
        DispatchInputs in;
        in.width = g.width;
        in.height = g.height;
        in.gb_format = detail::gb_code(o.precision);

        // Uniform material: no per-pixel gather. The scan also validates indices.
        if (!g.material.empty() && npix > 0) {
            const std::uint32_t first_mat = g.material[0];
            std::uint32_t hi = 0;
            bool same = true;
            for (std::size_t i = 0; i < npix; ++i) {
                const std::uint32_t m = g.material[i];
                hi = std::max(hi, m);
                same &= m == first_mat;
            }
            in.uniform_material = same;
            in.first_material = first_mat;
            if (hi >= scene.materials.size()) {
                for (std::size_t i = 0; i < npix; ++i)
                    if (g.material[i] >= scene.materials.size() && !g.is_background(i))
                        throw material_error(g.material[i], i, g.width, scene.materials.size());
                // Out-of-range indices only at background pixels: harmless (clamped).
            }
            in.material = g.material.data();
        }

        // Inputs: caller memory in place, or the engine's compressed copy.
        const AlignedVector<float>* src[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
        for (int c = 0; c < 6; ++c) in.planes[c] = src[c]->data();
        in.plane_bytes = padded * sizeof(float);
        if (!g.coverage.empty()) in.coverage = g.coverage.data();
        if (in.gb_format == 1) {
            in.origin = scene.eye;
            encode_half(g, scene.eye, padded, half_planes);
            for (int c = 0; c < 6; ++c) in.planes[c] = half_planes[std::size_t(c)].data();
            in.plane_bytes = padded * 2;
        } else if (in.gb_format == 2) {
            in.host_invalid = encode_oct(g, padded, oct_plane, cov_plane);
            in.planes[3] = in.planes[4] = in.planes[5] = oct_plane.data();
            in.coverage = cov_plane.data();
        }
        run(in, scene, o, out, out_floats, allow_cull, kernel_ms, [&] { report_invalid(g); });
    }

    /// The same from an EncodedGBuffer: nothing is scanned or converted per frame.
    void dispatch(const EncodedGBuffer::Data& e, const Scene& scene, const ShadeOptions& o, float* out,
                  std::size_t out_floats, double& kernel_ms) {
        if (e.has_lit_material && e.max_lit_material >= scene.materials.size())
            throw material_error(e.max_lit_material, e.max_lit_material_pixel, e.width, scene.materials.size());
        if (e.invalid_pixels > 0 && !o.mask_invalid) throw ValidationError(e.invalid_field, e.invalid_message);
        DispatchInputs in;
        in.width = e.width;
        in.height = e.height;
        in.gb_format = detail::gb_code(e.precision);
        in.origin = e.origin;
        const std::size_t padded = padded_pixels(std::size_t(e.width) * std::size_t(e.height));
        if (in.gb_format == 1) {
            for (int c = 0; c < 6; ++c) in.planes[c] = e.half_planes[std::size_t(c)].data();
            in.plane_bytes = padded * 2;
        } else {
            for (int c = 0; c < 6; ++c) in.planes[c] = e.float_planes[std::size_t(c)].data();
            in.plane_bytes = padded * sizeof(float);
            if (in.gb_format == 2) in.planes[3] = in.planes[4] = in.planes[5] = e.oct_plane.data();
        }
        if (!e.coverage.empty()) in.coverage = e.coverage.data();
        if (!e.material.empty()) {
            in.material = e.material.data();
            in.uniform_material = e.uniform_material;
            in.first_material = e.first_material;
        }
        in.host_invalid = e.host_invalid;
        run(in, scene, o, out, out_floats, true, kernel_ms,
            [&] { throw ValidationError(e.invalid_field, e.invalid_message); });
    }

    void run(const DispatchInputs& in, const Scene& scene, const ShadeOptions& o, float* out,
             std::size_t out_floats, bool allow_cull, double& kernel_ms, const std::function<void()>& report) {
        const std::size_t npix = std::size_t(in.width) * std::size_t(in.height);
        const std::size_t padded = padded_pixels(npix);
        const int gbf = in.gb_format;
        const std::uint32_t first_mat = in.first_material < scene.materials.size() ? in.first_material : 0;
        const bool has_material = in.material != nullptr;
        Packed pk = pack(scene, o, in.coverage != nullptr, has_material, has_material ? in.uniform_material : true,
                         first_mat, allow_cull && gbf != 1, in.origin);
        cls_frame& f = pk.frame;
        f.width = cls_uint(in.width);
        f.height = cls_uint(in.height);
        set_shape(pk.features);
        const int tile_w = pk.features.tile_w(), tile_h = detail::Features::tile_h;
        f.tiles_x = cls_uint((in.width + tile_w - 1) / tile_w);
        const cls_uint tiles_y = cls_uint((in.height + tile_h - 1) / tile_h);

        double build_ms = 0;
        bool hit = false;
        auto prog = program_for(pk.features, build_ms, hit);
        last.build_ms += build_ms;
        last.cache_hit = hit;
        last.build_options = prog->options + "\n" + pk.features.defines();

        const cl_mem_flags ro = CL_MEM_READ_ONLY;
        auto wrap = [&](int slot, const void* p, std::size_t bytes) -> const cl::Buffer& {
            return inputs[std::size_t(slot)].wrap(context, ro, p, bytes);
        };
        std::array<cl::Buffer, 6> planes;
        for (int c = 0; c < 6; ++c) {
            const bool shared = gbf == 2 && c > 3; // oct16: one packed normal plane
            planes[std::size_t(c)] = shared ? planes[3] : wrap(c, in.planes[c], in.plane_bytes);
        }
        const std::size_t fb = padded * sizeof(float);
        const std::size_t host_invalid = in.host_invalid;
        const cl::Buffer& mat = !has_material ? upload(dummy_material, std::vector<std::uint32_t>(1, 0u))
                                              : wrap(6, in.material, padded * 4);
        const cl::Buffer& cov = in.coverage != nullptr ? wrap(7, in.coverage, fb) : planes[0];
        const cl::Buffer& dirs_b = upload(dirs, pk.dirs);
        const cl::Buffer& points_b = upload(points, pk.points);
        const cl::Buffer& spots_b = upload(spots, pk.spots);
        const cl::Buffer& areas_b = upload(areas, pk.areas);
        const cl::Buffer& mats_b = upload(materials, pk.materials);
        const std::size_t mask_words = std::size_t(f.tiles_x) * tiles_y * std::max<cls_uint>(f.cull_words, 1);
        const cl::Buffer& masks_b = masks.ensure(context, CL_MEM_READ_WRITE, mask_words * 4);
        const cl::Buffer& out_b = output.wrap(context, CL_MEM_WRITE_ONLY, out, out_floats * sizeof(float));

        std::vector<cl::Event> events;
        const std::size_t per_item = std::size_t(pk.features.vw * pk.features.pixvec);
        if (pk.features.cull) {
            cl::Kernel& k = prog->cull;
            int a = 0;
            for (int c = 0; c < 6; ++c) k.setArg(a++, planes[std::size_t(c)]);
            k.setArg(a++, cov);
            k.setArg(a++, sizeof(cls_frame), &f);
            k.setArg(a++, points_b);
            k.setArg(a++, spots_b);
            k.setArg(a++, masks_b);
            cl::Event ev;
            // One work-item per tile; on a CPU also one per work-group (no work-item loop
            // for PoCL to split into regions).
            queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(f.tiles_x, tiles_y),
                                       per_item > 1 ? cl::NDRange(1, 1) : cl::NullRange,
                                       nullptr, &ev);
            events.push_back(ev);
        }
        cl::Kernel& k = prog->shade;
        int a = 0;
        for (int c = 0; c < 6; ++c) k.setArg(a++, planes[std::size_t(c)]);
        k.setArg(a++, mat);
        k.setArg(a++, cov);
        k.setArg(a++, out_b);
        k.setArg(a++, sizeof(cls_frame), &f);
        k.setArg(a++, dirs_b);
        k.setArg(a++, points_b);
        k.setArg(a++, spots_b);
        k.setArg(a++, areas_b);
        k.setArg(a++, mats_b);
        k.setArg(a++, masks_b);
        // The counter only ever grows: a frame's count is the difference (mod 2^32), so no
        // command resets it per frame.
        const bool fresh = invalid_counter.bytes == 0;
        const cl::Buffer& counter = invalid_counter.ensure(context, CL_MEM_READ_WRITE, 4);
        if (fresh) {
            const cls_uint zero = 0;
            queue.enqueueWriteBuffer(counter, CL_TRUE, 0, 4, &zero);
            invalid_total = 0;
        }
        k.setArg(a++, counter);
        cl::Event ev;
        if (pk.features.cull) {
            if (per_item > 1) { // CPU: one work-item per tile, looping over its rows
                queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(f.tiles_x, tiles_y), cl::NDRange(1, 1),
                                           nullptr, &ev);
            } else { // GPU: a work-group per tile, a work-item per pixel
                const std::size_t lx = std::size_t(tile_w), ly = std::size_t(tile_h);
                queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(std::size_t(f.tiles_x) * lx, tiles_y * ly),
                                           cl::NDRange(lx, ly), nullptr, &ev);
            }
        } else {
            const std::size_t local = per_item == 1 ? 256 : 1;
            const std::size_t per_work_item = per_item * std::size_t(pk.features.chunks());
            std::size_t items = (npix + per_work_item - 1) / per_work_item;
            items = (items + local - 1) / local * local;
            if (items > 0)
                queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(items), cl::NDRange(local), nullptr, &ev);
        }
        if (ev() != nullptr) events.push_back(ev);
        // Map/unmap: makes the results visible in the caller's memory (no copy on a CPU).
        // One blocking call waits for all three (an in-order queue): each blocking call
        // is a round trip through PoCL's worker threads.
        void* mapped = queue.enqueueMapBuffer(out_b, CL_FALSE, CL_MAP_READ, 0, out_floats * sizeof(float));
        queue.enqueueUnmapMemObject(out_b, mapped);
        cls_uint total = 0;
        queue.enqueueReadBuffer(counter, CL_TRUE, 0, 4, &total);
        const cls_uint invalid = total - invalid_total;
        invalid_total = total;
        last.invalid_pixels += invalid + host_invalid;
        if (invalid + host_invalid > 0 && !o.mask_invalid) report();
        for (cl::Event& e : events) {
            const auto t0 = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
            const auto t1 = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
            kernel_ms += double(t1 - t0) * 1e-6;
        }
        last.lights_per_pixel = double(pk.points.size() + pk.spots.size() + pk.areas.size() + pk.dirs.size());
        if (pk.features.cull && mask_words > 0) {
            std::vector<cls_uint> m(mask_words);
            queue.enqueueReadBuffer(masks_b, CL_TRUE, 0, mask_words * 4, m.data());
            std::size_t bits = 0, tiles = 0;
            const std::size_t words = f.cull_words;
            for (std::size_t t = 0; t < std::size_t(f.tiles_x) * tiles_y; ++t) {
                std::size_t b = 0;
                for (std::size_t w = 0; w < words; ++w) b += std::size_t(__builtin_popcount(m[t * words + w]));
                bits += b;
                tiles += 1;
            }
            last.lights_per_pixel = double(bits) / double(std::max<std::size_t>(tiles, 1)) +
                                    double(pk.areas.size() + pk.dirs.size());
        }
    }
};

Engine::Engine(EngineOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

std::vector<DeviceInfo> Engine::list_devices() {
    std::vector<DeviceInfo> out;
    for (const auto& [p, d] : all_devices()) out.push_back(info_of(p, d));
    return out;
}

const DeviceInfo& Engine::device() const { return impl_->sel.info; }
const ShadeStats& Engine::last_stats() const { return impl_->last; }
ProgramCacheStats Engine::cache_stats() const { return impl_->cache_stats; }

Image Engine::shade(const GBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
    Image out(gbuffer.width, gbuffer.height);
    shade(gbuffer, scene, out, options);
    return out;
}

namespace {
void check_gbuffer(const GBuffer& g) {
    if (g.width < 0 || g.height < 0)
        throw ValidationError("gbuffer", "negative size " + std::to_string(g.width) + " x " + std::to_string(g.height));
    const std::size_t need = padded_pixels(g.pixel_count());
    auto check = [&](const char* name, std::size_t have, bool optional) {
        if (optional && have == 0) return;
        if (have < need)
            throw ValidationError(std::string("gbuffer.") + name,
                                  "holds " + std::to_string(have) + " entries, needs padded_pixels(" +
                                      std::to_string(g.width) + " * " + std::to_string(g.height) +
                                      ") = " + std::to_string(need) + " (construct with GBuffer(w, h))");
    };
    check("px", g.px.size(), false); check("py", g.py.size(), false); check("pz", g.pz.size(), false);
    check("nx", g.nx.size(), false); check("ny", g.ny.size(), false); check("nz", g.nz.size(), false);
    check("material", g.material.size(), true);
    check("coverage", g.coverage.size(), true);
}
} // namespace

void Engine::shade(const GBuffer& gbuffer, const Scene& scene, Image& out, const ShadeOptions& options) {
    const auto t0 = Clock::now();
    validate(scene);
    check_gbuffer(gbuffer);
    if (out.width != gbuffer.width || out.height != gbuffer.height ||
        out.rgb.size() < 3 * padded_pixels(gbuffer.pixel_count()))
        out = Image(gbuffer.width, gbuffer.height);
    impl_->last = ShadeStats{};
    if (gbuffer.pixel_count() == 0) return;
    double kernel_ms = 0;
    try {
        impl_->dispatch(gbuffer, scene, options, out.rgb.data(), out.rgb.size(), true, kernel_ms);
    } catch (const cl::Error& e) {
        throw DeviceError("shading on '" + impl_->sel.info.name + "': " + detail::describe(e));
    }
    impl_->last.kernel_ms = kernel_ms;
    impl_->last.total_ms = ms_since(t0);
}

EncodedGBuffer::EncodedGBuffer(const GBuffer& g, Precision precision, const dvec3& origin) {
    check_gbuffer(g);
    if (!(std::isfinite(origin.x) && std::isfinite(origin.y) && std::isfinite(origin.z)))
        throw ValidationError("origin", "must be finite");
    auto d = std::make_shared<Data>();
    d->width = g.width;
    d->height = g.height;
    d->precision = precision;
    const int gbf = detail::gb_code(precision);
    d->origin = gbf == 1 ? origin : dvec3(0.0);
    const std::size_t npix = g.pixel_count(), padded = padded_pixels(npix);
    auto copy = [padded](const auto& v, auto& dst) { dst.assign(v.begin(), v.begin() + std::ptrdiff_t(padded)); };
    if (!g.material.empty() && npix > 0) {
        copy(g.material, d->material);
        d->first_material = g.material[0];
        for (std::size_t i = 0; i < npix; ++i) {
            const std::uint32_t m = g.material[i];
            d->uniform_material &= m == d->first_material;
            if (g.is_background(i)) continue;
            if (!d->has_lit_material || m > d->max_lit_material) {
                d->max_lit_material = m;
                d->max_lit_material_pixel = i;
            }
            d->has_lit_material = true;
        }
    }
    if (!g.coverage.empty()) copy(g.coverage, d->coverage);
    d->invalid_pixels = find_invalid(g, d->invalid_field, d->invalid_message, false);
    const AlignedVector<float>* src[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    if (gbf == 1) {
        encode_half(g, d->origin, padded, d->half_planes);
    } else {
        for (int c = 0; c < (gbf == 2 ? 3 : 6); ++c) copy(*src[c], d->float_planes[std::size_t(c)]);
        if (gbf == 2) d->host_invalid = encode_oct(g, padded, d->oct_plane, d->coverage);
    }
    d_ = std::move(d);
}

int EncodedGBuffer::width() const { return d_->width; }
int EncodedGBuffer::height() const { return d_->height; }
Precision EncodedGBuffer::precision() const { return d_->precision; }
const dvec3& EncodedGBuffer::origin() const { return d_->origin; }
std::size_t EncodedGBuffer::invalid_pixels() const { return d_->invalid_pixels; }

Image Engine::shade(const EncodedGBuffer& gbuffer, const Scene& scene, const ShadeOptions& options) {
    Image out(gbuffer.width(), gbuffer.height());
    shade(gbuffer, scene, out, options);
    return out;
}

void Engine::shade(const EncodedGBuffer& gbuffer, const Scene& scene, Image& out, const ShadeOptions& options) {
    const auto t0 = Clock::now();
    const EncodedGBuffer::Data& e = *gbuffer.d_;
    if (options.precision != e.precision)
        throw ValidationError("options.precision", std::string("is '") + to_string(options.precision) +
                                                       "' but the G-buffer was encoded for '" +
                                                       to_string(e.precision) + "'");
    validate(scene);
    const std::size_t npix = std::size_t(e.width) * std::size_t(e.height);
    if (out.width != e.width || out.height != e.height || out.rgb.size() < 3 * padded_pixels(npix))
        out = Image(e.width, e.height);
    impl_->last = ShadeStats{};
    if (npix == 0) return;
    double kernel_ms = 0;
    try {
        impl_->dispatch(e, scene, options, out.rgb.data(), out.rgb.size(), kernel_ms);
    } catch (const cl::Error& err) {
        throw DeviceError("shading on '" + impl_->sel.info.name + "': " + detail::describe(err));
    }
    impl_->last.kernel_ms = kernel_ms;
    impl_->last.total_ms = ms_since(t0);
}

namespace {
GBuffer points_gbuffer(std::size_t n) {
    return GBuffer(int(n), n > 0 ? 1 : 0, true, false);
}
} // namespace

std::vector<float> Engine::shade_vertices(const Mesh& mesh, const Scene& scene, const ShadeOptions& options) {
    const auto t0 = Clock::now();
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
    impl_->last = ShadeStats{};
    std::vector<float> out(3 * padded_pixels(n));
    if (n == 0) return {};
    double kernel_ms = 0;
    ShadeOptions o = options;
    o.precision = o.precision == Precision::Half || o.precision == Precision::Oct16 ? Precision::Precise : o.precision;
    try {
        impl_->dispatch(g, scene, o, out.data(), out.size(), false, kernel_ms);
    } catch (const cl::Error& e) {
        throw DeviceError("vertex shading: " + detail::describe(e));
    }
    out.resize(3 * n);
    impl_->last.kernel_ms = kernel_ms;
    impl_->last.total_ms = ms_since(t0);
    return out;
}

std::vector<float> Engine::shade_facets(const Mesh& mesh, const Scene& scene, const ShadeOptions& options) {
    const auto t0 = Clock::now();
    validate(scene);
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangle_count();
    for (std::uint32_t i : mesh.indices)
        if (i >= nv)
            throw ValidationError("mesh.indices", "vertex index " + std::to_string(i) + " out of range (" +
                                                      std::to_string(nv) + " vertices)");
    impl_->last = ShadeStats{};
    if (nt == 0) return {};
    Impl& im = *impl_;
    GBuffer g = points_gbuffer(nt);
    for (std::size_t t = 0; t < nt; ++t) g.material[t] = mesh.material_of(t);
    double kernel_ms = 0;
    ShadeOptions o = options;
    o.precision = o.precision == Precision::Half || o.precision == Precision::Oct16 ? Precision::Precise : o.precision;
    std::vector<float> out(3 * padded_pixels(nt));
    try {
        // Facet centroids and normals on the device, one work-item per triangle.
        std::vector<float> soa[3];
        for (int c = 0; c < 3; ++c) {
            soa[c].resize(std::max<std::size_t>(nv, 1));
            for (std::size_t i = 0; i < nv; ++i) soa[c][i] = mesh.positions[i][c];
        }
        double build_ms = 0;
        bool hit = false;
        Packed pk = pack(scene, o, false, true, false, 0, false);
        auto prog = im.program_for(pk.features, build_ms, hit);
        im.last.build_ms += build_ms;
        cl::Kernel& k = prog->facets;
        int a = 0;
        for (int c = 0; c < 3; ++c) k.setArg(a++, im.upload(im.facet_pts[std::size_t(c)], soa[c]));
        k.setArg(a++, im.upload(im.facet_idx, mesh.indices));
        k.setArg(a++, cls_uint(nt));
        AlignedVector<float>* dst[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
        std::array<cl::Buffer, 6> outs;
        for (int c = 0; c < 6; ++c) {
            outs[std::size_t(c)] = cl::Buffer(im.context, CL_MEM_WRITE_ONLY | CL_MEM_USE_HOST_PTR,
                                              dst[c]->size() * 4, dst[c]->data());
            k.setArg(a++, outs[std::size_t(c)]);
        }
        cl::Event ev;
        im.queue.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(nt), cl::NullRange, nullptr, &ev);
        for (auto& b : outs) {
            void* p = im.queue.enqueueMapBuffer(b, CL_TRUE, CL_MAP_READ, 0, g.px.size() * 4);
            im.queue.enqueueUnmapMemObject(b, p);
        }
        im.queue.finish();
        kernel_ms += double(ev.getProfilingInfo<CL_PROFILING_COMMAND_END>() -
                            ev.getProfilingInfo<CL_PROFILING_COMMAND_START>()) * 1e-6;
        im.dispatch(g, scene, o, out.data(), out.size(), false, kernel_ms);
    } catch (const cl::Error& e) {
        throw DeviceError("facet shading: " + detail::describe(e));
    }
    out.resize(3 * nt);
    im.last.kernel_ms = kernel_ms;
    im.last.total_ms = ms_since(t0);
    return out;
}

} // namespace clshade
