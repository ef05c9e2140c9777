// Internal: one deferred dispatch (buffers, culling, shading, statistics) on one
// device queue, and the inputs it reads.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include <clshade/engine.hpp>
#include <clshade/mesh.hpp>

#include "engine/buffers.hpp"
#include "engine/device.hpp"
#include "engine/gbuffer_encoding.hpp"
#include "engine/kernel_args.hpp"
#include "engine/program_cache.hpp"
#include "engine/shadows.hpp"
#include "engine/tiers.hpp"

namespace clshade::detail {

/// The distance between two split-output layers of an image of `pixels` pixels, in
/// floats (halves with `half`): 3 per padded pixel, rounded up to 64 bytes, so that
/// every layer starts on a cache line (the kernel's grouped stores write whole lines).
inline std::size_t aov_layer_stride(std::size_t pixels, bool half) {
    const std::size_t per_line = half ? 32 : 16;
    return (3 * padded_pixels(pixels) + per_line - 1) / per_line * per_line;
}

/// Whether a program stores its layers grouped (AOV_GROUPED, ProgramKey::aov_grouped()):
/// each group of kGroup pixels of a layer planar (kGroup reds, greens, blues), a region
/// of aov_layer_stride() a layer. Only the flat dispatch of 16-wide vectors, whose
/// groups start at multiples of 16 pixels.
inline constexpr std::size_t kGroup = 16;
inline bool aov_grouped(const ProgramKey& ft) { return ft.aov_grouped(); }

/// Layer k of `layers` grouped ones (aov_grouped(); halves with `half`) to `floats`
/// interleaved RGB floats (3 x padded pixels), exactly (engine.cpp).
void unpack_grouped_layer(const void* buffer, bool half, std::size_t stride, std::size_t layers, std::size_t k,
                          float* dst, std::size_t floats);

/// Half-stored layers (AovRequest::half) back to float, exactly: F16C where the CPU
/// has it (and `allow_f16c`), bit by bit otherwise (engine.cpp).
void halves_to_floats(const std::uint16_t* src, float* dst, std::size_t n, bool allow_f16c = true);

/// What one deferred dispatch reads, in the kernel's storage format: host memory that
/// a CPU device uses in place, or planes already on the device.
struct FrameInputs {
    int width = 0, height = 0;
    int gb_format = CLS_GB_FLOAT;
    const void* planes[6] = {};        ///< px py pz nx ny nz (oct16: nx is the packed plane)
    const Planes* device_planes = nullptr; ///< instead of `planes` (float, facets)
    std::size_t plane_bytes = 0;       ///< bytes of each plane, padded
    const std::uint32_t* material = nullptr; ///< null: every pixel has material 0
    bool uniform_material = true;
    std::uint32_t first_material = 0;
    const float* coverage = nullptr;   ///< null: none
    const float* alpha = nullptr;      ///< null: none (docs/model.md section 9)
    const float* colour[6] = {};       ///< kd r g b, ks r g b; null: the material's
    glm::dvec3 origin{0.0};            ///< positions are relative to it (half)
    std::size_t host_invalid = 0;      ///< lit pixels the encoding made background (oct16)
    bool allow_cull = true;            ///< a 2-D image (not vertices or facets)
    cl::Event device_event;            ///< the kernel that wrote device_planes (timed with the frame)
    ShadowPoints shadow_points;        ///< the points' world positions, where the scene has shadows
};

class Dispatcher {
public:
    Dispatcher(SelectedDevice device, const EngineOptions& options);

    const DeviceInfo& info() const { return sel_.info; }
    ProgramCacheStats cache_stats() const { return cache_.stats(); }
    /// Waits for the programs building in the background (build tiers).
    void wait_for_builds() { cache_.finish(); }

    /// The inputs of a G-buffer (validated by check_gbuffer) in `p`'s storage format;
    /// scans material indices (throws ValidationError for one out of range at a lit
    /// pixel). Half and oct16 are converted into the dispatcher's planes. `frame`: the
    /// G-buffer's identity for shadow reuse (ShadeOptions::frame_id; 0: none).
    FrameInputs inputs_of(const GBuffer& g, const Scene& scene, Precision p, std::uint64_t frame = 0);
    /// The same from an encoded G-buffer: nothing is scanned or converted.
    FrameInputs inputs_of(const EncodedGBuffer::Data& e, const Scene& scene, const ShadeOptions& o);
    /// Facet centroids and normals computed on the device into the dispatcher's planes
    /// (one work-item per triangle), as the inputs of a one-row dispatch.
    FrameInputs facet_inputs(const Mesh& mesh, const Scene& scene, const ShadeOptions& o, ShadeStats& st);
    /// The facet planes read back into a G-buffer (error reports only).
    GBuffer read_facets(const FrameInputs& in);

    /// The program `in` would use, built now unless cached (build_ms, cache_hit, build_options).
    void prepare(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, ShadeStats& st);
    /// Shades `in` into `out` (3 floats per pixel, padded) and, with alpha and
    /// AlphaOutput::Premultiplied, the coverage into `out_alpha` (1 float per pixel, padded). Adds to st's kernel_ms,
    /// build_ms and invalid_pixels; returns the invalid pixels of this dispatch (the
    /// caller reports them unless o.mask_invalid).
    /// `aov_out`: o.aovs' layers (aov.cl), 3 floats (halves with o.aovs.half) per pixel,
    /// one after the other, aov_layer_stride() elements apart (aov_bytes in all, 64-byte
    /// aligned), or grouped (*aov_grouped set: aov_grouped(), unpack_grouped_layer());
    /// null when none are asked for.
    std::size_t run(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, float* out,
                    std::size_t out_floats, ShadeStats& st, float* out_alpha = nullptr, void* aov_out = nullptr,
                    std::size_t aov_bytes = 0, bool* aov_grouped = nullptr);

private:
    Packed plan(const FrameInputs& in, const Scene& scene, const ShadeOptions& o) const;
    template <class T>
    const cl::Buffer& upload(GrowBuffer& b, const T* data, std::size_t n);
    double cull_lights_per_pixel(const Packed& pk, std::size_t tiles, std::size_t mask_words);

    SelectedDevice sel_;
    int vector_width_;
    cl::Context context_;
    cl::CommandQueue queue_;
    ProgramCache cache_;
    TierPolicy tiers_; ///< EngineOptions::tiered, general_first
    std::array<HostBuffer, 15> inputs_; ///< 6 planes, material, coverage, alpha, 6 colour planes
    HostBuffer output_, output_alpha_, aov_output_;
    GrowBuffer dirs_, points_, spots_, areas_, materials_, masks_, dummy_material_;
    GrowBuffer invalid_counter_;
    cls_uint invalid_total_ = 0; ///< the counter's value after the last dispatch
    std::vector<cls_uint> mask_copy_; ///< cull masks read back (ShadeOptions::cull_stats)
    // Compressed G-buffers are encoded into these (engine-owned, reused).
    std::array<AlignedVector<std::uint16_t>, 6> half_planes_;
    AlignedVector<std::uint32_t> oct_plane_;
    AlignedVector<float> cov_plane_;
    // Facets: vertex planes and indices in, centroid/normal planes out (device-owned).
    std::array<std::vector<float>, 3> facet_soa_;
    std::array<GrowBuffer, 3> facet_pts_;
    GrowBuffer facet_idx_;
    std::array<GrowBuffer, 6> facet_out_;
    Planes facet_planes_;
    AlignedVector<std::uint32_t> facet_material_;
    // Shadows: the visibility input (built on the host, read by shadow.cl).
    ShadowBuilder shadows_;
    HostBuffer vis_input_;
    std::vector<std::uint8_t> lit_plane_;               ///< ShadowPoints::lit of a GBuffer
    std::uint64_t lit_frame_ = 0;                       ///< the frame id lit_plane_ was made for (0: none)
    std::array<std::vector<float>, 3> facet_centroids_; ///< facets' positions for their shadow rays
    std::array<std::vector<float>, 3> facet_normals_;   ///< their normals (where a light adds nothing: no ray)
};

} // namespace clshade::detail
