#include <clshade/gbuffer.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <clshade/error.hpp>

#include "model/background.hpp"

namespace clshade {

GBuffer::GBuffer(int w, int h, bool with_material, bool with_coverage) : width(w), height(h) {
    const std::size_t n = padded_pixels(pixel_count());
    for (auto* a : {&px, &py, &pz, &nx, &ny, &nz}) a->assign(n, 0.0f);
    if (with_material) material.assign(n, 0u);
    if (with_coverage) coverage.assign(n, 0.0f);
}

bool GBuffer::is_background(std::size_t i) const {
    return detail::is_background(alpha.empty() ? nullptr : alpha.data(), coverage.empty() ? nullptr : coverage.data(),
                                 nx.data(), ny.data(), nz.data(), i);
}

void GBuffer::add_alpha() { alpha.assign(padded_pixels(pixel_count()), 0.0f); }
void GBuffer::add_kd() {
    for (auto* a : {&kd_r, &kd_g, &kd_b}) a->assign(padded_pixels(pixel_count()), 0.0f);
}
void GBuffer::add_ks() {
    for (auto* a : {&ks_r, &ks_g, &ks_b}) a->assign(padded_pixels(pixel_count()), 0.0f);
}

const char* to_string(Positions p) { return p == Positions::Filtered ? "filtered" : "stored"; }

Positions parse_positions(const std::string& name) {
    if (name == "stored") return Positions::Stored;
    if (name == "filtered") return Positions::Filtered;
    throw ValidationError("positions", "unknown position filter '" + name + "' (expected stored or filtered)");
}

namespace {

/// The unit direction of (x, y, z) in double (any finite length, denormal included);
/// false for zero or non-finite.
bool direction(float x, float y, float z, double out[3]) {
    const double m = std::max(std::fabs(double(x)), std::max(std::fabs(double(y)), std::fabs(double(z))));
    if (!(m > 0 && m <= std::numeric_limits<double>::max())) return false;
    const double u[3] = {x / m, y / m, z / m};
    const double len = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; ++k) out[k] = u[k] / len;
    return true;
}

} // namespace

PositionRepair resolve_positions(GBuffer& g, Positions positions) {
    PositionRepair r;
    if (!g.has_alpha()) return r;
    const std::size_t n = g.pixel_count();
    if (positions == Positions::Filtered) {
        constexpr double kMax = std::numeric_limits<float>::max();
        for (std::size_t i = 0; i < n; ++i) {
            if (g.is_background(i)) continue;
            const double c = double(g.coverage_at(i));
            for (AlignedVector<float>* a : {&g.px, &g.py, &g.pz}) (*a)[i] = float(std::clamp(double((*a)[i]) / c, -kMax, kMax));
        }
        return r;
    }
    // Which pixels have a position of their own: not background, finite, not (0, 0, 0).
    auto unwritten = [&g](std::size_t i) { return g.px[i] == 0.0f && g.py[i] == 0.0f && g.pz[i] == 0.0f; };
    std::vector<std::uint8_t> has(n, 0);
    std::vector<std::size_t> missing;
    for (std::size_t i = 0; i < n; ++i) {
        if (g.is_background(i)) continue;
        if (!unwritten(i)) has[i] = std::isfinite(g.px[i]) && std::isfinite(g.py[i]) && std::isfinite(g.pz[i]);
        else if (g.coverage_at(i) < 1.0f) missing.push_back(i);
    }
    // Each from the pixels with a position of their own (never from an estimate).
    const int w = g.width, h = g.height;
    for (const std::size_t i : missing) {
        const int x = int(i % std::size_t(w)), y = int(i / std::size_t(w));
        double n0[3] = {0, 0, 0};
        const bool own = direction(g.nx[i], g.ny[i], g.nz[i], n0);
        std::size_t best = n;
        double best_cos = -2.0;
        for (int radius = 1; radius <= 2 && best == n; ++radius)
            for (int v = std::max(0, y - radius); v <= std::min(h - 1, y + radius); ++v)
                for (int u = std::max(0, x - radius); u <= std::min(w - 1, x + radius); ++u) {
                    const std::size_t j = g.index(u, v);
                    if (!has[j]) continue;
                    double nj[3];
                    const double cos = own && direction(g.nx[j], g.ny[j], g.nz[j], nj)
                                           ? n0[0] * nj[0] + n0[1] * nj[1] + n0[2] * nj[2]
                                           : -1.0;
                    if (best == n || cos > best_cos) best = j, best_cos = cos;
                }
        if (best == n) {
            g.nx[i] = g.ny[i] = g.nz[i] = 0.0f; // background; alpha kept
            ++r.left_out;
            continue;
        }
        g.px[i] = g.px[best];
        g.py[i] = g.py[best];
        g.pz[i] = g.pz[best];
        ++r.estimated;
    }
    return r;
}

} // namespace clshade
