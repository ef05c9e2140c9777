#include "engine/frame.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <clshade/error.hpp>

#include "model/background.hpp"

namespace clshade::detail {

std::size_t sample_bytes(SampleFormat f) { return f == SampleFormat::Half ? 2 : 4; }

bool Frame::is_background(std::size_t i) const {
    return detail::is_background(floats(kAlpha), floats(kMask), floats(kNx), floats(kNy), floats(kNz), i);
}

std::array<const AlignedVector<float>*, kRoles> float_planes(const GBuffer& g) {
    return {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz, nullptr, &g.coverage, &g.alpha,
            &g.kd_r, &g.kd_g, &g.kd_b, &g.ks_r, &g.ks_g, &g.ks_b};
}

const char* member_name(Role r) {
    static const char* const names[kRoles] = {"px",    "py",   "pz",   "nx",   "ny",   "nz",   "material", "coverage",
                                              "alpha", "kd_r", "kd_g", "kd_b", "ks_r", "ks_g", "ks_b"};
    return names[r];
}

Frame frame_of(const GBuffer& g) {
    Frame f;
    f.width = g.width;
    f.height = g.height;
    const auto planes = float_planes(g);
    for (int r = 0; r < kRoles; ++r)
        if (planes[r] != nullptr && !planes[r]->empty()) f.planes[std::size_t(r)] = {planes[r]->data(), SampleFormat::Float};
    if (!g.material.empty()) f[kMaterial] = {g.material.data(), SampleFormat::Index};
    f.origin_x = g.origin_x;
    f.origin_y = g.origin_y;
    f.display = g.display;
    return f;
}

ValidationError first_invalid_error(const Frame& f) {
    FrameSummary s;
    summarize(f, SummaryParts{false, false, SummaryParts::Invalid::First}, s);
    return ValidationError(s.invalid_field, s.invalid_message);
}

void throw_material_error(std::uint32_t index, std::size_t pixel, int width, std::size_t count) {
    const std::size_t w = std::size_t(std::max(width, 1));
    throw ValidationError("material", "index " + std::to_string(index) + " at pixel (" + std::to_string(pixel % w) +
                                          ", " + std::to_string(pixel / w) + ") is out of range: the scene has " +
                                          std::to_string(count) + " materials");
}

namespace {

/// Uniform material (no per-pixel gather) and the largest index, in one pass the
/// compiler vectorises.
void material_range(const Frame& f, FrameSummary& s) {
    s.uniform_material = true;
    s.first_material = s.max_material = 0;
    const std::size_t n = f.pixel_count();
    if (!f.has(kMaterial) || n == 0) return;
    const std::uint32_t* mat = f[kMaterial].words();
    const std::uint32_t first = mat[0];
    std::uint32_t hi = 0;
    bool same = true;
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t m = mat[i];
        hi = std::max(hi, m);
        same &= m == first;
    }
    s.uniform_material = same;
    s.first_material = first;
    s.max_material = hi;
}

/// 1 where the pixel is shaded, 0 for background (model/background.hpp), in loops the
/// compiler vectorises: per plane, not per pixel.
void lit_mask(const Frame& f, std::vector<std::uint8_t>& lit) {
    const std::size_t n = f.pixel_count();
    lit.resize(n);
    std::uint8_t* __restrict l = lit.data();
    const float* __restrict x = f.floats(kNx);
    const float* __restrict y = f.floats(kNy);
    const float* __restrict z = f.floats(kNz);
    for (std::size_t i = 0; i < n; ++i) l[i] = std::uint8_t(has_normal(x[i], y[i], z[i]));
    for (const Role r : {kAlpha, kMask}) {
        if (!f.has(r)) continue;
        const float* __restrict c = f.floats(r);
        for (std::size_t i = 0; i < n; ++i) l[i] = std::uint8_t(l[i] & covers(c[i]));
    }
}

/// Lit pixels with a NaN/Inf P or N sample; the first (scanline order) as an error's
/// field and message. With `first_only`, stops there.
void invalid_samples(const Frame& f, bool first_only, FrameSummary& s) {
    const char* names[6] = {"P.x", "P.y", "P.z", "N.x", "N.y", "N.z"};
    s.invalid = 0;
    for (std::size_t i = 0, n = f.pixel_count(); i < n; ++i) {
        if (f.is_background(i)) continue;
        for (int c = 0; c < 6; ++c) {
            const float v = f.floats(Role(c))[i];
            if (std::isfinite(v)) continue;
            if (s.invalid++ == 0) {
                std::ostringstream o;
                o << v << " at pixel (" << i % std::size_t(f.width) << ", " << i / std::size_t(f.width)
                  << ") (the first in scanline order; ShadeOptions::mask_invalid shades such pixels as background)";
                s.invalid_field = std::string("gbuffer.") + names[c];
                s.invalid_message = o.str();
                if (first_only) return;
            }
            break;
        }
    }
    if (s.invalid == 0) {
        s.invalid_field = "gbuffer";
        s.invalid_message = "non-finite values at lit pixels";
    }
}

} // namespace

void summarize(const Frame& f, SummaryParts parts, FrameSummary& s) {
    if (parts.material) material_range(f, s);
    if (parts.lit) lit_mask(f, s.lit);
    if (parts.invalid != SummaryParts::Invalid::None)
        invalid_samples(f, parts.invalid == SummaryParts::Invalid::First, s);
}

} // namespace clshade::detail
