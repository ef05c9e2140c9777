// The program key (src/engine/program_key.hpp) without an OpenCL device: normalisation
// of the fields that change nothing, equality of keys that compile the same program,
// and the #define prolog generated from a key.
#include <catch2/catch.hpp>

#include <regex>
#include <string>
#include <unordered_set>

#include <clshade/clshade.hpp>

#include "engine/features.hpp"
#include "engine/program_key.hpp"

using namespace clshade;
using namespace clshade::detail;
using Catch::Matchers::Contains;

namespace {

/// The value of `#define NAME v` in `prolog`, or "" where NAME is not defined.
std::string defined(const std::string& prolog, const std::string& name) {
    std::smatch m;
    if (std::regex_search(prolog, m, std::regex("#define " + name + " (-?[0-9]+)\n"))) return m[1];
    return "";
}

/// A specialised key of a scene with one point light, nothing else on.
ProgramKey plain() {
    ProgramKey k;
    k.vw = 16;
    k.pixvec = 3;
    k.n_dir = 0;
    k.n_point = 1;
    k.n_spot = 0;
    k.n_area = 0;
    k.att_general = 0;
    k.has_range = 0;
    k.spot_soft = k.spot_exponent = false;
    k.fog_mode = CLS_FOG_NONE;
    k.has_coverage = false;
    k.has_shadows = false;
    return k.normalised();
}

ProgramKey key_of(const Scene& s, const ShadeOptions& o = {}) {
    SurfaceTraits t;
    t.has_material_plane = true;
    t.allow_cull = true;
    return pack(s, o, t).features;
}

} // namespace

TEST_CASE("program key: fields that change nothing are filtered", "[key][unit]") {
    const ProgramKey base = plain();
    auto same_as_base = [&](ProgramKey k) {
        CHECK(k != base);             // differs before normalisation
        CHECK(k.normalised() == base); // and compiles the same program
    };
    ProgramKey k = base;
    k.aov_half = true; // half layers, but no layers
    same_as_base(k);
    k = base;
    k.alpha_composite = true; // compositing, but no alpha plane
    same_as_base(k);
    k = base;
    k.has_specular = false;
    const ProgramKey no_spec = k.normalised();
    k.spec_int = 16; // an integer shininess, but no specular term
    k.spec_blinn = true;
    CHECK(k.normalised() == no_spec);
    k = base;
    k.spot_soft = k.spot_exponent = true; // spot shapes, but no spot records
    same_as_base(k);
    k = base;
    k.aov_direct = true; // direct per-light layers, but no per-light layers
    same_as_base(k);
}

TEST_CASE("program key: culling folds the point and spot counts, attenuation without lights", "[key][unit]") {
    ProgramKey k = plain();
    k.cull = true;
    k.n_point = 3;
    k.n_spot = 2;
    k.aov_lights = 2;
    k.aov_direct = true;
    const ProgramKey n = k.normalised();
    CHECK(n.n_point == -1);
    CHECK(n.n_spot == -1);
    CHECK_FALSE(n.aov_direct); // a culled light stores no layer of its own
    CHECK(n.aov_lights == 2);
    k.n_point = 7; // another count: the same culled program
    CHECK(k.normalised() == n);

    ProgramKey dir = plain();
    dir.n_point = 0;
    dir.n_dir = 1;
    const ProgramKey d = dir.normalised();
    dir.att_general = 1; // no positional record: attenuation compiles nothing
    dir.has_range = 1;
    CHECK(dir.normalised() == d);
}

TEST_CASE("program key: normalisation keeps what changes the program, and is idempotent", "[key][unit]") {
    const ProgramKey base = plain();
    std::unordered_set<ProgramKey, ProgramKeyHash> seen{base};
    auto distinct = [&](ProgramKey k) {
        const ProgramKey n = k.normalised();
        CHECK(n != base);
        CHECK(n.normalised() == n);
        CHECK(seen.insert(n).second);
    };
    ProgramKey k = base;
    k.has_alpha = true;
    distinct(k);
    k.alpha_composite = true;
    distinct(k);
    k = base;
    k.aov_diffuse = true;
    distinct(k);
    k.aov_half = true;
    distinct(k);
    k = base;
    k.spec_int = 8;
    distinct(k);
    k = base;
    k.att_general = 1;
    distinct(k);
    k.has_range = 1;
    distinct(k);
    k = base;
    k.n_point = 2;
    distinct(k);
    k = base;
    k.vw = 1;
    distinct(k);
    CHECK(k.normalised().pixvec == 1); // one pixel a work-item: one group
    CHECK(ProgramKeyHash{}(base.normalised()) == ProgramKeyHash{}(base));
}

TEST_CASE("program key: scenes that compile the same program have equal keys", "[key][unit]") {
    Scene a;
    a.lights = {Light::directional({0, 0, -1}, {1, 1, 1})};
    a.materials = {Material{{0.1, 0.1, 0.1}, {0.7, 0.7, 0.7}, {0, 0, 0}, 16}};
    Scene b = a;
    b.specular = SpecularModel::BlinnPhong; // no specular term: the model changes nothing
    b.materials[0].shininess = 40;
    b.lights[0].color = {0.5, 0.2, 0.1};
    CHECK(key_of(a) == key_of(b));
    ShadeOptions half;
    half.aovs.half = true; // half layers asked for, none asked for
    CHECK(key_of(a, half) == key_of(a));
    ShadeOptions composite;
    composite.alpha = AlphaOutput::Composite; // no alpha plane
    CHECK(key_of(a, composite) == key_of(a));
    b.materials[0].ks = {0.2, 0.2, 0.2}; // now it does
    CHECK(key_of(a) != key_of(b));
    ShadeOptions generic;
    generic.kernel = KernelKind::Generic;
    const ProgramKey g = key_of(a, generic);
    CHECK(g.is_general());
    CHECK(g == g.normalised());
    Scene c = a; // other lights, materials and shininess, the same model: one general program
    c.materials[0].ks = {0.5, 0.5, 0.5};
    c.materials[0].shininess = 7;
    c.lights.push_back(Light::spot({0, 0, 2}, {0, 0, -1}, {1, 1, 1}, 30, 20));
    c.lights.push_back(Light::point({0, 1, 2}, {1, 1, 1}));
    CHECK(key_of(c, generic) == g);
    CHECK(key_of(c) != key_of(a));
    CHECK(key_of(b, generic) != g); // the specular model is kept
}

TEST_CASE("program key: the prolog is generated from the key", "[key][unit]") {
    ProgramKey k = plain();
    std::string p = k.prolog();
    CHECK(defined(p, "VW") == "16");
    CHECK(defined(p, "PIXVEC") == "3");
    CHECK(defined(p, "TILE_W") == "48");
    CHECK(defined(p, "N_POINT") == "1");
    CHECK(defined(p, "FOG_MODE") == std::to_string(CLS_FOG_NONE));
    CHECK(defined(p, "COLOR_SCALE") == "0");
    // The layout the kernel follows, decided here: no layers, flat 16-wide groups, no fold
    // (no uniform material).
    CHECK(defined(p, "AOV_COUNT") == "0");
    CHECK(defined(p, "AOV_GROUPED") == "1");
    CHECK(defined(p, "FOLD_MATERIAL") == "0");
    k.color_scale = true;
    k.fog_mode = CLS_FOG_EXP2;
    p = k.prolog();
    CHECK(defined(p, "COLOR_SCALE") == "1");
    k.color_scale = false;
    k.uniform_material = true;
    CHECK(defined(k.prolog(), "FOLD_MATERIAL") == "1");
    k.aov_ambient = true; // a layer needs kd and ks apart
    k.aov_lights = 2;
    k.aov_direct = true;
    k.cull = true;
    p = k.normalised().prolog();
    CHECK(defined(p, "FOLD_MATERIAL") == "0");
    CHECK(defined(p, "AOV_UNIFORM") == "1");
    CHECK(defined(p, "AOV_COUNT") == "3");
    CHECK(defined(p, "AOV_KEPT") == "3"); // culled: no direct layers, all kept
    CHECK(defined(p, "AOV_GROUPED") == "0");
    k.cull = false;
    p = k.normalised().prolog();
    CHECK(defined(p, "AOV_KEPT") == "1"); // the per-light layers stored from the light loop
    CHECK(defined(p, "AOV_GROUPED") == "1");
    CHECK(defined(p, "FOG_MODE") == std::to_string(CLS_FOG_EXP2));
    // Equal keys, equal prologs; a normalised key's prolog shows the filtered value.
    ProgramKey c = plain();
    c.alpha_composite = true;
    CHECK(defined(c.prolog(), "ALPHA_COMPOSITE") == "1");
    CHECK(c.normalised().prolog() == plain().prolog());
    CHECK_THAT(plain().prolog(), Contains("#define ALPHA_COMPOSITE 0\n"));
}
