// Checking a G-buffer's pixels as they are decoded (gbuffer_validate.hpp).
#include "io/gbuffer_validate.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace clshade::detail {

namespace {

std::string describe_nonfinite(float v) {
    return std::isnan(v) ? "NaN" : (v > 0 ? "+Inf" : "-Inf");
}

std::string format_value(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

} // namespace

PixelValidator::PixelValidator(GBuffer& g, const GBufferChannels& ch, const float* material_float,
                               const GBufferReadOptions& options)
    : g_(g), planes_{g.px.data(), g.py.data(), g.pz.data(), g.nx.data(), g.ny.data(), g.nz.data()},
      names_{&ch.P[0].name, &ch.P[1].name, &ch.P[2].name, &ch.N[0].name, &ch.N[1].name, &ch.N[2].name},
      material_(ch.material), mask_(ch.mask), alpha_(ch.alpha), material_float_(material_float),
      material_count_(options.material_count), lenient_(options.lenient) {
    const float* const colour[6] = {g.kd_r.data(), g.kd_g.data(), g.kd_b.data(),
                                    g.ks_r.data(), g.ks_g.data(), g.ks_b.data()};
    for (int c = 0; c < 3; ++c) {
        if (ch.kd) colour_[c] = colour[c], colour_names_[c] = &(*ch.kd)[std::size_t(c)].name;
        if (ch.ks) colour_[3 + c] = colour[3 + c], colour_names_[3 + c] = &(*ch.ks)[std::size_t(c)].name;
    }
}

std::optional<GBufferIssue> PixelValidator::material_issue(std::size_t i, int x, int y) {
    auto issue = [&](std::string what) { return GBufferIssue{x, y, material_.name, std::move(what)}; };
    const std::size_t count = material_count_;
    if (!material_float_) { // an integer channel, read as stored
        const std::uint32_t m = g_.material[i];
        if (count && m >= count)
            return issue("index " + std::to_string(m) + " out of range [0, " + std::to_string(count) + ")");
        return std::nullopt;
    }
    const float m = material_float_[i];
    if (!std::isfinite(m)) return issue(describe_nonfinite(m));
    // 4294967296.0f, not 4294967295.0f: that literal rounds up to 2^32, which would
    // pass and then not fit a uint32 (undefined).
    if (m != std::floor(m) || m < 0.0f || m >= 4294967296.0f)
        return issue(format_value(m) + " is not a material index (a non-negative integer)");
    if (count && double(m) >= double(count))
        return issue("index " + format_value(m) + " out of range [0, " + std::to_string(count) + ")");
    g_.material[i] = static_cast<std::uint32_t>(m);
    return std::nullopt;
}

/// The first problem of pixel i, (x, y); none for a background or good pixel.
std::optional<GBufferIssue> PixelValidator::issue_at(std::size_t i, int x, int y) {
    std::optional<GBufferIssue> issue;
    auto flag = [&](const std::string& channel, std::string what) {
        if (!issue) issue = GBufferIssue{x, y, channel, std::move(what)};
    };
    if (alpha_) { // alpha decides background (docs/model.md section 9)
        const float a = g_.alpha[i];
        if (!std::isfinite(a)) flag(alpha_.name, describe_nonfinite(a));
        else if (!(a > 0.0f)) return std::nullopt; // background: its values are ignored
    }
    if (mask_ && !issue) {
        const float m = g_.coverage[i];
        if (!std::isfinite(m)) flag(mask_.name, describe_nonfinite(m));
        else if (!(m > 0.0f)) return std::nullopt;
    }
    if (!issue && g_.nx[i] == 0.0f && g_.ny[i] == 0.0f && g_.nz[i] == 0.0f) return std::nullopt;
    for (int c = 0; c < 6 && !issue; ++c) {
        const float v = planes_[c][i];
        if (!std::isfinite(v)) flag(*names_[c], describe_nonfinite(v));
    }
    for (int c = 0; c < 6 && !issue; ++c)
        if (colour_[c] && !std::isfinite(colour_[c][i]))
            flag(*colour_names_[c], describe_nonfinite(colour_[c][i]));
        else if (colour_[c] && colour_[c][i] < 0.0f) // a lossy codec's rounding, say
            flag(*colour_names_[c], "negative (" + format_value(colour_[c][i]) + ")");
    if (material_ && !issue) issue = material_issue(i, x, y);
    return issue;
}

void PixelValidator::make_background(std::size_t i) {
    for (float* a : {g_.px.data(), g_.py.data(), g_.pz.data(), g_.nx.data(), g_.ny.data(), g_.nz.data()})
        a[i] = 0.0f;
    if (mask_) g_.coverage[i] = 0.0f;
    if (alpha_) g_.alpha[i] = 0.0f;
    if (material_) g_.material[i] = 0;
}

void PixelValidator::check(std::size_t i0, std::size_t i1) {
    const std::size_t w = std::size_t(g_.width);
    int x = int(i0 % w), y = int(i0 / w);
    for (std::size_t i = i0; i < i1; ++i) {
        if (std::optional<GBufferIssue> issue = issue_at(i, x, y)) {
            ++bad_;
            if (!first_) first_ = *issue;
            if (lenient_) {
                if (issues_.size() < GBufferReadReport::kMaxIssues) issues_.push_back(std::move(*issue));
                make_background(i);
            }
        }
        if (++x == g_.width) x = 0, ++y;
    }
}

void PixelValidator::finish(const std::string& path, GBufferReadReport& rep) {
    rep.bad_pixels = bad_;
    rep.issues = std::move(issues_);
    if (!first_ || lenient_) return;
    std::string what =
        first_->what + " at pixel (" + std::to_string(first_->x) + ", " + std::to_string(first_->y) + ")";
    if (bad_ > 1) what += " (first of " + std::to_string(bad_) + " bad pixels in scanline order)";
    throw FileValidationError(path, first_->channel, what);
}

} // namespace clshade::detail
