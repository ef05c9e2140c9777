// Built-in shapes, transforms and smooth normals (see clshade/shapes.hpp).
#include <clshade/shapes.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include <clshade/error.hpp>

namespace clshade {
namespace {

constexpr double kPi = glm::pi<double>();

void require_positive(const char* field, double value) {
    if (!(value > 0.0) || !std::isfinite(value))
        throw ValidationError(field, "must be finite and > 0, got " + std::to_string(value));
}

/// Resolution parameters: at least `minimum`, at most kMaxResolution, so vertex counts
/// and index arithmetic stay far inside int and uint32 (fuzzing found an overflow and
/// an unbounded allocation).
constexpr int kMaxResolution = 4096;

void require_at_least(const char* field, int value, int minimum) {
    if (value < minimum || value > kMaxResolution)
        throw ValidationError(field, "must be in [" + std::to_string(minimum) + ", " +
                                         std::to_string(kMaxResolution) + "], got " + std::to_string(value));
}

/// Appends a vertex; returns its index.
std::uint32_t add_vertex(Mesh& m, const glm::dvec3& p, const glm::dvec3& n) {
    m.positions.emplace_back(p);
    m.normals.emplace_back(n);
    return std::uint32_t(m.positions.size() - 1);
}

void add_triangle(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    m.indices.insert(m.indices.end(), {a, b, c});
}

/// Triangles of a grid of vertices `index(i, j)`, with i along the first parameter and
/// j along the second, for cells [i, i+1] x [j, j+1]: the cell's corners a=(i,j),
/// b=(i,j+1), c=(i+1,j), d=(i+1,j+1) make (a, b, c) and (c, b, d), counter-clockwise
/// where cross(dp/dj, dp/di) points to the front.
template <class Index>
void add_grid(Mesh& m, int ni, int nj, Index index) {
    for (int i = 0; i < ni; ++i)
        for (int j = 0; j < nj; ++j) {
            const std::uint32_t a = index(i, j), b = index(i, j + 1);
            const std::uint32_t c = index(i + 1, j), d = index(i + 1, j + 1);
            add_triangle(m, a, b, c);
            add_triangle(m, c, b, d);
        }
}

} // namespace

Mesh uv_sphere(double radius, int segments, int rings) {
    require_positive("uv_sphere.radius", radius);
    require_at_least("uv_sphere.segments", segments, 3);
    require_at_least("uv_sphere.rings", rings, 2);
    Mesh m;
    // Point at polar angle theta from +y and azimuth phi (from +x towards +z).
    auto direction = [](double theta, double phi) {
        return glm::dvec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                          std::sin(theta) * std::sin(phi));
    };
    const std::uint32_t north = add_vertex(m, {0, radius, 0}, {0, 1, 0});
    for (int i = 1; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            const glm::dvec3 d = direction(kPi * i / rings, 2 * kPi * j / segments);
            add_vertex(m, radius * d, d);
        }
    const std::uint32_t south = add_vertex(m, {0, -radius, 0}, {0, -1, 0});
    auto ring = [&](int i, int j) { // i in [1, rings-1]; j wraps
        return std::uint32_t(1 + (i - 1) * segments + (j % segments));
    };
    // Along +phi, cross(dp/dphi, dp/dtheta) points outwards, so (upper j, upper j+1,
    // lower j) and (upper j+1, lower j+1, lower j) are counter-clockwise from outside.
    for (int j = 0; j < segments; ++j) add_triangle(m, north, ring(1, j + 1), ring(1, j));
    for (int i = 1; i + 1 < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            add_triangle(m, ring(i, j), ring(i, j + 1), ring(i + 1, j));
            add_triangle(m, ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
        }
    for (int j = 0; j < segments; ++j) add_triangle(m, ring(rings - 1, j), ring(rings - 1, j + 1), south);
    return m;
}

Mesh icosphere(double radius, int subdivisions) {
    require_positive("icosphere.radius", radius);
    require_at_least("icosphere.subdivisions", subdivisions, 0);
    if (subdivisions > 9)
        throw ValidationError("icosphere.subdivisions",
                              "must be <= 9 (20 * 4^9 triangles), got " + std::to_string(subdivisions));
    // Unit-sphere directions in double; the mesh is written once at the end.
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    std::vector<glm::dvec3> dirs = {
        {-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
        {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (auto& d : dirs) d = glm::normalize(d);
    std::vector<std::uint32_t> tris = {
        0, 11, 5, 0, 5, 1,  0, 1, 7,   0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,
        11, 10, 2, 10, 7, 6, 7, 1, 8,  3, 9, 4,  3, 4, 2,   3, 2, 6, 3, 6, 8,
        3, 8, 9,  4, 9, 5,  2, 4, 11,  6, 2, 10, 8, 6, 7,   9, 8, 1};
    for (int level = 0; level < subdivisions; ++level) {
        // Each edge's midpoint is created once (keyed by its sorted vertex pair), so
        // neighbouring triangles share it and the mesh stays watertight.
        std::unordered_map<std::uint64_t, std::uint32_t> midpoints;
        midpoints.reserve(tris.size());
        auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            const std::uint64_t key = a < b ? (std::uint64_t(a) << 32 | b) : (std::uint64_t(b) << 32 | a);
            auto [it, inserted] = midpoints.try_emplace(key, std::uint32_t(dirs.size()));
            if (inserted) dirs.push_back(glm::normalize(dirs[a] + dirs[b]));
            return it->second;
        };
        std::vector<std::uint32_t> next;
        next.reserve(tris.size() * 4);
        for (std::size_t k = 0; k < tris.size(); k += 3) {
            const std::uint32_t a = tris[k], b = tris[k + 1], c = tris[k + 2];
            const std::uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
        }
        tris.swap(next);
    }
    Mesh m;
    m.positions.reserve(dirs.size());
    m.normals.reserve(dirs.size());
    for (const auto& d : dirs) add_vertex(m, radius * d, d);
    m.indices = std::move(tris);
    return m;
}

Mesh plane(double size_x, double size_z, int divisions) {
    require_positive("plane.size_x", size_x);
    require_positive("plane.size_z", size_z);
    require_at_least("plane.divisions", divisions, 1);
    Mesh m;
    const int n = divisions + 1;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const double x = size_x * (double(i) / divisions - 0.5);
            const double z = size_z * (double(j) / divisions - 0.5);
            add_vertex(m, {x, 0.0, z}, {0, 1, 0});
        }
    // i along x, j along z: cross(dz, dx) = +y.
    add_grid(m, divisions, divisions, [n](int i, int j) { return std::uint32_t(i * n + j); });
    return m;
}

Mesh cube(double size) {
    require_positive("cube.size", size);
    Mesh m;
    const double h = size / 2;
    for (int axis = 0; axis < 3; ++axis)
        for (double sign : {1.0, -1.0}) {
            // Tangents with cross(u, v) = n: for n = +e_k, (e_{k+1}, e_{k+2}); for -e_k
            // the two swap.
            glm::dvec3 n(0.0), u(0.0), v(0.0);
            n[axis] = sign;
            u[(axis + 1) % 3] = 1.0;
            v[(axis + 2) % 3] = 1.0;
            if (sign < 0) std::swap(u, v);
            const std::uint32_t base = std::uint32_t(m.positions.size());
            for (auto [su, sv] : {std::array<double, 2>{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
                add_vertex(m, h * (n + su * u + sv * v), n);
            add_triangle(m, base, base + 1, base + 2);
            add_triangle(m, base, base + 2, base + 3);
        }
    return m;
}

Mesh torus(double major_radius, double minor_radius, int segments, int sides) {
    require_positive("torus.major_radius", major_radius);
    require_positive("torus.minor_radius", minor_radius);
    if (!(minor_radius < major_radius))
        throw ValidationError("torus.minor_radius", "must be < major_radius");
    require_at_least("torus.segments", segments, 3);
    require_at_least("torus.sides", sides, 3);
    Mesh m;
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < sides; ++j) {
            const double u = 2 * kPi * i / segments, v = 2 * kPi * j / sides;
            const glm::dvec3 n(std::cos(v) * std::cos(u), std::sin(v), std::cos(v) * std::sin(u));
            const glm::dvec3 centre(major_radius * std::cos(u), 0.0, major_radius * std::sin(u));
            add_vertex(m, centre + minor_radius * n, n);
        }
    // i along u (around the ring), j along v (around the tube): cross(dp/dv, dp/du)
    // points outwards.
    add_grid(m, segments, sides, [=](int i, int j) {
        return std::uint32_t((i % segments) * sides + (j % sides));
    });
    return m;
}

Mesh cylinder(double radius, double height, int segments, bool capped) {
    require_positive("cylinder.radius", radius);
    require_positive("cylinder.height", height);
    require_at_least("cylinder.segments", segments, 3);
    Mesh m;
    const double y0 = -height / 2, y1 = height / 2;
    // Rim points are computed by one expression everywhere, so the caps' rims match
    // the side's rims bit for bit.
    auto rim = [&](int j, double y) {
        const double phi = 2 * kPi * (j % segments) / segments;
        return glm::dvec3(radius * std::cos(phi), y, radius * std::sin(phi));
    };
    for (int j = 0; j < segments; ++j) {
        const glm::dvec3 bottom = rim(j, y0);
        const glm::dvec3 n(bottom.x / radius, 0.0, bottom.z / radius);
        add_vertex(m, bottom, n);
        add_vertex(m, rim(j, y1), n);
    }
    // i along phi, j along y: cross(dy, dphi) points outwards.
    add_grid(m, segments, 1, [=](int i, int j) { return std::uint32_t((i % segments) * 2 + j); });
    if (capped) {
        for (double sign : {-1.0, 1.0}) {
            const double y = sign < 0 ? y0 : y1;
            const glm::dvec3 n(0.0, sign, 0.0);
            const std::uint32_t centre = add_vertex(m, {0.0, y, 0.0}, n);
            for (int j = 0; j < segments; ++j) add_vertex(m, rim(j, y), n);
            auto at = [&](int j) { return centre + 1 + std::uint32_t(j % segments); };
            for (int j = 0; j < segments; ++j) {
                if (sign > 0) add_triangle(m, centre, at(j + 1), at(j)); // seen from +y
                else add_triangle(m, centre, at(j), at(j + 1));          // seen from -y
            }
        }
    }
    return m;
}

glm::dmat4 Transform::worldFromObject() const {
    glm::dmat4 rotation(1.0);
    if (angle_degrees != 0.0) {
        if (!(glm::length(axis) > 0.0))
            throw ValidationError("transform.axis", "must be non-zero for a rotation");
        rotation = glm::rotate(glm::dmat4(1.0), glm::radians(angle_degrees), glm::normalize(axis));
    }
    const glm::dvec3 e = glm::radians(euler_degrees);
    const glm::dmat4 rx = glm::rotate(glm::dmat4(1.0), e.x, glm::dvec3(1, 0, 0));
    const glm::dmat4 ry = glm::rotate(glm::dmat4(1.0), e.y, glm::dvec3(0, 1, 0));
    const glm::dmat4 rz = glm::rotate(glm::dmat4(1.0), e.z, glm::dvec3(0, 0, 1));
    if (scale.x == 0.0 || scale.y == 0.0 || scale.z == 0.0)
        throw ValidationError("transform.scale", "every component must be non-zero");
    return glm::translate(glm::dmat4(1.0), translate) * rotation * (rz * ry * rx) *
           glm::scale(glm::dmat4(1.0), scale);
}

void apply_transform(Mesh& mesh, const glm::dmat4& worldFromObject) {
    const glm::dmat4& M = worldFromObject;
    if (M[0][3] != 0.0 || M[1][3] != 0.0 || M[2][3] != 0.0 || M[3][3] != 1.0)
        throw ValidationError("transform", "worldFromObject must be affine (last row 0 0 0 1)");
    const glm::dmat3 linear(M);
    const double det = glm::determinant(linear);
    if (!(std::abs(det) > 0.0) || !std::isfinite(det))
        throw ValidationError("transform", "worldFromObject is singular or not finite");
    const glm::dmat3 normalFromObject = glm::transpose(glm::inverse(linear));
    for (auto& p : mesh.positions) p = glm::vec3(M * glm::dvec4(glm::dvec3(p), 1.0));
    for (auto& n : mesh.normals) {
        const glm::dvec3 t = normalFromObject * glm::dvec3(n);
        const double len = glm::length(t);
        n = len > 0.0 ? glm::vec3(t / len) : glm::vec3(0.0f);
    }
    if (det < 0.0)
        for (std::size_t k = 0; k + 2 < mesh.indices.size(); k += 3)
            std::swap(mesh.indices[k + 1], mesh.indices[k + 2]);
}

void compute_smooth_normals(Mesh& mesh) {
    std::vector<glm::dvec3> sum(mesh.positions.size(), glm::dvec3(0.0));
    for (std::size_t k = 0; k + 2 < mesh.indices.size(); k += 3) {
        const std::uint32_t a = mesh.indices[k], b = mesh.indices[k + 1], c = mesh.indices[k + 2];
        const glm::dvec3 pa(mesh.positions.at(a)), pb(mesh.positions.at(b)), pc(mesh.positions.at(c));
        // |cross| is twice the area: the sum weights each face by its area.
        const glm::dvec3 face = glm::cross(pb - pa, pc - pa);
        sum[a] += face;
        sum[b] += face;
        sum[c] += face;
    }
    mesh.normals.resize(mesh.positions.size());
    for (std::size_t v = 0; v < sum.size(); ++v) {
        const double len = glm::length(sum[v]);
        mesh.normals[v] = len > 0.0 ? glm::vec3(sum[v] / len) : glm::vec3(0.0f);
    }
}

} // namespace clshade
