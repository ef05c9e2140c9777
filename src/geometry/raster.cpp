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

#include "util/parallel.hpp"

namespace clshade {
namespace {

using detail::parallel_blocks;
using detail::parallel_tasks;
using detail::pool_threads;

constexpr int kSubpixelBits = 8;
constexpr std::int64_t kSubpixel = std::int64_t(1) << kSubpixelBits; // units per pixel
constexpr std::int64_t kHalfPixel = kSubpixel / 2;                    // pixel centre offset
constexpr int kBandShift = 3; // rows are dealt to threads in bands of 8
/// Clipped vertices stay within +-kGuardPixels of the image, so snapped coordinates fit
/// 2^28 and edge functions (products of two 2^29 differences) fit int64 easily.
constexpr double kGuardPixels = double(1 << 20);
constexpr std::uint32_t kNone = kNoTriangle;

/// Plane a*x + b*y + c in pixel coordinates (pixel centres at x + 0.5, y + 0.5).
struct PlaneEq {
    double a = 0, b = 0, c = 0;
    double at(double x, double y) const { return a * x + b * y + c; }
};

/// e_i(x, y) = (M^-1 (x, y, 1))_i, M's columns the triangle's vertices in
/// pixel-homogeneous coordinates (X w, Y w, w). The perspective-correct barycentrics at
/// (x, y) are b_i = e_i / (e_0 + e_1 + e_2), exact for the original triangle whatever
/// clipping did; and since sum_i w_i e_i = 1, NDC depth z/w = sum_i z_i e_i.
struct BarycentricPlanes {
    std::array<PlaneEq, 3> e;
};

/// A screen-space triangle: the original, or one piece of its clipped polygon.
struct SubTriangle {
    std::array<std::int32_t, 3> X{}, Y{}; ///< snapped positions, 1/256 pixel, CCW on screen
    std::int32_t x0 = 0, y0 = 0, x1 = -1, y1 = -1; ///< covered pixel bounds, inclusive, in the image
    std::uint32_t triangle = 0;           ///< global triangle index
    std::uint32_t carried = kNone;        ///< clipped: index of its vertices' barycentrics
    PlaneEq depth;                        ///< NDC z, the exact plane of the original triangle
};

/// Barycentrics (with respect to the original triangle) of a clipped sub-triangle's
/// vertices, in SubTriangle vertex order.
using Carried = std::array<glm::dvec3, 3>;

struct ClipVertex {
    glm::dvec4 c; ///< clip-space position
    glm::dvec3 b; ///< barycentrics with respect to the original triangle
};

constexpr int kPlaneCount = 6;

/// Signed distance (>= 0 inside) to the near, far and four guard-band planes.
struct ClipPlanes {
    double gx = 1, gy = 1; ///< guard band half-extent in NDC units
    double distance(int plane, const glm::dvec4& c) const {
        switch (plane) {
        case 0: return c.w + c.z;       // near: z >= -w
        case 1: return c.w - c.z;       // far:  z <= w
        case 2: return gx * c.w + c.x;  // guard band, left
        case 3: return gx * c.w - c.x;  //             right
        case 4: return gy * c.w + c.y;  //             bottom
        default: return gy * c.w - c.y; //             top
        }
    }
    unsigned outcode(const glm::dvec4& c) const {
        unsigned code = 0;
        for (int p = 0; p < kPlaneCount; ++p)
            if (!(distance(p, c) >= 0.0)) code |= 1u << p;
        return code;
    }
};

/// The intersection of edge (in, out) with a plane, always computed from the inside
/// vertex: the two triangles sharing an edge get bit-identical clipped vertices.
ClipVertex intersect(const ClipVertex& in, double d_in, const ClipVertex& out, double d_out) {
    const double t = d_in / (d_in - d_out);
    return {in.c + t * (out.c - in.c), in.b + t * (out.b - in.b)};
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) { // b > 0
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// Calls f(row) for every row, rows split in `threads` contiguous blocks.
template <class F>
void for_rows(int height, int threads, const F& f) {
    parallel_blocks(std::size_t(height), threads, [&](std::size_t y0, std::size_t y1) {
        for (std::size_t y = y0; y < y1; ++y) f(int(y));
    });
}

void validate_inputs(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height) {
    validate(camera);
    if (width < 1 || width > kMaxRasterSize || height < 1 || height > kMaxRasterSize)
        throw ValidationError("size", "width and height must be in [1, " + std::to_string(kMaxRasterSize) +
                                          "], got " + std::to_string(width) + "x" + std::to_string(height));
    std::size_t total = 0;
    for (std::size_t m = 0; m < meshes.size(); ++m) {
        const Mesh& mesh = meshes[m];
        const std::string path = "meshes[" + std::to_string(m) + "]";
        if (mesh.indices.size() % 3 != 0)
            throw ValidationError(path + ".indices", "size must be a multiple of 3");
        for (std::uint32_t i : mesh.indices)
            if (i >= mesh.positions.size())
                throw ValidationError(path + ".indices", "index " + std::to_string(i) + " >= " +
                                                             std::to_string(mesh.positions.size()) + " vertices");
        if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
            throw ValidationError(path + ".normals", "must be empty or one per position");
        if (!mesh.triangle_material.empty() && mesh.triangle_material.size() != mesh.triangle_count())
            throw ValidationError(path + ".triangle_material", "must be empty or one per triangle");
        total += mesh.triangle_count();
    }
    if (total >= kNone) throw ValidationError("meshes", "too many triangles");
}

int thread_count(const RasterOptions& options, int width, int height) {
    if (options.threads > 0) return std::min(options.threads, 256);
    if (std::int64_t(width) * height < 256 * 256) return 1;
    return std::clamp(pool_threads(), 1, 256);
}

/// Everything about the frame that setup needs, shared by all passes.
struct Geometry {
    const std::vector<Mesh>* meshes = nullptr;
    std::vector<std::uint32_t> offsets; ///< first global triangle of each mesh, then the total
    glm::dmat4 clipFromWorld{1.0};
    int width = 0, height = 0;
    bool cull = false;
    ClipPlanes planes;

    Geometry(const std::vector<Mesh>& m, const Camera& camera, int w, int h, bool cull_backfaces)
        : meshes(&m), clipFromWorld(camera.clipFromWorld(double(w) / double(h))), width(w), height(h),
          cull(cull_backfaces) {
        offsets.assign(1, 0u);
        for (const Mesh& mesh : m) offsets.push_back(offsets.back() + std::uint32_t(mesh.triangle_count()));
        // |x/w| <= g keeps screen x within (g + 1) / 2 * width <= kGuardPixels.
        planes.gx = 2.0 * kGuardPixels / w - 1.0;
        planes.gy = 2.0 * kGuardPixels / h - 1.0;
    }

    std::uint32_t mesh_of(std::uint32_t global) const {
        return std::uint32_t(std::upper_bound(offsets.begin(), offsets.end(), global) - offsets.begin()) - 1;
    }

    glm::dvec4 clip(const Mesh& mesh, std::uint32_t local, int corner) const {
        const glm::vec3& p = mesh.positions[mesh.indices[3 * std::size_t(local) + std::size_t(corner)]];
        return clipFromWorld * glm::dvec4(glm::dvec3(p), 1.0);
    }

    /// False when the triangle is edge-on through the eye (no pixel sees it).
    bool barycentric_planes(const std::array<glm::dvec4, 3>& c, BarycentricPlanes& out) const {
        glm::dmat3 M;
        for (int k = 0; k < 3; ++k)
            M[k] = glm::dvec3((0.5 * c[std::size_t(k)].x + 0.5 * c[std::size_t(k)].w) * width,
                              (0.5 * c[std::size_t(k)].w - 0.5 * c[std::size_t(k)].y) * height, c[std::size_t(k)].w);
        const double det = glm::determinant(M);
        if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
        const glm::dmat3 inv = glm::inverse(M);
        for (int i = 0; i < 3; ++i) out.e[std::size_t(i)] = PlaneEq{inv[0][i], inv[1][i], inv[2][i]};
        return true;
    }

    BarycentricPlanes barycentric_planes(std::uint32_t global) const {
        const std::uint32_t m = mesh_of(global);
        const Mesh& mesh = (*meshes)[m];
        const std::uint32_t local = global - offsets[m];
        BarycentricPlanes planes_out;
        barycentric_planes({clip(mesh, local, 0), clip(mesh, local, 1), clip(mesh, local, 2)}, planes_out);
        return planes_out;
    }
};

/// Output of the setup pass for one contiguous range of triangles.
struct SetupChunk {
    std::vector<SubTriangle> subs;
    std::vector<Carried> carried;
};

/// Clips, snaps and splits one triangle; appends its screen triangles.
void setup_triangle(const Geometry& geo, std::uint32_t global, std::uint32_t mesh_index, SetupChunk& out) {
    const Mesh& mesh = (*geo.meshes)[mesh_index];
    const std::uint32_t local = global - geo.offsets[mesh_index];
    {   // A triangle of zero world-space area has no facet normal and covers nothing.
        const std::uint32_t* idx = &mesh.indices[3 * std::size_t(local)];
        const glm::dvec3 p0(mesh.positions[idx[0]]), p1(mesh.positions[idx[1]]), p2(mesh.positions[idx[2]]);
        if (glm::cross(p1 - p0, p2 - p0) == glm::dvec3(0.0)) return;
    }
    std::array<ClipVertex, 3> v;
    std::array<glm::dvec4, 3> c;
    for (int k = 0; k < 3; ++k) {
        c[std::size_t(k)] = geo.clip(mesh, local, k);
        const glm::dvec4& q = c[std::size_t(k)];
        if (!(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w)))
            return; // a non-finite vertex makes no pixels
        v[std::size_t(k)].c = q;
        v[std::size_t(k)].b = glm::dvec3(0.0);
        v[std::size_t(k)].b[k] = 1.0;
    }
    const unsigned o0 = geo.planes.outcode(c[0]), o1 = geo.planes.outcode(c[1]), o2 = geo.planes.outcode(c[2]);
    if (o0 & o1 & o2) return; // wholly outside one plane

    // Sutherland-Hodgman against the planes some vertex is outside of. A convex polygon
    // gains at most one vertex per plane: 3 + 6 at most.
    std::array<ClipVertex, 3 + kPlaneCount> poly, next;
    int n = 3;
    std::copy(v.begin(), v.end(), poly.begin());
    const unsigned any = o0 | o1 | o2;
    for (int plane = 0; plane < kPlaneCount && n >= 3; ++plane) {
        if (!(any & (1u << plane))) continue;
        int m = 0;
        for (int k = 0; k < n; ++k) {
            const ClipVertex& cur = poly[std::size_t(k)];
            const ClipVertex& nxt = poly[std::size_t((k + 1) % n)];
            const double dc = geo.planes.distance(plane, cur.c), dn = geo.planes.distance(plane, nxt.c);
            const bool cin = dc >= 0.0, nin = dn >= 0.0;
            if (cin) next[std::size_t(m++)] = cur;
            if (cin != nin) next[std::size_t(m++)] = cin ? intersect(cur, dc, nxt, dn) : intersect(nxt, dn, cur, dc);
        }
        poly.swap(next);
        n = m;
    }
    if (n < 3) return;

    BarycentricPlanes bary;
    if (!geo.barycentric_planes(c, bary)) return; // edge-on through the eye
    PlaneEq depth;
    for (int i = 0; i < 3; ++i) {
        const double z = c[std::size_t(i)].z;
        depth.a += z * bary.e[std::size_t(i)].a;
        depth.b += z * bary.e[std::size_t(i)].b;
        depth.c += z * bary.e[std::size_t(i)].c;
    }

    // Snap to the 1/256 pixel grid (after clipping every w >= near > 0, or w = 1).
    std::array<std::int32_t, 3 + kPlaneCount> X, Y;
    for (int k = 0; k < n; ++k) {
        const glm::dvec4& q = poly[std::size_t(k)].c;
        const double inv_w = 1.0 / q.w;
        const double xs = (0.5 * q.x * inv_w + 0.5) * geo.width;  // pixels, right
        const double ys = (0.5 - 0.5 * q.y * inv_w) * geo.height; // pixels, down
        X[std::size_t(k)] = std::int32_t(std::llround(xs * double(kSubpixel)));
        Y[std::size_t(k)] = std::int32_t(std::llround(ys * double(kSubpixel)));
    }

    const bool clipped = any != 0;
    for (int k = 1; k + 1 < n; ++k) {
        std::array<int, 3> idx = {0, k, k + 1};
        // Twice the signed area in 1/256^2 pixel^2; > 0: counter-clockwise on screen.
        std::int64_t area = (std::int64_t(X[std::size_t(k + 1)]) - X[0]) * (std::int64_t(Y[std::size_t(k)]) - Y[0]) -
                            (std::int64_t(Y[std::size_t(k + 1)]) - Y[0]) * (std::int64_t(X[std::size_t(k)]) - X[0]);
        if (area == 0) continue;
        if (area < 0) {
            if (geo.cull) continue;
            std::swap(idx[1], idx[2]);
        }
        SubTriangle s;
        for (int j = 0; j < 3; ++j) {
            s.X[std::size_t(j)] = X[std::size_t(idx[std::size_t(j)])];
            s.Y[std::size_t(j)] = Y[std::size_t(idx[std::size_t(j)])];
        }
        const auto [min_x, max_x] = std::minmax({s.X[0], s.X[1], s.X[2]});
        const auto [min_y, max_y] = std::minmax({s.Y[0], s.Y[1], s.Y[2]});
        // Pixels whose centre (256 p + 128) lies within the bounds.
        s.x0 = std::int32_t(std::max<std::int64_t>(0, floor_div(min_x - kHalfPixel + kSubpixel - 1, kSubpixel)));
        s.x1 = std::int32_t(std::min<std::int64_t>(geo.width - 1, floor_div(max_x - kHalfPixel, kSubpixel)));
        s.y0 = std::int32_t(std::max<std::int64_t>(0, floor_div(min_y - kHalfPixel + kSubpixel - 1, kSubpixel)));
        s.y1 = std::int32_t(std::min<std::int64_t>(geo.height - 1, floor_div(max_y - kHalfPixel, kSubpixel)));
        if (s.x0 > s.x1 || s.y0 > s.y1) continue;
        s.triangle = global;
        s.depth = depth;
        if (clipped) {
            s.carried = std::uint32_t(out.carried.size());
            out.carried.push_back({poly[std::size_t(idx[0])].b, poly[std::size_t(idx[1])].b, poly[std::size_t(idx[2])].b});
        }
        out.subs.push_back(s);
    }
}

/// Setup of every triangle of every mesh, in parallel over contiguous triangle ranges.
std::vector<SetupChunk> setup_all(const Geometry& geo, int threads) {
    const std::uint32_t total = geo.offsets.back();
    const int chunks = total < 4096 ? 1 : threads;
    std::vector<SetupChunk> parts(static_cast<std::size_t>(chunks));
    parallel_tasks(chunks, [&](int ci) {
        const std::uint32_t first = std::uint32_t(std::uint64_t(total) * std::uint64_t(ci) / std::uint64_t(chunks));
        const std::uint32_t last = std::uint32_t(std::uint64_t(total) * std::uint64_t(ci + 1) / std::uint64_t(chunks));
        SetupChunk& out = parts[std::size_t(ci)];
        out.subs.reserve(last - first); // address space only: pages are touched as used
        if (first == last) return;
        std::uint32_t m = geo.mesh_of(first);
        for (std::uint32_t g = first; g < last; ++g) {
            while (g >= geo.offsets[m + 1]) ++m;
            setup_triangle(geo, g, m, out);
        }
    });
    return parts;
}

/// Rasterizes the rows of `thread`'s bands of every screen triangle, in submission
/// order, calling op(pixel_index, x, y, sub) for each covered pixel centre, where
/// `sub` numbers the screen triangles across chunks.
template <class Op>
void raster_bands(const std::vector<SetupChunk>& chunks, int width, int thread, int threads, Op& op) {
    const std::int64_t T = threads;
    std::uint32_t base = 0;
    for (const SetupChunk& chunk : chunks) {
        for (std::size_t si = 0; si < chunk.subs.size(); ++si) {
            const SubTriangle& s = chunk.subs[si];
            const std::int64_t first_band = std::int64_t(s.y0) >> kBandShift;
            const std::int64_t last_band = std::int64_t(s.y1) >> kBandShift;
            std::int64_t band = first_band + ((thread - first_band % T) + T) % T;
            if (band > last_band) continue;
            // Edge k runs from vertex k to k+1: E(P) = A P.x + B P.y + C, > 0 inside.
            // Top-left rule (y down, CCW): edges going down (A > 0) or going left along a
            // row (A = 0, B > 0) own the pixel centres on them; the others need E > 0,
            // i.e. E - 1 >= 0 in integers.
            std::array<std::int64_t, 3> A, B, C;
            for (std::size_t a = 0; a < 3; ++a) {
                const std::size_t b = (a + 1) % 3;
                A[a] = std::int64_t(s.Y[b]) - s.Y[a];
                B[a] = std::int64_t(s.X[a]) - s.X[b];
                const bool top_left = A[a] > 0 || (A[a] == 0 && B[a] > 0);
                C[a] = -A[a] * s.X[a] - B[a] * s.Y[a] - (top_left ? 0 : 1);
            }
            const std::int64_t px0 = std::int64_t(s.x0) * kSubpixel + kHalfPixel;
            const std::int64_t s0 = A[0] * kSubpixel, s1 = A[1] * kSubpixel, s2 = A[2] * kSubpixel;
            const std::uint32_t id = base + std::uint32_t(si);
            for (; band <= last_band; band += T) {
                const std::int64_t row0 = std::max<std::int64_t>(s.y0, band << kBandShift);
                const std::int64_t row1 = std::min<std::int64_t>(s.y1, ((band + 1) << kBandShift) - 1);
                for (std::int64_t y = row0; y <= row1; ++y) {
                    const std::int64_t py = y * kSubpixel + kHalfPixel;
                    std::int64_t e0 = A[0] * px0 + B[0] * py + C[0];
                    std::int64_t e1 = A[1] * px0 + B[1] * py + C[1];
                    std::int64_t e2 = A[2] * px0 + B[2] * py + C[2];
                    const std::size_t row = std::size_t(y) * std::size_t(width);
                    for (std::int32_t x = s.x0; x <= s.x1; ++x, e0 += s0, e1 += s1, e2 += s2)
                        if ((e0 | e1 | e2) >= 0) op(row + std::size_t(x), x, std::int32_t(y), s, id);
                }
            }
        }
        base += std::uint32_t(chunk.subs.size());
    }
}

std::array<double, 3> perspective_barycentrics(const BarycentricPlanes& t, double x, double y) {
    const double e0 = t.e[0].at(x, y), e1 = t.e[1].at(x, y), e2 = t.e[2].at(x, y);
    const double inv = 1.0 / (e0 + e1 + e2);
    return {e0 * inv, e1 * inv, e2 * inv};
}

/// Affine barycentrics of the snapped screen triangle at pixel-centre coordinates
/// (x, y): lambda_j = E_j / area, E_j the edge function opposite vertex j; carried over
/// to the original triangle for a clipped piece.
std::array<double, 3> screen_barycentrics(const SubTriangle& s, const Carried* carried, double x, double y) {
    const double px = x * double(kSubpixel), py = y * double(kSubpixel);
    std::array<double, 3> l;
    for (std::size_t j = 0; j < 3; ++j) {
        const std::size_t a = (j + 1) % 3, b = (j + 2) % 3;
        l[j] = (px - s.X[a]) * (double(s.Y[b]) - s.Y[a]) - (py - s.Y[a]) * (double(s.X[b]) - s.X[a]);
    }
    const double inv = 1.0 / (l[0] + l[1] + l[2]); // = 1 / area: the sum is constant
    for (double& v : l) v *= inv;
    if (!carried) return l;
    const glm::dvec3 b = l[0] * (*carried)[0] + l[1] * (*carried)[1] + l[2] * (*carried)[2];
    return {b.x, b.y, b.z};
}

/// Clamps to a convex combination, so interpolated colours stay within the vertices'.
std::array<double, 3> convex(std::array<double, 3> b) {
    for (double& v : b) v = std::max(v, 0.0);
    const double sum = b[0] + b[1] + b[2];
    if (!(sum > 0.0)) return {1.0 / 3, 1.0 / 3, 1.0 / 3};
    for (double& v : b) v /= sum;
    return b;
}

void check_colors(const std::vector<Mesh>& meshes, const std::vector<std::vector<float>>& colors,
                  bool per_vertex) {
    if (colors.size() != meshes.size())
        throw ValidationError("colors", "need one array per mesh: " + std::to_string(meshes.size()) +
                                            ", got " + std::to_string(colors.size()));
    for (std::size_t m = 0; m < meshes.size(); ++m) {
        const std::size_t want = 3 * (per_vertex ? meshes[m].positions.size() : meshes[m].triangle_count());
        if (colors[m].size() != want)
            throw ValidationError("colors[" + std::to_string(m) + "]",
                                  "need 3 floats per " + std::string(per_vertex ? "vertex" : "triangle") +
                                      " (" + std::to_string(want) + "), got " + std::to_string(colors[m].size()));
    }
}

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
