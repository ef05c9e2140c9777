// clshade/reference.hpp - the scalar reference: docs/model.md written out in C++.
//
// This is the definition the kernels are held to. It favours clarity over speed;
// instantiate it with double to judge a device, with float to see float's own error.
// Its functions mirror the kernel's one for one (kernels/lights.cl, illumination.cl):
// attenuation, spot_factor, emitter_factor, add_light (one light's terms),
// add_positional, light_sums, fog_factor, compose. The area-light samples (the grid
// they are shaded at, the per-point points their visibility is tested towards) are
// area_samples.hpp, which the record packer and the shadow caster use too. Visibility (shadow_offset,
// ray_hits_triangle, visible) is exact ray casting in double against every occluder
// triangle: brute force, the definition the engine's shadow modes are measured against.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <clshade/area_samples.hpp>
#include <clshade/direction.hpp>
#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
#include <clshade/output.hpp>
#include <clshade/scene.hpp>

namespace clshade {
namespace reference {

template <class T>
using vec3 = glm::vec<3, T, glm::defaultp>;

template <class T>
T smoothstep(T e0, T e1, T x) {
    if (e1 <= e0) return x > e0 ? T(1) : T(0); // hard edge (theta_i = theta_o)
    T t = std::clamp((x - e0) / (e1 - e0), T(0), T(1));
    return t * t * (T(3) - T(2) * t);
}

/// |v| without overflow or underflow in its squares (hypot-style: scaled by the largest
/// |component| outside the range where the plain formula is exact enough; the plain
/// formula, and so its bits, inside it).
template <class T>
T safe_length(const vec3<T>& v) {
    const T m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    const T hi = std::sqrt(std::numeric_limits<T>::max()) / T(4), lo = std::sqrt(std::numeric_limits<T>::min()) * T(4);
    if (m > lo && m < hi) return glm::length(v);
    if (!(m > T(0)) || !std::isfinite(m)) return glm::length(v);
    return m * glm::length(v / m);
}

/// v / |v| for a non-zero v of any magnitude: glm::normalize where its squares are
/// exact enough (so its bits), else v scaled by its largest |component| first (a normal
/// of 1e300 or 1e-320 would overflow or underflow in them).
template <class T>
vec3<T> safe_normalize(const vec3<T>& v) {
    const T m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    const T hi = std::sqrt(std::numeric_limits<T>::max()) / T(4), lo = std::sqrt(std::numeric_limits<T>::min()) * T(4);
    if ((m > lo && m < hi) || !(m > T(0)) || !std::isfinite(m)) return glm::normalize(v);
    return glm::normalize(v / m);
}

/// max(x, 0)^s with x^0 = 1 for every x >= 0 (docs/model.md).
template <class T>
T pow_clamped(T x, T s) {
    if (s == T(0)) return T(1);
    return std::pow(std::max(x, T(0)), s);
}

/// att(d) = window(d) / (kc + kl de + kq de^2), de = max(d, r) (kernel: cls_attenuation).
template <class T>
T attenuation(const Light& light, T d) {
    T de = std::max(d, T(light.radius));
    T denom = T(light.attenuation.kc) + T(light.attenuation.kl) * de +
              T(light.attenuation.kq) * de * de;
    T window = T(1);
    if (light.range) {
        T q = d / T(*light.range);
        T w = std::clamp(T(1) - q * q * q * q, T(0), T(1));
        window = w * w;
    }
    return window / denom;
}

/// The spot factor (kernel: cls_spot_factor): max(c,0)^e * smoothstep(cos theta_o,
/// cos theta_i, c), c = -L . normalize(D); theta_i = theta_o is a hard edge, 1 where
/// c > cos theta_o (the boundary itself outside).
template <class T>
T spot_factor(const Light& light, const vec3<T>& L) {
    const vec3<T> axis(unit_direction(light.direction));
    const SpotCone sc = spot_cone(light);
    const T cos_o = T(sc.cos_outer), cos_i = T(sc.cos_inner);
    const T c = -glm::dot(L, axis);
    const T cone = sc.hard ? (c > cos_o ? T(1) : T(0)) : smoothstep(cos_o, cos_i, c);
    return pow_clamped(c, T(light.exponent)) * cone;
}

/// The Lambertian emitter factor of an area-light sample (kernel: cls_emitter_factor):
/// max(m . (-L), 0), m the emitter normal (area_emitter_normal).
template <class T>
T emitter_factor(const vec3<T>& m, const vec3<T>& L) {
    return std::max(glm::dot(m, -L), T(0));
}

/// The self-intersection offset of docs/model.md section 7: hits closer to P than
/// delta = 1e-4 (1 + max |P_i|) along a shadow ray are ignored.
inline double shadow_offset(const glm::dvec3& P) {
    return 1e-4 * (1.0 + std::max({std::abs(P.x), std::abs(P.y), std::abs(P.z)}));
}
/// With a scene's shadow_bias b > 0 (section 7): delta = b, and the ray starts at
/// P + b n (n the unit normal, where it is known and finite), off a proxy that only
/// approximates the surface; b = 0: shadow_offset(P) from P itself.
inline glm::dvec3 shadow_origin(const glm::dvec3& P, const glm::dvec3& n, double bias) {
    if (!(bias > 0)) return P;
    const double len = glm::length(n);
    if (!(len > 0) || !std::isfinite(len)) return P;
    return P + (bias / len) * n;
}

/// Whether the ray O + t D (D unit) meets triangle (a, b, c) at some t in (tmin, tmax):
/// Moller-Trumbore in double, two-sided, edges and corners included.
inline bool ray_hits_triangle(const glm::dvec3& O, const glm::dvec3& D, double tmin, double tmax,
                              const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
    const glm::dvec3 e1 = b - a, e2 = c - a;
    const glm::dvec3 p = glm::cross(D, e2);
    const double det = glm::dot(e1, p);
    if (det == 0.0) return false; // the ray lies in the triangle's plane, or a degenerate triangle
    const double inv = 1.0 / det;
    const glm::dvec3 s = O - a;
    const double u = glm::dot(s, p) * inv;
    if (!(u >= 0.0 && u <= 1.0)) return false;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(D, q) * inv;
    if (!(v >= 0.0 && u + v <= 1.0)) return false;
    const double t = glm::dot(e2, q) * inv;
    return t > tmin && t < tmax;
}

/// A bounding sphere per occluder mesh: rays that pass outside one skip its triangles
/// (a conservative test, so visibility stays exact). Optional: shade_image uses them.
struct OccluderBounds {
    std::vector<glm::dvec3> centre;
    std::vector<double> radius;
};
inline OccluderBounds occluder_bounds(const Scene& scene) {
    OccluderBounds b;
    for (const Mesh& m : scene.occluders) {
        glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
        for (const glm::vec3& p : m.positions) {
            lo = glm::min(lo, glm::dvec3(p));
            hi = glm::max(hi, glm::dvec3(p));
        }
        const glm::dvec3 c = m.positions.empty() ? glm::dvec3(0.0) : 0.5 * (lo + hi);
        double r = 0;
        for (const glm::vec3& p : m.positions) r = std::max(r, glm::length(glm::dvec3(p) - c));
        b.centre.push_back(c);
        b.radius.push_back(r * (1 + 1e-9) + 1e-300);
    }
    return b;
}

/// Visibility from P along the unit direction D up to distance `dist` (the light's
/// distance; +Inf for a directional light): 1 where the ray (delta, dist) meets no
/// occluder triangle, else 0 (docs/model.md section 7; delta is the scene's shadow_bias
/// where set, and P then its shadow_origin). Exact, in double, brute force
/// (with `bounds`, meshes whose bounding sphere the ray misses are skipped).
inline double visible(const Scene& scene, const glm::dvec3& P, const glm::dvec3& D, double dist,
                      const OccluderBounds* bounds = nullptr) {
    const double delta = scene.shadow_bias > 0 ? scene.shadow_bias : shadow_offset(P);
    if (!(dist > delta)) return 1.0; // nothing fits between P and the light
    for (std::size_t k = 0; k < scene.occluders.size(); ++k) {
        const Mesh& m = scene.occluders[k];
        if (bounds) { // the closest point of the ray's segment to the sphere's centre
            const glm::dvec3 oc = bounds->centre[k] - P;
            const double t = std::clamp(glm::dot(oc, D), 0.0, dist);
            if (glm::length(oc - t * D) > bounds->radius[k]) continue;
        }
        for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
            const glm::dvec3 a(m.positions[m.indices[t]]), b(m.positions[m.indices[t + 1]]),
                c(m.positions[m.indices[t + 2]]);
            if (ray_hits_triangle(P, D, delta, dist, a, b, c)) return 0.0;
        }
    }
    return 1.0;
}

/// The surface point (kernel: cls_surface, cls_make_surface): unit normal n, unit view
/// vector V (V = n where E = P), eye distance z, shininess s.
template <class T>
struct Surface {
    vec3<T> P, n, V;
    T z, shininess;
    const OccluderBounds* bounds = nullptr; ///< speeds up visible(); null: none
    /// The point's place, which picks its area samples' visibility points
    /// (area_visibility_point): pixel (x, y) of a G-buffer, (i, 0) for the i-th vertex
    /// or facet of a mesh.
    std::uint32_t x = 0, y = 0;
};

template <class T>
Surface<T> make_surface(const Scene& scene, const vec3<T>& P, const vec3<T>& N, T shininess) {
    Surface<T> s;
    s.P = P;
    s.n = safe_normalize(N);
    const vec3<T> toEye = vec3<T>(scene.eye) - P;
    s.z = safe_length(toEye); // an eye at 1e308: |E - P|^2 would overflow
    s.V = s.z > T(0) ? toEye / s.z : s.n; // E = P: take V = n
    s.shininess = shininess;
    return s;
}

/// The light sums (kernel: cls_sums): sum_j w_j I_j max(n.L_j, 0) and sum_j w_j I_j spec_j.
template <class T>
struct Sums {
    vec3<T> diffuse{T(0)}, specular{T(0)};
};

/// One light's terms (kernel: cls_add_light): adds w I max(n.L, 0) and w I spec for a
/// unit direction L (towards the light), weight w = att * spot * emitter and colour I.
template <class T>
void add_light(const Scene& scene, const Surface<T>& s, const vec3<T>& L, T w, const vec3<T>& color,
               Sums<T>& acc) {
    const T ndotl = glm::dot(s.n, L);
    if (ndotl <= T(0)) return; // a back-facing light adds nothing, whatever s is
    T specular = T(0);
    if (scene.specular == SpecularModel::Phong) {
        const vec3<T> R = T(2) * ndotl * s.n - L;
        specular = pow_clamped(glm::dot(R, s.V), s.shininess);
    } else {
        const vec3<T> h = L + s.V;
        const T len = glm::length(h);
        if (len > T(0)) specular = pow_clamped(glm::dot(s.n, h / len), s.shininess); // L + V = 0: none
    }
    acc.diffuse += w * color * ndotl;
    acc.specular += w * color * specular;
}

/// A point light, spot or area sample at S (kernel: cls_add_positional): its direction,
/// attenuation and factor (spot, emitter; 1 for a point light), visibility where
/// `shadowed` (kernel: cls_shadow_visibility), then its terms. The light on the point
/// (d = 0) adds nothing; nor does a hidden one. Visibility is tested towards S, or
/// towards *vis_at where given (an area sample's jittered point).
template <class T, class Factor>
void add_positional(const Scene& scene, const Surface<T>& s, const Light& light, const vec3<T>& S,
                    const vec3<T>& color, Factor&& factor, bool shadowed, Sums<T>& acc,
                    const glm::dvec3* vis_at = nullptr) {
    const vec3<T> D = S - s.P;
    const T d = safe_length(D);
    if (d == T(0)) return;
    const vec3<T> L = D / d;
    const T w = attenuation(light, d) * factor(L);
    if (!(w > T(0))) return;
    if (shadowed) {
        const glm::dvec3 Pd = shadow_origin(glm::dvec3(s.P), glm::dvec3(s.n), scene.shadow_bias);
        const glm::dvec3 Dd = (vis_at ? *vis_at : glm::dvec3(S)) - Pd;
        const double dd = glm::length(Dd);
        if (visible(scene, Pd, Dd / dd, dd, s.bounds) == 0.0) return;
    }
    add_light(scene, s, L, w, color, acc);
}

/// One light's terms (ambient light: none; it is in compose), hidden where `shadowed`
/// and an occluder lies between the point and the light (or an area sample's visibility
/// point). `index`: the light's place in the scene (its area samples' pattern).
template <class T>
void add_scene_light(const Scene& scene, const Surface<T>& s, const Light& light, std::size_t index, bool shadowed,
                     Sums<T>& acc) {
    auto one = [](const vec3<T>&) { return T(1); };
    const vec3<T> color(light.color);
    switch (light.type) {
    case LightType::Ambient: break; // counted once, in compose
    case LightType::Directional: {
        const glm::dvec3 toward = -unit_direction(light.direction);
        if (shadowed && visible(scene, shadow_origin(glm::dvec3(s.P), glm::dvec3(s.n), scene.shadow_bias), toward,
                                std::numeric_limits<double>::infinity(), s.bounds) == 0.0)
            break;
        add_light(scene, s, vec3<T>(toward), T(1), color, acc);
        break;
    }
    case LightType::Point:
        add_positional(scene, s, light, vec3<T>(light.position), color, one, shadowed, acc);
        break;
    case LightType::Spot:
        add_positional(scene, s, light, vec3<T>(light.position), color,
                       [&](const vec3<T>& L) { return spot_factor(light, L); }, shadowed, acc);
        break;
    case LightType::Area: {
        const vec3<T> m = area_emitter_normal<T>(light);
        const vec3<T> sample_color = area_sample_color<T>(light);
        for_each_area_sample<T>(light, [&](const vec3<T>& S, int a, int b) {
            const glm::dvec3 at = area_visibility_point(area_sample_cell(light, std::uint32_t(index), a, b), s.x, s.y);
            add_positional(scene, s, light, S, sample_color,
                           [&](const vec3<T>& L) { return emitter_factor(m, L); }, shadowed, acc, &at);
        });
        break;
    }
    }
}

/// Every light's terms (kernel: cls_light_sums); ambient light is in compose.
template <class T>
Sums<T> light_sums(const Scene& scene, const Surface<T>& s) {
    Sums<T> acc;
    for (std::size_t i = 0; i < scene.lights.size(); ++i)
        add_scene_light(scene, s, scene.lights[i], i, scene.shadowed(i), acc);
    return acc;
}

/// The fog blend factor f(z) in [0, 1] (kernel: cls_fog_factor); 1 without fog.
template <class T>
T fog_factor(const Fog& fog, T z) {
    switch (fog.mode) {
    case FogMode::Linear:
        if (fog.end <= fog.start) return z < T(fog.end) ? T(1) : T(0); // start = end: a step
        // Halved (exact): end - start of -1e308 .. 1.7e308 would overflow.
        return std::clamp((T(0.5) * T(fog.end) - T(0.5) * z) / (T(0.5) * T(fog.end) - T(0.5) * T(fog.start)), T(0),
                          T(1));
    case FogMode::Exp: return std::exp(-T(fog.density) * z);
    case FogMode::Exp2: { const T x = T(fog.density) * z; return std::exp(-x * x); }
    case FogMode::None: break;
    }
    return T(1);
}

/// compose (kernel: cls_compose): I = ka Ia + kd * diffuse + ks * specular, then fog:
/// f I + (1 - f) far_colour. No saturation (saturate_to_float does it at the end).
template <class T>
vec3<T> compose(const Scene& scene, const Material& m, const Sums<T>& acc, const Surface<T>& s) {
    const vec3<T> I = vec3<T>(m.ka) * vec3<T>(scene.total_ambient()) + vec3<T>(m.kd) * acc.diffuse +
                      vec3<T>(m.ks) * acc.specular;
    const Fog& fog = scene.fog;
    if (fog.mode == FogMode::None) return I;
    const T f = fog_factor(fog, s.z);
    return f * I + (T(1) - f) * vec3<T>(fog.color);
}

/// The lit colour I at one surface point, with fog; no saturation. (x, y): the point's
/// place (Surface::x, y).
template <class T>
vec3<T> shade_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N,
                    std::uint32_t material_index, const OccluderBounds* bounds = nullptr, std::uint32_t x = 0,
                    std::uint32_t y = 0) {
    const Material& m = scene.materials.at(material_index);
    Surface<T> s = make_surface(scene, P, N, T(m.shininess));
    s.bounds = bounds;
    s.x = x;
    s.y = y;
    return compose(scene, m, light_sums(scene, s), s);
}

/// docs/model.md's float output: a result beyond float range saturates to the largest float.
template <class T>
float saturate_to_float(T x) {
    const T big = T(std::numeric_limits<float>::max());
    if (!(x < big)) return std::numeric_limits<float>::max();
    return float(std::max(x, T(0)));
}

/// The material of pixel i (docs/model.md section 10): the indexed one, with kd and ks
/// from the G-buffer's colour passes where it has them, divided by the coverage c
/// (unpremultiplied), and ka = kd where the material follows kd.
inline Material pixel_material(const GBuffer& g, std::size_t i, const Scene& scene, double c = 1.0) {
    Material m = scene.materials.at(g.material_at(i));
    if (g.has_kd()) {
        m.kd = dvec3(double(g.kd_r[i]), double(g.kd_g[i]), double(g.kd_b[i])) / c;
        if (m.ka_follows_kd) m.ka = m.kd;
    }
    if (g.has_ks()) m.ks = dvec3(double(g.ks_r[i]), double(g.ks_g[i]), double(g.ks_b[i])) / c;
    return m;
}

/// The lit colour of pixel i (not background), unpremultiplied: with alpha, the colour
/// passes divided by c = min(alpha, 1) first; P as stored (docs/model.md section 9).
template <class T>
vec3<T> shade_gbuffer_point(const GBuffer& g, std::size_t i, const Scene& scene,
                            const OccluderBounds* bounds = nullptr) {
    const double c = double(g.coverage_at(i));
    const Material m = pixel_material(g, i, scene, c);
    const vec3<T> P(T(g.px[i]), T(g.py[i]), T(g.pz[i]));
    const vec3<T> N(T(g.nx[i]), T(g.ny[i]), T(g.nz[i]));
    Surface<T> s = make_surface(scene, P, N, T(m.shininess));
    s.bounds = bounds;
    s.x = std::uint32_t(i % std::size_t(g.width));
    s.y = std::uint32_t(i / std::size_t(g.width));
    return compose(scene, m, light_sums(scene, s), s);
}

/// Pixel i as the output holds it (docs/model.md section 9), not yet saturated: without
/// alpha the lit colour or the background; with alpha c I (background 0) when
/// premultiplied, c I + (1 - c) background when composited. `alpha_out`, if given,
/// receives the output alpha (c, 0 at background; 1 without alpha).
template <class T>
vec3<T> shade_gbuffer_pixel(const GBuffer& g, std::size_t i, const Scene& scene,
                            AlphaOutput mode = AlphaOutput::Premultiplied, T* alpha_out = nullptr,
                            const OccluderBounds* bounds = nullptr) {
    const vec3<T> bg(scene.background);
    const bool bgpix = g.is_background(i);
    if (!g.has_alpha()) {
        if (alpha_out) *alpha_out = T(1);
        return bgpix ? bg : shade_gbuffer_point<T>(g, i, scene, bounds);
    }
    const T c = bgpix ? T(0) : T(g.coverage_at(i));
    if (alpha_out) *alpha_out = c;
    const vec3<T> I = bgpix ? vec3<T>(T(0)) : shade_gbuffer_point<T>(g, i, scene, bounds);
    if (mode == AlphaOutput::Premultiplied) return c * I;
    return c * I + (T(1) - c) * bg;
}

/// Reference shading of a whole G-buffer (background pixels get the background; with
/// alpha, shade_gbuffer_pixel's output and Image::alpha when premultiplied). Runs in T
/// and rounds to float at the end. The windows are carried to the image.
template <class T>
Image shade_image(const GBuffer& g, const Scene& scene, AlphaOutput mode = AlphaOutput::Premultiplied) {
    Image out(g.width, g.height);
    out.origin_x = g.origin_x;
    out.origin_y = g.origin_y;
    out.display = g.display;
    const bool alpha = g.has_alpha() && mode == AlphaOutput::Premultiplied;
    if (alpha) out.alpha.assign(padded_pixels(g.pixel_count()), 0.0f);
    const std::size_t n = g.pixel_count();
    const OccluderBounds bounds = occluder_bounds(scene);
    for (std::size_t i = 0; i < n; ++i) {
        float* o = &out.rgb[3 * i];
        T a = T(1);
        const vec3<T> I = shade_gbuffer_pixel<T>(g, i, scene, mode, &a, &bounds);
        for (int c = 0; c < 3; ++c) o[c] = g.is_background(i) && !g.has_alpha() ? saturate_to_float(scene.background[c])
                                                                                  : saturate_to_float(I[c]);
        if (alpha) out.alpha[i] = float(a);
    }
    return out;
}

/// Split outputs at one point (docs/model.md "Split outputs"; kernel: aov.cl), before
/// fog and saturation: ka Ia, kd * diffuse sum, ks * specular sum, and per light asked
/// for kd * its diffuse + ks * its specular.
template <class T>
struct Split {
    vec3<T> ambient{T(0)}, diffuse{T(0)}, specular{T(0)};
    std::vector<vec3<T>> lights;
};

template <class T>
Split<T> split_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N, const Material& m,
                     const AovRequest& request, const OccluderBounds* bounds = nullptr, std::uint32_t x = 0,
                     std::uint32_t y = 0) {
    Surface<T> s = make_surface(scene, P, N, T(m.shininess));
    s.bounds = bounds;
    s.x = x;
    s.y = y;
    const Sums<T> all = light_sums(scene, s);
    Split<T> out;
    out.ambient = vec3<T>(m.ka) * vec3<T>(scene.total_ambient());
    out.diffuse = vec3<T>(m.kd) * all.diffuse;
    out.specular = vec3<T>(m.ks) * all.specular;
    for (std::size_t i : request.lights) {
        Sums<T> one;
        add_scene_light(scene, s, scene.lights.at(i), i, scene.shadowed(i), one);
        out.lights.push_back(vec3<T>(m.kd) * one.diffuse + vec3<T>(m.ks) * one.specular);
    }
    return out;
}

/// split_point with the scene's material `material_index`.
template <class T>
Split<T> split_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N, std::uint32_t material_index,
                     const AovRequest& request, const OccluderBounds* bounds = nullptr, std::uint32_t x = 0,
                     std::uint32_t y = 0) {
    return split_point<T>(scene, P, N, scene.materials.at(material_index), request, bounds, x, y);
}

/// Reference split outputs of a whole G-buffer, as Engine::shade returns them (names
/// from aov_layer_names; background pixels 0). With alpha the colours are unpremultiplied
/// as in shade_gbuffer_point and every layer premultiplied by the coverage c, as the
/// beauty is (whatever the AlphaOutput: layers are never composited). Runs in T,
/// rounds to float at the end. The windows are carried to the layers.
template <class T>
std::vector<Layer> shade_layers(const GBuffer& g, const Scene& scene, const AovRequest& request) {
    const std::vector<std::string> names = aov_layer_names(scene, request);
    std::vector<Layer> layers(names.size());
    for (std::size_t k = 0; k < names.size(); ++k) {
        layers[k].name = names[k];
        layers[k].image = Image(g.width, g.height);
        layers[k].image.origin_x = g.origin_x;
        layers[k].image.origin_y = g.origin_y;
        layers[k].image.display = g.display;
    }
    const std::size_t n = g.pixel_count();
    const OccluderBounds bounds = occluder_bounds(scene);
    for (std::size_t i = 0; i < n; ++i) {
        if (g.is_background(i)) continue;
        const double cov = double(g.coverage_at(i));
        const Material m = pixel_material(g, i, scene, cov);
        const vec3<T> P(T(g.px[i]), T(g.py[i]), T(g.pz[i]));
        const vec3<T> N(T(g.nx[i]), T(g.ny[i]), T(g.nz[i]));
        Split<T> sp = split_point<T>(scene, P, N, m, request, &bounds, std::uint32_t(i % std::size_t(g.width)),
                                     std::uint32_t(i / std::size_t(g.width)));
        if (g.has_alpha()) {
            sp.ambient *= T(cov);
            sp.diffuse *= T(cov);
            sp.specular *= T(cov);
            for (vec3<T>& l : sp.lights) l *= T(cov);
        }
        std::vector<vec3<T>> values;
        if (request.ambient) values.push_back(sp.ambient);
        if (request.diffuse) values.push_back(sp.diffuse);
        if (request.specular) values.push_back(sp.specular);
        values.insert(values.end(), sp.lights.begin(), sp.lights.end());
        for (std::size_t k = 0; k < values.size(); ++k)
            for (int c = 0; c < 3; ++c) layers[k].image.rgb[3 * i + std::size_t(c)] = saturate_to_float(values[k][c]);
    }
    return layers;
}

} // namespace reference
} // namespace clshade
