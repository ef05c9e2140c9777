// clshade/mesh.hpp - indexed triangle meshes.
#pragma once
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

namespace clshade {

/// Indexed triangle mesh, counter-clockwise front faces. Positions and normals are
/// world space once transformed (see raster.hpp / render.hpp for the helpers).
struct Mesh {
    std::vector<glm::vec3> positions;           ///< per vertex
    std::vector<glm::vec3> normals;             ///< per vertex, same size as positions
    std::vector<std::uint32_t> indices;         ///< 3 per triangle
    std::uint32_t material = 0;                 ///< index into Scene::materials
    std::vector<std::uint32_t> triangle_material; ///< optional, one per triangle; overrides `material`

    std::size_t triangle_count() const { return indices.size() / 3; }
    std::uint32_t material_of(std::size_t tri) const {
        return triangle_material.empty() ? material : triangle_material[tri];
    }
};

} // namespace clshade
