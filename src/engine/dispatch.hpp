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
#include "engine/frame.hpp"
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

/// What one deferred dispatch reads: a view of a frame (frame.hpp) in the kernel's
/// storage formats, host memory that a CPU device uses in place, or P and N planes
/// already on the device.
struct FrameInputs {
    Frame frame;                           ///< the planes (P and N absent with device_planes), windows, origin
    const FrameSummary* summary = nullptr; ///< the frame's material range (null: no material plane)
    const Planes* device_planes = nullptr; ///< instead of the frame's P and N planes (float, facets)
    std::size_t host_invalid = 0;          ///< lit pixels the encoding made background (oct16)
    bool allow_cull = true;                ///< a 2-D image (not vertices or facets)
    cl::Event device_event;                ///< the kernel that wrote device_planes (timed with the frame)
    ShadowPoints shadow_points;            ///< the points' world positions, where the scene has shadows
};

/// What the frame of `in` contributes to the program (features.hpp), the one place it
/// is derived: the planes present and the material range (`n_materials`: the scene's).
SurfaceTraits surface_traits(const FrameInputs& in, std::size_t n_materials);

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
    /// The frame's planes as the kernels' buffers: host planes wrapped where they lie,
    /// absent ones bound to a plane the kernel has (it compiles no read of them).
    struct FrameBuffers {
        Planes planes;
        const cl::Buffer *material = nullptr, *coverage = nullptr, *alpha = nullptr;
        std::array<const cl::Buffer*, 6> colour{}; ///< kd r g b, ks r g b
    };
    void wrap_frame(const FrameInputs& in, FrameBuffers& fb);
    /// The shade kernel over the frame: a work-item a tile (culling) or runs of pixels.
    void enqueue_shade(cl::Kernel& k, const ProgramKey& ft, const cls_frame& f, cls_uint tiles_y, std::size_t npix,
                       cl::Event* event);
    /// Makes the outputs visible to the host and reads the invalid counter (one blocking
    /// call); returns this frame's invalid pixels; adds the events' times to st.
    std::size_t finish(const cl::Buffer& out_b, std::size_t out_bytes, const cl::Buffer* out_alpha_b,
                       std::size_t alpha_bytes, const cl::Buffer* aov_b, std::size_t aov_bytes,
                       const cl::Buffer& counter, const cl::Event (&events)[3], std::size_t host_invalid,
                       ShadeStats& st);
    template <class T>
    const cl::Buffer& upload(GrowBuffer& b, const T* data, std::size_t n);
    double cull_lights_per_pixel(const Packed& pk, std::size_t tiles, std::size_t mask_words);

    SelectedDevice sel_;
    int vector_width_;
    cl::Context context_;
    cl::CommandQueue queue_;
    ProgramCache cache_;
    TierPolicy tiers_; ///< EngineOptions::tiered, general_first
    std::array<HostBuffer, kRoles> inputs_; ///< the host planes, one a role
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
    FrameSummary summary_;                              ///< of the last GBuffer (its lit mask: ShadowPoints::lit)
    std::uint64_t lit_frame_ = 0;                       ///< the frame id summary_.lit was made for (0: none)
    FrameSummary facet_summary_;                        ///< of the last facets
    std::array<std::vector<float>, 3> facet_centroids_; ///< facets' positions for their shadow rays
    std::array<std::vector<float>, 3> facet_normals_;   ///< their normals (where a light adds nothing: no ray)
};

} // namespace clshade::detail
