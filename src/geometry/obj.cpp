// Wavefront OBJ loading through tinyobjloader (see load_obj in clshade/shapes.hpp).
#include <clshade/shapes.hpp>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <string_view>
#include <system_error>
#include <vector>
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

namespace {

/// The file's lines, as tinyobjloader splits them (LF, CR LF or CR).
std::vector<std::string_view> obj_lines(const std::string& text) {
    std::vector<std::string_view> lines;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= text.size(); ++i) {
        if (i < text.size() && text[i] != '\n' && text[i] != '\r') continue;
        lines.emplace_back(text.data() + start, i - start);
        if (i + 1 < text.size() && text[i] == '\r' && text[i + 1] == '\n') ++i;
        start = i + 1;
    }
    return lines;
}

std::vector<std::string_view> tokens(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        std::size_t j = i;
        while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
        if (j > i) out.push_back(line.substr(i, j - i));
        i = j;
    }
    return out;
}

std::string shown(std::string_view t) {
    return "\"" + std::string(t.substr(0, 40)) + (t.size() > 40 ? "..." : "") + "\"";
}

/// A decimal number whose float is finite: what tinyobjloader reads as 0 (a hex "0x10",
/// "nan", "inf", a word) or as Inf (1e39) is not.
bool decimal_float(std::string_view t) {
    if (t.empty() || t.size() > 64) return false;
    for (char c : t)
        if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E'))
            return false;
    const std::string z(t);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(z.c_str(), &end);
    if (end != z.c_str() + z.size()) return false;
    return std::isfinite(v) && std::fabs(v) <= double(std::numeric_limits<float>::max());
}

/// Checks what tinyobjloader would misread silently, naming file and line: vertex,
/// normal and texture coordinates (a missing one, a hex or non-finite value, one beyond
/// float read as 0 or Inf) and face indices (0, out of range, or beyond 32 bits, which it
/// wraps: 4294967299 became 3).
void prescan_obj(const std::string& path, const std::string& text) {
    const std::vector<std::string_view> lines = obj_lines(text);
    long long total_v = 0, total_vt = 0, total_vn = 0;
    for (std::string_view line : lines) {
        const auto t = tokens(line);
        if (t.empty()) continue;
        total_v += t[0] == "v", total_vt += t[0] == "vt", total_vn += t[0] == "vn";
    }
    long long nv = 0, nvt = 0, nvn = 0;
    for (std::size_t k = 0; k < lines.size(); ++k) {
        const auto t = tokens(lines[k]);
        if (t.empty() || t[0][0] == '#') continue;
        const std::string where = path + ":" + std::to_string(k + 1) + ": ";
        auto coordinates = [&](const char* what, std::size_t min, std::size_t max) {
            if (t.size() - 1 < min || t.size() - 1 > max)
                throw IoError(where + what + " needs " + std::to_string(min) +
                              (min == max ? "" : " to " + std::to_string(max)) + " coordinates, got " +
                              std::to_string(t.size() - 1));
            for (std::size_t i = 1; i < t.size(); ++i)
                if (!decimal_float(t[i]))
                    throw IoError(where + what + " coordinate " + shown(t[i]) +
                                  " is not a finite decimal number within float range");
        };
        if (t[0] == "v") {
            coordinates("v", 3, 7); // x y z [w], or x y z r g b (vertex colours)
            ++nv;
        } else if (t[0] == "vn") {
            coordinates("vn", 3, 3);
            ++nvn;
        } else if (t[0] == "vt") {
            coordinates("vt", 1, 3);
            ++nvt;
        } else if (t[0] == "f") {
            if (t.size() < 4) throw IoError(where + "a face needs at least 3 corners, got " + std::to_string(t.size() - 1));
            for (std::size_t i = 1; i < t.size(); ++i) {
                std::size_t part = 0, at = 0;
                const std::string_view c = t[i];
                while (at <= c.size()) {
                    std::size_t slash = c.find('/', at);
                    if (slash == std::string_view::npos) slash = c.size();
                    const std::string_view idx = c.substr(at, slash - at);
                    const long long defined = part == 0 ? nv : part == 1 ? nvt : nvn;
                    const long long total = part == 0 ? total_v : part == 1 ? total_vt : total_vn;
                    const char* kind = part == 0 ? "vertex" : part == 1 ? "texture coordinate" : "normal";
                    if (part > 2) throw IoError(where + "face corner " + shown(c) + " has more than 3 indices");
                    if (!idx.empty() || part == 0) {
                        long long v = 0;
                        bool ok = !idx.empty() && idx.size() <= 19;
                        for (std::size_t q = (idx.size() > 0 && idx[0] == '-') ? 1 : 0; ok && q < idx.size(); ++q)
                            ok = std::isdigit(static_cast<unsigned char>(idx[q])) != 0;
                        if (ok && (idx == "-")) ok = false;
                        if (ok) v = std::stoll(std::string(idx));
                        if (!ok) throw IoError(where + "face index " + shown(idx) + " is not an integer");
                        if (v == 0) throw IoError(where + "face index 0 (OBJ indices start at 1)");
                        if (v > 0 && v > total)
                            throw IoError(where + "face refers to " + kind + " " + std::string(idx) + ", the file has " +
                                          std::to_string(total));
                        if (v < 0 && -v > defined)
                            throw IoError(where + "face refers to " + kind + " " + std::string(idx) + ", only " +
                                          std::to_string(defined) + " defined before it");
                    }
                    ++part;
                    at = slash + 1;
                }
            }
        }
    }
}

} // namespace

Mesh load_obj(const std::string& path) {
    {
        // A regular file only: "/dev/zero" or a FIFO would be read forever (fuzzing).
        std::error_code ec;
        const auto st = std::filesystem::status(path, ec);
        if (ec && ec == std::errc::too_many_symbolic_link_levels) throw IoError(path + ": too many levels of symbolic links");
        if (!std::filesystem::exists(st)) throw IoError(path + ": no such file");
        if (std::filesystem::is_directory(st)) throw IoError(path + ": is a directory, not a file");
        if (!std::filesystem::is_regular_file(st)) throw IoError(path + ": not a regular file (a device, FIFO or socket)");
        std::ifstream probe(path, std::ios::binary);
        if (!probe) throw IoError(path + ": cannot open file");
        std::string text((std::istreambuf_iterator<char>(probe)), std::istreambuf_iterator<char>());
        prescan_obj(path, text);
    }
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    // Materials are not used: resolve `mtllib` nowhere, so that "mtllib /dev/zero" (or a
    // FIFO beside the file) is never opened.
    config.mtl_search_path = "/nonexistent-clshade-mtl";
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
