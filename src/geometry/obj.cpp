// Wavefront OBJ loading through tinyobjloader (see load_obj in clshade/shapes.hpp).
#include <clshade/shapes.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>

#include <clshade/error.hpp>

#if defined(CLSHADE_HAVE_TINYOBJLOADER)
#include <tiny_obj_loader.h>
#endif

namespace clshade {

#if defined(CLSHADE_HAVE_TINYOBJLOADER)

Mesh load_obj(const std::string& path) {
    {
        // A regular file only: "/dev/zero" or a FIFO would be read forever (fuzzing).
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path + ": not a regular file");
        std::ifstream probe(path, std::ios::binary);
        if (!probe) throw IoError(path + ": cannot open file");
    }
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config)) {
        std::string what = reader.Error();
        while (!what.empty() && (what.back() == '\n' || what.back() == '\r')) what.pop_back();
        throw IoError(path + ": " + (what.empty() ? std::string("cannot parse OBJ") : what));
    }
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    const std::size_t position_count = attrib.vertices.size() / 3;
    const std::size_t normal_count = attrib.normals.size() / 3;

    // Use the file's normals only when every corner has one; otherwise corners merge by
    // position alone and get smooth normals.
    bool all_normals = true;
    for (const tinyobj::shape_t& shape : reader.GetShapes())
        for (const tinyobj::index_t& c : shape.mesh.indices) all_normals = all_normals && c.normal_index >= 0;

    Mesh mesh;
    // One vertex per distinct (position, normal) pair; -1 stands for "no normal".
    std::map<std::pair<int, int>, std::uint32_t> vertex_of;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& corners = shape.mesh.indices;
        std::size_t offset = 0;
        for (const unsigned char face_size : shape.mesh.num_face_vertices) {
            // Triangulated already; a leftover point or line (size < 3) is skipped.
            if (face_size != 3) {
                offset += face_size;
                continue;
            }
            for (std::size_t k = 0; k < 3; ++k) {
                const tinyobj::index_t& c = corners[offset + k];
                if (c.vertex_index < 0 || std::size_t(c.vertex_index) >= position_count)
                    throw IoError(path + ": face refers to a missing vertex");
                const int normal = all_normals ? c.normal_index : -1;
                if (normal >= 0 && std::size_t(normal) >= normal_count)
                    throw IoError(path + ": face refers to a missing normal");
                auto [it, inserted] = vertex_of.try_emplace({c.vertex_index, normal},
                                                            std::uint32_t(mesh.positions.size()));
                if (inserted) {
                    const float* p = &attrib.vertices[3 * std::size_t(c.vertex_index)];
                    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
                        throw IoError(path + ": non-finite vertex position");
                    mesh.positions.emplace_back(p[0], p[1], p[2]);
                    if (normal >= 0) {
                        const float* n = &attrib.normals[3 * std::size_t(normal)];
                        mesh.normals.emplace_back(n[0], n[1], n[2]);
                    } else {
                        mesh.normals.emplace_back(0.0f);
                    }
                }
                mesh.indices.push_back(it->second);
            }
            offset += 3;
        }
    }
    if (mesh.indices.empty()) throw IoError(path + ": no triangles");
    if (!all_normals) compute_smooth_normals(mesh);
    return mesh;
}

#else

Mesh load_obj(const std::string& path) {
    throw IoError(path + ": OBJ support not built (tinyobjloader was not found)");
}

#endif

} // namespace clshade
