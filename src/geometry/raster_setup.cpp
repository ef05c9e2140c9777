// The rasterizer's setup pass and the helpers its passes share (raster_setup.hpp).
#include "raster_setup.hpp"

#include <string>

#include <glm/geometric.hpp>

#include <clshade/error.hpp>

namespace clshade::raster_setup {

namespace {

/// The intersection of edge (in, out) with a plane, always computed from the inside
/// vertex: the two triangles sharing an edge get bit-identical clipped vertices.
ClipVertex intersect(const ClipVertex& in, double d_in, const ClipVertex& out, double d_out) {
    const double t = d_in / (d_in - d_out);
    return {in.c + t * (out.c - in.c), in.b + t * (out.b - in.b)};
}

/// Sutherland-Hodgman of triangle `v` against the planes in `outside` (those some vertex
/// is outside of) into `poly`; returns its vertex count (< 3: nothing is left). A convex
/// polygon gains at most one vertex per plane: 3 + 6 at most.
int clip_triangle(const Geometry& geo, const std::array<ClipVertex, 3>& v, unsigned outside,
                  std::array<ClipVertex, 3 + kPlaneCount>& poly) {
    std::array<ClipVertex, 3 + kPlaneCount> next;
    int n = 3;
    std::copy(v.begin(), v.end(), poly.begin());
    for (int plane = 0; plane < kPlaneCount && n >= 3; ++plane) {
        if (!(outside & (1u << plane))) continue;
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
    return n;
}

/// The polygon's `n` vertices snapped to the 1/256 pixel grid, in X (right) and Y
/// (down). After clipping every w >= near > 0, or w = 1.
void snap(const Geometry& geo, const std::array<ClipVertex, 3 + kPlaneCount>& poly, int n,
          std::array<std::int32_t, 3 + kPlaneCount>& X, std::array<std::int32_t, 3 + kPlaneCount>& Y) {
    for (int k = 0; k < n; ++k) {
        const glm::dvec4& q = poly[std::size_t(k)].c;
        const double inv_w = 1.0 / q.w;
        const double xs = (0.5 * q.x * inv_w + 0.5) * geo.width;  // pixels, right
        const double ys = (0.5 - 0.5 * q.y * inv_w) * geo.height; // pixels, down
        X[std::size_t(k)] = std::int32_t(std::llround(xs * double(kSubpixel)));
        Y[std::size_t(k)] = std::int32_t(std::llround(ys * double(kSubpixel)));
    }
}

/// The snapped polygon as a fan of screen triangles (counter-clockwise, those with
/// pixels), appended to `out`; a clipped one carries its vertices' barycentrics.
void split_into_triangles(const Geometry& geo, std::uint32_t global, const PlaneEq& depth, bool clipped,
                          const std::array<ClipVertex, 3 + kPlaneCount>& poly, int n,
                          const std::array<std::int32_t, 3 + kPlaneCount>& X,
                          const std::array<std::int32_t, 3 + kPlaneCount>& Y, SetupChunk& out) {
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

    const unsigned any = o0 | o1 | o2;
    std::array<ClipVertex, 3 + kPlaneCount> poly;
    const int n = clip_triangle(geo, v, any, poly);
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

    std::array<std::int32_t, 3 + kPlaneCount> X, Y;
    snap(geo, poly, n, X, Y);
    split_into_triangles(geo, global, depth, any != 0, poly, n, X, Y, out);
}

} // namespace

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

} // namespace clshade::raster_setup
