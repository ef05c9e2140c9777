// The engine's vertex and facet shading: a mesh's points as a one-row frame.
#include <clshade/engine.hpp>
#include <clshade/error.hpp>

#include <vector>

#include "engine/engine_impl.hpp"

namespace clshade {

namespace {

/// A one-row G-buffer of n points (vertices), with a material plane.
GBuffer points_gbuffer(std::size_t n) { return GBuffer(int(n), n > 0 ? 1 : 0, true, false); }

} // namespace

std::vector<float> Engine::shade_vertices(const Mesh& mesh, const Scene& scene, const ShadeOptions& options,
                                          ShadeStats* stats) {
    Impl& im = impl();
    validate(scene);
    const std::size_t n = mesh.positions.size();
    if (mesh.normals.size() != n)
        throw ValidationError("mesh.normals", std::to_string(mesh.normals.size()) + " normals for " +
                                                  std::to_string(n) + " positions");
    GBuffer g = points_gbuffer(n);
    for (std::size_t i = 0; i < n; ++i) {
        g.px[i] = mesh.positions[i].x; g.py[i] = mesh.positions[i].y; g.pz[i] = mesh.positions[i].z;
        g.nx[i] = mesh.normals[i].x; g.ny[i] = mesh.normals[i].y; g.nz[i] = mesh.normals[i].z;
        g.material[i] = mesh.material;
    }
    // With per-triangle materials, a vertex takes the material of its first triangle.
    if (!mesh.triangle_material.empty()) {
        std::vector<bool> set(n, false);
        for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t v = mesh.indices[3 * t + std::size_t(c)];
                if (v < n && !set[v]) { g.material[v] = mesh.triangle_material[t]; set[v] = true; }
            }
    }
    ShadeOptions o = options;
    o.precision = point_precision(options.precision);
    o.aovs = {};
    std::vector<float> out;
    const ShadeStats st = im.locked("vertex shading", o.precision, [&](ShadeStats& s) {
        if (n == 0) return;
        out.resize(3 * padded_pixels(n));
        detail::FrameInputs in = im.dispatcher.inputs_of(g, scene, o.precision);
        in.allow_cull = false;
        if (im.dispatcher.run(in, scene, o, out.data(), out.size(), s) > 0 && !o.mask_invalid)
            throw detail::first_invalid_error(detail::frame_of(g));
        out.resize(3 * n);
    });
    if (stats) *stats = st;
    return out;
}

std::vector<float> Engine::shade_facets(const Mesh& mesh, const Scene& scene, const ShadeOptions& options,
                                        ShadeStats* stats) {
    Impl& im = impl();
    validate(scene);
    const std::size_t nv = mesh.positions.size(), nt = mesh.triangle_count();
    for (std::uint32_t i : mesh.indices)
        if (i >= nv)
            throw ValidationError("mesh.indices", "vertex index " + std::to_string(i) + " out of range (" +
                                                      std::to_string(nv) + " vertices)");
    ShadeOptions o = options;
    o.precision = point_precision(options.precision);
    o.aovs = {};
    std::vector<float> out;
    const ShadeStats st = im.locked("facet shading", o.precision, [&](ShadeStats& s) {
        if (nt == 0) return;
        out.resize(3 * padded_pixels(nt));
        const detail::FrameInputs in = im.dispatcher.facet_inputs(mesh, scene, o, s);
        if (im.dispatcher.run(in, scene, o, out.data(), out.size(), s) > 0 && !o.mask_invalid)
            throw detail::first_invalid_error(detail::frame_of(im.dispatcher.read_facets(in)));
        out.resize(3 * nt);
    });
    if (stats) *stats = st;
    return out;
}

} // namespace clshade
