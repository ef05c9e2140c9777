// Internal: G-buffer validation and the storage formats of the precision modes (half
// planes, octahedral normals), and EncodedGBuffer's data. No OpenCL here.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/gbuffer.hpp>

#include "engine/frame.hpp"
#include "engine/half.hpp"

namespace clshade::detail {

/// Throws ValidationError naming the field (gbuffer.width, gbuffer.px, ...) unless the
/// size is non-negative and every array holds padded_pixels(width * height) entries
/// (material and coverage may be empty). Allocates nothing.
void check_gbuffer(const GBuffer& g);

/// Octahedral encoding of a normal (any non-zero finite length) into 2 x 16 bits: u in
/// the low half, v in the high half, each round((t + 1) / 2 * 65535). A vector without a
/// direction (zero, or a component NaN/Inf) encodes as 0, what background pixels hold.
std::uint32_t oct_encode(float x, float y, float z);

/// Half G-buffer: positions relative to `eye` (as stored, alpha or not: positions are
/// never premultiplied) and unit normals, `padded` pixels.
void encode_half(const GBuffer& g, const glm::dvec3& eye, std::size_t padded,
                 std::array<AlignedVector<std::uint16_t>, 6>& half_planes);
/// Octahedral normals and an explicit coverage plane; returns how many lit pixels had
/// a NaN/Inf normal (those become background, counted).
std::size_t encode_oct(const GBuffer& g, std::size_t padded, AlignedVector<std::uint32_t>& oct_plane,
                       AlignedVector<float>& cov_plane);

} // namespace clshade::detail

namespace clshade {

/// A G-buffer's frame in a precision mode's formats, with its summary (computed once,
/// when it is encoded). The frame and `world` point into this object's own planes: it
/// is neither copied nor moved (EncodedGBuffer shares it).
struct EncodedGBuffer::Data {
    Data() = default;
    Data(const Data&) = delete;
    Data& operator=(const Data&) = delete;

    Precision precision = Precision::Precise;
    detail::Frame frame;   ///< the planes the kernel reads
    /// World positions in float for shadow rays (src/engine/shadows/), and float normals
    /// where the format keeps them: half's are a float copy of the input's, since its
    /// planes are rounded and eye-relative.
    detail::Frame world;
    detail::FrameSummary summary; ///< lit mask, invalid samples (all counted), material range
    std::size_t host_invalid = 0; ///< oct16: NaN/Inf normals made background
    std::uint64_t shadow_id = 0;  ///< identifies these points to the shadow cache
    // The storage the frames point into.
    std::array<AlignedVector<float>, 6> float_planes;        ///< float formats (oct16: positions)
    std::array<AlignedVector<std::uint16_t>, 6> half_planes; ///< half
    AlignedVector<std::uint32_t> oct_plane;                  ///< oct16 normals
    AlignedVector<float> coverage;                           ///< oct16: always; else as given
    AlignedVector<float> alpha;                              ///< as given
    std::array<AlignedVector<float>, 6> colour;              ///< kd r g b, ks r g b; empty: none
    AlignedVector<std::uint32_t> material;                   ///< empty: all 0
    std::array<AlignedVector<float>, 3> shadow_positions;    ///< half only; else float_planes[0..2]
};

} // namespace clshade
