#include "engine/features.hpp"

#include <sstream>

namespace clshade::detail {

std::string Features::defines() const {
    std::ostringstream o;
    auto def = [&](const char* name, long v) { o << "#define " << name << ' ' << v << '\n'; };
    def("VW", vw);
    def("PIXVEC", pixvec);
    def("TILE_W", tile_w());
    def("TILE_H", tile_h);
    def("CHUNKS", chunks());
    def("MATH_MODE", math_mode);
    def("GB_FORMAT", gb_format);
    def("N_DIR", n_dir);
    def("N_POINT", n_point);
    def("N_SPOT", n_spot);
    def("N_AREA", n_area);
    def("HAS_SPECULAR", specular);
    def("SPEC_INT", spec_int);
    def("SPEC_BLINN", blinn);
    def("ATT_GENERAL", att_general);
    def("HAS_RANGE", range);
    def("SPOT_SOFT", spot_soft);
    def("SPOT_EXPONENT", spot_exponent);
    def("FOG_MODE", fog_mode);
    def("UNIFORM_MATERIAL", uniform_material);
    def("HAS_COVERAGE", coverage);
    def("CULL", cull);
    return o.str();
}

std::string Features::math_options() const {
    // precise and native keep IEEE semantics (denormals too: they are valid normals);
    // fast trades them away.
    if (math_mode == 2) return "-cl-fast-relaxed-math -cl-mad-enable";
    return "";
}

int fog_code(FogMode m) {
    switch (m) {
    case FogMode::None: return 0;
    case FogMode::Linear: return 1;
    case FogMode::Exp: return 2;
    case FogMode::Exp2: return 3;
    }
    return 0;
}

int math_code(Precision p) {
    switch (p) {
    case Precision::Native: return 1;
    case Precision::Fast: return 2;
    default: return 0;
    }
}

int gb_code(Precision p) {
    switch (p) {
    case Precision::Half: return 1;
    case Precision::Oct16: return 2;
    default: return 0;
    }
}

} // namespace clshade::detail
