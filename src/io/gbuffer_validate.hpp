// Checking a G-buffer's pixels as the reader decodes them (docs/model.md section 9):
// NaN or Inf where a pixel is not background, negative colours, material indices.
#pragma once
#include <clshade/gbuffer.hpp>
#include <clshade/io.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "io/gbuffer_channels.hpp"

namespace clshade::detail {

/// Checks runs of pixels in scanline order as their planes are filled. Background
/// pixels (alpha, then mask, then a zero normal decide) are not checked: renderers
/// often write Inf there. A float material plane (`material_float`, null for an
/// integer channel read into GBuffer::material) is checked and converted into
/// GBuffer::material here. Lenient: a bad pixel becomes background.
class PixelValidator {
public:
    PixelValidator(GBuffer& g, const GBufferChannels& ch, const float* material_float,
                   const GBufferReadOptions& options);
    /// Pixels [i0, i1) (row-major indices), after those before i0.
    void check(std::size_t i0, std::size_t i1);
    /// The bad pixels into `rep` (bad_pixels, issues); not lenient, with any bad
    /// pixel: FileValidationError naming `path`, the first one's channel and (x, y).
    void finish(const std::string& path, GBufferReadReport& rep);

private:
    std::optional<GBufferIssue> issue_at(std::size_t i, int x, int y);
    std::optional<GBufferIssue> material_issue(std::size_t i, int x, int y);
    void make_background(std::size_t i);

    GBuffer& g_;
    const float* planes_[6];       ///< px py pz nx ny nz
    const std::string* names_[6];
    const float* colour_[6] = {};  ///< kd r g b, ks r g b; null: absent
    const std::string* colour_names_[6] = {};
    const Channel& material_;
    const Channel& mask_;
    const Channel& alpha_;
    const float* material_float_;
    std::size_t material_count_;
    bool lenient_;
    std::optional<GBufferIssue> first_;
    std::size_t bad_ = 0;
    std::vector<GBufferIssue> issues_;
};

} // namespace clshade::detail
