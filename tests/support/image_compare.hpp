// support/image_compare.hpp - what the tests and the benchmarks both measure a shaded
// image by: the double reference (a whole image or every n-th row, saturated as the
// float output contract says) and one set of error metrics against it.
//
// Library clshade_testsupport (tests/support/CMakeLists.txt); namespace
// clshade::testsupport. tests/fixtures.hpp and bench/bench_util.hpp bring the names
// into clshade::test and clshade::bench.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/scene.hpp>

namespace clshade::testsupport {

/// The default floor of the relative error: rel = |got - want| / max(|want|, floor), so
/// values below the floor are in effect compared absolutely (CLBlast's
/// TestSimilarityNear in spirit).
inline constexpr double kRelFloor = 1e-3;

/// The double reference on rows 0, row_step, 2 row_step, ... (all columns); row_step 1
/// is the whole image. Each value is the reference's result saturated as the float
/// output contract says (beyond FLT_MAX, or NaN: FLT_MAX; negative: 0) but not
/// rounded to float; background pixels hold the scene's background.
struct ReferenceImage {
    int width = 0, height = 0, row_step = 1;
    std::vector<int> rows;   ///< the rows evaluated, ascending
    std::vector<double> rgb; ///< 3 per sampled pixel, rows in order, all columns
    double ms = 0;           ///< wall time of the evaluation
    std::size_t pixels() const { return rgb.size() / 3; }
    /// The 3 values of pixel x of the k-th sampled row (image row rows[k]).
    const double* at(std::size_t k, int x) const { return &rgb[(k * std::size_t(width) + std::size_t(x)) * 3]; }
};

/// reference::shade_point<T> on every `row_step`-th row (a step below 1 counts as 1),
/// in parallel over rows where the library was built with OpenMP. T: double or float.
template <class T = double>
ReferenceImage reference_rows(const GBuffer& g, const Scene& scene, int row_step);

/// The whole image: reference_rows<T>(g, scene, 1).
template <class T = double>
ReferenceImage reference_image(const GBuffer& g, const Scene& scene) {
    return reference_rows<T>(g, scene, 1);
}

/// Errors of a float image against a reference, over channel values. Non-finite
/// results are counted and left out of every other figure. (A NaN reference value,
/// which neither reference_rows nor reference::shade_image gives, is passed over by
/// max_rel and max_abs and makes mean_abs and psnr_db NaN.)
struct ErrorMetrics {
    double rel_floor = kRelFloor; ///< the floor max_rel was measured with
    double max_rel = 0;           ///< max |got - want| / max(|want|, rel_floor)
    double max_abs = 0;           ///< max |got - want|
    double mean_abs = 0;          ///< mean |got - want| over finite results
    double psnr_db = 0;           ///< on linear values clamped to [0,1], peak 1; inf when equal
    int max_srgb8 = 0;            ///< max |srgb8(got) - srgb8(want)| in 8-bit levels
    std::size_t srgb8_diff_count = 0; ///< values whose 8-bit sRGB level differs
    std::size_t nonfinite = 0;    ///< results that are NaN or +-Inf
    std::size_t negative = 0;     ///< finite results below 0
    std::size_t compared = 0;     ///< values compared (all channels, non-finite included)
    /// Where max_rel is (the first such value); -1 when no value differs.
    int worst_x = -1, worst_y = -1, worst_c = -1;
    float worst_got = 0;
    double worst_want = 0;

    /// One line for a test's INFO or a log.
    std::string describe() const;
};

/// Accumulates ErrorMetrics value by value: full images and row samples both go
/// through add(), so the two cannot measure differently.
class ErrorAccumulator {
public:
    explicit ErrorAccumulator(double rel_floor = kRelFloor);
    /// One channel value: `got` from the image under test, `want` from the reference,
    /// at pixel (x, y), channel c.
    void add(int x, int y, int c, float got, double want);
    /// The metrics so far (mean_abs and psnr_db computed here).
    ErrorMetrics finish() const;

private:
    ErrorMetrics e_;
    double sum_abs_ = 0, sum_sq_ = 0;
};

/// Errors of `got` against the sampled reference's rows. Throws std::invalid_argument
/// when the sizes differ.
ErrorMetrics compare(const Image& got, const ReferenceImage& want, double rel_floor = kRelFloor);

/// Errors of `got` against another float image (often reference::shade_image, the
/// reference rounded to float), every pixel. Throws std::invalid_argument when the
/// sizes differ.
ErrorMetrics compare(const Image& got, const Image& want, double rel_floor = kRelFloor);

} // namespace clshade::testsupport
