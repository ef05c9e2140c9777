// Internal: the derivation of a program key (program_key.hpp) from a scene, the options
// and the G-buffer it shades. No OpenCL here.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>

#include <clshade/engine.hpp>
#include <clshade/scene.hpp>

#include "engine/program_key.hpp"
#include "engine/records.hpp"
#include "types.h"

namespace clshade::detail {

/// Sets the key's shape for a device of `vector_width` (1 or 16): PIXVEC 3 on a CPU,
/// 1 where per-light layers are stored from the light loop (their stores and the light
/// loop's registers leave no room for more groups), 1 on a GPU.
void set_shape(ProgramKey& k, int vector_width);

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
ProgramKey derive_features(const Scene& scene, const SceneRecords& r, const ShadeOptions& o,
                         const SurfaceTraits& s);

/// The general program that computes the same operations as the specialised program of
/// `specialised` for any scene (the build tier that shades while it builds): every scene
/// feature on, counts, fog and the features that change operations read at run time
/// (SPEC_INT, ATT_GENERAL, HAS_RANGE -1: the records' copies, stamp_tier_fields). What
/// the G-buffer and the options contribute (formats, math mode, alpha, colour planes,
/// uniform material, culling, split outputs, the specular model) is kept.
ProgramKey general_features(const ProgramKey& specialised);

/// Copies what the specialised program of `ft` compiles in into the records that the
/// general program reads it from (cls_pos_light.tier, cls_material.spec_int).
void stamp_tier_fields(const ProgramKey& ft, SceneRecords& r);

/// Records and features of one dispatch; the frame's cull_words are set for culling.
struct Packed {
    SceneRecords records;
    ProgramKey features;
};
Packed pack(const Scene& scene, const ShadeOptions& o, const SurfaceTraits& s,
            const glm::dvec3& origin = glm::dvec3(0.0));

} // namespace clshade::detail
