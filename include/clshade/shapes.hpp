// clshade/shapes.hpp - built-in meshes, OBJ loading and object-to-world transforms.
//
// Every shape is built in object space, centred at the origin, with counter-clockwise
// front faces seen from outside and unit-length outward vertex normals. Sizes are in
// scene units, angles in degrees. Out-of-range arguments throw ValidationError naming
// the argument (`uv_sphere.segments`).
#pragma once
#include <string>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <clshade/mesh.hpp>

namespace clshade {

/// Latitude/longitude sphere: `segments` >= 3 around the y axis, `rings` >= 2 from pole
/// to pole. Watertight: one vertex per pole, the seam shares its vertices.
/// 2 + (rings-1)*segments vertices, 2*segments*(rings-1) triangles. radius > 0.
Mesh uv_sphere(double radius = 1.0, int segments = 32, int rings = 16);

/// Subdivided icosahedron projected onto the sphere: 20 * 4^subdivisions triangles,
/// subdivisions in [0, 9]. Watertight, near-uniform triangles. radius > 0.
Mesh icosphere(double radius = 1.0, int subdivisions = 3);

/// Square grid in the xz plane at y = 0, facing +y: [-size_x/2, size_x/2] x
/// [-size_z/2, size_z/2], `divisions` >= 1 cells per edge. Sizes > 0.
Mesh plane(double size_x = 2.0, double size_z = 2.0, int divisions = 1);

/// Axis-aligned cube of edge `size` > 0: 24 vertices (4 per face), flat face normals.
Mesh cube(double size = 2.0);

/// Torus around the y axis: ring radius `major_radius` > `minor_radius` > 0 (tube
/// radius), `segments` >= 3 around the ring, `sides` >= 3 around the tube. Watertight.
Mesh torus(double major_radius = 1.0, double minor_radius = 0.25, int segments = 48,
           int sides = 24);

/// Cylinder along y from -height/2 to height/2, `segments` >= 3 around. The side has
/// smooth radial normals; caps (optional) have their own vertices with flat +-y
/// normals, at the same positions as the side's rims (no cracks when rasterized).
Mesh cylinder(double radius = 1.0, double height = 2.0, int segments = 32, bool capped = true);

/// Loads a Wavefront OBJ file: polygons are triangulated (fan), each distinct
/// (position, normal) corner becomes one vertex, and area-weighted smooth normals are
/// computed when the file has none (or not for every corner). Texture coordinates and
/// materials (`usemtl`) are ignored: the mesh gets material 0.
/// Throws IoError("<path>: <what>") for a missing, unreadable, malformed or empty file.
Mesh load_obj(const std::string& path);

/// Object-to-world placement: world = translate * rotate * scale * object, where
/// rotate = (axis-angle rotation) * (Euler rotation). Either rotation may be left at
/// its identity default.
struct Transform {
    glm::dvec3 translate{0.0};
    /// Euler angles in degrees, applied about the x, then y, then z axis
    /// (R = Rz * Ry * Rx).
    glm::dvec3 euler_degrees{0.0};
    /// Rotation by `angle_degrees` about `axis` (any non-zero length), after Euler.
    glm::dvec3 axis{0.0, 1.0, 0.0};
    double angle_degrees = 0.0;
    glm::dvec3 scale{1.0}; ///< per-axis, non-zero (negative mirrors)

    glm::dmat4 worldFromObject() const;
};

/// Transforms positions by `worldFromObject` (affine, w = 1) and normals by the inverse
/// transpose of its upper 3x3, renormalised. A mirroring transform (negative
/// determinant) also reverses every triangle's winding, so front faces stay
/// counter-clockwise. Throws ValidationError for a singular or projective matrix.
void apply_transform(Mesh& mesh, const glm::dmat4& worldFromObject);

/// Replaces the normals by area-weighted averages of the adjacent face normals
/// (the sum of the faces' cross products, normalised). A vertex used by no
/// non-degenerate triangle gets a zero normal.
void compute_smooth_normals(Mesh& mesh);

} // namespace clshade
