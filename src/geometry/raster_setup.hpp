// Internal to the rasterizer (raster.cpp): its first two passes, setup (clip, snap,
// split into screen triangles) and raster (bands of rows, edge functions, depth), and
// the barycentrics its resolves share (raster_setup.cpp). Conventions: clshade/raster.hpp.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <glm/vec4.hpp>

#include <clshade/camera.hpp>
#include <clshade/mesh.hpp>
#include <clshade/raster.hpp>

#include "util/parallel.hpp"

namespace clshade::raster_setup {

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


inline std::int64_t floor_div(std::int64_t a, std::int64_t b) { // b > 0
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

/// Calls f(row) for every row, rows split in `threads` contiguous blocks.
template <class F>
void for_rows(int height, int threads, const F& f) {
    parallel_blocks(std::size_t(height), threads, [&](std::size_t y0, std::size_t y1) {
        for (std::size_t y = y0; y < y1; ++y) f(int(y));
    });
}

void validate_inputs(const std::vector<Mesh>& meshes, const Camera& camera, int width, int height);

int thread_count(const RasterOptions& options, int width, int height);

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

/// Setup of every triangle of every mesh, in parallel over contiguous triangle ranges.
std::vector<SetupChunk> setup_all(const Geometry& geo, int threads);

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

std::array<double, 3> perspective_barycentrics(const BarycentricPlanes& t, double x, double y);

/// Affine barycentrics of the snapped screen triangle at pixel-centre coordinates
/// (x, y): lambda_j = E_j / area, E_j the edge function opposite vertex j; carried over
/// to the original triangle for a clipped piece.
std::array<double, 3> screen_barycentrics(const SubTriangle& s, const Carried* carried, double x, double y);

/// Clamps to a convex combination, so interpolated colours stay within the vertices'.
std::array<double, 3> convex(std::array<double, 3> b);

void check_colors(const std::vector<Mesh>& meshes, const std::vector<std::vector<float>>& colors,
                  bool per_vertex);

} // namespace clshade::raster_setup
