// Internal: the scene feature set that a specialised program is compiled for, and its
// derivation from a scene and the G-buffer it shades. No OpenCL here.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>

#include <clshade/engine.hpp>
#include <clshade/scene.hpp>

#include "engine/aov_tuning.hpp"
#include "engine/records.hpp"
#include "types.h"

namespace clshade::detail {

/// What one program is compiled for. Every field is the #define of common.cl with the
/// same name in upper case (n_dir: N_DIR, has_specular: HAS_SPECULAR, ...); the generic
/// kernel has every feature on and counts at run time (-1).
struct Features {
    int vw = 16;
    int pixvec = 2;                 ///< groups of vw pixels per work-item
    int math_mode = CLS_MATH_PRECISE;
    int gb_format = CLS_GB_FLOAT;
    int n_dir = -1, n_point = -1, n_spot = -1, n_area = -1;
    bool has_specular = true;
    int spec_int = 0;               ///< uniform integer shininess 1..64 compiled in (binary powering); 0 off
    bool spec_blinn = false;
    /// Tri-state (the general program: -1, each record's tier bits choose at run time).
    int att_general = 1, has_range = 1;
    /// Every positional record's attenuation denominator is >= FLT_MIN (at de = radius, so
    /// everywhere): the direct path's weight is finite, a constant of the program.
    bool att_bounded = false;
    bool spot_soft = true, spot_exponent = true;
    int fog_mode = CLS_FOG_RUNTIME; ///< CLS_FOG_*; CLS_FOG_RUNTIME: the frame's, read at run time
    bool uniform_material = false;
    bool has_coverage = true;
    bool has_alpha = false;         ///< coverage from alpha: unpremultiply, premultiply (coverage.cl)
    bool alpha_composite = false;   ///< with alpha: composite over the background, no alpha plane
    bool kd_plane = false, ks_plane = false; ///< per-pixel kd / ks planes
    bool cull = false;
    bool has_shadows = true;        ///< some light record reads a visibility plane (shadow.cl)
    /// Split outputs (aov.cl): the layers asked for, not a scene feature (both kernels).
    bool aov_ambient = false, aov_diffuse = false, aov_specular = false;
    int aov_lights = 0; ///< per-light layers
    bool aov_half = false; ///< the layers stored as half (AovRequest::half)
    /// Every per-light layer is one light record and none is culled: each is stored from
    /// the light loop, with no accumulator kept across it (aov.cl).
    bool aov_direct = false;
    bool color_scale = false; ///< SceneRecords::color_scale (defined only when set: other programs unchanged)

    /// The #define prolog, one per line, in a fixed order (part of the cache key).
    std::string defines() const;
    int tile_w() const { return std::max(CLS_TILE_W_MIN, vw * pixvec); }
    /// Runs of vw * pixvec pixels per work-item without culling (deferred.cl CHUNKS).
    int chunks() const { return vw > 1 ? CLS_CHUNKS_CPU : 1; }
    static constexpr int tile_h = CLS_TILE_H;
};

/// The tuning applied to a program's features (after vw and pixvec are set).
void apply_aov_tuning(Features& ft);

/// Counts up to this are compiled in (constant trip counts; larger ones are read from the frame).
inline constexpr int kMaxCompiledCount = 16;

int fog_code(FogMode m);   ///< CLS_FOG_*
int math_code(Precision p); ///< CLS_MATH_*
int gb_code(Precision p);   ///< CLS_GB_*

/// What the G-buffer being shaded contributes to the feature set.
struct SurfaceTraits {
    bool has_coverage = false;
    bool has_material_plane = false;
    bool uniform_material = true;     ///< every pixel has material `uniform_index`
    std::uint32_t uniform_index = 0;  ///< in range of the scene's materials
    bool allow_cull = false;          ///< tiles are meaningful (a 2-D image, float positions)
    bool has_alpha = false;           ///< an alpha plane (coverage, premultiplied passes)
    bool has_kd = false, has_ks = false; ///< per-pixel colour planes
};

/// Whether the program reads one material rather than gathering per pixel (the G-buffer's
/// material plane holds one index, or there is none): the same for both kernels.
bool uniform_material(const ShadeOptions& o, const SurfaceTraits& s);

/// The feature set a scene needs, nothing more (specialised), or the general program's
/// (KernelKind::Generic: general_features of the specialised set); `r` are its packed
/// records (packed with uniform_material(o, s)).
Features derive_features(const Scene& scene, const SceneRecords& r, const ShadeOptions& o,
                         const SurfaceTraits& s);

/// The general program that computes the same operations as the specialised program of
/// `specialised` for any scene (the build tier that shades while it builds): every scene
/// feature on, counts, fog and the features that change operations read at run time
/// (SPEC_INT, ATT_GENERAL, HAS_RANGE -1: the records' copies, stamp_tier_fields). What
/// the G-buffer and the options contribute (formats, math mode, alpha, colour planes,
/// uniform material, culling, split outputs, the specular model) is kept.
Features general_features(const Features& specialised);

/// Copies what the specialised program of `ft` compiles in into the records that the
/// general program reads it from (cls_pos_light.tier, cls_material.spec_int).
void stamp_tier_fields(const Features& ft, SceneRecords& r);

/// Records and features of one dispatch; the frame's cull_words are set for culling.
struct Packed {
    SceneRecords records;
    Features features;
};
Packed pack(const Scene& scene, const ShadeOptions& o, const SurfaceTraits& s,
            const glm::dvec3& origin = glm::dvec3(0.0));

} // namespace clshade::detail
