// Internal: the one frame model the engine shades. A frame is a set of planes by role
// (P, N, material, mask, alpha, kd, ks), each in its sample format, with the data and
// display windows; its summary (lit mask, invalid samples, material range) is computed
// from it by one function. A GBuffer is a frame of float planes (frame_of), an
// EncodedGBuffer holds one in a precision mode's formats; the dispatch's inputs, the
// shadow points and the program's surface traits are views of it. No OpenCL here.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include <clshade/error.hpp>
#include <clshade/gbuffer.hpp>

#include "types.h"

namespace clshade::detail {

/// How one plane stores its samples.
enum class SampleFormat : std::uint8_t {
    Float, ///< 32-bit float
    Half,  ///< IEEE binary16 (half.hpp)
    Oct16, ///< a unit normal in 2 x 16 bits, one plane for N's three roles (oct_encode)
    Index, ///< 32-bit unsigned material index
};
std::size_t sample_bytes(SampleFormat f);

/// The planes of a frame, in the kernel's argument order (kernel_args.hpp).
enum Role : int { kPx, kPy, kPz, kNx, kNy, kNz, kMaterial, kMask, kAlpha, kKdR, kKdG, kKdB, kKsR, kKsG, kKsB, kRoles };
inline constexpr Role kKd = kKdR, kKs = kKsR; ///< the first of each colour triple

struct Plane {
    const void* data = nullptr; ///< padded_pixels(width * height) samples; null: absent
    SampleFormat format = SampleFormat::Float;
    const float* floats() const { return static_cast<const float*>(data); }
    const std::uint32_t* words() const { return static_cast<const std::uint32_t*>(data); }
};

struct Frame {
    int width = 0, height = 0;
    std::array<Plane, kRoles> planes{};
    int gb_format = CLS_GB_FLOAT;  ///< the kernel's GB_FORMAT of the P and N planes
    glm::dvec3 origin{0.0};        ///< positions are relative to it (half)
    int origin_x = 0, origin_y = 0; ///< the data window's corner
    Window display;                 ///< empty: the data window

    const Plane& operator[](Role r) const { return planes[std::size_t(r)]; }
    Plane& operator[](Role r) { return planes[std::size_t(r)]; }
    bool has(Role r) const { return (*this)[r].data != nullptr; }
    const float* floats(Role r) const { return (*this)[r].floats(); }
    std::size_t pixel_count() const { return std::size_t(width) * std::size_t(height); }
    std::size_t plane_bytes(Role r) const { return padded_pixels(pixel_count()) * sample_bytes((*this)[r].format); }
    /// Pixel i is background (model/background.hpp); P and N in float.
    bool is_background(std::size_t i) const;
};

/// The one table of which GBuffer member holds which role: its float planes (null at
/// kMaterial, the uint32 plane g.material), and the members' names (px ... ks_b).
std::array<const AlignedVector<float>*, kRoles> float_planes(const GBuffer& g);
const char* member_name(Role r);

/// The float frame of a G-buffer (checked by check_gbuffer): its planes in place.
Frame frame_of(const GBuffer& g);

/// What summarize() computes; each part only when asked for.
struct SummaryParts {
    bool material = true; ///< the material range (always cheap: one vectorised pass)
    bool lit = false;     ///< the lit mask
    enum class Invalid { None, First, All } invalid = Invalid::None;
};

/// A frame's summary, computed once by summarize().
struct FrameSummary {
    bool uniform_material = true;    ///< every pixel has material first_material (or there is no plane)
    std::uint32_t first_material = 0;
    std::uint32_t max_material = 0;  ///< the largest index at any pixel (lit or not)
    std::vector<std::uint8_t> lit;   ///< 1 where the pixel is shaded, 0 for background
    std::size_t invalid = 0;         ///< lit pixels with a NaN/Inf P or N sample
    std::string invalid_field = "gbuffer", invalid_message = "non-finite values at lit pixels"; ///< the first of them
};

/// The parts asked for of `f` (float P and N) into `s` (its lit mask keeps its capacity).
void summarize(const Frame& f, SummaryParts parts, FrameSummary& s);

/// Throws ValidationError naming the first lit pixel (scanline order) whose material
/// index is not below `n_materials`. `background(i)` is asked only when s.max_material
/// is out of range.
template <class IsBackground>
void check_material_range(const Frame& f, const FrameSummary& s, std::size_t n_materials, IsBackground&& background);
/// The error naming the first lit pixel of `f` (float P and N) with a NaN/Inf sample
/// (the kernel counted some): a scan only on this error's path.
ValidationError first_invalid_error(const Frame& f);
[[noreturn]] void throw_material_error(std::uint32_t index, std::size_t pixel, int width, std::size_t count);

template <class IsBackground>
void check_material_range(const Frame& f, const FrameSummary& s, std::size_t n_materials, IsBackground&& background) {
    if (!f.has(kMaterial) || s.max_material < n_materials) return;
    const std::uint32_t* mat = f[kMaterial].words();
    for (std::size_t i = 0, n = f.pixel_count(); i < n; ++i)
        if (mat[i] >= n_materials && !background(i)) throw_material_error(mat[i], i, f.width, n_materials);
}

} // namespace clshade::detail
