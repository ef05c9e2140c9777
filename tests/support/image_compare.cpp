#include "support/image_compare.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <clshade/reference.hpp>

namespace clshade::testsupport {

template <class T>
ReferenceImage reference_rows(const GBuffer& g, const Scene& scene, int row_step) {
    using Clock = std::chrono::steady_clock;
    constexpr double kFloatMax = double(std::numeric_limits<float>::max());
    ReferenceImage r;
    r.width = g.width;
    r.height = g.height;
    r.row_step = std::max(row_step, 1);
    for (int y = 0; y < g.height; y += r.row_step) r.rows.push_back(y);
    r.rgb.assign(r.rows.size() * std::size_t(g.width) * 3, 0.0);
    const auto t0 = Clock::now();
    const int nrows = int(r.rows.size());
    const reference::OccluderBounds bounds = reference::occluder_bounds(scene);
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
    for (int k = 0; k < nrows; ++k) {
        const int y = r.rows[std::size_t(k)];
        for (int x = 0; x < g.width; ++x) {
            const std::size_t i = g.index(x, y);
            double* o = &r.rgb[(std::size_t(k) * std::size_t(g.width) + std::size_t(x)) * 3];
            if (g.is_background(i) && !g.has_alpha()) {
                for (int c = 0; c < 3; ++c) o[c] = scene.background[c];
                continue;
            }
            // With alpha: premultiplied (docs/model.md section 9), background 0.
            const reference::vec3<T> I = reference::shade_gbuffer_pixel<T>(g, i, scene, AlphaOutput::Premultiplied, nullptr, &bounds);
            for (int c = 0; c < 3; ++c) {
                // reference::saturate_to_float without the rounding: NaN and values
                // beyond float range give FLT_MAX, negatives 0.
                const double v = double(I[c]);
                o[c] = v < kFloatMax ? std::max(v, 0.0) : kFloatMax;
            }
        }
    }
    r.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return r;
}

template ReferenceImage reference_rows<double>(const GBuffer&, const Scene&, int);
template ReferenceImage reference_rows<float>(const GBuffer&, const Scene&, int);

std::string ErrorMetrics::describe() const {
    std::ostringstream o;
    o.precision(3);
    o << "max rel " << max_rel << " (floor " << rel_floor << "), max abs " << max_abs << " over " << compared
      << " values; worst at (" << worst_x << ", " << worst_y << ") channel " << worst_c << ": got " << worst_got
      << ", want " << worst_want << "; non-finite " << nonfinite << ", negative " << negative << "; mean abs "
      << mean_abs << ", PSNR " << psnr_db << " dB, max sRGB8 diff " << max_srgb8 << " (" << srgb8_diff_count
      << " values)";
    return o.str();
}

ErrorAccumulator::ErrorAccumulator(double rel_floor) { e_.rel_floor = rel_floor; }

void ErrorAccumulator::add(int x, int y, int c, float got, double want) {
    ++e_.compared;
    if (!std::isfinite(got)) {
        ++e_.nonfinite;
        return;
    }
    if (got < 0) ++e_.negative;
    const double d = std::fabs(double(got) - want);
    const double rel = d / std::max(std::fabs(want), e_.rel_floor);
    e_.max_abs = std::max(e_.max_abs, d);
    if (rel > e_.max_rel) {
        e_.max_rel = rel;
        e_.worst_x = x;
        e_.worst_y = y;
        e_.worst_c = c;
        e_.worst_got = got;
        e_.worst_want = want;
    }
    sum_abs_ += d;
    const double ca = std::clamp(double(got), 0.0, 1.0), cb = std::clamp(want, 0.0, 1.0);
    sum_sq_ += (ca - cb) * (ca - cb);
    const int dl = std::abs(int(srgb_encode8(got)) - int(srgb_encode8(float(want))));
    e_.max_srgb8 = std::max(e_.max_srgb8, dl);
    if (dl) ++e_.srgb8_diff_count;
}

ErrorMetrics ErrorAccumulator::finish() const {
    ErrorMetrics e = e_;
    const std::size_t finite = e.compared - e.nonfinite;
    e.mean_abs = finite ? sum_abs_ / double(finite) : 0;
    const double mse = finite ? sum_sq_ / double(finite) : 0;
    e.psnr_db = mse > 0 ? 10 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
    return e;
}

namespace {

void check_size(const Image& got, int width, int height, const char* what) {
    if (got.width != width || got.height != height) {
        std::ostringstream o;
        o << "testsupport::compare: image " << got.width << "x" << got.height << " against " << what << " "
          << width << "x" << height;
        throw std::invalid_argument(o.str());
    }
}

} // namespace

ErrorMetrics compare(const Image& got, const ReferenceImage& want, double rel_floor) {
    check_size(got, want.width, want.height, "reference");
    ErrorAccumulator acc(rel_floor);
    for (std::size_t k = 0; k < want.rows.size(); ++k) {
        const int y = want.rows[k];
        for (int x = 0; x < want.width; ++x) {
            const float* a = got.at(x, y);
            const double* b = want.at(k, x);
            for (int c = 0; c < 3; ++c) acc.add(x, y, c, a[c], b[c]);
        }
    }
    return acc.finish();
}

ErrorMetrics compare(const Image& got, const Image& want, double rel_floor) {
    check_size(got, want.width, want.height, "image");
    ErrorAccumulator acc(rel_floor);
    for (int y = 0; y < want.height; ++y)
        for (int x = 0; x < want.width; ++x) {
            const float* a = got.at(x, y);
            const float* b = want.at(x, y);
            for (int c = 0; c < 3; ++c) acc.add(x, y, c, a[c], double(b[c]));
        }
    return acc.finish();
}

} // namespace clshade::testsupport
