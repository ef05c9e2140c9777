// EncodedGBuffer: a G-buffer converted once into a precision mode's storage format.
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <cmath>

#include "engine/features.hpp"
#include "engine/gbuffer_encoding.hpp"
#include "engine/shadows.hpp"

namespace clshade {

EncodedGBuffer::EncodedGBuffer(const GBuffer& g, Precision precision, const dvec3& origin) {
    detail::check_gbuffer(g);
    if (!(std::isfinite(origin.x) && std::isfinite(origin.y) && std::isfinite(origin.z)))
        throw ValidationError("origin", "must be finite");
    auto d = std::make_shared<Data>();
    d->width = g.width;
    d->height = g.height;
    d->precision = precision;
    const int gbf = detail::gb_code(precision);
    d->origin = gbf == CLS_GB_HALF ? origin : dvec3(0.0);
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
    if (g.has_alpha()) copy(g.alpha, d->alpha);
    const AlignedVector<float>* colour[6] = {&g.kd_r, &g.kd_g, &g.kd_b, &g.ks_r, &g.ks_g, &g.ks_b};
    for (int c = 0; c < 6; ++c)
        if (!colour[c]->empty()) copy(*colour[c], d->colour[std::size_t(c)]);
    d->origin_x = g.origin_x;
    d->origin_y = g.origin_y;
    d->display = g.display;
    d->invalid_pixels = detail::find_invalid(g, d->invalid_field, d->invalid_message, false);
    const AlignedVector<float>* src[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    if (gbf == CLS_GB_HALF) {
        detail::encode_half(g, d->origin, padded, d->half_planes);
        for (int c = 0; c < 3; ++c) copy(*src[c], d->shadow_positions[std::size_t(c)]);
    } else {
        const int n = gbf == CLS_GB_OCT16 ? 3 : 6; // oct16: positions only, normals packed
        for (int c = 0; c < n; ++c) copy(*src[c], d->float_planes[std::size_t(c)]);
        if (gbf == CLS_GB_OCT16) d->host_invalid = detail::encode_oct(g, padded, d->oct_plane, d->coverage);
    }
    d->lit.resize(npix);
    for (std::size_t i = 0; i < npix; ++i) d->lit[i] = g.is_background(i) ? 0 : 1;
    d->shadow_id = detail::new_shadow_points_id();
    d_ = std::move(d);
}

int EncodedGBuffer::width() const { return d_->width; }
int EncodedGBuffer::height() const { return d_->height; }
Precision EncodedGBuffer::precision() const { return d_->precision; }
const dvec3& EncodedGBuffer::origin() const { return d_->origin; }
std::size_t EncodedGBuffer::invalid_pixels() const { return d_->invalid_pixels; }

} // namespace clshade
