#include "engine/features.hpp"

#include <cmath>
#include <vector>

namespace clshade::detail {

namespace {
/// Groups of 16 pixels per work-item on a CPU device (AVX-512): three independent chains
/// for the out-of-order core through each light's long dependent sequence (|D|^2, 1/sqrt,
/// its Newton step, the power); two leave the core waiting (docs/performance.md).
constexpr int kPixvecCpu = 3;
/// Split outputs stored from the light loop (AOV_DIRECT): one group. Each light then
/// stores its layer of one group as soon as it is done, with 1/3 of the live state of
/// PIXVEC 3, whose live layers spill to the stack.
constexpr int kPixvecAovDirect = 1;
} // namespace

void set_shape(ProgramKey& k, int vector_width) {
    k.vw = vector_width;
    k.pixvec = vector_width >= 16 ? (k.aov_direct ? kPixvecAovDirect : kPixvecCpu) : 1;
}

int fog_code(FogMode m) {
    switch (m) {
    case FogMode::None: return CLS_FOG_NONE;
    case FogMode::Linear: return CLS_FOG_LINEAR;
    case FogMode::Exp: return CLS_FOG_EXP;
    case FogMode::Exp2: return CLS_FOG_EXP2;
    }
    return CLS_FOG_NONE;
}

int math_code(Precision p) {
    switch (p) {
    case Precision::Native: return CLS_MATH_NATIVE;
    default: return CLS_MATH_PRECISE;
    }
}

int gb_code(Precision p) {
    switch (p) {
    case Precision::Half: return CLS_GB_HALF;
    case Precision::Oct16: return CLS_GB_OCT16;
    default: return CLS_GB_FLOAT;
    }
}

bool uniform_material(const ShadeOptions&, const SurfaceTraits& s) {
    // The general program folds the material as the specialised one does (the same bits).
    return s.uniform_material;
}

ProgramKey derive_features(const Scene& scene, const SceneRecords& r, const ShadeOptions& o,
                         const SurfaceTraits& s) {
    ProgramKey ft;
    const bool uniform = uniform_material(o, s);
    ft.has_coverage = s.has_coverage;
    // Alpha and colour planes are data too: both kernels compile what the G-buffer has.
    ft.has_alpha = s.has_alpha;
    ft.alpha_composite = s.has_alpha && o.alpha == AlphaOutput::Composite;
    ft.kd_plane = s.has_kd;
    ft.ks_plane = s.has_ks;
    ft.math_mode = math_code(o.precision);
    ft.gb_format = gb_code(o.precision);
    ft.spec_blinn = scene.specular == SpecularModel::BlinnPhong; // a model, not a feature
    ft.uniform_material = uniform;
    ft.color_scale = r.color_scale;
    ft.aov_ambient = o.aovs.ambient;
    ft.aov_diffuse = o.aovs.diffuse;
    ft.aov_specular = o.aovs.specular;
    ft.aov_lights = int(o.aovs.lights.size());
    ft.aov_half = o.aovs.half && o.aovs.any();
    {
        auto count = [](std::size_t n) { return n <= std::size_t(kMaxCompiledCount) ? int(n) : -1; };
        ft.n_dir = count(r.dirs.size());
        ft.n_point = count(r.points.size());
        ft.n_spot = count(r.spots.size());
        ft.n_area = count(r.areas.size());
        ft.has_specular = false;
        for (const cls_material& m : r.materials)
            ft.has_specular = ft.has_specular || m.ks_r > 0 || m.ks_g > 0 || m.ks_b > 0;
        ft.has_specular = ft.has_specular || s.has_ks; // per-pixel ks
        if (uniform && ft.has_specular) {
            const double sh = scene.materials.at(s.uniform_index).shininess;
            if (sh >= 1 && sh <= 64 && sh == std::floor(sh)) ft.spec_int = int(sh);
        }
        ft.att_general = 0;
        ft.has_range = 0;
        ft.spot_soft = false;
        ft.spot_exponent = false;
        for (const Light& l : scene.lights) {
            if (l.type == LightType::Ambient || l.type == LightType::Directional) continue;
            ft.att_general = ft.att_general || !(l.attenuation == Attenuation{}) || l.radius > 0;
            ft.has_range = ft.has_range || l.range.has_value();
            if (l.type == LightType::Spot) {
                ft.spot_soft = ft.spot_soft || l.inner_angle < l.outer_angle;
                ft.spot_exponent = ft.spot_exponent || l.exponent != 0;
            }
        }
        ft.fog_mode = fog_code(scene.fog.mode);
        ft.has_shadows = !r.shadow_targets.empty();
    }
    if (s.allow_cull && o.cull) {
        for (const auto* v : {&r.points, &r.spots})
            for (const cls_pos_light& l : *v) ft.cull = ft.cull || l.cull_radius > 0;
    }
    if (ft.cull) { // the culled loop walks a bit mask: counts come from the frame
        ft.n_point = -1;
        ft.n_spot = -1;
    }
    if (ft.aov_lights > 0 && !ft.cull) {
        // One record a layer (an area light's samples share theirs): stored as computed.
        std::vector<int> records(std::size_t(ft.aov_lights), 0);
        auto tally = [&](float slot) {
            if (slot >= 0 && slot < float(ft.aov_lights)) ++records[std::size_t(slot)];
        };
        for (const cls_dir_light& l : r.dirs) tally(l.aov_slot);
        for (const auto* v : {&r.points, &r.spots, &r.areas})
            for (const cls_pos_light& l : *v) tally(l.aov_slot);
        ft.aov_direct = std::all_of(records.begin(), records.end(), [](int n) { return n == 1; });
    }
    return o.kernel == KernelKind::Generic ? general_features(ft) : ft.normalised();
}

ProgramKey general_features(const ProgramKey& specialised) {
    ProgramKey g = specialised;
    g.n_dir = g.n_point = g.n_spot = g.n_area = -1;
    g.has_specular = true;
    g.spec_int = -1;
    g.att_general = -1;
    g.has_range = -1;
    g.spot_soft = g.spot_exponent = true;
    g.fog_mode = CLS_FOG_RUNTIME;
    g.has_shadows = true;
    return g.normalised();
}

void stamp_tier_fields(const ProgramKey& ft, SceneRecords& r) {
    const cls_uint tier = (ft.att_general > 0 ? CLS_TIER_ATT_GENERAL : 0u) | (ft.has_range > 0 ? CLS_TIER_HAS_RANGE : 0u);
    for (auto* v : {&r.points, &r.spots, &r.areas})
        for (cls_pos_light& l : *v) l.tier = tier;
    if (ft.uniform_material && !r.materials.empty()) r.materials[0].spec_int = cls_uint(std::max(ft.spec_int, 0));
}

Packed pack(const Scene& scene, const ShadeOptions& o, const SurfaceTraits& s, const glm::dvec3& origin) {
    Packed pk;
    pk.records = pack_records(scene, o, uniform_material(o, s), s.uniform_index, origin, s.has_kd);
    ShadeOptions specialised = o;
    specialised.kernel = KernelKind::Specialised;
    pk.features = derive_features(scene, pk.records, specialised, s);
    stamp_tier_fields(pk.features, pk.records);
    if (o.kernel == KernelKind::Generic) pk.features = general_features(pk.features);
    if (pk.features.cull)
        pk.records.frame.cull_words = cls_uint((pk.records.points.size() + pk.records.spots.size() + 31) / 32);
    return pk;
}

} // namespace clshade::detail
