#include "engine/program_key.hpp"

#include <functional>
#include <sstream>
#include <vector>

namespace clshade::detail {
namespace {

/// Every field with its macro name, in the prolog's order: the one list that the prolog,
/// equality and the hash read.
template <class F>
void each_field(const ProgramKey& k, F&& f) {
    f("VW", k.vw);
    f("PIXVEC", k.pixvec);
    f("TILE_W", k.tile_w());
    f("TILE_H", ProgramKey::tile_h);
    f("CHUNKS", k.chunks());
    f("MATH_MODE", k.math_mode);
    f("GB_FORMAT", k.gb_format);
    f("N_DIR", k.n_dir);
    f("N_POINT", k.n_point);
    f("N_SPOT", k.n_spot);
    f("N_AREA", k.n_area);
    f("HAS_SPECULAR", k.has_specular);
    f("SPEC_INT", k.spec_int);
    f("SPEC_BLINN", k.spec_blinn);
    f("ATT_GENERAL", k.att_general);
    f("HAS_RANGE", k.has_range);
    f("SPOT_SOFT", k.spot_soft);
    f("SPOT_EXPONENT", k.spot_exponent);
    f("FOG_MODE", k.fog_mode);
    f("UNIFORM_MATERIAL", k.uniform_material);
    f("HAS_COVERAGE", k.has_coverage);
    f("HAS_ALPHA", k.has_alpha);
    f("ALPHA_COMPOSITE", k.alpha_composite);
    f("KD_PLANE", k.kd_plane);
    f("KS_PLANE", k.ks_plane);
    f("CULL", k.cull);
    f("HAS_SHADOWS", k.has_shadows);
    f("AOV_AMBIENT", k.aov_ambient);
    f("AOV_DIFFUSE", k.aov_diffuse);
    f("AOV_SPECULAR", k.aov_specular);
    f("AOV_LIGHTS", k.aov_lights);
    f("AOV_HALF", k.aov_half);
    f("AOV_DIRECT", k.aov_direct);
    f("COLOR_SCALE", k.color_scale);
}

/// The layout macros derived from the fields (program_key.hpp), after them in the prolog.
template <class F>
void each_derived(const ProgramKey& k, F&& f) {
    f("AOV_COUNT", k.aov_count());
    f("AOV_KEPT", k.aov_kept());
    f("AOV_GROUPED", k.aov_grouped());
    f("AOV_UNIFORM", k.aov_uniform());
    f("FOLD_MATERIAL", k.fold_material());
}

std::vector<long> values(const ProgramKey& k) {
    std::vector<long> v;
    v.reserve(40);
    each_field(k, [&](const char*, long x) { v.push_back(x); });
    return v;
}

} // namespace

ProgramKey ProgramKey::normalised() const {
    ProgramKey k = *this;
    if (k.vw != 16) k.vw = 1;
    k.pixvec = k.vw == 1 ? 1 : std::clamp(k.pixvec, 1, 3);
    if (k.cull) { // the culled loop walks a bit mask: counts from the frame, no direct layers
        k.n_point = k.n_spot = -1;
        k.aov_direct = false;
    }
    if (k.ks_plane) k.has_specular = true;
    if (!k.has_specular) {
        k.spec_blinn = false;
        if (k.spec_int > 0) k.spec_int = 0;
    }
    if (!k.has_alpha) k.alpha_composite = false;
    if (k.n_spot == 0) k.spot_soft = k.spot_exponent = false;
    if (k.n_point == 0 && k.n_spot == 0 && k.n_area == 0) {
        k.att_general = k.has_range = 0;
    }
    if (!k.any_aov()) k.aov_half = false;
    if (k.aov_lights <= 0) {
        k.aov_lights = 0;
        k.aov_direct = false;
    }
    return k;
}

std::string ProgramKey::prolog() const {
    std::ostringstream o;
    auto def = [&](const char* name, long v) { o << "#define " << name << ' ' << v << '\n'; };
    each_field(*this, def);
    each_derived(*this, def);
    return o.str();
}

bool ProgramKey::operator==(const ProgramKey& o) const { return values(*this) == values(o); }

std::size_t ProgramKeyHash::operator()(const ProgramKey& k) const {
    std::size_t h = 0;
    each_field(k, [&](const char*, long v) { h = h * 1000003u ^ std::hash<long>{}(v); });
    return h;
}

} // namespace clshade::detail
