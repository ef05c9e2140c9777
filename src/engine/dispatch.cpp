#include "engine/dispatch.hpp"

#include <glm/geometric.hpp>

#include <algorithm>
#include <memory>

#include <clshade/error.hpp>

#include "model/background.hpp"

namespace clshade::detail {

namespace {

/// Whether some light of the scene is shadowed (its points then need shadow rays).
bool any_shadowed(const Scene& scene) {
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
        if (scene.shadowed(i)) return true;
    return false;
}

/// The shadow rays' points of a frame of world positions (float P; float N where
/// the frame has them) whose lit pixels are `lit`: the one place ShadowPoints are made.
ShadowPoints shadow_points_of(const Frame& world, const std::uint8_t* lit, std::uint64_t id, std::uint64_t frame) {
    ShadowPoints sp{world.width, world.height, {world.floats(kPx), world.floats(kPy), world.floats(kPz)}, {}, lit, id, frame};
    if (world[kNx].format == SampleFormat::Float)
        for (int c = 0; c < 3; ++c) sp.n[c] = world.floats(Role(kNx + c));
    return sp;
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
    in.frame = frame_of(g); // caller memory in place, or below the engine's compressed copy
    const bool shadowed = any_shadowed(scene);
    const bool lit = shadowed && (frame == 0 || frame != lit_frame_ || summary_.lit.size() != npix);
    summarize(in.frame, SummaryParts{true, lit}, summary_);
    if (shadowed) lit_frame_ = frame;
    check_material_range(in.frame, summary_, scene.materials.size(), [&g](std::size_t i) { return g.is_background(i); });
    if (in.frame.has(kMaterial)) in.summary = &summary_;
    if (shadowed) in.shadow_points = shadow_points_of(in.frame, summary_.lit.data(), 0, frame); // the input's positions

    Frame& f = in.frame;
    f.gb_format = gb_code(p);
    if (f.gb_format == CLS_GB_HALF) {
        f.origin = scene.eye;
        encode_half(g, scene.eye, padded, half_planes_);
        for (int c = 0; c < 6; ++c) f.planes[std::size_t(c)] = {half_planes_[std::size_t(c)].data(), SampleFormat::Half};
    } else if (f.gb_format == CLS_GB_OCT16) {
        in.host_invalid = encode_oct(g, padded, oct_plane_, cov_plane_);
        for (const Role r : {kNx, kNy, kNz}) f[r] = {oct_plane_.data(), SampleFormat::Oct16};
        f[kMask] = {cov_plane_.data(), SampleFormat::Float};
    }
    return in;
}

FrameInputs Dispatcher::inputs_of(const EncodedGBuffer::Data& e, const Scene& scene, const ShadeOptions& o) {
    check_material_range(e.frame, e.summary, scene.materials.size(), [&e](std::size_t i) { return e.summary.lit[i] == 0; });
    if (e.summary.invalid > 0 && !o.mask_invalid) throw ValidationError(e.summary.invalid_field, e.summary.invalid_message);
    FrameInputs in;
    in.frame = e.frame;
    if (e.frame.has(kMaterial)) in.summary = &e.summary;
    in.host_invalid = e.host_invalid;
    in.shadow_points = shadow_points_of(e.world, e.summary.lit.data(), e.shadow_id, 0);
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
    Frame& f = in.frame;
    f.width = int(nt);
    f.height = 1;
    f.gb_format = gb_code(o.precision);
    in.device_planes = &facet_planes_;
    in.allow_cull = false;
    std::vector<std::uint8_t>& lit = facet_summary_.lit;
    if (any_shadowed(scene)) { // centroids on the host too, for the shadow rays
        for (auto& c : facet_centroids_) c.assign(nt, 0.0f);
        for (auto& c : facet_normals_) c.assign(nt, 0.0f);
        lit.assign(nt, 1);
        for (std::size_t t = 0; t < nt; ++t) {
            glm::vec3 v[3];
            for (int c = 0; c < 3; ++c) v[c] = mesh.positions[mesh.indices[3 * t + std::size_t(c)]];
            for (int c = 0; c < 3; ++c) facet_centroids_[std::size_t(c)][t] = (v[0][c] + v[1][c] + v[2][c]) / 3.0f;
            const glm::vec3 n = glm::cross(v[1] - v[0], v[2] - v[0]);
            for (int c = 0; c < 3; ++c) facet_normals_[std::size_t(c)][t] = n[c];
            lit[t] = has_normal(n.x, n.y, n.z);
        }
        Frame world = f;
        for (int c = 0; c < 3; ++c) {
            world.planes[std::size_t(kPx + c)] = {facet_centroids_[std::size_t(c)].data(), SampleFormat::Float};
            world.planes[std::size_t(kNx + c)] = {facet_normals_[std::size_t(c)].data(), SampleFormat::Float};
        }
        in.shadow_points = shadow_points_of(world, lit.data(), 0, 0);
    }
    facet_material_.assign(padded, 0u);
    for (std::size_t t = 0; t < nt; ++t) facet_material_[t] = mesh.material_of(t);
    f[kMaterial] = {facet_material_.data(), SampleFormat::Index};
    summarize(f, SummaryParts{}, facet_summary_);
    in.summary = &facet_summary_;
    std::unique_ptr<GBuffer> normals; // read back only if some index is out of range
    check_material_range(f, facet_summary_, scene.materials.size(), [&](std::size_t i) {
        if (!normals) normals = std::make_unique<GBuffer>(read_facets(in));
        return normals->is_background(i);
    });
    in.device_event = ev; // timed with the shading, which waits for it (in-order queue)
    return in;
}

SurfaceTraits surface_traits(const FrameInputs& in, std::size_t n_materials) {
    const Frame& f = in.frame;
    SurfaceTraits s;
    s.has_coverage = f.has(kMask);
    s.has_alpha = f.has(kAlpha);
    s.has_kd = f.has(kKd);
    s.has_ks = f.has(kKs);
    s.has_material_plane = f.has(kMaterial);
    s.uniform_material = in.summary != nullptr ? in.summary->uniform_material : true;
    const std::uint32_t first = in.summary != nullptr ? in.summary->first_material : 0;
    s.uniform_index = first < n_materials ? first : 0;
    // Half positions are camera-relative (half's range ends at 65504): no culling.
    s.allow_cull = in.allow_cull;
    return s;
}

GBuffer Dispatcher::read_facets(const FrameInputs& in) {
    GBuffer g(in.frame.width, in.frame.height, false, false);
    AlignedVector<float>* dst[6] = {&g.px, &g.py, &g.pz, &g.nx, &g.ny, &g.nz};
    for (std::size_t c = 0; c < 6; ++c)
        queue_.enqueueReadBuffer((*in.device_planes)[c], CL_TRUE, 0, dst[c]->size() * sizeof(float), dst[c]->data());
    return g;
}

Packed Dispatcher::plan(const FrameInputs& in, const Scene& scene, const ShadeOptions& o) const {
    const SurfaceTraits s = surface_traits(in, scene.materials.size());
    Packed pk = pack(scene, o, s, in.frame.origin);
    set_shape(pk.features, vector_width_);
    cls_frame& f = pk.records.frame;
    f.width = cls_uint(in.frame.width);
    f.height = cls_uint(in.frame.height);
    const int tile_w = pk.features.tile_w();
    f.tiles_x = cls_uint((in.frame.width + tile_w - 1) / tile_w);
    return pk;
}

void Dispatcher::prepare(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, ShadeStats& st) {
    const Packed pk = plan(in, scene, o);
    note_choice(choose_program(cache_, pk.features, TierPolicy::Off), st);
}

void Dispatcher::wrap_frame(const FrameInputs& in, FrameBuffers& fb) {
    const Frame& fr = in.frame;
    const cl_mem_flags ro = CL_MEM_READ_ONLY;
    // Each host plane wrapped in its slot (HostBuffer: re-created only when it moves).
    auto wrap = [&](Role r) -> const cl::Buffer& {
        return inputs_[std::size_t(r)].wrap(context_, ro, fr[r].data, fr.plane_bytes(r));
    };
    if (in.device_planes != nullptr) fb.planes = *in.device_planes;
    else
        for (std::size_t c = 0; c < 6; ++c) {
            const bool shared = fr[Role(c)].format == SampleFormat::Oct16 && c > 3; // oct16: one packed normal plane
            fb.planes[c] = shared ? fb.planes[3] : wrap(Role(c));
        }
    static const std::uint32_t kMaterialZero[1] = {0u};
    fb.material = fr.has(kMaterial) ? &wrap(kMaterial) : &upload(dummy_material_, kMaterialZero, 1);
    // Absent planes are bound to a plane the kernel has (it compiles no read of them).
    fb.coverage = fr.has(kMask) ? &wrap(kMask) : &fb.planes[0];
    fb.alpha = fr.has(kAlpha) ? &wrap(kAlpha) : &fb.planes[0];
    for (int c = 0; c < 6; ++c) {
        const Role r = Role(kKdR + c);
        fb.colour[std::size_t(c)] = fr.has(r) ? &wrap(r) : &fb.planes[0];
    }
}

void Dispatcher::enqueue_shade(cl::Kernel& k, const ProgramKey& ft, const cls_frame& f, cls_uint tiles_y,
                               std::size_t npix, cl::Event* event) {
    const std::size_t per_item = std::size_t(ft.vw * ft.pixvec);
    if (ft.cull) {
        if (per_item > 1) { // CPU: one work-item per tile, looping over its rows
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(f.tiles_x, tiles_y), cl::NDRange(1, 1),
                                        nullptr, event);
        } else { // GPU: a work-group per tile, a work-item per pixel
            const std::size_t lx = std::size_t(ft.tile_w()), ly = std::size_t(ProgramKey::tile_h);
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(std::size_t(f.tiles_x) * lx, tiles_y * ly),
                                        cl::NDRange(lx, ly), nullptr, event);
        }
    } else {
        const std::size_t local = per_item == 1 ? 256 : 1;
        const std::size_t per_work_item = per_item * std::size_t(ft.chunks());
        std::size_t items = (npix + per_work_item - 1) / per_work_item;
        items = (items + local - 1) / local * local;
        if (items > 0)
            queue_.enqueueNDRangeKernel(k, cl::NullRange, cl::NDRange(items), cl::NDRange(local), nullptr, event);
    }
}

std::size_t Dispatcher::finish(const cl::Buffer& out_b, std::size_t out_bytes, const cl::Buffer* out_alpha_b,
                               std::size_t alpha_bytes, const cl::Buffer* aov_b, std::size_t aov_bytes,
                               const cl::Buffer& counter, const cl::Event (&events)[3], std::size_t host_invalid,
                               ShadeStats& st) {
    // Map/unmap: makes the results visible in the caller's memory (no copy on a CPU).
    // One blocking call waits for all three (an in-order queue): each blocking call
    // is a round trip through PoCL's worker threads.
    void* mapped = queue_.enqueueMapBuffer(out_b, CL_FALSE, CL_MAP_READ, 0, out_bytes);
    queue_.enqueueUnmapMemObject(out_b, mapped);
    if (out_alpha_b != nullptr) {
        void* mapped_alpha = queue_.enqueueMapBuffer(*out_alpha_b, CL_FALSE, CL_MAP_READ, 0, alpha_bytes);
        queue_.enqueueUnmapMemObject(*out_alpha_b, mapped_alpha);
    }
    if (aov_b != nullptr) {
        void* layers = queue_.enqueueMapBuffer(*aov_b, CL_FALSE, CL_MAP_READ, 0, aov_bytes);
        queue_.enqueueUnmapMemObject(*aov_b, layers);
    }
    cls_uint total = 0;
    queue_.enqueueReadBuffer(counter, CL_TRUE, 0, 4, &total);
    const std::size_t invalid = std::size_t(cls_uint(total - invalid_total_)) + host_invalid;
    invalid_total_ = total;
    st.invalid_pixels += invalid;
    for (const cl::Event& e : events) {
        if (e() == nullptr) continue;
        const auto t0 = e.getProfilingInfo<CL_PROFILING_COMMAND_START>();
        const auto t1 = e.getProfilingInfo<CL_PROFILING_COMMAND_END>();
        st.kernel_ms += double(t1 - t0) * 1e-6;
    }
    return invalid;
}

std::size_t Dispatcher::run(const FrameInputs& in, const Scene& scene, const ShadeOptions& o, float* out,
                            std::size_t out_floats, ShadeStats& st, float* out_alpha, void* aov_out,
                            std::size_t aov_bytes, bool* grouped) {
    const Frame& fr = in.frame;
    const std::size_t npix = fr.pixel_count();
    const std::size_t padded = padded_pixels(npix);
    Packed pk = plan(in, scene, o);
    const ProgramKey& ft = pk.features;
    const SceneRecords& rec = pk.records;
    const cls_frame& f = rec.frame;
    const cls_uint tiles_y = cls_uint((fr.height + ProgramKey::tile_h - 1) / ProgramKey::tile_h);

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
    FrameBuffers fb;
    wrap_frame(in, fb);
    const Planes& planes = fb.planes;
    const cl::Buffer &mat = *fb.material, &cov = *fb.coverage, &alpha = *fb.alpha;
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
    bind(k, ShadeArgs{&planes, &mat, &cov, &alpha, &fb.colour, &out_b, &out_alpha_b, &f, &dirs_b, &points_b, &spots_b,
                      &areas_b, &mats_b, &masks_b, &counter,
                      vis ? &vis_input_.wrap(context_, ro, vis, vis_bytes) : &mat, &aov_b, cls_uint(aov_layer_stride(npix, ft.aov_half))});
    enqueue_shade(k, ft, f, tiles_y, npix, &events[2]);
    const std::size_t invalid = finish(out_b, out_floats * sizeof(float), alpha_out ? &out_alpha_b : nullptr,
                                       padded * sizeof(float), aov_out != nullptr ? &aov_b : nullptr, aov_bytes,
                                       counter, events, in.host_invalid, st);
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
