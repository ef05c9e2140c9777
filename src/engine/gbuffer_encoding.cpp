#include "engine/gbuffer_encoding.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <clshade/error.hpp>

#include "engine/features.hpp"
#include "util/parallel.hpp"

namespace clshade::detail {
namespace {

/// f(begin, end) over [0, n) in contiguous blocks, one a pool thread (small n: at once).
template <class F>
void parallel_for(std::size_t n, F&& f) {
    if (n < 65536) {
        f(std::size_t(0), n);
        return;
    }
    parallel_blocks(n, pool_threads(), f);
}


} // namespace

void check_gbuffer(const GBuffer& g) {
    if (g.width < 0) throw ValidationError("gbuffer.width", "is negative (" + std::to_string(g.width) + ")");
    if (g.height < 0) throw ValidationError("gbuffer.height", "is negative (" + std::to_string(g.height) + ")");
    const std::size_t need = padded_pixels(g.pixel_count());
    auto check = [&](const char* name, std::size_t have, bool optional) {
        if (optional && have == 0) return;
        if (have < need)
            throw ValidationError(std::string("gbuffer.") + name,
                                  "holds " + std::to_string(have) + " entries, needs padded_pixels(" +
                                      std::to_string(g.width) + " * " + std::to_string(g.height) +
                                      ") = " + std::to_string(need) + " (construct with GBuffer(w, h))");
    };
    const auto planes = float_planes(g);
    for (int r = 0; r <= kAlpha; ++r)
        check(member_name(Role(r)), r == kMaterial ? g.material.size() : planes[std::size_t(r)]->size(), r > kNz);
    for (const Role first : {kKd, kKs}) { // each triple whole, then its sizes
        const AlignedVector<float>* t[3] = {planes[first], planes[first + 1], planes[first + 2]};
        const bool any = !t[0]->empty() || !t[1]->empty() || !t[2]->empty();
        if (any && (t[0]->empty() || t[1]->empty() || t[2]->empty()))
            throw ValidationError(std::string("gbuffer.") + (first == kKd ? "kd" : "ks"),
                                  "has only some of its r, g, b planes (all three or none)");
        for (int c = 0; c < 3; ++c) check(member_name(Role(first + c)), t[c]->size(), true);
    }
    // The colour passes are material data: a value below 0, NaN or Inf at a lit pixel is
    // an input error (docs/model.md section 10), the first named by channel and pixel.
    if (g.kd_r.empty() && g.ks_r.empty()) return;
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 6; ++c) {
            const AlignedVector<float>& plane = *planes[std::size_t(kKdR + c)];
            if (plane.empty()) continue;
            const float v = plane[i];
            if (v >= 0 && v <= std::numeric_limits<float>::max()) continue;
            if (g.is_background(i)) break;
            std::ostringstream o;
            o << "must be finite and >= 0 at lit pixels, got " << v << " at pixel (" << i % std::size_t(g.width)
              << ", " << i / std::size_t(g.width) << ") (the first in scanline order)";
            throw ValidationError(std::string("gbuffer.") + member_name(Role(kKdR + c)), o.str());
        }
}

std::uint32_t oct_encode(float x, float y, float z) {
    const float s = std::fabs(x) + std::fabs(y) + std::fabs(z);
    if (!(s > 0 && s <= std::numeric_limits<float>::max())) return 0u; // no direction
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

/// Half holds offsets up to 65504: a lit point farther from `origin` in a coordinate
/// would be stored as Inf (and shaded as if it had no position). ValidationError at the
/// first such pixel.
void check_half_offsets(const GBuffer& g, const glm::dvec3& origin) {
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        if (g.is_background(i)) continue;
        const double d[3] = {double(g.px[i]) - origin.x, double(g.py[i]) - origin.y, double(g.pz[i]) - origin.z};
        for (int c = 0; c < 3; ++c)
            if (std::isfinite(d[c]) && std::fabs(d[c]) > 65504.0)
                throw ValidationError(std::string("P.") + "XYZ"[c],
                                      "the point at pixel (" + std::to_string(i % std::size_t(g.width)) + ", " +
                                          std::to_string(i / std::size_t(g.width)) + ") lies " +
                                          std::to_string(d[c]) + " from the half origin (the eye, or "
                                          "EncodedGBuffer's origin) in " + "xyz"[c] +
                                          "; half holds offsets up to 65504: use precise or oct16, or an origin "
                                          "nearer the points");
    }
}

void encode_half(const GBuffer& g, const glm::dvec3& eye, std::size_t padded,
                 std::array<AlignedVector<std::uint16_t>, 6>& half_planes) {
    check_half_offsets(g, eye);
    for (auto& h : half_planes) h.resize(padded);
    parallel_for(padded, [&](std::size_t lo, std::size_t hi) {
        constexpr std::size_t kBlock = 1024;
        alignas(64) float tmp[6][kBlock];
        for (std::size_t b = lo; b < hi; b += kBlock) {
            const std::size_t n = std::min(kBlock, hi - b);
            for (std::size_t i = 0; i < n; ++i) { // vectorised by the compiler
                const std::size_t j = b + i;
                // Positions as stored, with or without alpha (docs/model.md section 9).
                tmp[0][i] = float(double(g.px[j]) - eye.x);
                tmp[1][i] = float(double(g.py[j]) - eye.y);
                tmp[2][i] = float(double(g.pz[j]) - eye.z);
                const double x = g.nx[j], y = g.ny[j], z = g.nz[j];
                const double m = std::max(std::fabs(x), std::max(std::fabs(y), std::fabs(z)));
                // In double, dividing by the largest component first: any length,
                // 1e-30 or 1e30 or denormal, keeps its direction; then normalise.
                const bool keep = m > 0 && m <= std::numeric_limits<double>::max();
                const double kn = keep ? 1.0 / m : 1.0;
                const double ux = x * kn, uy = y * kn, uz = z * kn;
                const double inv = 1.0 / std::sqrt(std::max(ux * ux + uy * uy + uz * uz, 1e-30));
                tmp[3][i] = keep ? float(ux * inv) : float(x); // zero and non-finite stay
                tmp[4][i] = keep ? float(uy * inv) : float(y);
                tmp[5][i] = keep ? float(uz * inv) : float(z);
            }
            for (int c = 0; c < 6; ++c) floats_to_halves(tmp[c], half_planes[std::size_t(c)].data() + b, n);
        }
    });
}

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

} // namespace clshade::detail
