// The host rasterizer: coverage against exact references, the fill rule, depth,
// clipping, perspective-correct attributes and determinism. Pure host tests.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/trigonometric.hpp>

#include <clshade/camera.hpp>
#include <clshade/error.hpp>
#include <clshade/raster.hpp>
#include <clshade/shapes.hpp>

using namespace clshade;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// Orthographic camera mapping world (x, y) to pixel coordinates (x, height - y):
/// one world unit per pixel, so coverage can be checked against exact areas.
Camera pixel_camera(int width, int height) {
    Camera c;
    c.projection = Camera::Projection::Orthographic;
    c.position = {width / 2.0, height / 2.0, 10.0};
    c.target = {width / 2.0, height / 2.0, 0.0};
    c.up = {0, 1, 0};
    c.ortho_height = height;
    c.near_plane = 1.0;
    c.far_plane = 100.0;
    return c;
}

/// A vertex given in pixel coordinates (x right, y down) for pixel_camera.
struct Px {
    double x, y;
};

/// One triangle in pixel coordinates at world depth z, wound to face the camera (or
/// away from it when `front` is false).
Mesh pixel_triangle(Px a, Px b, Px c, int height, double z = 0.0, bool front = true) {
    // Counter-clockwise in world (y up) is clockwise in pixel coordinates (y down).
    const double cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if ((cross < 0) != front) std::swap(b, c);
    Mesh m;
    for (const Px& p : {a, b, c}) {
        m.positions.emplace_back(float(p.x), float(height - p.y), float(z));
        m.normals.emplace_back(0.0f, 0.0f, 1.0f);
    }
    m.indices = {0, 1, 2};
    return m;
}

/// Exact reference for the top-left rule, written from its definition: a pixel centre
/// is covered when it is strictly inside every edge, or exactly on an edge that is a
/// top edge (horizontal, triangle below it) or a left edge (triangle to its right).
/// Coordinates in 1/256 pixel, y down.
bool reference_covers(const std::array<std::array<std::int64_t, 2>, 3>& v, std::int64_t px, std::int64_t py) {
    auto side = [](const std::array<std::int64_t, 2>& a, const std::array<std::int64_t, 2>& b, std::int64_t x,
                   std::int64_t y) { return (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]); };
    const std::int64_t area = side(v[0], v[1], v[2][0], v[2][1]);
    if (area == 0) return false;
    for (int e = 0; e < 3; ++e) {
        const auto& a = v[std::size_t(e)];
        const auto& b = v[std::size_t((e + 1) % 3)];
        const auto& c = v[std::size_t((e + 2) % 3)];
        const std::int64_t s = side(a, b, px, py);
        if (s != 0) {
            if ((s > 0) != (area > 0)) return false;
            continue;
        }
        const bool top = a[1] == b[1] && c[1] > a[1];
        const bool left = a[1] != b[1] && ((side(a, b, a[0] + 1, a[1]) > 0) == (area > 0));
        if (!top && !left) return false;
    }
    return true;
}

/// Unit view ray through the centre of pixel (x, y) of a perspective camera, built
/// from the camera's basis (independent of the rasterizer's matrices).
glm::dvec3 pixel_ray(const Camera& c, int width, int height, int x, int y) {
    const glm::dvec3 f = glm::normalize(c.target - c.position);
    const glm::dvec3 r = glm::normalize(glm::cross(f, c.up));
    const glm::dvec3 u = glm::cross(r, f);
    const double t = std::tan(glm::radians(c.fov_y) / 2.0), aspect = double(width) / height;
    const double sx = ((x + 0.5) / width * 2.0 - 1.0) * t * aspect;
    const double sy = (1.0 - (y + 0.5) / height * 2.0) * t;
    return glm::normalize(f + sx * r + sy * u);
}

Mesh quad(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
    Mesh m; // a b c d counter-clockwise from the front
    for (const auto& p : {a, b, c, d}) m.positions.emplace_back(p);
    const glm::vec3 n(glm::normalize(glm::cross(b - a, d - a)));
    m.normals.assign(4, n);
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

std::size_t count_nonzero(const AlignedVector<std::uint32_t>& v, std::size_t n) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) k += v[i] != 0;
    return k;
}

} // namespace

TEST_CASE("axis-aligned rectangles cover exactly their area (top-left rule)", "[raster][unit]") {
    const int W = 32, H = 24;
    const Camera cam = pixel_camera(W, H);
    // Edges through pixel centres: the left and top edges own them, right and bottom not.
    const double x0 = 3.5, x1 = 11.5, y0 = 2.5, y1 = 9.5;
    std::vector<Mesh> meshes = {pixel_triangle({x0, y0}, {x1, y0}, {x1, y1}, H),
                                pixel_triangle({x0, y0}, {x1, y1}, {x0, y1}, H)};
    const auto counts = fragment_counts(meshes, cam, W, H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const bool inside = x >= 3 && x <= 10 && y >= 2 && y <= 8;
            REQUIRE(counts[std::size_t(y * W + x)] == (inside ? 1u : 0u));
        }
    CHECK(count_nonzero(counts, std::size_t(W * H)) == std::size_t((x1 - x0) * (y1 - y0)));

    // Integer edges (between pixel centres): the count equals the area too.
    meshes = {pixel_triangle({1, 1}, {21, 1}, {21, 13}, H), pixel_triangle({1, 1}, {21, 13}, {1, 13}, H)};
    CHECK(count_nonzero(fragment_counts(meshes, cam, W, H), std::size_t(W * H)) == 20u * 12u);
}

TEST_CASE("slanted triangles match the exact reference coverage", "[raster][unit]") {
    const int W = 48, H = 40;
    const Camera cam = pixel_camera(W, H);
    std::mt19937 rng(1234);
    // Vertices on the 1/256 grid (exact after snapping), some off screen.
    std::uniform_int_distribution<int> coord(-8 * 256, 56 * 256);
    std::size_t total = 0;
    for (int trial = 0; trial < 60; ++trial) {
        std::array<std::array<std::int64_t, 2>, 3> v{};
        std::array<Px, 3> p{};
        for (int k = 0; k < 3; ++k) {
            v[std::size_t(k)] = {coord(rng), coord(rng) * H / W};
            p[std::size_t(k)] = {v[std::size_t(k)][0] / 256.0, v[std::size_t(k)][1] / 256.0};
        }
        // Every fourth triangle's vertices on pixel centres, to exercise edges through centres.
        if (trial % 4 == 0)
            for (int k = 0; k < 3; ++k) {
                v[std::size_t(k)] = {v[std::size_t(k)][0] / 256 * 256 + 128, v[std::size_t(k)][1] / 256 * 256 + 128};
                p[std::size_t(k)] = {v[std::size_t(k)][0] / 256.0, v[std::size_t(k)][1] / 256.0};
            }
        const std::vector<Mesh> meshes = {pixel_triangle(p[0], p[1], p[2], H, 0.0, trial % 2 == 0)};
        const auto counts = fragment_counts(meshes, cam, W, H);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const bool expected = reference_covers(v, 256 * x + 128, 256 * y + 128);
                REQUIRE(counts[std::size_t(y * W + x)] == (expected ? 1u : 0u));
                total += expected;
            }
    }
    CHECK(total > 5000); // the trials did cover something

    // A large slanted triangle: the count is the area within a perimeter's worth.
    const Px a{2.1, 3.7}, b{45.3, 9.2}, c{12.6, 38.9};
    const double area = 0.5 * std::abs((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
    const auto counts = fragment_counts({pixel_triangle(a, b, c, H)}, cam, W, H);
    CHECK(std::abs(double(count_nonzero(counts, std::size_t(W * H))) - area) < 0.02 * area);
}

TEST_CASE("shared edges are hit exactly once: a fan around a centre", "[raster][unit]") {
    const int W = 64, H = 64;
    const Camera cam = pixel_camera(W, H);
    const Px centre{32.0 + 77 / 256.0, 31.0 + 201 / 256.0};
    const int n = 37;
    const double R = 27.0;
    std::vector<Px> ring;
    for (int k = 0; k < n; ++k) {
        const double t = 2 * glm::pi<double>() * k / n;
        ring.push_back({std::round((centre.x + R * std::cos(t)) * 256) / 256,
                        std::round((centre.y + R * std::sin(t)) * 256) / 256});
    }
    // One mesh of n triangles sharing the centre and the spokes.
    Mesh fan;
    fan.positions.emplace_back(float(centre.x), float(H - centre.y), 0.0f);
    for (const Px& p : ring) fan.positions.emplace_back(float(p.x), float(H - p.y), 0.0f);
    fan.normals.assign(fan.positions.size(), glm::vec3(0, 0, 1));
    for (int k = 0; k < n; ++k) // increasing angle in y-down pixels = clockwise in world: flip
        fan.indices.insert(fan.indices.end(), {0u, std::uint32_t(1 + (k + 1) % n), std::uint32_t(1 + k)});
    const auto counts = fragment_counts({fan}, cam, W, H, RasterOptions{/*cull_backfaces=*/true});
    const double inscribed = R * std::cos(glm::pi<double>() / n) - 0.01;
    std::size_t inside = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const std::uint32_t c = counts[std::size_t(y * W + x)];
            REQUIRE(c <= 1u); // no double hits
            if (std::hypot(x + 0.5 - centre.x, y + 0.5 - centre.y) < inscribed) {
                REQUIRE(c == 1u); // no cracks
                ++inside;
            }
        }
    CHECK(inside > 2000);
}

TEST_CASE("closed meshes have no cracks and no double hits", "[raster][unit]") {
    Camera cam; // perspective, looking at the origin from +z
    cam.position = {0.3, 0.4, 3.0};
    cam.fov_y = 50.0;
    const int W = 160, H = 120;
    Mesh ico = icosphere(1.0, 3);
    Mesh uv = uv_sphere(0.9, 40, 20);
    Transform t;
    t.euler_degrees = {20, 35, 0};
    apply_transform(uv, t.worldFromObject());
    for (const Mesh* m : {&ico, &uv}) {
        const std::vector<Mesh> meshes = {*m};
        const auto culled = fragment_counts(meshes, cam, W, H, RasterOptions{true});
        const auto both = fragment_counts(meshes, cam, W, H, RasterOptions{false});
        std::size_t covered = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = std::size_t(y * W + x);
                REQUIRE(culled[i] <= 1u);
                REQUIRE(both[i] == 2 * culled[i]); // front and back both watertight
                covered += culled[i];
                // Well inside the silhouette (the mesh is inscribed in the sphere), a
                // pixel must be covered: a crack would show as 0.
                const glm::dvec3 d = pixel_ray(cam, W, H, x, y);
                const glm::dvec3 oc = cam.position;
                const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - 0.8 * 0.8;
                if (b * b - c > 0.0) REQUIRE(culled[i] == 1u);
            }
        CHECK(covered > 3000);
    }
}

TEST_CASE("the nearer triangle wins regardless of submission order", "[raster][unit]") {
    const int W = 40, H = 30;
    const Camera cam = pixel_camera(W, H); // looks down -z from z = 10: larger z is nearer
    Mesh far_quad = pixel_triangle({2, 2}, {30, 2}, {2, 25}, H, 0.0);
    Mesh near_quad = pixel_triangle({10, 5}, {38, 5}, {38, 28}, H, 3.0);
    far_quad.material = 7;
    near_quad.material = 9;
    for (bool near_first : {false, true}) {
        const std::vector<Mesh> meshes = near_first ? std::vector<Mesh>{near_quad, far_quad}
                                                    : std::vector<Mesh>{far_quad, near_quad};
        const GBuffer g = rasterize_gbuffer(meshes, cam, W, H);
        int overlap = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = g.index(x, y);
                const bool in_far = x + 0.5 < 30 - (y + 0.5 - 2) * 28.0 / 23.0 && y >= 2 && x >= 2;
                const bool in_near = y >= 5 && x <= 37 && (x + 0.5 - 10) > (y + 0.5 - 5) * 28.0 / 23.0;
                if (in_near) {
                    REQUIRE(g.material[i] == 9u);
                    REQUIRE(g.pz[i] == 3.0f);
                    overlap += in_far;
                } else if (in_far) {
                    REQUIRE(g.material[i] == 7u);
                    REQUIRE(g.pz[i] == 0.0f);
                }
            }
        CHECK(overlap > 50);
    }
    // Coincident surfaces: the first submitted stays.
    Mesh a = far_quad, b = far_quad;
    b.material = 3;
    const GBuffer g = rasterize_gbuffer({a, b}, cam, W, H);
    CHECK(g.material[g.index(5, 5)] == 7u);
}

TEST_CASE("triangles crossing the near plane are clipped, not dropped", "[raster][unit]") {
    // A wall x = 0.3 running from behind the camera (z = 2) to z = -20; near = 1 cuts
    // it on screen. Both of its triangles cross the near plane.
    Camera cam;
    cam.position = {0, 0, 0};
    cam.target = {0, 0, -1};
    cam.fov_y = 60.0;
    cam.near_plane = 1.0;
    cam.far_plane = 100.0;
    const int W = 96, H = 64;
    const std::vector<Mesh> meshes = {quad({0.3, -2, 2}, {0.3, -2, -20}, {0.3, 2, -20}, {0.3, 2, 2})};
    AlignedVector<std::uint32_t> ids;
    const GBuffer g = rasterize_gbuffer(meshes, cam, W, H, {}, &ids);
    // Analytic coverage of a pixel-centre ray: hits the wall within its bounds, at a
    // view depth in [near, far]. Skips rays within a hair of a boundary.
    auto hit = [&](const glm::dvec3& d, double eps) -> int {
        if (d.x <= 0) return 0;
        const double t = 0.3 / d.x;
        const glm::dvec3 p = t * d;
        const double depth = -p.z; // view looks down -z
        const double m[] = {p.y + 2, 2 - p.y, p.z + 20, 2 - p.z, depth - 1.0, 100.0 - depth};
        for (double v : m) {
            if (std::abs(v) < eps) return -1;
            if (v < 0) return 0;
        }
        return 1;
    };
    int covered = 0, near_cut = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const glm::dvec3 d = pixel_ray(cam, W, H, x, y);
            const int expected = hit(d, 1e-3);
            if (expected < 0) continue;
            const std::size_t i = g.index(x, y);
            REQUIRE(g.coverage[i] == (expected ? 1.0f : 0.0f));
            if (!expected) {
                REQUIRE(ids[i] == kNoTriangle);
                // Pixels cut by the near plane, not by the wall's extent.
                near_cut += d.x > 0 && -(0.3 / d.x * d).z < 1.0 && std::abs((0.3 / d.x * d).y) < 2;
                continue;
            }
            ++covered;
            const glm::dvec3 p = 0.3 / d.x * d; // exact ray/plane intersection
            REQUIRE_THAT(g.px[i], WithinAbs(0.3, 1e-6));
            REQUIRE_THAT(g.py[i], WithinAbs(p.y, 1e-5));
            REQUIRE_THAT(g.pz[i], WithinAbs(p.z, 1e-5));
        }
    CHECK(covered > 500);
    CHECK(near_cut > 200);
}

TEST_CASE("positions and normals are perspective-correct at pixel centres", "[raster][unit]") {
    Camera cam;
    cam.position = {0.2, 1.0, 2.0};
    cam.target = {0.0, -0.5, -6.0};
    cam.fov_y = 55.0;
    const int W = 120, H = 90;
    // A plane strongly tilted in depth, with distinct vertex normals.
    const glm::dvec3 P[4] = {{-3, -1, -1}, {3, -1, -1}, {3, 1.5, -14}, {-3, 1.5, -14}};
    Mesh m = quad(P[0], P[1], P[2], P[3]);
    m.normals = {{0, 1, 0}, {1, 1, 0}, {0, 1, 1}, {-1, 2, 0}};
    const std::vector<Mesh> meshes = {m};
    AlignedVector<std::uint32_t> ids;
    const GBuffer g = rasterize_gbuffer(meshes, cam, W, H, {}, &ids);
    const glm::dvec3 n = glm::normalize(glm::cross(P[1] - P[0], P[3] - P[0]));

    // Vertex colours: the red channel carries world z, to compare the two interpolations.
    std::vector<float> colors;
    for (const auto& p : m.positions) colors.insert(colors.end(), {p.z, 0.0f, 1.0f});
    const Image persp = rasterize_vertex_colors(meshes, {colors}, cam, W, H, ColorInterpolation::PerspectiveCorrect,
                                                glm::dvec3(-1.0));
    const Image affine = rasterize_vertex_colors(meshes, {colors}, cam, W, H, ColorInterpolation::ScreenSpace,
                                                 glm::dvec3(-1.0));
    int covered = 0;
    double max_affine_error = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const std::size_t i = g.index(x, y);
            if (ids[i] == kNoTriangle) {
                REQUIRE(g.coverage[i] == 0.0f);
                REQUIRE((g.nx[i] == 0.0f && g.ny[i] == 0.0f && g.nz[i] == 0.0f));
                REQUIRE(persp.at(x, y)[0] == -1.0f);
                continue;
            }
            ++covered;
            const glm::dvec3 d = pixel_ray(cam, W, H, x, y);
            const double t = glm::dot(P[0] - cam.position, n) / glm::dot(d, n);
            const glm::dvec3 hit = cam.position + t * d;
            REQUIRE_THAT(g.px[i], WithinAbs(hit.x, 2e-5));
            REQUIRE_THAT(g.py[i], WithinAbs(hit.y, 2e-5));
            REQUIRE_THAT(g.pz[i], WithinAbs(hit.z, 2e-5));
            // Expected normal: world-space barycentrics of the hit in its triangle.
            const std::uint32_t* tri = &m.indices[3 * ids[i]];
            const glm::dvec3 a = P[tri[0]], b = P[tri[1]], c = P[tri[2]];
            const double area = glm::dot(glm::cross(b - a, c - a), n);
            const double b1 = glm::dot(glm::cross(hit - a, c - a), n) / area;
            const double b2 = glm::dot(glm::cross(b - a, hit - a), n) / area;
            const glm::dvec3 N = (1 - b1 - b2) * glm::dvec3(m.normals[tri[0]]) +
                                 b1 * glm::dvec3(m.normals[tri[1]]) + b2 * glm::dvec3(m.normals[tri[2]]);
            REQUIRE_THAT(g.nx[i], WithinAbs(N.x, 1e-5));
            REQUIRE_THAT(g.ny[i], WithinAbs(N.y, 1e-5));
            REQUIRE_THAT(g.nz[i], WithinAbs(N.z, 1e-5));
            REQUIRE(g.coverage[i] == 1.0f);
            // Colours: perspective-correct equals the hit's z (up to the convex clamp at
            // the very edge); screen-space does not.
            if (b1 > 1e-3 && b2 > 1e-3 && b1 + b2 < 1 - 1e-3)
                REQUIRE_THAT(persp.at(x, y)[0], WithinAbs(hit.z, 1e-4));
            REQUIRE(persp.at(x, y)[2] == 1.0f);
            max_affine_error = std::max(max_affine_error, std::abs(affine.at(x, y)[0] - hit.z));
        }
    CHECK(covered > 2000);
    CHECK(max_affine_error > 0.5); // the classic interpolation is visibly different
}

TEST_CASE("screen-space colours are affine in screen space", "[raster][unit]") {
    // With an orthographic camera both interpolations are affine and agree.
    const int W = 64, H = 64;
    const Camera cam = pixel_camera(W, H);
    Mesh m = pixel_triangle({3, 4}, {60, 10}, {20, 58}, H);
    m.positions[1].z = -5.0f; // depth varies, but w = 1
    const std::vector<float> colors = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    const Image a = rasterize_vertex_colors({m}, {colors}, cam, W, H, ColorInterpolation::ScreenSpace, glm::dvec3(0.25));
    const Image p = rasterize_vertex_colors({m}, {colors}, cam, W, H, ColorInterpolation::PerspectiveCorrect, glm::dvec3(0.25));
    int covered = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float* ca = a.at(x, y);
            const float* cp = p.at(x, y);
            if (ca[0] == 0.25f && ca[1] == 0.25f && ca[2] == 0.25f) continue; // background
            ++covered;
            REQUIRE_THAT(ca[0] + ca[1] + ca[2], WithinAbs(1.0, 1e-5)); // convex combination
            for (int c = 0; c < 3; ++c) REQUIRE_THAT(ca[c], WithinAbs(cp[c], 1e-4));
        }
    CHECK(covered > 1000);

    // Clipped by the near plane (world z = 9): the pieces carry the original triangle's
    // barycentrics, so both interpolations still agree and the cut is where z = 9.
    Mesh clipped = pixel_triangle({3, 4}, {60, 10}, {20, 58}, H);
    clipped.positions[2].z = 18.0f; // behind the camera (z = 10): crosses z = 9 half way
    const Image ca = rasterize_vertex_colors({clipped}, {colors}, cam, W, H, ColorInterpolation::ScreenSpace, glm::dvec3(-1));
    const Image cp = rasterize_vertex_colors({clipped}, {colors}, cam, W, H, ColorInterpolation::PerspectiveCorrect, glm::dvec3(-1));
    const GBuffer cg = rasterize_gbuffer({clipped}, cam, W, H);
    int kept = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const std::size_t i = cg.index(x, y);
            REQUIRE((ca.at(x, y)[0] == -1.0f) == (cg.coverage[i] == 0.0f));
            if (cg.coverage[i] == 0.0f) continue;
            ++kept;
            REQUIRE(cg.pz[i] <= 9.0f + 1e-4f);
            // z is linear over the triangle and the third colour channel is its weight
            // of the far vertex: z = 18 * b2.
            REQUIRE_THAT(cp.at(x, y)[2] * 18.0, WithinAbs(cg.pz[i], 1e-3));
            for (int c = 0; c < 3; ++c) REQUIRE_THAT(ca.at(x, y)[c], WithinAbs(cp.at(x, y)[c], 1e-3));
        }
    CHECK(kept > 300);
    CHECK(ca.at(57, 10)[0] == -1.0f); // next to the far vertex (pixel 60, 10): cut away

    // Flat: each pixel gets its triangle's colour.
    const Image f = rasterize_facet_colors({m}, {{0.5f, 0.25f, 2.0f}}, cam, W, H, glm::dvec3(0.0));
    CHECK(f.at(25, 25)[2] == 2.0f);
    CHECK(f.at(1, 1)[2] == 0.0f);
    CHECK_THROWS_AS(rasterize_facet_colors({m}, {{0.5f}}, cam, W, H, glm::dvec3(0.0)), ValidationError);
    CHECK_THROWS_AS(rasterize_vertex_colors({m}, {}, cam, W, H, ColorInterpolation::ScreenSpace, glm::dvec3(0.0)),
                    ValidationError);
}

TEST_CASE("back-face culling drops exactly the back faces", "[raster][unit]") {
    const int W = 40, H = 40;
    const Camera cam = pixel_camera(W, H);
    const Mesh front = pixel_triangle({5, 5}, {35, 8}, {12, 33}, H, 0.0, true);
    const Mesh back = pixel_triangle({5, 5}, {35, 8}, {12, 33}, H, 0.0, false);
    const RasterOptions cull{true};
    const auto f = fragment_counts({front}, cam, W, H, cull);
    const auto b = fragment_counts({back}, cam, W, H, cull);
    const auto b_all = fragment_counts({back}, cam, W, H);
    CHECK(count_nonzero(f, W * H) > 300);
    CHECK(count_nonzero(b, W * H) == 0);
    CHECK(std::memcmp(f.data(), b_all.data(), f.size() * sizeof(std::uint32_t)) == 0);
    // An unculled back face keeps its own (away-facing) normal: surfaces are one-sided.
    const GBuffer g = rasterize_gbuffer({back}, cam, W, H);
    CHECK(g.nz[g.index(15, 15)] == 1.0f);

    // A sphere with culling shows only triangles facing the eye.
    Camera persp;
    persp.position = {0, 0, 4};
    const Mesh s = uv_sphere(1.0, 24, 12);
    AlignedVector<std::uint32_t> ids;
    rasterize_gbuffer({s}, persp, 64, 64, cull, &ids);
    for (std::size_t i = 0; i < 64 * 64; ++i) {
        if (ids[i] == kNoTriangle) continue;
        const std::uint32_t* t = &s.indices[3 * ids[i]];
        const glm::dvec3 p0(s.positions[t[0]]), p1(s.positions[t[1]]), p2(s.positions[t[2]]);
        REQUIRE(glm::dot(glm::cross(p1 - p0, p2 - p0), persp.position - p0) > 0.0);
    }
}

TEST_CASE("the rasterizer is bit-identical for every thread count", "[raster][unit]") {
    Camera cam;
    cam.position = {1.5, 2.0, 5.0};
    cam.target = {0, 0.3, 0};
    cam.near_plane = 2.0; // cuts the nearest sphere
    const int W = 173, H = 131;
    std::vector<Mesh> meshes;
    meshes.push_back(plane(12.0, 12.0, 7));
    for (int k = 0; k < 4; ++k) {
        Mesh s = icosphere(0.8, 3);
        Transform t;
        t.translate = {-2.0 + 1.4 * k, 0.8, 2.2 - 1.5 * k};
        t.scale = {1.0, 1.0 + 0.3 * k, 1.0};
        apply_transform(s, t.worldFromObject());
        s.material = std::uint32_t(k);
        meshes.push_back(std::move(s));
    }
    const RasterFrame one(meshes, cam, W, H, RasterOptions{false, 1});
    const GBuffer g1 = one.gbuffer();
    std::vector<std::vector<float>> vcol, fcol;
    for (const Mesh& m : meshes) {
        vcol.emplace_back(3 * m.positions.size());
        for (std::size_t i = 0; i < vcol.back().size(); ++i) vcol.back()[i] = float(i % 7) / 7.0f;
        fcol.emplace_back(3 * m.triangle_count(), 0.5f);
    }
    const Image c1 = one.vertex_colors(vcol, ColorInterpolation::ScreenSpace, glm::dvec3(0.1));
    CHECK(one.covered_pixels() > std::size_t(W * H / 3));
    auto same = [](const auto& a, const auto& b) {
        return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
    };
    for (int threads : {2, 3, 5, 16}) {
        const RasterFrame f(meshes, cam, W, H, RasterOptions{false, threads});
        const GBuffer g = f.gbuffer();
        CHECK(same(one.triangle_ids(), f.triangle_ids()));
        CHECK(same(g1.px, g.px));
        CHECK(same(g1.py, g.py));
        CHECK(same(g1.pz, g.pz));
        CHECK(same(g1.nx, g.nx));
        CHECK(same(g1.ny, g.ny));
        CHECK(same(g1.nz, g.nz));
        CHECK(same(g1.material, g.material));
        CHECK(same(g1.coverage, g.coverage));
        CHECK(same(c1.rgb, f.vertex_colors(vcol, ColorInterpolation::ScreenSpace, glm::dvec3(0.1)).rgb));
        CHECK(same(fragment_counts(meshes, cam, W, H, RasterOptions{false, 1}),
                   fragment_counts(meshes, cam, W, H, RasterOptions{false, threads})));
    }
}

TEST_CASE("G-buffer layout: padding, background and ids", "[raster][unit]") {
    const int W = 13, H = 7; // 91 pixels, padded to 96
    const Camera cam = pixel_camera(W, H);
    std::vector<Mesh> meshes = {pixel_triangle({0, 0}, {13, 0}, {0, 7}, H), pixel_triangle({13, 0}, {13, 7}, {0, 7}, H)};
    meshes[1].material = 2;
    const RasterFrame frame(meshes, cam, W, H);
    const GBuffer g = frame.gbuffer();
    CHECK(g.px.size() == padded_pixels(91));
    CHECK(frame.covered_pixels() == 91u); // two triangles tile the image exactly
    CHECK(frame.mesh_triangle_offsets() == std::vector<std::uint32_t>{0, 1, 2});
    for (std::size_t i = 0; i < 91; ++i) {
        REQUIRE(g.coverage[i] == 1.0f);
        REQUIRE(g.material[i] == (frame.triangle_ids()[i] == 1 ? 2u : 0u));
    }
    for (std::size_t i = 91; i < g.px.size(); ++i) {
        REQUIRE(g.is_background(i));
        REQUIRE(frame.triangle_ids()[i] == kNoTriangle);
    }
    // Pixel (x, y) is at world (x + 0.5, H - y - 0.5): row 0 is the top.
    CHECK(g.px[g.index(4, 0)] == 4.5f);
    CHECK(g.py[g.index(4, 0)] == 6.5f);

    const GBuffer empty = rasterize_gbuffer({}, cam, W, H);
    for (std::size_t i = 0; i < empty.px.size(); ++i) {
        REQUIRE(empty.is_background(i));
        REQUIRE(empty.nx[i] == 0.0f);
        REQUIRE(std::isinf(empty.px[i]));
    }
}

TEST_CASE("orthographic sphere covers its projected area", "[raster][unit]") {
    const int W = 64, H = 64;
    const Camera cam = pixel_camera(W, H);
    Mesh s = uv_sphere(20.0, 96, 48);
    Transform t;
    t.translate = {32, 32, -40}; // wholly between the near and far planes
    apply_transform(s, t.worldFromObject());
    const auto counts = fragment_counts({s}, cam, W, H, RasterOptions{true});
    CHECK_THAT(double(count_nonzero(counts, W * H)), WithinRel(glm::pi<double>() * 400.0, 0.02));
}

TEST_CASE("camera and mesh inputs are validated", "[raster][unit]") {
    const Camera good = pixel_camera(8, 8);
    const std::vector<Mesh> none;
    Camera c = good;
    c.target = c.position;
    CHECK_THROWS_AS(rasterize_gbuffer(none, c, 8, 8), ValidationError);
    c = good;
    c.near_plane = 0.0;
    CHECK_THROWS_AS(rasterize_gbuffer(none, c, 8, 8), ValidationError);
    c = good;
    c.projection = Camera::Projection::Perspective;
    c.fov_y = 180.0;
    CHECK_THROWS_AS(rasterize_gbuffer(none, c, 8, 8), ValidationError);
    c = good;
    c.up = {0, 0, 1}; // parallel to the view direction
    CHECK_THROWS_AS(rasterize_gbuffer(none, c, 8, 8), ValidationError);
    CHECK_THROWS_AS(rasterize_gbuffer(none, good, 0, 8), ValidationError);
    Mesh bad = pixel_triangle({0, 0}, {4, 0}, {0, 4}, 8);
    bad.indices[2] = 5;
    CHECK_THROWS_AS(rasterize_gbuffer({bad}, good, 8, 8), ValidationError);
    bad = pixel_triangle({0, 0}, {4, 0}, {0, 4}, 8);
    bad.normals.pop_back();
    CHECK_THROWS_AS(rasterize_gbuffer({bad}, good, 8, 8), ValidationError);
}

TEST_CASE("camera matrices follow OpenGL conventions", "[raster][unit]") {
    Camera c;
    c.position = {1, 2, 3};
    c.target = {1, 2, -7};
    c.near_plane = 0.5;
    c.far_plane = 50.0;
    c.fov_y = 90.0;
    const glm::dmat4 M = c.clipFromWorld(2.0);
    auto ndc = [&](glm::dvec3 p) {
        const glm::dvec4 q = M * glm::dvec4(p, 1.0);
        return glm::dvec3(q) / q.w;
    };
    CHECK_THAT(ndc({1, 2, 2.5}).z, WithinAbs(-1.0, 1e-12));  // near plane
    CHECK_THAT(ndc({1, 2, -47}).z, WithinAbs(1.0, 1e-12));   // far plane
    CHECK_THAT(ndc({1, 3, 2}).y, WithinAbs(1.0, 1e-12));     // tan(45) = 1 at depth 1
    CHECK_THAT(ndc({3, 2, 2}).x, WithinAbs(1.0, 1e-12));     // aspect 2
    c.projection = Camera::Projection::Orthographic;
    c.ortho_height = 4.0;
    const glm::dmat4 O = c.clipFromWorld(1.5);
    const glm::dvec4 top_right = O * glm::dvec4(1 + 3.0, 2 + 2.0, -10, 1);
    CHECK_THAT(top_right.x, WithinAbs(1.0, 1e-12));
    CHECK_THAT(top_right.y, WithinAbs(1.0, 1e-12));
    CHECK(top_right.w == 1.0);
}

TEST_CASE("supersampled G-buffer: coverage, filtered normals, positions from one sample", "[raster][supersample][unit]") {
    const int W = 4, H = 2;
    // World x in [0, 2.4] over the whole height: pixels 0 and 1 covered, pixel 2 partly.
    const std::vector<Mesh> m = {quad({0, 0, 0}, {2.4, 0, 0}, {2.4, H, 0}, {0, H, 0})};
    SECTION("3 x 3: a third of pixel 2, position from the covered sample nearest the centre") {
        const RasterFrame frame(m, pixel_camera(W, H), 3 * W, 3 * H);
        const GBuffer g = frame.resolve_gbuffer(3);
        REQUIRE(g.width == W);
        REQUIRE(g.height == H);
        REQUIRE(g.has_alpha());
        REQUIRE(g.coverage.empty());
        for (int y = 0; y < H; ++y) {
            const std::size_t i0 = g.index(0, y), i2 = g.index(2, y), i3 = g.index(3, y);
            CHECK(g.alpha[i0] == 1.0f);
            CHECK(g.nz[i0] == 1.0f);
            // Pixel 0's centre sample is its centre: the one-sample position there.
            CHECK_THAT(g.px[i0], WithinAbs(0.5, 1e-5));
            CHECK_THAT(g.py[i0], WithinAbs(H - (y + 0.5), 1e-5));
            // Samples at x = 2 + 1/6, 2.5, 2 + 5/6: only the first column is covered.
            CHECK_THAT(g.alpha[i2], WithinAbs(1.0 / 3.0, 1e-7));
            CHECK_THAT(g.nz[i2], WithinAbs(1.0 / 3.0, 1e-7)); // premultiplied by coverage
            CHECK(g.nx[i2] == 0.0f);
            // The centre sample (2.5) missed; the nearest covered one in scanline order is
            // (0, 1): x = 2 + 1/6 at the pixel's middle row. Not divided by alpha.
            CHECK_THAT(g.px[i2], WithinAbs(2.0 + 1.0 / 6.0, 1e-5));
            CHECK_THAT(g.py[i2], WithinAbs(H - (y + 0.5), 1e-5));
            CHECK(g.material[i2] == 0u);
            CHECK(g.alpha[i3] == 0.0f);
            CHECK(g.nz[i3] == 0.0f);
            CHECK(std::isinf(g.px[i3]));
            CHECK_FALSE(g.is_background(i2));
            CHECK(g.is_background(i3));
        }
    }
    SECTION("4 x 4: a half-covered pixel has alpha 1/2") {
        const std::vector<Mesh> half = {quad({0, 0, 0}, {2.5, 0, 0}, {2.5, H, 0}, {0, H, 0})};
        const RasterFrame frame(half, pixel_camera(W, H), 4 * W, 4 * H);
        const GBuffer g = frame.resolve_gbuffer(4);
        const std::size_t i2 = g.index(2, 0);
        CHECK(g.alpha[i2] == 0.5f);
        CHECK(g.nz[i2] == 0.5f);
        // Sample (1, 1) at x = 2 + 1.5/4, y = 1.5/4: the first of the four central ones.
        CHECK_THAT(g.px[i2], WithinAbs(2.375, 1e-5));
        CHECK_THAT(g.py[i2], WithinAbs(H - 0.375, 1e-5));
    }
    SECTION("the size must be a multiple of the samples") {
        const RasterFrame frame(m, pixel_camera(W, H), 3 * W + 1, 3 * H);
        CHECK_THROWS_AS(frame.resolve_gbuffer(3), ValidationError);
    }
}

TEST_CASE("terminator_point lifts points onto the curved patch", "[raster][terminator][unit]") {
    // A triangle inscribed in the unit sphere, its vertex normals the sphere's.
    const std::array<glm::dvec3, 3> v = {glm::normalize(glm::dvec3(1, 0.1, 0.1)),
                                          glm::normalize(glm::dvec3(0.1, 1, 0.1)),
                                          glm::normalize(glm::dvec3(0.1, 0.1, 1))};
    const std::array<double, 3> b = {1.0 / 3, 1.0 / 3, 1.0 / 3};
    const glm::dvec3 P = b[0] * v[0] + b[1] * v[1] + b[2] * v[2];
    const glm::dvec3 Q = terminator_point(P, b, v, v);
    CHECK(glm::length(Q) > glm::length(P));                     // lifted outwards
    CHECK(std::abs(glm::length(Q) - 1.0) < std::abs(glm::length(P) - 1.0)); // nearer the sphere
    // At a vertex nothing moves; with the facet normal everywhere (flat) nothing moves.
    CHECK(terminator_point(v[0], {1, 0, 0}, v, v) == v[0]);
    const glm::dvec3 n = glm::normalize(glm::cross(v[1] - v[0], v[2] - v[0]));
    const glm::dvec3 F = terminator_point(P, b, v, {n, n, n});
    CHECK(glm::length(F - P) < 1e-12);
    CHECK(terminator_point(P, b, v, {glm::dvec3(0), n, n}) == P); // a zero normal
}
