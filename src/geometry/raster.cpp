// The host rasterizer (see clshade/raster.hpp for the conventions it guarantees).
//
// Three passes, each parallel and each a pure function of its input per triangle or
// per pixel, so the result cannot depend on how work is split over threads:
// 1. Setup, over contiguous triangle ranges (kept as ordered chunks): transform to clip
//    space, clip in homogeneous space, snap to 1/256 pixel, fan the clipped polygon into
//    screen triangles ("sub-triangles") with the exact depth plane of the original.
// 2. Raster, over interleaved 8-row bands: every sub-triangle in submission order;
//    integer edge functions decide coverage, the depth plane decides visibility, and
//    each pixel records its winning sub-triangle (a visibility buffer).
// 3. Resolves, over rows: attributes are computed per pixel from the winner alone, so
//    overdraw costs only a depth test. The perspective-correct barycentric planes are
//    built only for triangles that won a pixel.
#include <clshade/raster.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/vec4.hpp>

#include <clshade/error.hpp>

#include "raster_setup.hpp"

namespace clshade {
namespace {

using namespace raster_setup;

} // namespace

/// Hanika, "Hacking the Shadow Terminator" (Ray Tracing Gems II, 2021): the point of the
/// triangle's curved patch above P, p' = P + sum_i b_i max(0, (v_i - P) . n_i) n_i with
/// the unit vertex normals n_i: P lifted onto each vertex's tangent plane where it lies
/// below it, blended by the barycentrics. Without vertex normals (or a zero one): P.
glm::dvec3 terminator_point(const glm::dvec3& P, const std::array<double, 3>& b,
                            const std::array<glm::dvec3, 3>& v, const std::array<glm::dvec3, 3>& normals) {
    glm::dvec3 lift(0.0);
    for (std::size_t k = 0; k < 3; ++k) {
        const glm::dvec3& n = normals[k];
        const double len = glm::length(n);
        if (!(len > 0.0) || !std::isfinite(len)) return P;
        const glm::dvec3 u = n / len;
        lift += b[k] * std::max(0.0, glm::dot(v[k] - P, u)) * u;
    }
    return P + lift;
}

namespace {

/// The attributes of covered pixel (or sample) i at (x, y) of the frame: Phong's
/// position and normal, and the material.
struct SampleAttributes {
    glm::dvec3 P;
    glm::vec3 N;
    std::uint32_t material;
};

} // namespace

struct RasterFrame::Impl {
    Geometry geo;
    int threads = 1;
    std::vector<SetupChunk> chunks;
    std::vector<std::uint32_t> chunk_base;  ///< first sub index of each chunk
    AlignedVector<std::uint32_t> winner;    ///< per pixel: sub index, or kNone
    AlignedVector<std::uint32_t> triangle;  ///< per pixel: global triangle index, or kNone
    /// Barycentric planes of every triangle that won a pixel, and where to find them.
    std::vector<BarycentricPlanes> planes;
    std::vector<std::uint32_t> planes_of; ///< per global triangle: index into planes, or kNone
    std::size_t covered = 0;
    bool terminator_offset = false; ///< RasterOptions::terminator_offset

    Impl(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height, bool cull)
        : geo(meshes, camera, width, height, cull) {}

    const SubTriangle& sub(std::uint32_t id, const Carried** carried) const {
        const std::size_t c = std::size_t(std::upper_bound(chunk_base.begin(), chunk_base.end(), id) -
                                          chunk_base.begin()) - 1;
        const SubTriangle& s = chunks[c].subs[id - chunk_base[c]];
        *carried = s.carried == kNone ? nullptr : &chunks[c].carried[s.carried];
        return s;
    }

    SampleAttributes sample_attributes(std::size_t i, int x, int y) const {
        const Impl& f = *this;
        const std::uint32_t tri = f.triangle[i];
        const std::uint32_t m = f.geo.mesh_of(tri);
        const Mesh& mesh = (*f.geo.meshes)[m];
        const std::uint32_t local = tri - f.geo.offsets[m];
        const std::uint32_t* idx = &mesh.indices[3 * std::size_t(local)];
        const auto b = perspective_barycentrics(f.planes[f.planes_of[tri]], x + 0.5, y + 0.5);
        const glm::dvec3 p0(mesh.positions[idx[0]]), p1(mesh.positions[idx[1]]), p2(mesh.positions[idx[2]]);
        glm::dvec3 P = b[0] * p0 + b[1] * p1 + b[2] * p2;
        glm::vec3 N(0.0f);
        if (!mesh.normals.empty())
            N = glm::vec3(b[0] * glm::dvec3(mesh.normals[idx[0]]) + b[1] * glm::dvec3(mesh.normals[idx[1]]) +
                          b[2] * glm::dvec3(mesh.normals[idx[2]]));
        // Setup dropped zero-area triangles, so the facet normal exists.
        if (N == glm::vec3(0.0f)) N = glm::vec3(glm::normalize(glm::cross(p1 - p0, p2 - p0)));
        else if (f.terminator_offset)
            P = terminator_point(P, b, {p0, p1, p2},
                                 {glm::dvec3(mesh.normals[idx[0]]), glm::dvec3(mesh.normals[idx[1]]),
                                  glm::dvec3(mesh.normals[idx[2]])});
        return {P, N, mesh.material_of(local)};
    }

    Image background_image(const glm::dvec3& background) const {
        Image image(geo.width, geo.height);
        const std::size_t n = image.pixel_count();
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t c = 0; c < 3; ++c) image.rgb[3 * i + c] = float(background[int(c)]);
        return image;
    }
};

RasterFrame::RasterFrame(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height,
                         const RasterOptions& options) {
    validate_inputs(meshes, camera, width, height);
    impl_ = std::make_unique<Impl>(meshes, camera, width, height, options.cull_backfaces);
    Impl& f = *impl_;
    f.terminator_offset = options.terminator_offset;
    f.threads = thread_count(options, width, height);
    f.chunks = setup_all(f.geo, f.threads);
    f.chunk_base.clear();
    std::uint32_t total_subs = 0;
    for (const auto& c : f.chunks) {
        f.chunk_base.push_back(total_subs);
        total_subs += std::uint32_t(c.subs.size());
    }

    const std::size_t n = std::size_t(width) * std::size_t(height);
    f.winner.assign(padded_pixels(n), kNone);
    AlignedVector<double> depth(n, std::numeric_limits<double>::infinity());
    parallel_tasks(f.threads, [&](int t) {
        auto op = [&](std::size_t i, std::int32_t x, std::int32_t y, const SubTriangle& s, std::uint32_t id) {
            const double z = s.depth.at(x + 0.5, y + 0.5);
            if (z < depth[i]) { // strictly nearer: the first submitted keeps a tie
                depth[i] = z;
                f.winner[i] = id;
            }
        };
        raster_bands(f.chunks, width, t, f.threads, op);
    });

    // Global triangle ids, and the barycentric planes of each winning triangle (in
    // first-pixel order, so the layout is deterministic too).
    f.triangle.assign(padded_pixels(n), kNone);
    f.planes_of.assign(f.geo.offsets.back(), kNone);
    std::vector<std::uint32_t> winners;
    for (std::size_t i = 0; i < n; ++i) {
        if (f.winner[i] == kNone) continue;
        const Carried* carried = nullptr;
        const std::uint32_t tri = f.sub(f.winner[i], &carried).triangle;
        f.triangle[i] = tri;
        ++f.covered;
        if (f.planes_of[tri] == kNone) {
            f.planes_of[tri] = std::uint32_t(winners.size());
            winners.push_back(tri);
        }
    }
    f.planes.resize(winners.size());
    const int t = winners.size() < 4096 ? 1 : f.threads;
    parallel_tasks(t, [&](int i) {
        const std::size_t a = winners.size() * std::size_t(i) / std::size_t(t);
        const std::size_t b = winners.size() * std::size_t(i + 1) / std::size_t(t);
        for (std::size_t k = a; k < b; ++k) f.planes[k] = f.geo.barycentric_planes(winners[k]);
    });
}

RasterFrame::~RasterFrame() = default;
RasterFrame::RasterFrame(RasterFrame&&) noexcept = default;
RasterFrame& RasterFrame::operator=(RasterFrame&&) noexcept = default;

int RasterFrame::width() const { return impl_->geo.width; }
int RasterFrame::height() const { return impl_->geo.height; }
const AlignedVector<std::uint32_t>& RasterFrame::triangle_ids() const { return impl_->triangle; }
const std::vector<std::uint32_t>& RasterFrame::mesh_triangle_offsets() const { return impl_->geo.offsets; }
std::size_t RasterFrame::covered_pixels() const { return impl_->covered; }

GBuffer RasterFrame::gbuffer() const {
    const Impl& f = *impl_;
    GBuffer g(f.geo.width, f.geo.height, /*with_material=*/true, /*with_coverage=*/true);
    const float inf = std::numeric_limits<float>::infinity();
    std::fill(g.px.begin(), g.px.end(), inf);
    std::fill(g.py.begin(), g.py.end(), inf);
    std::fill(g.pz.begin(), g.pz.end(), inf);
    for_rows(f.geo.height, f.threads, [&](int y) {
        for (int x = 0; x < f.geo.width; ++x) {
            const std::size_t i = g.index(x, y);
            if (f.triangle[i] == kNone) continue;
            const SampleAttributes a = f.sample_attributes(i, x, y);
            g.px[i] = float(a.P.x);
            g.py[i] = float(a.P.y);
            g.pz[i] = float(a.P.z);
            g.nx[i] = a.N.x;
            g.ny[i] = a.N.y;
            g.nz[i] = a.N.z;
            g.material[i] = a.material;
            g.coverage[i] = 1.0f;
        }
    });
    return g;
}

GBuffer RasterFrame::resolve_gbuffer(int samples) const {
    const Impl& f = *impl_;
    const int n = samples;
    if (n < 1 || f.geo.width % n != 0 || f.geo.height % n != 0)
        throw ValidationError("samples", "the frame's size " + std::to_string(f.geo.width) + "x" +
                                             std::to_string(f.geo.height) + " is not a multiple of " +
                                             std::to_string(n) + " samples per edge");
    const int w = f.geo.width / n, h = f.geo.height / n;
    GBuffer g(w, h, /*with_material=*/true, /*with_coverage=*/false);
    g.add_alpha();
    const float inf = std::numeric_limits<float>::infinity();
    std::fill(g.px.begin(), g.px.end(), inf);
    std::fill(g.py.begin(), g.py.end(), inf);
    std::fill(g.pz.begin(), g.pz.end(), inf);
    // The sample nearest the pixel centre first: (n - 1 - 2 s)^2 summed over the axes,
    // ties in scanline order. With odd n the centre sample is the pixel centre itself.
    std::vector<int> order(std::size_t(n) * std::size_t(n));
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = int(k);
    auto dist2 = [n](int k) {
        const int sx = k % n, sy = k / n;
        return (n - 1 - 2 * sx) * (n - 1 - 2 * sx) + (n - 1 - 2 * sy) * (n - 1 - 2 * sy);
    };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist2(a) < dist2(b); });
    const double inv = 1.0 / (double(n) * double(n));
    for_rows(h, f.threads, [&](int y) {
        for (int x = 0; x < w; ++x) {
            glm::dvec3 nsum(0.0);
            int covered = 0, first = -1;
            for (int k : order) {
                const int sx = n * x + k % n, sy = n * y + k / n;
                const std::size_t i = std::size_t(sy) * std::size_t(f.geo.width) + std::size_t(sx);
                if (f.triangle[i] == kNone) continue;
                const SampleAttributes a = f.sample_attributes(i, sx, sy);
                ++covered;
                const glm::dvec3 N(a.N);
                nsum += N / glm::length(N);
                if (first < 0) {
                    first = k;
                    const std::size_t o = g.index(x, y);
                    g.px[o] = float(a.P.x);
                    g.py[o] = float(a.P.y);
                    g.pz[o] = float(a.P.z);
                    g.material[o] = a.material;
                }
            }
            if (covered == 0) continue;
            const std::size_t o = g.index(x, y);
            nsum *= inv; // background samples count as zero: premultiplied by the coverage
            g.nx[o] = float(nsum.x);
            g.ny[o] = float(nsum.y);
            g.nz[o] = float(nsum.z);
            g.alpha[o] = float(double(covered) * inv);
        }
    });
    return g;
}

Image RasterFrame::vertex_colors(const std::vector<std::vector<float>>& colors, ColorInterpolation mode,
                                 const glm::dvec3& background) const {
    const Impl& f = *impl_;
    check_colors(*f.geo.meshes, colors, /*per_vertex=*/true);
    Image image = f.background_image(background);
    for_rows(f.geo.height, f.threads, [&](int y) {
        for (int x = 0; x < f.geo.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(f.geo.width) + std::size_t(x);
            const std::uint32_t tri = f.triangle[i];
            if (tri == kNone) continue;
            const std::uint32_t m = f.geo.mesh_of(tri);
            const std::uint32_t* idx = &(*f.geo.meshes)[m].indices[3 * std::size_t(tri - f.geo.offsets[m])];
            std::array<double, 3> b;
            if (mode == ColorInterpolation::PerspectiveCorrect) {
                b = perspective_barycentrics(f.planes[f.planes_of[tri]], x + 0.5, y + 0.5);
            } else {
                const Carried* carried = nullptr;
                const SubTriangle& s = f.sub(f.winner[i], &carried);
                b = screen_barycentrics(s, carried, x + 0.5, y + 0.5);
            }
            b = convex(b);
            const float* c = colors[m].data();
            for (std::size_t ch = 0; ch < 3; ++ch)
                image.rgb[3 * i + ch] = float(b[0] * c[3 * idx[0] + ch] + b[1] * c[3 * idx[1] + ch] +
                                              b[2] * c[3 * idx[2] + ch]);
        }
    });
    return image;
}

Image RasterFrame::facet_colors(const std::vector<std::vector<float>>& colors, const glm::dvec3& background) const {
    const Impl& f = *impl_;
    check_colors(*f.geo.meshes, colors, /*per_vertex=*/false);
    Image image = f.background_image(background);
    const std::size_t n = image.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t tri = f.triangle[i];
        if (tri == kNone) continue;
        const std::uint32_t m = f.geo.mesh_of(tri);
        const float* c = &colors[m][3 * std::size_t(tri - f.geo.offsets[m])];
        for (std::size_t ch = 0; ch < 3; ++ch) image.rgb[3 * i + ch] = c[ch];
    }
    return image;
}

GBuffer rasterize_gbuffer(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height,
                          const RasterOptions& options, AlignedVector<std::uint32_t>* triangle_ids) {
    RasterFrame frame(meshes, camera, width, height, options);
    if (triangle_ids) *triangle_ids = frame.triangle_ids();
    return frame.gbuffer();
}

Image rasterize_vertex_colors(const std::vector<Mesh>& meshes, const std::vector<std::vector<float>>& vertex_colors,
                              const Camera& camera, int width, int height, ColorInterpolation mode,
                              const glm::dvec3& background, const RasterOptions& options) {
    check_colors(meshes, vertex_colors, /*per_vertex=*/true);
    return RasterFrame(meshes, camera, width, height, options).vertex_colors(vertex_colors, mode, background);
}

Image rasterize_facet_colors(const std::vector<Mesh>& meshes, const std::vector<std::vector<float>>& triangle_colors,
                             const Camera& camera, int width, int height, const glm::dvec3& background,
                             const RasterOptions& options) {
    check_colors(meshes, triangle_colors, /*per_vertex=*/false);
    return RasterFrame(meshes, camera, width, height, options).facet_colors(triangle_colors, background);
}

AlignedVector<std::uint32_t> fragment_counts(const std::vector<Mesh>& meshes, const Camera& camera, int width,
                                             int height, const RasterOptions& options) {
    validate_inputs(meshes, camera, width, height);
    const Geometry geo(meshes, camera, width, height, options.cull_backfaces);
    const int threads = thread_count(options, width, height);
    const std::vector<SetupChunk> chunks = setup_all(geo, threads);
    AlignedVector<std::uint32_t> counts(padded_pixels(std::size_t(width) * std::size_t(height)), 0u);
    parallel_tasks(threads, [&](int t) {
        auto op = [&](std::size_t i, std::int32_t, std::int32_t, const SubTriangle&, std::uint32_t) { ++counts[i]; };
        raster_bands(chunks, width, t, threads, op);
    });
    return counts;
}

} // namespace clshade
