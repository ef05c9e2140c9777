// Built-in shapes, transforms, smooth normals and OBJ loading: closed-form checks.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <tuple>

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <clshade/error.hpp>
#include <clshade/shapes.hpp>

using namespace clshade;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kPi = glm::pi<double>();

glm::dvec3 d3(const glm::vec3& v) { return glm::dvec3(v); }

/// Signed volume by the divergence theorem (> 0 for outward, CCW-from-outside faces).
double signed_volume(const Mesh& m) {
    double v = 0;
    for (std::size_t k = 0; k < m.indices.size(); k += 3)
        v += glm::dot(d3(m.positions[m.indices[k]]),
                      glm::cross(d3(m.positions[m.indices[k + 1]]), d3(m.positions[m.indices[k + 2]])));
    return v / 6.0;
}

double surface_area(const Mesh& m) {
    double a = 0;
    for (std::size_t k = 0; k < m.indices.size(); k += 3) {
        const glm::dvec3 p0 = d3(m.positions[m.indices[k]]);
        a += 0.5 * glm::length(glm::cross(d3(m.positions[m.indices[k + 1]]) - p0,
                                          d3(m.positions[m.indices[k + 2]]) - p0));
    }
    return a;
}

/// Every directed edge (by position, so duplicated vertices count as one) appears once,
/// and its reverse once: a closed, consistently oriented 2-manifold.
bool watertight(const Mesh& m) {
    std::map<std::tuple<float, float, float>, int> id;
    auto key = [&](std::uint32_t v) {
        const glm::vec3& p = m.positions[v];
        return id.try_emplace({p.x, p.y, p.z}, int(id.size())).first->second;
    };
    std::map<std::pair<int, int>, int> directed;
    for (std::size_t k = 0; k < m.indices.size(); k += 3)
        for (int e = 0; e < 3; ++e)
            ++directed[{key(m.indices[k + std::size_t(e)]), key(m.indices[k + std::size_t((e + 1) % 3)])}];
    for (const auto& [edge, count] : directed) {
        if (count != 1) return false;
        auto rev = directed.find({edge.second, edge.first});
        if (rev == directed.end() || rev->second != 1) return false;
    }
    return true;
}

/// Structural checks every built-in shape passes; `convex` adds outwardness about the origin.
void check_shape(const Mesh& m, bool convex) {
    REQUIRE(m.indices.size() % 3 == 0);
    REQUIRE(m.normals.size() == m.positions.size());
    for (std::uint32_t i : m.indices) REQUIRE(i < m.positions.size());
    for (const auto& n : m.normals) REQUIRE_THAT(glm::length(d3(n)), WithinAbs(1.0, 1e-6));
    int bad_vertex_normal = 0, bad_outward = 0;
    for (std::size_t k = 0; k < m.indices.size(); k += 3) {
        const glm::dvec3 p0 = d3(m.positions[m.indices[k]]), p1 = d3(m.positions[m.indices[k + 1]]),
                         p2 = d3(m.positions[m.indices[k + 2]]);
        const glm::dvec3 face = glm::cross(p1 - p0, p2 - p0);
        REQUIRE(glm::length(face) > 0.0);
        for (int c = 0; c < 3; ++c)
            if (glm::dot(face, d3(m.normals[m.indices[k + std::size_t(c)]])) <= 0.0) ++bad_vertex_normal;
        if (convex && glm::dot(face, (p0 + p1 + p2) / 3.0) <= 0.0) ++bad_outward;
    }
    CHECK(bad_vertex_normal == 0);
    CHECK(bad_outward == 0);
}

std::filesystem::path temp_file(const std::string& name, const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() / ("clshade_test_shapes_" + name);
    std::ofstream(path) << text;
    return path;
}

} // namespace

TEST_CASE("uv_sphere is closed, outward and close to the analytic sphere", "[shapes][unit]") {
    const Mesh m = uv_sphere(1.5, 64, 32);
    check_shape(m, /*convex=*/true);
    CHECK(watertight(m));
    CHECK(m.positions.size() == 2 + 31 * 64);
    CHECK(m.triangle_count() == 2 * 64 * 31);
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
        REQUIRE_THAT(glm::length(d3(m.positions[v])), WithinAbs(1.5, 1e-6));
        REQUIRE(glm::dot(d3(m.normals[v]), glm::normalize(d3(m.positions[v]))) > 1.0 - 1e-6);
    }
    // Inscribed polyhedron: slightly less than the sphere, converging as O(1/n^2).
    const double volume = 4.0 / 3.0 * kPi * 1.5 * 1.5 * 1.5, area = 4.0 * kPi * 1.5 * 1.5;
    CHECK(signed_volume(m) < volume);
    CHECK_THAT(signed_volume(m), WithinRel(volume, 0.01));
    CHECK(surface_area(m) < area);
    CHECK_THAT(surface_area(m), WithinRel(area, 0.01));
}

TEST_CASE("icosphere is closed, outward and close to the analytic sphere", "[shapes][unit]") {
    const Mesh base = icosphere(1.0, 0);
    CHECK(base.positions.size() == 12);
    CHECK(base.triangle_count() == 20);
    check_shape(base, true);
    CHECK(watertight(base));
    const Mesh m = icosphere(2.0, 4);
    CHECK(m.triangle_count() == 20 * 256);
    CHECK(m.positions.size() == 10 * 256 + 2); // V = 10 * 4^n + 2
    check_shape(m, true);
    CHECK(watertight(m));
    CHECK_THAT(signed_volume(m), WithinRel(4.0 / 3.0 * kPi * 8.0, 0.01));
    CHECK_THAT(surface_area(m), WithinRel(4.0 * kPi * 4.0, 0.01));
    CHECK_THROWS_AS(icosphere(1.0, 10), ValidationError);
}

TEST_CASE("cube has 24 vertices, flat normals and the exact volume", "[shapes][unit]") {
    const Mesh m = cube(3.0);
    CHECK(m.positions.size() == 24);
    CHECK(m.triangle_count() == 12);
    check_shape(m, true);
    CHECK(watertight(m));
    CHECK_THAT(signed_volume(m), WithinRel(27.0, 1e-12));
    CHECK_THAT(surface_area(m), WithinRel(54.0, 1e-12));
    for (std::size_t k = 0; k < m.indices.size(); k += 3) {
        const glm::dvec3 n = d3(m.normals[m.indices[k]]);
        // Flat: one normal per face, equal to the face's, pointing along one axis.
        for (int c = 1; c < 3; ++c) REQUIRE(d3(m.normals[m.indices[k + std::size_t(c)]]) == n);
        REQUIRE(std::abs(n.x) + std::abs(n.y) + std::abs(n.z) == 1.0);
        REQUIRE(glm::dot(d3(m.positions[m.indices[k]]), n) == 1.5);
    }
}

TEST_CASE("plane faces +y with the requested size", "[shapes][unit]") {
    const Mesh m = plane(4.0, 2.0, 5);
    CHECK(m.positions.size() == 36);
    CHECK(m.triangle_count() == 50);
    check_shape(m, false);
    CHECK_THAT(surface_area(m), WithinRel(8.0, 1e-12));
    for (std::size_t k = 0; k < m.indices.size(); k += 3) {
        const glm::dvec3 p0 = d3(m.positions[m.indices[k]]);
        const glm::dvec3 face = glm::cross(d3(m.positions[m.indices[k + 1]]) - p0, d3(m.positions[m.indices[k + 2]]) - p0);
        REQUIRE(face.y > 0.0);
        REQUIRE(face.x == 0.0);
        REQUIRE(face.z == 0.0);
    }
    for (const auto& p : m.positions) {
        REQUIRE(p.y == 0.0f);
        REQUIRE(std::abs(p.x) <= 2.0f);
        REQUIRE(std::abs(p.z) <= 1.0f);
    }
}

TEST_CASE("torus and cylinder are closed with the analytic volume", "[shapes][unit]") {
    const Mesh t = torus(2.0, 0.5, 96, 48);
    check_shape(t, false);
    CHECK(watertight(t));
    CHECK_THAT(signed_volume(t), WithinRel(2.0 * kPi * kPi * 2.0 * 0.25, 0.01)); // 2 pi^2 R r^2
    CHECK_THAT(surface_area(t), WithinRel(4.0 * kPi * kPi * 2.0 * 0.5, 0.01));   // 4 pi^2 R r
    for (std::size_t v = 0; v < t.positions.size(); ++v) { // normal = direction from the tube's core
        const glm::dvec3 p = d3(t.positions[v]);
        const glm::dvec3 core = 2.0 * glm::normalize(glm::dvec3(p.x, 0.0, p.z));
        REQUIRE(glm::dot(glm::normalize(p - core), d3(t.normals[v])) > 1.0 - 1e-6);
    }

    const Mesh c = cylinder(1.0, 3.0, 128, true);
    check_shape(c, true);
    CHECK(watertight(c)); // caps share positions with the side's rims
    CHECK_THAT(signed_volume(c), WithinRel(kPi * 3.0, 0.01));
    const Mesh open = cylinder(1.0, 3.0, 16, false);
    check_shape(open, true);
    CHECK_FALSE(watertight(open));
    CHECK(open.triangle_count() == 32);
}

TEST_CASE("shape arguments are validated", "[shapes][unit]") {
    CHECK_THROWS_AS(uv_sphere(1.0, 2, 8), ValidationError);
    CHECK_THROWS_AS(uv_sphere(0.0, 8, 8), ValidationError);
    CHECK_THROWS_AS(uv_sphere(1.0, 8, 1), ValidationError);
    CHECK_THROWS_AS(plane(1.0, 1.0, 0), ValidationError);
    CHECK_THROWS_AS(cube(-1.0), ValidationError);
    CHECK_THROWS_AS(torus(1.0, 1.0, 8, 8), ValidationError);
    CHECK_THROWS_AS(cylinder(1.0, std::nan(""), 8, true), ValidationError);
    try {
        uv_sphere(1.0, 2, 8);
    } catch (const ValidationError& e) {
        CHECK(e.path() == "uv_sphere.segments");
    }
}

TEST_CASE("Transform composes translate * rotate * scale", "[shapes][unit]") {
    Transform t;
    t.translate = {1, 2, 3};
    t.scale = {2, 3, 4};
    t.euler_degrees = {0, 0, 90}; // about z: x -> y
    const glm::dmat4 M = t.worldFromObject();
    const glm::dvec4 p = M * glm::dvec4(1, 0, 0, 1); // scaled to (2,0,0), rotated to (0,2,0)
    CHECK_THAT(p.x, WithinAbs(1.0, 1e-12));
    CHECK_THAT(p.y, WithinAbs(4.0, 1e-12));
    CHECK_THAT(p.z, WithinAbs(3.0, 1e-12));

    // Euler order: Rx first, then Ry. (0,1,0) -Rx(90)-> (0,0,1) -Ry(90)-> (1,0,0).
    Transform e;
    e.euler_degrees = {90, 90, 0};
    const glm::dvec4 q = e.worldFromObject() * glm::dvec4(0, 1, 0, 1);
    CHECK_THAT(q.x, WithinAbs(1.0, 1e-12));
    CHECK_THAT(q.y, WithinAbs(0.0, 1e-12));
    CHECK_THAT(q.z, WithinAbs(0.0, 1e-12));

    // Axis-angle after Euler: 90 degrees about y takes (0,0,1) to (1,0,0).
    Transform a;
    a.axis = {0, 2, 0};
    a.angle_degrees = 90;
    const glm::dvec4 r = a.worldFromObject() * glm::dvec4(0, 0, 1, 1);
    CHECK_THAT(r.x, WithinAbs(1.0, 1e-12));
    CHECK_THAT(r.z, WithinAbs(0.0, 1e-12));

    Transform zero;
    zero.scale = {1, 0, 1};
    CHECK_THROWS_AS(zero.worldFromObject(), ValidationError);
}

TEST_CASE("normals transform by the inverse transpose under non-uniform scale", "[shapes][unit]") {
    Mesh m = uv_sphere(1.0, 24, 12);
    Transform t;
    t.scale = {3.0, 1.0, 0.5};
    t.euler_degrees = {30, -20, 10};
    t.translate = {5, -1, 2};
    const glm::dmat4 M = t.worldFromObject();
    apply_transform(m, M);
    // The ellipsoid f(p) = |S^-1 R^-1 (p - T)|^2 = 1 has normal grad f; compare to it.
    const glm::dmat4 inv = glm::inverse(M);
    const glm::dmat3 L(inv);
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
        const glm::dvec3 local = glm::dvec3(inv * glm::dvec4(d3(m.positions[v]), 1.0));
        const glm::dvec3 grad = glm::normalize(glm::transpose(L) * local);
        REQUIRE_THAT(glm::length(d3(m.normals[v])), WithinAbs(1.0, 1e-6));
        REQUIRE(glm::dot(grad, d3(m.normals[v])) > 1.0 - 1e-5);
        // The naive transform (M applied to the normal) would be visibly off.
    }
    check_shape(m, false);
    CHECK(signed_volume(m) > 0.0);

    // A mirror keeps the faces outward and counter-clockwise.
    Mesh mirrored = icosphere(1.0, 1);
    Transform flip;
    flip.scale = {-1.0, 2.0, 1.0};
    apply_transform(mirrored, flip.worldFromObject());
    CHECK(signed_volume(mirrored) > 0.0);
    check_shape(mirrored, true);

    glm::dmat4 singular(1.0);
    singular[1][1] = 0.0;
    CHECK_THROWS_AS(apply_transform(mirrored, singular), ValidationError);
}

TEST_CASE("smooth normals are area weighted", "[shapes][unit]") {
    // Vertex 0 is shared by a face of area 1 in the xy plane (normal +z) and a face of
    // area 3 in the xz plane (normal -y).
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {2, 0, 0}};
    m.indices = {0, 1, 2, 0, 4, 3};
    compute_smooth_normals(m);
    const glm::dvec3 expected = glm::normalize(glm::dvec3(0, -3, 1)); // 1*(+z) + 3*(-y)
    CHECK_THAT(m.normals[0].x, WithinAbs(expected.x, 1e-6));
    CHECK_THAT(m.normals[0].y, WithinAbs(expected.y, 1e-6));
    CHECK_THAT(m.normals[0].z, WithinAbs(expected.z, 1e-6));
    CHECK(d3(m.normals[2]) == glm::dvec3(0, 0, 1));
    CHECK(d3(m.normals[3]) == glm::dvec3(0, -1, 0));

    Mesh s = uv_sphere(1.0, 32, 16);
    compute_smooth_normals(s);
    for (std::size_t v = 0; v < s.positions.size(); ++v)
        REQUIRE(glm::dot(d3(s.normals[v]), d3(s.positions[v])) > 0.995);
}

TEST_CASE("load_obj reads triangles and quads with and without normals", "[shapes][unit]") {
    SECTION("with normals, a quad is triangulated and corners merge by (v, vn)") {
        const auto path = temp_file("quad.obj",
                                    "# a unit quad in the xy plane, facing +z\n"
                                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                    "vn 0 0 1\n"
                                    "f 1//1 2//1 3//1 4//1\n");
        const Mesh m = load_obj(path.string());
        CHECK(m.triangle_count() == 2);
        CHECK(m.positions.size() == 4);
        for (const auto& n : m.normals) CHECK(d3(n) == glm::dvec3(0, 0, 1));
        CHECK_THAT(surface_area(m), WithinRel(1.0, 1e-12));
        std::filesystem::remove(path);
    }
    SECTION("without normals, smooth normals are computed") {
        // An octahedron, counter-clockwise from outside, 1-based indices.
        const auto path = temp_file("octa.obj",
                                    "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
                                    "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\n"
                                    "f 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n");
        const Mesh m = load_obj(path.string());
        CHECK(m.triangle_count() == 8);
        CHECK(m.positions.size() == 6);
        check_shape(m, true);
        CHECK(watertight(m));
        for (std::size_t v = 0; v < m.positions.size(); ++v) // symmetric: normal = position
            CHECK(glm::dot(d3(m.normals[v]), d3(m.positions[v])) > 1.0 - 1e-6);
        std::filesystem::remove(path);
    }
    SECTION("missing, empty and broken files throw IoError naming the path") {
        const std::string missing = (std::filesystem::temp_directory_path() / "clshade_no_such.obj").string();
        try {
            load_obj(missing);
            FAIL("no exception");
        } catch (const IoError& e) {
            CHECK(std::string(e.what()).find(missing) == 0);
        }
        const auto empty = temp_file("empty.obj", "# nothing\n");
        CHECK_THROWS_AS(load_obj(empty.string()), IoError);
        const auto bad = temp_file("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
        CHECK_THROWS_AS(load_obj(bad.string()), IoError);
        std::filesystem::remove(empty);
        std::filesystem::remove(bad);
    }
}
