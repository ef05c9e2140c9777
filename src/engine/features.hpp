// Internal: the scene feature set that a specialised program is compiled for.
#pragma once
#include <algorithm>
#include <string>

#include <clshade/engine.hpp>
#include <clshade/scene.hpp>

namespace clshade::detail {

/// What one program is compiled for. Every field becomes a #define of common.cl; the
/// generic kernel has every feature on and counts at run time (-1).
struct Features {
    int vw = 16;
    int pixvec = 2;     ///< groups of vw pixels per work-item
    int math_mode = 0;  ///< 0 precise, 1 native, 2 fast
    int gb_format = 0;  ///< 0 float, 1 half, 2 oct16
    int n_dir = -1, n_point = -1, n_spot = -1, n_area = -1;
    int spec_int = 0;   ///< uniform integer shininess 1..64 compiled in (binary powering); 0 off
    bool specular = true, blinn = false, att_general = true, range = true;
    bool spot_soft = true, spot_exponent = true;
    int fog_mode = -1;  ///< 0 none, 1 linear, 2 exp, 3 exp2; -1 chosen at run time
    bool uniform_material = false;
    bool coverage = true;
    bool cull = false;

    /// The #define prolog, one per line, in a fixed order (part of the cache key).
    std::string defines() const;
    /// -cl-* options of the precision mode.
    std::string math_options() const;
    int tile_w() const { return std::max(16, vw * pixvec); }
    /// Runs of vw * pixvec pixels per work-item without culling (deferred.cl CHUNKS).
    int chunks() const { return vw > 1 ? 32 : 1; }
    static constexpr int tile_h = 16;
};

/// Counts up to this are compiled in (constant trip counts; larger ones are read from the frame).
inline constexpr int kMaxCompiledCount = 16;

int fog_code(FogMode m);
int math_code(Precision p);
int gb_code(Precision p);

} // namespace clshade::detail
