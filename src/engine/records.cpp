#include "engine/records.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include <clshade/area_samples.hpp>
#include <clshade/direction.hpp>
#include <clshade/error.hpp>

#include "engine/features.hpp"

namespace clshade::detail {

// The records crossing to the kernels: one definition (kernels/types.h), checked here.
static_assert(sizeof(cls_dir_light) == 16 * 4);
static_assert(offsetof(cls_dir_light, kd_r) == 8 * 4);
static_assert(sizeof(cls_pos_light) == 32 * 4);
static_assert(offsetof(cls_pos_light, kd_r) == 24 * 4);
static_assert(offsetof(cls_pos_light, ax) == 14 * 4);
static_assert(offsetof(cls_pos_light, cull_radius) == 20 * 4);
static_assert(sizeof(cls_material) == 12 * 4);
static_assert(offsetof(cls_material, shininess) == 9 * 4);
static_assert(sizeof(cls_frame) == 25 * 4);
static_assert(offsetof(cls_pos_light, vis_plane) == 21 * 4);
static_assert(offsetof(cls_dir_light, vis_plane) == 6 * 4);
static_assert(offsetof(cls_pos_light, aov_slot) == 23 * 4);
static_assert(offsetof(cls_dir_light, aov_slot) == 7 * 4);
static_assert(offsetof(cls_frame, fog_mode) == 23 * 4);
static_assert(offsetof(cls_frame, width) == 14 * 4);
static_assert(offsetof(cls_frame, cull_words) == 22 * 4);

/// The volatile keeps the rounding to float: GCC 12 at -O2 was seen to vectorise three
/// of these calls and fold (double)(float)x back to x, which made every lo part 0.
void split(double x, float& hi, float& lo) {
    volatile float h = float(x);
    hi = h;
    lo = float(x - double(h));
}

/// An exponent (shininess, spot exponent) as the kernel's float: a positive one below
/// FLT_MIN becomes FLT_MIN, not 0 (x^0 = 1 would light x <= 0) nor a denormal (which a
/// flush-to-zero device reads as 0). For every float x > 0, x^s rounds to 1 either way.
float exponent_to_float(double s) {
    if (s > 0 && s < double(std::numeric_limits<float>::min())) return std::numeric_limits<float>::min();
    return float(s);
}

float to_float_sat(double x) {
    const double big = std::numeric_limits<float>::max();
    if (!(x < big)) return std::numeric_limits<float>::max();
    return float(std::max(x, 0.0));
}

/// x >= 0 as a float, +Inf beyond float range.
float to_float_inf(double x) {
    if (x > double(std::numeric_limits<float>::max())) return std::numeric_limits<float>::infinity();
    return to_float_sat(x);
}

void split_colour(double x, float& hi, float& s) {
    s = 1.0f;
    if (!(x > double(std::numeric_limits<float>::max()))) {
        hi = to_float_sat(x);
        return;
    }
    int k = 0;
    while (x > double(std::numeric_limits<float>::max()) && k < 127) x *= 0.25, ++k;
    hi = to_float_sat(x);
    s = std::ldexp(1.0f, k);
}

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

namespace {

cls_pos_light pack_positional(const Light& l, const glm::dvec3& S, const glm::dvec3& color,
                              const glm::dvec3& origin, const ShadeOptions& o) {
    cls_pos_light r{};
    split(S.x - origin.x, r.sx, r.slx);
    split(S.y - origin.y, r.sy, r.sly);
    split(S.z - origin.z, r.sz, r.slz);
    // Coefficients far from 1 (kq = 1e-40: its denominator kq d^2 is below float range)
    // are scaled by a power of two and the colour by the same: att I is unchanged, and
    // each factor has a float form (a colour beyond float range is split below).
    const Attenuation& a = l.attenuation;
    const double amax = std::max({a.kc, a.kl, a.kq});
    const int e = (amax < 0x1p-32 || amax > 0x1p32) ? -std::ilogb(amax) : 0;
    const glm::dvec3 c = e ? color * std::ldexp(1.0, e) : color;
    split_colour(c.x, r.r, r.kd_r); // scales in kd_*: used only with COLOR_SCALE
    split_colour(c.y, r.g, r.kd_g);
    split_colour(c.z, r.b, r.kd_b);
    r.kc = float(std::ldexp(a.kc, e));
    r.kl = float(std::ldexp(a.kl, e));
    r.kq = float(std::ldexp(a.kq, e));
    // A radius beyond float range is FLT_MAX, not +Inf (Inf x 0 in the denominator).
    r.radius = to_float_sat(l.radius);
    r.inv_range2 = l.range ? float(1.0 / (*l.range * *l.range)) : 0.0f;
    double cull = l.range ? *l.range : 0.0;
    if (o.cull_threshold > 0 && l.type != LightType::Area) {
        const double t = threshold_radius(l, o.cull_threshold);
        cull = cull > 0 ? std::min(cull, t) : t;
    }
    r.cull_radius = float(cull);
    r.exponent = 0;
    r.vis_plane = CLS_NO_SHADOW;
    return r;
}

void pack_light(const Light& l, const glm::dvec3& origin, const ShadeOptions& o, float slot, SceneRecords& pk) {
    const std::size_t first_dir = pk.dirs.size(), first_point = pk.points.size(), first_spot = pk.spots.size(),
                      first_area = pk.areas.size();
    struct SetSlot { // every record this light adds carries its split-output slot
        SceneRecords& pk;
        std::size_t d, p, s, a;
        float slot;
        ~SetSlot() {
            for (std::size_t i = d; i < pk.dirs.size(); ++i) pk.dirs[i].aov_slot = slot;
            for (std::size_t i = p; i < pk.points.size(); ++i) pk.points[i].aov_slot = slot;
            for (std::size_t i = s; i < pk.spots.size(); ++i) pk.spots[i].aov_slot = slot;
            for (std::size_t i = a; i < pk.areas.size(); ++i) pk.areas[i].aov_slot = slot;
        }
    } set_slot{pk, first_dir, first_point, first_spot, first_area, slot};
    switch (l.type) {
    case LightType::Ambient: break;
    case LightType::Directional: {
        cls_dir_light d{};
        const glm::dvec3 L = -unit_direction(l.direction);
        d.lx = float(L.x); d.ly = float(L.y); d.lz = float(L.z);
        split_colour(l.color.x, d.r, d.kd_r); // scales in kd_*: used only with COLOR_SCALE
        split_colour(l.color.y, d.g, d.kd_g);
        split_colour(l.color.z, d.b, d.kd_b);
        d.vis_plane = CLS_NO_SHADOW;
        pk.dirs.push_back(d);
        break;
    }
    case LightType::Point: pk.points.push_back(pack_positional(l, l.position, l.color, origin, o)); break;
    case LightType::Spot: {
        cls_pos_light r = pack_positional(l, l.position, l.color, origin, o);
        const glm::dvec3 axis = unit_direction(l.direction);
        r.ax = float(axis.x); r.ay = float(axis.y); r.az = float(axis.z);
        const SpotCone cone = spot_cone(l);
        const double co = cone.cos_outer, ci = cone.cos_inner;
        r.cos_outer = float(co);
        const float span = float(ci) - float(co);
        r.inv_cos_span = (!cone.hard && span > 0) ? float(1.0 / (ci - co)) : 0.0f;
        r.exponent = exponent_to_float(l.exponent);
        pk.spots.push_back(r);
        break;
    }
    case LightType::Area: { // k x k samples at the centres of a grid over the emitter
        const glm::dvec3 m = area_emitter_normal<double>(l);
        const glm::dvec3 c = area_sample_color<double>(l);
        for_each_area_sample<double>(l, [&](const glm::dvec3& S, int, int) {
            cls_pos_light r = pack_positional(l, S, c, origin, o);
            r.ax = float(m.x); r.ay = float(m.y); r.az = float(m.z);
            pk.areas.push_back(r);
        });
        break;
    }
    }
}

cls_material pack_material(const Material& m, const glm::dvec3& Ia, bool per_pixel_kd) {
    cls_material r{};
    const bool follow = per_pixel_kd && m.ka_follows_kd; // ka = the pixel's kd: the kernel multiplies
    const glm::dvec3 ka = follow ? glm::dvec3(1.0) : m.ka;
    // ka Ia beyond float range is +Inf (the kernel saturates it after fog), except where
    // the kernel multiplies it by a per-pixel kd (which may be 0).
    auto ambient = [follow](double x) { return follow ? to_float_sat(x) : to_float_inf(x); };
    r.ka_ia_r = ambient(ka.x * Ia.x);
    r.ka_ia_g = ambient(ka.y * Ia.y);
    r.ka_ia_b = ambient(ka.z * Ia.z);
    r.ka_kd = follow ? 1.0f : 0.0f;
    r.kd_r = float(m.kd.x); r.kd_g = float(m.kd.y); r.kd_b = float(m.kd.z);
    r.ks_r = float(m.ks.x); r.ks_g = float(m.ks.y); r.ks_b = float(m.ks.z);
    r.shininess = exponent_to_float(m.shininess);
    return r;
}

/// Options built in code: a finite cull threshold, and enumerations holding one of
/// their values (any value of the underlying type fits them).
void check_options(const ShadeOptions& o) {
    // Decided (issue 28): NaN, negative and Inf are errors (Inf culled every light).
    if (!(o.cull_threshold >= 0 && std::isfinite(o.cull_threshold)))
        throw ValidationError("options.cull_threshold", "must be finite and >= 0 (0: off), got " +
                                                            std::to_string(o.cull_threshold));
    // Options built in code can hold any value of an enum's underlying type.
    auto known = [](const char* field, int value, int last) {
        if (value < 0 || value > last)
            throw ValidationError(field, "is " + std::to_string(value) + ", not one of the enumeration's values");
    };
    known("options.precision", int(o.precision), int(Precision::Oct16));
    known("options.kernel", int(o.kernel), int(KernelKind::Generic));
    known("options.alpha", int(o.alpha), int(AlphaOutput::Composite));
    known("options.shadows", int(o.shadows), int(ShadowMode::Fast));
}

/// Light i's visibility planes: each record it added to `pk` since the counts `nd`,
/// `np`, `ns`, `na` gets one (an area light one per sample), with where the light can
/// add something (ShadowTarget).
void add_shadow_targets(const Light& l, std::size_t i, std::size_t nd, std::size_t np, std::size_t ns,
                        std::size_t na, SceneRecords& pk) {
    ShadowTarget region; // where this light can add something (ShadowTarget)
    if (l.range && l.type != LightType::Directional) region.range = *l.range; // attenuation: positional lights only
    if (l.type == LightType::Spot) {
        const SpotCone cone = spot_cone(l);
        region.spot = true;
        region.axis = unit_direction(l.direction);
        region.cos_outer = cone.cos_outer;
        region.cos_inner = cone.cos_inner;
        region.exponent = l.exponent;
    }
    if (l.type == LightType::Area) {
        region.emitter = true;
        region.emitter_normal = area_emitter_normal<double>(l);
    }
    auto plane = [&](cls_uint& vis_plane, bool directional, const glm::dvec3& target) -> ShadowTarget& {
        vis_plane = cls_uint(pk.shadow_targets.size());
        ShadowTarget t = region;
        t.directional = directional;
        t.target = target;
        pk.shadow_targets.push_back(t);
        return pk.shadow_targets.back();
    };
    if (pk.dirs.size() > nd) plane(pk.dirs[nd].vis_plane, true, -unit_direction(l.direction));
    if (pk.points.size() > np) plane(pk.points[np].vis_plane, false, l.position);
    if (pk.spots.size() > ns) plane(pk.spots[ns].vis_plane, false, l.position);
    if (pk.areas.size() > na) {
        std::size_t k = na;
        for_each_area_sample<double>(l, [&](const glm::dvec3& S, int a, int b) {
            ShadowTarget& t = plane(pk.areas[k++].vis_plane, false, S);
            t.jittered = true;
            t.cell = area_sample_cell(l, std::uint32_t(i), a, b);
        });
    }
}

/// A colour beyond float range (COLOR_SCALE): the records keep their scales in kd_*,
/// and the kernel folds no material in. Otherwise kd_* are 0 or the folded products.
void settle_color_scale(SceneRecords& pk) {
    auto scaled = [](const auto& r) { return r.kd_r != 1.0f || r.kd_g != 1.0f || r.kd_b != 1.0f; };
    for (const auto& r : pk.dirs) pk.color_scale = pk.color_scale || scaled(r);
    for (const auto* v : {&pk.points, &pk.spots, &pk.areas})
        for (const auto& r : *v) pk.color_scale = pk.color_scale || scaled(r);
    auto clear_scales = [](auto& r) { r.kd_r = r.kd_g = r.kd_b = 0.0f; };
    if (!pk.color_scale) {
        for (auto& r : pk.dirs) clear_scales(r);
        for (auto* v : {&pk.points, &pk.spots, &pk.areas})
            for (auto& r : *v) clear_scales(r);
    }
}

/// The materials: the one uniform material, folded into each light's colour unless
/// COLOR_SCALE, else all of the scene's.
void pack_materials(const Scene& scene, bool uniform_material, std::uint32_t uniform_index, bool per_pixel_kd,
                    SceneRecords& pk) {
    const glm::dvec3 Ia = scene.total_ambient();
    if (uniform_material) {
        pk.materials.push_back(pack_material(scene.materials.at(uniform_index), Ia, per_pixel_kd));
        // The material folded into each light's colour (illumination.cl, FOLD_MATERIAL):
        // the float product of the float kd (ks) and colour, rounded once.
        const cls_material& m = pk.materials.back();
        auto fold = [&m](auto& r) {
            r.kd_r = float(double(m.kd_r) * double(r.r)); r.kd_g = float(double(m.kd_g) * double(r.g));
            r.kd_b = float(double(m.kd_b) * double(r.b));
            r.ks_r = float(double(m.ks_r) * double(r.r)); r.ks_g = float(double(m.ks_g) * double(r.g));
            r.ks_b = float(double(m.ks_b) * double(r.b));
        };
        if (!pk.color_scale) {
            for (auto& r : pk.dirs) fold(r);
            for (auto& r : pk.points) fold(r);
            for (auto& r : pk.spots) fold(r);
            for (auto& r : pk.areas) fold(r);
        }
    } else
        for (const Material& m : scene.materials) pk.materials.push_back(pack_material(m, Ia, per_pixel_kd));
}

/// The fog's two parameters: linear fog as (end, 1/(end - start)), or its affine form
/// where those have no float; exp and exp2 fog as the density.
void pack_fog(const Fog& fog, cls_frame& f) {
    if (fog.mode == FogMode::Linear) {
        const double start = fog.start, end = fog.end;
        const double span = end - start;
        f.fog_a = float(end);
        f.fog_b2 = span > 0 ? float(1.0 / span) : 0.0f;
        if (!(f.fog_b2 < std::numeric_limits<float>::infinity())) f.fog_b2 = 0.0f;
        const double inv_span = span > 0 ? 1.0 / span : 0.0;
        if (span > 0 && inv_span < double(std::numeric_limits<float>::max()) &&
            (std::fabs(end) > 1e38 || inv_span < double(std::numeric_limits<float>::min()))) {
            // end or 1/(end - start) has no float form (fog from -1e300 to 1e300): the
            // affine form f = A - B z, A = end/(end - start), B = 1/(end - start), with
            // -B in fog_b2 (its sign marks the form; B may round to -0). Halved first:
            // end - start may overflow double.
            const double half_span = 0.5 * end - 0.5 * start;
            const double A = std::clamp(0.5 * end / half_span, -double(std::numeric_limits<float>::max()),
                                        double(std::numeric_limits<float>::max()));
            f.fog_a = float(A);
            f.fog_b2 = -float(0.5 / half_span);
        }
    } else {
        // A density beyond float range is FLT_MAX: density z stays 0 at the eye (z = 0).
        f.fog_a = to_float_sat(fog.density);
    }
}

/// The per-frame record: the eye relative to `origin` (hi and lo parts), background,
/// fog and the record counts.
void pack_frame(const Scene& scene, const glm::dvec3& origin, SceneRecords& pk) {
    cls_frame& f = pk.frame;
    split(scene.eye.x - origin.x, f.ex, f.elx);
    split(scene.eye.y - origin.y, f.ey, f.ely);
    split(scene.eye.z - origin.z, f.ez, f.elz);
    f.bg_r = to_float_sat(scene.background.x);
    f.bg_g = to_float_sat(scene.background.y);
    f.bg_b = to_float_sat(scene.background.z);
    f.fog_r = to_float_inf(scene.fog.color.x); // beyond float range: +Inf (cls_blend)
    f.fog_g = to_float_inf(scene.fog.color.y);
    f.fog_b = to_float_inf(scene.fog.color.z);
    pack_fog(scene.fog, f);
    f.n_dir = cls_uint(pk.dirs.size());
    f.n_point = cls_uint(pk.points.size());
    f.n_spot = cls_uint(pk.spots.size());
    f.n_area = cls_uint(pk.areas.size());
    f.n_materials = cls_uint(pk.materials.size());
    f.fog_mode = cls_uint(fog_code(scene.fog.mode));
}

} // namespace

SceneRecords pack_records(const Scene& scene, const ShadeOptions& o, bool uniform_material,
                          std::uint32_t uniform_index, const glm::dvec3& origin, bool per_pixel_kd) {
    check_options(o);
    SceneRecords pk;
    for (std::size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        const std::size_t nd = pk.dirs.size(), np = pk.points.size(), ns = pk.spots.size(), na = pk.areas.size();
        // The light's layer among the per-light split outputs asked for; -1: none.
        const auto& asked = o.aovs.lights;
        const auto at = std::find(asked.begin(), asked.end(), i);
        pack_light(l, origin, o, at == asked.end() ? -1.0f : float(at - asked.begin()), pk);
        // Each record this light added gets a visibility plane (an area light one per sample).
        if (scene.shadowed(i)) add_shadow_targets(l, i, nd, np, ns, na, pk);
    }
    settle_color_scale(pk);
    pack_materials(scene, uniform_material, uniform_index, per_pixel_kd, pk);
    pack_frame(scene, origin, pk);
    return pk;
}

} // namespace clshade::detail
