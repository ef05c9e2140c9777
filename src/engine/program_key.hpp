// Internal: the program key, what one compiled program is specialised for (in the manner
// of Filament's Variant.h: every field enumerated, its values listed here, the valid
// combinations stated, and the fields that change nothing in a combination filtered by
// normalise()). The program cache is keyed by the normalised key and the build options;
// the kernel's #define prolog is generated from it (prolog()). No OpenCL here.
// docs/programs.md documents the same list for readers of the kernels.
#pragma once
#include <algorithm>
#include <cstddef>
#include <string>

#include "types.h"

namespace clshade::detail {

/// One program. Each field is the kernel macro of the same name in upper case (n_dir:
/// N_DIR, has_specular: HAS_SPECULAR, ...), with its default in kernels/common.cl.
/// Tri-state fields use -1 for "read at run time" (the general program of the build
/// tiers, general_features()).
///
/// Valid combinations (normalise() makes any key valid and canonical):
/// - vw is 1 (one pixel a work-item, GPUs) or 16 (CPUs); pixvec is 1 with vw 1, 1..3 with 16.
/// - culling reads its point and spot lights from a tile mask: with cull, n_point and
///   n_spot are -1 and aov_direct is 0 (a culled light stores no layer of its own).
/// - has_specular 0 leaves no specular code: spec_int (unless -1) and spec_blinn are 0.
/// - ks_plane implies has_specular; alpha_composite implies has_alpha.
/// - no spot records (n_spot 0): spot_soft and spot_exponent are 0.
/// - no positional records (n_point, n_spot, n_area all 0): att_general and has_range are 0.
/// - aov_half, aov_direct only with layers (aov_direct only with per-light layers).
/// - the general program (spec_int -1) has every count -1, att_general and has_range -1,
///   fog_mode CLS_FOG_RUNTIME, has_specular, spot_soft, spot_exponent, has_shadows 1.
struct ProgramKey {
    // Shape: host layout decisions (Dispatcher::plan).
    int vw = 16;     ///< VW: pixels a vector, 1 or 16
    int pixvec = 2;  ///< PIXVEC: groups of vw pixels a work-item, 1..3
    // Formats and math.
    int math_mode = CLS_MATH_PRECISE; ///< MATH_MODE: CLS_MATH_PRECISE, CLS_MATH_NATIVE
    int gb_format = CLS_GB_FLOAT;     ///< GB_FORMAT: CLS_GB_FLOAT, CLS_GB_HALF, CLS_GB_OCT16
    // Lights.
    /// N_DIR .. N_AREA: record counts compiled in, 0..kMaxCompiledCount; -1 read at run time.
    int n_dir = -1, n_point = -1, n_spot = -1, n_area = -1;
    /// ATT_GENERAL, HAS_RANGE: 0 (every light 1/d^2, no range), 1 (compiled in), -1 (each
    /// record's tier bits choose, the general program).
    int att_general = 1, has_range = 1;
    bool spot_soft = true;      ///< SPOT_SOFT: some spot has a soft edge
    bool spot_exponent = true;  ///< SPOT_EXPONENT: some spot has an exponent
    bool has_shadows = true;    ///< HAS_SHADOWS: some light record reads a visibility plane
    bool cull = false;          ///< CULL: tiled culling of point and spot lights (cull.cl)
    /// COLOR_SCALE: some light colour lies beyond float range (records.cpp).
    bool color_scale = false;
    // Materials and specular.
    bool has_specular = true;   ///< HAS_SPECULAR: some material (or the ks plane) has ks > 0
    /// SPEC_INT: one material of integer shininess 1..64 compiled in; 0 any shininess;
    /// -1 the material record's (the general program, and its mark: is_general()).
    int spec_int = 0;
    bool spec_blinn = false;    ///< SPEC_BLINN: 0 Phong (R.V), 1 Blinn-Phong (n.H)
    bool uniform_material = false; ///< UNIFORM_MATERIAL: one material record for every pixel
    // Fog.
    int fog_mode = CLS_FOG_RUNTIME; ///< FOG_MODE: CLS_FOG_NONE .. CLS_FOG_EXP2; CLS_FOG_RUNTIME the frame's
    // What the G-buffer carries.
    bool has_coverage = true;   ///< HAS_COVERAGE: a coverage plane
    bool has_alpha = false;     ///< HAS_ALPHA: coverage from alpha, premultiplied (coverage.cl)
    bool alpha_composite = false; ///< ALPHA_COMPOSITE: with alpha, composited over the background
    bool kd_plane = false, ks_plane = false; ///< KD_PLANE, KS_PLANE: per-pixel colour planes
    // Split outputs (aov.cl): the layers asked for, not a scene feature.
    bool aov_ambient = false, aov_diffuse = false, aov_specular = false; ///< AOV_AMBIENT ..
    int aov_lights = 0;         ///< AOV_LIGHTS: per-light layers, 0..
    bool aov_half = false;      ///< AOV_HALF: layers stored as half (AovRequest::half)
    /// AOV_DIRECT: every per-light layer is one light record and none is culled: each is
    /// stored from the light loop, with no accumulator kept across it.
    bool aov_direct = false;

    bool is_general() const { return spec_int < 0; }
    bool any_aov() const { return aov_ambient || aov_diffuse || aov_specular || aov_lights > 0; }

    // Layout decisions derived from the fields, emitted into the prolog after them (the
    // kernel derives none of its own).
    /// AOV_COUNT: the layers.
    int aov_count() const { return int(aov_ambient) + int(aov_diffuse) + int(aov_specular) + aov_lights; }
    /// AOV_KEPT: the layers kept to the end of the pass (the per-light layers are stored
    /// from the light loop instead with aov_direct).
    int aov_kept() const { return aov_direct && aov_lights > 0 ? aov_count() - aov_lights : aov_count(); }
    /// AOV_GROUPED: layers stored group by group, each group of 16 pixels planar (the
    /// flat dispatch of 16-wide vectors, whose groups start at multiples of 16 pixels).
    bool aov_grouped() const { return !cull && vw == 16; }
    /// AOV_UNIFORM: one material for every lane, no colour planes (kd I and ks I are
    /// scalars of the light).
    bool aov_uniform() const { return uniform_material && !kd_plane && !ks_plane; }
    /// FOLD_MATERIAL: the one material folded into each light's colour (records.cpp), where
    /// no layer needs kd and ks apart and no colour is scaled.
    bool fold_material() const { return aov_uniform() && aov_count() == 0 && !color_scale; }
    int tile_w() const { return std::max(CLS_TILE_W_MIN, vw * pixvec); }
    /// Runs of vw * pixvec pixels per work-item without culling (deferred.cl CHUNKS).
    int chunks() const { return vw > 1 ? CLS_CHUNKS_CPU : 1; }
    static constexpr int tile_h = CLS_TILE_H;

    /// The same program's key with every field that changes nothing in this combination
    /// set to its canonical value, and invalid combinations made valid (the list above).
    ProgramKey normalised() const;
    /// The #define prolog, one per line, in a fixed order: what the kernel is compiled with.
    std::string prolog() const;
    bool operator==(const ProgramKey& o) const;
    bool operator!=(const ProgramKey& o) const { return !(*this == o); }
};

/// Hash of every field (for the program cache's index).
struct ProgramKeyHash {
    std::size_t operator()(const ProgramKey& k) const;
};

/// Counts up to this are compiled in (constant trip counts; larger ones are read from the frame).
inline constexpr int kMaxCompiledCount = 16;

} // namespace clshade::detail
