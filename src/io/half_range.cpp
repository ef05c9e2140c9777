#include "io/half_range.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include <clshade/error.hpp>

namespace clshade::detail {

void check_half_range(const GBuffer& g) {
    constexpr float kHalfMax = 65504.0f;
    const AlignedVector<float>* planes[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    const char* names[6] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        if (g.is_background(i)) continue;
        for (int c = 0; c < 6; ++c) {
            const float v = (*planes[c])[i];
            if (std::isfinite(v) && std::fabs(v) > kHalfMax) {
                std::ostringstream o;
                o << v;
                throw ValidationError(names[c], o.str() + " at pixel (" + std::to_string(i % std::size_t(g.width)) + ", " +
                                                    std::to_string(i / std::size_t(g.width)) +
                                                    ") is beyond half range (65504); write float, or positions "
                                                    "relative to a nearer origin");
            }
        }
    }
}

} // namespace clshade::detail
