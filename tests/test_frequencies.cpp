// The three shading frequencies: Gouraud and flat kernels against the reference at
// vertices and centroids, flat facets of one colour, and Phong shading through the
// rasterizer against the exact ray-cast G-buffer.
#include <catch2/catch.hpp>

#include <map>

#include "fixtures.hpp"

using namespace clshade;
using namespace clshade::test;

namespace {

Scene frequency_scene() {
    Scene s;
    s.eye = {0.5, 0.8, 4};
    s.ambient = {0.05, 0.05, 0.05};
    s.lights = {Light::point({2, 2, 2}, {6, 5, 4}), Light::directional({-1, -0.5, -1}, {0.3, 0.3, 0.4}),
                Light::spot({-1, 2, 2}, {0.3, -0.6, -0.5}, {8, 8, 8}, 30, 20, 1),
                Light::area({0, 2.5, 0}, {1, 0, 0}, {0, 0, 1}, {4, 4, 4}, 2)};
    s.materials = {Material::plastic({0.8, 0.3, 0.2}, 40), Material::metal({0.3, 0.6, 0.9}, 7.5)};
    s.fog = Fog{FogMode::Exp, 0, 1, 0.05, {0.5, 0.5, 0.5}};
    return s;
}

Mesh test_mesh() {
    Mesh m = icosphere(1.0, 2);
    Transform t;
    t.scale = {1.0, 0.7, 1.3}; // non-uniform: normals by the inverse transpose
    t.euler_degrees = {20, 30, 0};
    apply_transform(m, t.worldFromObject());
    m.triangle_material.resize(m.triangle_count());
    for (std::size_t i = 0; i < m.triangle_count(); ++i) m.triangle_material[i] = std::uint32_t(i % 2);
    return m;
}

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-3); }

} // namespace

TEST_CASE("the Gouraud kernel matches the reference at every vertex", "[frequency]") {
    const Scene s = frequency_scene();
    Mesh m = test_mesh();
    m.triangle_material.clear();
    m.material = 1;
    const std::vector<float> c = engine().shade_vertices(m, s);
    REQUIRE(c.size() == 3 * m.positions.size());
    double worst = 0;
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
        const auto want = reference::shade_point<double>(s, glm::dvec3(m.positions[v]), glm::dvec3(m.normals[v]), 1,
                                                         nullptr, std::uint32_t(v));
        for (int k = 0; k < 3; ++k) worst = std::max(worst, rel(c[3 * v + std::size_t(k)], want[k]));
    }
    INFO("worst relative error over " << m.positions.size() << " vertices: " << worst);
    CHECK(worst <= kPreciseRel);
}

TEST_CASE("the flat kernel matches the reference at every centroid", "[frequency]") {
    const Scene s = frequency_scene();
    const Mesh m = test_mesh();
    const std::vector<float> c = engine().shade_facets(m, s);
    REQUIRE(c.size() == 3 * m.triangle_count());
    double worst = 0;
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
        const glm::dvec3 p0(m.positions[m.indices[3 * t]]), p1(m.positions[m.indices[3 * t + 1]]),
            p2(m.positions[m.indices[3 * t + 2]]);
        const glm::dvec3 centroid = (p0 + p1 + p2) / 3.0, n = glm::cross(p1 - p0, p2 - p0);
        const auto want = reference::shade_point<double>(s, centroid, n, m.material_of(t), nullptr, std::uint32_t(t));
        for (int k = 0; k < 3; ++k) worst = std::max(worst, rel(c[3 * t + std::size_t(k)], want[k]));
    }
    INFO("worst relative error over " << m.triangle_count() << " facets: " << worst);
    CHECK(worst <= kPreciseRel);
}

TEST_CASE("a flat-shaded facet is one colour", "[frequency]") {
    RenderScene rs;
    rs.scene = frequency_scene();
    rs.meshes = {test_mesh()};
    rs.camera.position = rs.scene.eye;
    rs.width = 160;
    rs.height = 120;
    RenderOptions o;
    o.frequency = ShadingFrequency::Flat;
    o.samples = 1; // one sample per pixel, as the frame below
    const Image img = render(engine(), rs, o);
    const RasterFrame frame(rs.meshes, rs.camera, rs.width, rs.height);
    const auto& ids = frame.triangle_ids();
    std::map<std::uint32_t, std::array<float, 3>> colour_of;
    std::size_t covered = 0, mismatched = 0;
    for (std::size_t i = 0; i < img.pixel_count(); ++i) {
        if (ids[i] == kNoTriangle) continue;
        ++covered;
        const std::array<float, 3> c{img.rgb[3 * i], img.rgb[3 * i + 1], img.rgb[3 * i + 2]};
        auto [it, fresh] = colour_of.emplace(ids[i], c);
        if (!fresh && it->second != c) ++mismatched;
    }
    CHECK(covered > 1000);
    CHECK(colour_of.size() > 50);
    CHECK(mismatched == 0);
}

TEST_CASE("Phong shading through the rasterizer agrees with the ray-cast sphere", "[frequency]") {
    // A finely tessellated sphere rasterized vs the exact ray-cast sphere: positions and
    // normals differ by the tessellation (chord error ~ r (1 - cos(pi/segments))), so
    // the tolerance is stated for that mesh: 2% relative on interior pixels.
    RenderScene rs;
    rs.scene = frequency_scene();
    rs.scene.materials = {Material::plastic({0.7, 0.5, 0.3}, 20)};
    rs.camera.position = rs.scene.eye;
    rs.camera.target = {0, 0, 0};
    rs.width = 200;
    rs.height = 150;
    rs.meshes = {uv_sphere(1.0, 256, 128)};
    GBuffer raster;
    // Geometry only: the mesh's self-shadowing near the terminator (its flat facets
    // behind a smooth normal, docs/model.md section 7) is not what is compared here.
    RenderOptions no_shadows;
    no_shadows.mesh_shadows = false;
    no_shadows.samples = 1; // pixel centres, as the ray-cast G-buffer
    const Image a = render(engine(), rs, no_shadows, &raster);
    AnalyticScene exact;
    exact.spheres = {{{0, 0, 0}, 1.0, 0}};
    const GBuffer cast = ray_cast_gbuffer(exact, rs.camera, rs.width, rs.height);
    const Image b = engine().shade(cast, rs.scene);
    std::size_t compared = 0, coverage_differs = 0;
    double worst = 0, sum = 0;
    for (int y = 1; y + 1 < rs.height; ++y)
        for (int x = 1; x + 1 < rs.width; ++x) {
            const std::size_t i = raster.index(x, y);
            const bool ra = raster.coverage[i] > 0, ca = cast.coverage[i] > 0;
            if (ra != ca) { ++coverage_differs; continue; }
            if (!ra) continue;
            // Interior pixels only: all 8 neighbours covered in both.
            bool interior = true;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    interior &= cast.coverage[cast.index(x + dx, y + dy)] > 0 && raster.coverage[raster.index(x + dx, y + dy)] > 0;
            if (!interior) continue;
            for (int k = 0; k < 3; ++k) {
                const double e = rel(a.rgb[3 * i + std::size_t(k)], b.rgb[3 * i + std::size_t(k)]);
                worst = std::max(worst, e);
                sum += e;
                ++compared;
            }
        }
    INFO("compared " << compared << " values, worst " << worst << ", mean " << sum / double(compared)
                     << ", silhouette pixels differing in coverage: " << coverage_differs);
    CHECK(compared > 15000);
    CHECK(worst <= 0.02);
    CHECK(sum / double(compared) <= 2e-3);
    CHECK(coverage_differs <= std::size_t(2 * (rs.width + rs.height))); // only along the silhouette
}
