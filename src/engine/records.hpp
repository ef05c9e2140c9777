// Internal: packing a scene into the records that cross to the kernels (kernels/types.h),
// in double on the host. No OpenCL here.
#pragma once
#include <cstdint>
#include <vector>

#include <clshade/area_samples.hpp>
#include <clshade/engine.hpp>
#include <clshade/scene.hpp>

#include "types.h"

namespace clshade::detail {

/// What one plane of the visibility input (kernels/shadow.cl) tests: rays from every
/// point towards `target` (a point light's, spot's or area sample's position, world
/// space), or along `target` without end (a directional light: the unit vector towards it).
///
/// Where the light adds nothing whatever the visibility (docs/model.md section 7: n.L <= 0,
/// outside a spot's cone, beyond the range, behind an area light's emitter) the plane's
/// value does not matter: no ray is cast there. The fields below describe that region.
struct ShadowTarget {
    bool directional = false;
    glm::dvec3 target{0.0};
    double range = 0;              ///< > 0: nothing at distances d with window(d) = 0
    bool spot = false;             ///< a spot: nothing where its factor is 0
    glm::dvec3 axis{0.0};          ///< spot: unit cone axis
    double cos_outer = -1, cos_inner = -1, exponent = 0; ///< spot: as reference::spot_factor
    bool emitter = false;          ///< an area sample: nothing where m . (-L) <= 0
    glm::dvec3 emitter_normal{0.0};///< area: m
    /// An area sample: `target` is its shading point (where the light adds nothing is
    /// decided there), and each point's ray goes to area_visibility_point(cell, x, y)
    /// instead, (x, y) the point's place (pixel (x, y); (i, 0) in a row of points).
    bool jittered = false;
    AreaSampleCell cell;
};

/// The light, material and frame records of one dispatch. The frame's size, tile and
/// cull-word fields are the dispatcher's to fill.
struct SceneRecords {
    std::vector<cls_dir_light> dirs;
    std::vector<cls_pos_light> points, spots, areas; ///< areas: one record per sample
    std::vector<cls_material> materials;
    /// One per visibility plane, in plane order (a shadowed record's vis_plane indexes it).
    std::vector<ShadowTarget> shadow_targets;
    cls_frame frame{};
    /// Some light colour channel lies beyond float range: each record's r, g, b then hold
    /// c_hi and its kd_r, kd_g, kd_b the scales s (colour = c_hi s^2; COLOR_SCALE in
    /// illumination.cl), and no material is folded in.
    bool color_scale = false;
};

/// A double as a float pair hi + lo (about 48 significant bits).
void split(double x, float& hi, float& lo);
/// x as a float in [0, FLT_MAX]: negatives are 0, beyond FLT_MAX (and NaN) FLT_MAX.
float to_float_sat(double x);
/// x >= 0 as a float; +Inf beyond float range (a fog colour, ka Ia: the kernel saturates them).
float to_float_inf(double x);
/// A light colour channel x >= 0 as hi * s * s: hi a float <= FLT_MAX, s = 2^k with k
/// in [0, 127] (s = 1 within float range). Beyond 2^382 (hi = FLT_MAX, s = 2^127) every
/// positive float weight saturates the product, as it does the true value.
void split_colour(double x, float& hi, float& s);

/// Radius beyond which a light's largest contribution colour * att(d) * 2 (kd + ks
/// <= 2) is below `threshold`.
double threshold_radius(const Light& l, double threshold);

/// The scene's records. Positions are relative to `origin` (what the G-buffer's are
/// relative to: the eye for half, else 0). `uniform_material`: only material
/// `uniform_index` is packed; else every material. Materials carry ka * Ia, or (with
/// `per_pixel_kd`, for a material whose ka follows kd) Ia and ka_kd = 1.
SceneRecords pack_records(const Scene& scene, const ShadeOptions& o, bool uniform_material,
                          std::uint32_t uniform_index, const glm::dvec3& origin = glm::dvec3(0.0),
                          bool per_pixel_kd = false);

} // namespace clshade::detail
