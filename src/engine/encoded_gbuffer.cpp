// EncodedGBuffer: a G-buffer converted once into a precision mode's storage format.
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <cmath>

#include "engine/features.hpp"
#include "engine/gbuffer_encoding.hpp"
#include "engine/shadows.hpp"

namespace clshade {

namespace {

using detail::Frame;
using detail::SampleFormat;

/// Copies `g`'s planes into d's storage in d's precision mode's formats and points
/// d.frame (and d.world) at them.
void encode_planes(const GBuffer& g, const dvec3& origin, EncodedGBuffer::Data& d) {
    const Frame in = detail::frame_of(g);
    Frame& f = d.frame;
    f = in; // windows and sizes; every plane is re-pointed below
    f.planes = {};
    f.gb_format = detail::gb_code(d.precision);
    f.origin = f.gb_format == CLS_GB_HALF ? origin : dvec3(0.0);
    const std::size_t padded = padded_pixels(g.pixel_count());
    auto copy = [padded](const auto& v, auto& dst) { dst.assign(v.begin(), v.begin() + std::ptrdiff_t(padded)); };
    auto plane = [&](detail::Role r, const auto& src, auto& dst, SampleFormat fmt) {
        if (src.empty()) return;
        copy(src, dst);
        f[r] = {dst.data(), fmt};
    };
    const auto src = detail::float_planes(g);
    plane(detail::kMaterial, g.material, d.material, SampleFormat::Index);
    plane(detail::kMask, *src[detail::kMask], d.coverage, SampleFormat::Float);
    plane(detail::kAlpha, *src[detail::kAlpha], d.alpha, SampleFormat::Float);
    for (int c = 0; c < 6; ++c)
        plane(detail::Role(detail::kKdR + c), *src[std::size_t(detail::kKdR + c)], d.colour[std::size_t(c)],
              SampleFormat::Float);
    d.world = f;
    if (f.gb_format == CLS_GB_HALF) {
        detail::encode_half(g, f.origin, padded, d.half_planes);
        for (int c = 0; c < 6; ++c) f.planes[std::size_t(c)] = {d.half_planes[std::size_t(c)].data(), SampleFormat::Half};
        for (int c = 0; c < 3; ++c) {
            copy(*src[std::size_t(c)], d.shadow_positions[std::size_t(c)]);
            d.world.planes[std::size_t(c)] = {d.shadow_positions[std::size_t(c)].data(), SampleFormat::Float};
        }
        return;
    }
    const int n = f.gb_format == CLS_GB_OCT16 ? 3 : 6; // oct16: positions only, normals packed
    for (int c = 0; c < n; ++c) {
        copy(*src[std::size_t(c)], d.float_planes[std::size_t(c)]);
        f.planes[std::size_t(c)] = d.world.planes[std::size_t(c)] = {d.float_planes[std::size_t(c)].data(), SampleFormat::Float};
    }
    if (f.gb_format == CLS_GB_OCT16) {
        d.host_invalid = detail::encode_oct(g, padded, d.oct_plane, d.coverage);
        for (const detail::Role r : {detail::kNx, detail::kNy, detail::kNz}) f[r] = {d.oct_plane.data(), SampleFormat::Oct16};
        f[detail::kMask] = {d.coverage.data(), SampleFormat::Float};
    }
}

} // namespace

EncodedGBuffer::EncodedGBuffer(const GBuffer& g, Precision precision, const dvec3& origin) {
    detail::check_gbuffer(g);
    if (!(std::isfinite(origin.x) && std::isfinite(origin.y) && std::isfinite(origin.z)))
        throw ValidationError("origin", "must be finite");
    auto d = std::make_shared<Data>();
    d->precision = precision;
    detail::summarize(detail::frame_of(g), detail::SummaryParts{true, true, detail::SummaryParts::Invalid::All},
                      d->summary);
    encode_planes(g, origin, *d);
    d->shadow_id = detail::new_shadow_points_id();
    d_ = std::move(d);
}

int EncodedGBuffer::width() const { return d_->frame.width; }
int EncodedGBuffer::height() const { return d_->frame.height; }
Precision EncodedGBuffer::precision() const { return d_->precision; }
const dvec3& EncodedGBuffer::origin() const { return d_->frame.origin; }
std::size_t EncodedGBuffer::invalid_pixels() const { return d_->summary.invalid; }

} // namespace clshade
