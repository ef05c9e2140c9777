#include "engine/dispatch.hpp"

#include <glm/geometric.hpp>

#include <algorithm>
#include <memory>

#include <clshade/error.hpp>

namespace clshade::detail {

namespace {

/// Whether some light of the scene is shadowed (its points then need shadow rays).
bool any_shadowed(const Scene& scene) {
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
        if (scene.shadowed(i)) return true;
    return false;
}

ValidationError material_error(std::uint32_t index, std::size_t pixel, int width, std::size_t count) {
    const std::size_t w = std::size_t(std::max(width, 1));
    return ValidationError("material", "index " + std::to_string(index) + " at pixel (" + std::to_string(pixel % w) +
                                           ", " + std::to_string(pixel / w) + ") is out of range: the scene has " +
                                           std::to_string(count) + " materials");
}

/// Uniform material (no per-pixel gather) and index validation: an out-of-range index
/// at a lit pixel throws; at background pixels it is harmless (clamped).
/// `is_background(i)` is asked only when some index is out of range.
template <class IsBackground>
void scan_materials(const std::uint32_t* mat, std::size_t npix, int width, std::size_t n_materials,
                    IsBackground&& is_background, FrameInputs& in) {
    const std::uint32_t first_mat = mat[0];
    std::uint32_t hi = 0;
    bool same = true;
    for (std::size_t i = 0; i < npix; ++i) {
        const std::uint32_t m = mat[i];
        hi = std::max(hi, m);
        same &= m == first_mat;
    }
    in.uniform_material = same;
    in.first_material = first_mat;
    if (hi >= n_materials)
        for (std::size_t i = 0; i < npix; ++i)
            if (mat[i] >= n_materials && !is_background(i))
                throw material_error(mat[i], i, width, n_materials);
    in.material = mat;
}

/// 1 where g's pixel is shaded, 0 for background (GBuffer::is_background), in loops the
/// compiler vectorises: per plane, not per pixel.
void lit_mask(const GBuffer& g, std::vector<std::uint8_t>& lit) {
    const std::size_t n = g.pixel_count();
    lit.resize(n);
    std::uint8_t* __restrict l = lit.data();
    const float* __restrict x = g.nx.data();
    const float* __restrict y = g.ny.data();
    const float* __restrict z = g.nz.data();
    for (std::size_t i = 0; i < n; ++i) l[i] = std::uint8_t((x[i] != 0.0f) | (y[i] != 0.0f) | (z[i] != 0.0f));
    for (const AlignedVector<float>* m : {&g.alpha, &g.coverage}) {
        if (m->empty()) continue;
        const float* __restrict c = m->data();
        for (std::size_t i = 0; i < n; ++i) l[i] = std::uint8_t(l[i] & (c[i] > 0.0f)); // NaN: background
    }
}

} // namespace

Dispatcher::Dispatcher(SelectedDevice device, const EngineOptions& options)
    : sel_(std::move(device)),
      vector_width_(options.vector_width == 1 || options.vector_width == 16 ? options.vector_width
                                                                            : (sel_.info.is_cpu ? 16 : 1)),
      context_(sel_.device), queue_(context_, sel_.device, CL_QUEUE_PROFILING_ENABLE),
      cache_(context_, sel_.device, sel_.info.name, options.build_options, options.dump_dir,
             options.program_cache_capacity),
      tiers_(!options.tiered ? TierPolicy::Off
                                : options.general_first ? TierPolicy::GeneralFirst : TierPolicy::Tiered) {}

FrameInputs Dispatcher::inputs_of(const GBuffer& g, const Scene& scene, Precision p, std::uint64_t frame) {
    const std::size_t npix = g.pixel_count();
    const std::size_t padded = padded_pixels(npix);
    FrameInputs in;
    in.width = g.width;
    in.height = g.height;
    if (any_shadowed(scene)) { // the points of shadow rays: the input's positions
        if (frame == 0 || frame != lit_frame_ || lit_plane_.size() != npix) lit_mask(g, lit_plane_);
        lit_frame_ = frame;
        in.shadow_points = ShadowPoints{g.width, g.height, {g.px.data(), g.py.data(), g.pz.data()},
                                        {g.nx.data(), g.ny.data(), g.nz.data()}, lit_plane_.data(), 0, frame};
    }
    in.gb_format = gb_code(p);
    if (!g.material.empty() && npix > 0)
        scan_materials(g.material.data(), npix, g.width, scene.materials.size(),
                       [&g](std::size_t i) { return g.is_background(i); }, in);

    // Caller memory in place, or the engine's compressed copy.
    const AlignedVector<float>* src[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    for (int c = 0; c < 6; ++c) in.planes[c] = src[c]->data();
    in.plane_bytes = padded * sizeof(float);
    if (!g.coverage.empty()) in.coverage = g.coverage.data();
    if (g.has_alpha()) in.alpha = g.alpha.data();
    const AlignedVector<float>* colour[6] = {&g.kd_r, &g.kd_g, &g.kd_b, &g.ks_r, &g.ks_g, &g.ks_b};
    for (int c = 0; c < 6; ++c)
        if (!colour[c]->empty()) in.colour[c] = colour[c]->data();
    if (in.gb_format == CLS_GB_HALF) {
        in.origin = scene.eye;
        encode_half(g, scene.eye, padded, half_planes_);
        for (int c = 0; c < 6; ++c) in.planes[c] = half_planes_[std::size_t(c)].data();
        in.plane_bytes = padded * 2;
    } else if (in.gb_format == CLS_GB_OCT16) {
        in.host_invalid = encode_oct(g, padded, oct_plane_, cov_plane_);
        in.planes[3] = in.planes[4] = in.planes[5] = oct_plane_.data();
        in.coverage = cov_plane_.data();
    }
    return in;
}

FrameInputs Dispatcher::inputs_of(const EncodedGBuffer::Data& e, const Scene& scene, const ShadeOptions& o) {
    if (e.has_lit_material && e.max_lit_material >= scene.materials.size())
        throw material_error(e.max_lit_material, e.max_lit_material_pixel, e.width, scene.materials.size());
    if (e.invalid_pixels > 0 && !o.mask_invalid) throw ValidationError(e.invalid_field, e.invalid_message);
    FrameInputs in;
    in.width = e.width;
    in.height = e.height;
    in.gb_format = gb_code(e.precision);
    in.origin = e.origin;
    const std::size_t padded = padded_pixels(std::size_t(e.width) * std::size_t(e.height));
    if (in.gb_format == CLS_GB_HALF) {
        for (int c = 0; c < 6; ++c) in.planes[c] = e.half_planes[std::size_t(c)].data();
        in.plane_bytes = padded * 2;
    } else {
        for (int c = 0; c < 6; ++c) in.planes[c] = e.float_planes[std::size_t(c)].data();
        in.plane_bytes = padded * sizeof(float);
        if (in.gb_format == CLS_GB_OCT16) in.planes[3] = in.planes[4] = in.planes[5] = e.oct_plane.data();
    }
    if (!e.coverage.empty()) in.coverage = e.coverage.data();
    if (!e.alpha.empty()) in.alpha = e.alpha.data();
    for (std::size_t c = 0; c < 6; ++c)
        if (!e.colour[c].empty()) in.colour[c] = e.colour[c].data();
    if (!e.material.empty()) {
        in.material = e.material.data();
        in.uniform_material = e.uniform_material;
        in.first_material = e.first_material;
    }
    in.host_invalid = e.host_invalid;
    const bool half = in.gb_format == CLS_GB_HALF;
    auto pos = [&](std::size_t c) { return half ? e.shadow_positions[c].data() : e.float_planes[c].data(); };
    in.shadow_points = ShadowPoints{e.width, e.height, {pos(0), pos(1), pos(2)}, {}, e.lit.data(), e.shadow_id};
    if (!half && in.gb_format != CLS_GB_OCT16) // float normals (half and oct16 keep only their encoding)
        for (int c = 0; c < 3; ++c) in.shadow_points.n[c] = e.float_planes[std::size_t(3 + c)].data();
    return in;
}

template <class T>
const cl::Buffer& Dispatcher::upload(GrowBuffer& b, const T* data, std::size_t n) {
    const cl::Buffer& buf = b.ensure(context_, CL_MEM_READ_ONLY, n * sizeof(T));
    b.write(queue_, data, n * sizeof(T));
    return buf;
}

FrameInputs Dispatcher::facet_inputs(const Mesh& mesh, const Scene& scene, const ShadeOptions& o, ShadeStats& st) {
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangle_count(), padded = padded_pixels(nt);
    // The facet program: compiled as the vertex program would be, without a uniform material.
    Packed pk = pack(scene, o, SurfaceTraits{false, true, false, 0, false});
    set_shape(pk.features, vector_width_);
    const ProgramCache::Lookup look = cache_.get(pk.features);
    st.build_ms += look.build_ms;

    for (int c = 0; c < 3; ++c) {
        std::vector<float>& soa = facet_soa_[std::size_t(c)];
        soa.resize(std::max<std::size_t>(nv, 1));
        for (std::size_t i = 0; i < nv; ++i) soa[i] = mesh.positions[i][c];
    }
    std::array<cl::Buffer, 3> vertices;
    for (std::size_t c = 0; c < 3; ++c) vertices[c] = upload(facet_pts_[c], facet_soa_[c].data(), facet_soa_[c].size());
    const cl::Buffer& idx = upload(facet_idx_, mesh.indices.data(), mesh.indices.size());
    for (std::size_t c = 0; c < 6; ++c) {
        facet_planes_[c] = facet_out_[c].ensure(context_, CL_MEM_READ_WRITE, padded * sizeof(float));
        if (padded > nt) // the padding is background: a zero normal
            queue_.enqueueFillBuffer(facet_planes_[c], 0.0f, nt * sizeof(float), (padded - nt) * sizeof(float));
    }
    cl::Kernel& k = look.program->facets;
    bind(k, FacetArgs{&vertices, &idx, cls_uint(nt), &facet_planes_});
    cl::Event ev;
    queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(nt), cl::NullRange, nullptr, &ev);

    FrameInputs in;
    in.width = int(nt);
    in.height = 1;
    in.gb_format = gb_code(o.precision);
    in.device_planes = &facet_planes_;
    in.plane_bytes = padded * sizeof(float);
    in.allow_cull = false;
    if (any_shadowed(scene)) { // centroids on the host too, for the shadow rays
        for (auto& c : facet_centroids_) c.assign(nt, 0.0f);
        for (auto& c : facet_normals_) c.assign(nt, 0.0f);
        lit_plane_.assign(nt, 1);
        lit_frame_ = 0;
        for (std::size_t t = 0; t < nt; ++t) {
            glm::vec3 v[3];
            for (int c = 0; c < 3; ++c) v[c] = mesh.positions[mesh.indices[3 * t + std::size_t(c)]];
            for (int c = 0; c < 3; ++c) facet_centroids_[std::size_t(c)][t] = (v[0][c] + v[1][c] + v[2][c]) / 3.0f;
            const glm::vec3 n = glm::cross(v[1] - v[0], v[2] - v[0]);
            for (int c = 0; c < 3; ++c) facet_normals_[std::size_t(c)][t] = n[c];
            lit_plane_[t] = n.x != 0 || n.y != 0 || n.z != 0;
        }
        in.shadow_points = ShadowPoints{int(nt), 1,
                                        {facet_centroids_[0].data(), facet_centroids_[1].data(), facet_centroids_[2].data()},
                                        {facet_normals_[0].data(), facet_normals_[1].data(), facet_normals_[2].data()},
                                        lit_plane_.data(), 0};
    }
    facet_material_.assign(padded, 0u);
    for (std::size_t t = 0; t < nt; ++t) facet_material_[t] = mesh.material_of(t);
    std::unique_ptr<GBuffer> normals; // read back only if some index is out of range
    scan_materials(facet_material_.data(), nt, int(nt), scene.materials.size(),
                   [&](std::size_t i) {
                       if (!normals) normals = std::make_unique<GBuffer>(read_facets(in));
                       return normals->is_background(i);
                   },
                   in);
    in.device_event = ev; // timed with the shading, which waits for it (in-order queue)
    return in;
}

GBuffer Dispatcher::read_facets(const FrameInputs& in) {
    GBuffer g(in.width, in.height, false, false);
    AlignedVector<float>* dst[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    for (std::size_t c = 0; c < 6; ++c)
        queue_.enqueueReadBuffer((*in.device_planes)[c], CL_TRUE, 0, dst[c]->size() * sizeof(float), dst[c]->data());
    return g;
}

Packed Dispatcher::plan(const FrameInputs& in, const Scene& scene, const ShadeOptions& o) const {
    const bool has_material = in.material != nullptr;
    SurfaceTraits s;
    s.has_coverage = in.coverage != nullptr;
    s.has_alpha = in.alpha != nullptr;
    s.has_kd = in.colour[0] != nullptr;
    s.has_ks = in.colour[3] != nullptr;
    s.has_material_plane = has_material;
    s.uniform_material = has_material ? in.uniform_material : true;
    s.uniform_index = in.first_material < scene.materials.size() ? in.first_material : 0;
    // Half positions are camera-relative (half's range ends at 65504): no culling.
    s.allow_cull = in.allow_cull;
    Packed pk = pack(scene, o, s, in.origin);
    set_shape(pk.features, vector_width_);
    cls_frame& f = pk.records.frame;
    f.width = cls_uint(in.width);
    f.height = cls_uint(in.height);
    const int tile_w = pk.features.tile_w();
    f.tiles_x = cls_uint((in.width + tile_w - 1) / tile_w);
    return pk;
}

void Dispatcher::prepare(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, ShadeStats& st) {
    const Packed pk = plan(in, scene, o);
    note_choice(choose_program(cache_, pk.features, TierPolicy::Off), st);
}

std::size_t Dispatcher::run(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, float* out,
                            std::size_t out_floats, ShadeStats& st, float* out_alpha, void* aov_out,
                            std::size_t aov_bytes, bool* grouped) {
    const std::size_t npix = std::size_t(in.width) * std::size_t(in.height);
    const std::size_t padded = padded_pixels(npix);
    Packed pk = plan(in, scene, o);
    const ProgramKey& ft = pk.features;
    const SceneRecords& rec = pk.records;
    const cls_frame& f = rec.frame;
    const int tile_w = ft.tile_w(), tile_h = ProgramKey::tile_h;
    const cls_uint tiles_y = cls_uint((in.height + tile_h - 1) / tile_h);

    const ProgramChoice look = choose_program(cache_, ft, tiers_);
    note_choice(look, st);
    if (grouped != nullptr) *grouped = aov_grouped(ft);

    // Shadows: the visibility input, built (or reused) on the host.
    const std::uint8_t* vis = nullptr;
    std::size_t vis_bytes = 0;
    if (!rec.shadow_targets.empty()) {
        std::size_t stride = 0;
        vis = shadows_.build(scene.occluders, scene.shadow_bias, in.shadow_points, rec.shadow_targets, o, st, stride, vis_bytes);
        pk.records.frame.vis_stride = cls_uint(stride);
    }

    const cl_mem_flags ro = CL_MEM_READ_ONLY;
    auto wrap = [&](int slot, const void* p, std::size_t bytes) -> const cl::Buffer& {
        return inputs_[std::size_t(slot)].wrap(context_, ro, p, bytes);
    };
    Planes wrapped;
    if (in.device_planes == nullptr)
        for (std::size_t c = 0; c < 6; ++c) {
            const bool shared = in.gb_format == CLS_GB_OCT16 && c > 3; // oct16: one packed normal plane
            wrapped[c] = shared ? wrapped[3] : wrap(int(c), in.planes[c], in.plane_bytes);
        }
    const Planes& planes = in.device_planes != nullptr ? *in.device_planes : wrapped;
    static const std::uint32_t kMaterialZero[1] = {0u};
    const cl::Buffer& mat = in.material == nullptr ? upload(dummy_material_, kMaterialZero, 1)
                                                   : wrap(6, in.material, padded * 4);
    const cl::Buffer& cov = in.coverage != nullptr ? wrap(7, in.coverage, padded * sizeof(float)) : planes[0];
    // Absent planes are bound to a plane the kernel has (it compiles no read of them).
    const cl::Buffer& alpha = in.alpha != nullptr ? wrap(8, in.alpha, padded * sizeof(float)) : planes[0];
    std::array<const cl::Buffer*, 6> colour;
    for (int c = 0; c < 6; ++c)
        colour[std::size_t(c)] =
            in.colour[c] != nullptr ? &wrap(9 + c, in.colour[c], padded * sizeof(float)) : &planes[0];
    const cl::Buffer& dirs_b = upload(dirs_, rec.dirs.data(), rec.dirs.size());
    const cl::Buffer& points_b = upload(points_, rec.points.data(), rec.points.size());
    const cl::Buffer& spots_b = upload(spots_, rec.spots.data(), rec.spots.size());
    const cl::Buffer& areas_b = upload(areas_, rec.areas.data(), rec.areas.size());
    const cl::Buffer& mats_b = upload(materials_, rec.materials.data(), rec.materials.size());
    const std::size_t tiles = std::size_t(f.tiles_x) * tiles_y;
    const std::size_t mask_words = tiles * std::max<cls_uint>(f.cull_words, 1);
    const cl::Buffer& masks_b = masks_.ensure(context_, CL_MEM_READ_WRITE, mask_words * 4);
    const cl::Buffer& out_b = output_.wrap(context_, CL_MEM_WRITE_ONLY, out, out_floats * sizeof(float));
    // Without split outputs the kernel has no AOV code: the argument is a placeholder.
    const cl::Buffer& aov_b = aov_out != nullptr
                                  ? aov_output_.wrap(context_, CL_MEM_WRITE_ONLY, aov_out, aov_bytes)
                                  : out_b;
    const bool alpha_out = ft.has_alpha && !ft.alpha_composite;
    if (alpha_out && out_alpha == nullptr) throw Error("shading with alpha needs an alpha plane to write");
    const cl::Buffer& out_alpha_b =
        alpha_out ? output_alpha_.wrap(context_, CL_MEM_WRITE_ONLY, out_alpha, padded * sizeof(float)) : out_b;
    // The counter only ever grows: a frame's count is the difference (mod 2^32), so no
    // command resets it per frame.
    const bool fresh = invalid_counter_.bytes == 0;
    const cl::Buffer& counter = invalid_counter_.ensure(context_, CL_MEM_READ_WRITE, 4);
    if (fresh) {
        const cls_uint zero = 0;
        queue_.enqueueWriteBuffer(counter, CL_TRUE, 0, 4, &zero);
        invalid_total_ = 0;
    }

    cl::Event events[3];
    if (in.device_event() != nullptr) events[0] = in.device_event;
    const std::size_t per_item = std::size_t(ft.vw * ft.pixvec);
    if (ft.cull) {
        cl::Kernel& k = look.program->cull;
        bind(k, CullArgs{&planes, &cov, &alpha, &f, &points_b, &spots_b, &masks_b});
        // One work-item per tile; on a CPU also one per work-group (no work-item loop
        // for PoCL to split into regions).
        queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(f.tiles_x, tiles_y),
                                    per_item > 1 ? cl::NDRange(1, 1) : cl::NullRange, nullptr, &events[1]);
    }
    cl::Kernel& k = look.program->shade;
    bind(k, ShadeArgs{&planes, &mat, &cov, &alpha, &colour, &out_b, &out_alpha_b, &f, &dirs_b, &points_b, &spots_b,
                      &areas_b, &mats_b, &masks_b, &counter,
                      vis ? &vis_input_.wrap(context_, ro, vis, vis_bytes) : &mat, &aov_b, cls_uint(aov_layer_stride(npix, ft.aov_half))});
    if (ft.cull) {
        if (per_item > 1) { // CPU: one work-item per tile, looping over its rows
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(f.tiles_x, tiles_y), cl::NDRange(1, 1),
                                        nullptr, &events[2]);
        } else { // GPU: a work-group per tile, a work-item per pixel
            const std::size_t lx = std::size_t(tile_w), ly = std::size_t(tile_h);
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(std::size_t(f.tiles_x) * lx, tiles_y * ly),
                                        cl::NDRange(lx, ly), nullptr, &events[2]);
        }
    } else {
        const std::size_t local = per_item == 1 ? 256 : 1;
        const std::size_t per_work_item = per_item * std::size_t(ft.chunks());
        std::size_t items = (npix + per_work_item - 1) / per_work_item;
        items = (items + local - 1) / local * local;
        if (items > 0)
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(items), cl::NDRange(local), nullptr, &events[2]);
    }
    // Map/unmap: makes the results visible in the caller's memory (no copy on a CPU).
    // One blocking call waits for all three (an in-order queue): each blocking call
    // is a round trip through PoCL's worker threads.
    void* mapped = queue_.enqueueMapBuffer(out_b, CL_FALSE, CL_MAP_READ, 0, out_floats * sizeof(float));
    queue_.enqueueUnmapMemObject(out_b, mapped);
    if (alpha_out) {
        void* mapped_alpha = queue_.enqueueMapBuffer(out_alpha_b, CL_FALSE, CL_MAP_READ, 0, padded * sizeof(float));
        queue_.enqueueUnmapMemObject(out_alpha_b, mapped_alpha);
    }
    if (aov_out != nullptr) {
        void* layers = queue_.enqueueMapBuffer(aov_b, CL_FALSE, CL_MAP_READ, 0, aov_bytes);
        queue_.enqueueUnmapMemObject(aov_b, layers);
    }
    cls_uint total = 0;
    queue_.enqueueReadBuffer(counter, CL_TRUE, 0, 4, &total);
    const std::size_t invalid = std::size_t(cls_uint(total - invalid_total_)) + in.host_invalid;
    invalid_total_ = total;
    st.invalid_pixels += invalid;
    for (const cl::Event& e : events) {
        if (e() == nullptr) continue;
        const auto t0 = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
        const auto t1 = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
        st.kernel_ms += double(t1 - t0) * 1e-6;
    }
    st.lights_per_pixel = double(rec.points.size() + rec.spots.size() + rec.areas.size() + rec.dirs.size());
    if (ft.cull && o.cull_stats) st.lights_per_pixel = cull_lights_per_pixel(pk, tiles, mask_words);
    return invalid;
}

/// The lights each tile kept, averaged over tiles, plus the unculled area and
/// directional lights: one blocking read of the masks (ShadeOptions::cull_stats).
double Dispatcher::cull_lights_per_pixel(const Packed& pk, std::size_t tiles, std::size_t mask_words) {
    mask_copy_.resize(mask_words);
    queue_.enqueueReadBuffer(masks_.buf, CL_TRUE, 0, mask_words * 4, mask_copy_.data());
    const std::size_t words = pk.records.frame.cull_words;
    std::size_t bits = 0;
    for (std::size_t t = 0; t < tiles; ++t)
        for (std::size_t w = 0; w < words; ++w) bits += std::size_t(__builtin_popcount(mask_copy_[t * words + w]));
    return double(bits) / double(std::max<std::size_t>(tiles, 1)) +
           double(pk.records.areas.size() + pk.records.dirs.size());
}

} // namespace clshade::detail
