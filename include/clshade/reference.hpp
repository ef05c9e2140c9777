// clshade/reference.hpp - the scalar reference: docs/model.md written out in C++.
//
// This is the definition the kernels are held to. It favours clarity over speed;
// instantiate it with double to judge a device, with float to see float's own error.
// Its functions mirror the kernel's one for one (kernels/lights.cl, illumination.cl):
// attenuation, spot_factor, emitter_factor, add_light (one light's terms),
// add_positional, light_sums, fog_factor, compose. The area-light sample grid is
// area_samples.hpp, which the record packer uses too.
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

/// The surface point (kernel: cls_surface, cls_make_surface): unit normal n, unit view
/// vector V (V = n where E = P), eye distance z, shininess s.
template <class T>
struct Surface {
    vec3<T> P, n, V;
    T z, shininess;
};

template <class T>
Surface<T> make_surface(const Scene& scene, const vec3<T>& P, const vec3<T>& N, T shininess) {
    Surface<T> s;
    s.P = P;
    s.n = glm::normalize(N);
    const vec3<T> toEye = vec3<T>(scene.eye) - P;
    s.z = glm::length(toEye);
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
/// attenuation and factor (spot, emitter; 1 for a point light), then its terms. The
/// light on the point (d = 0) adds nothing.
template <class T, class Factor>
void add_positional(const Scene& scene, const Surface<T>& s, const Light& light, const vec3<T>& S,
                    const vec3<T>& color, Factor&& factor, Sums<T>& acc) {
    const vec3<T> D = S - s.P;
    const T d = glm::length(D);
    if (d == T(0)) return;
    const vec3<T> L = D / d;
    const T w = attenuation(light, d) * factor(L);
    if (w > T(0)) add_light(scene, s, L, w, color, acc);
}

/// One light's terms (ambient light: none; it is in compose).
template <class T>
void add_scene_light(const Scene& scene, const Surface<T>& s, const Light& light, Sums<T>& acc) {
    auto one = [](const vec3<T>&) { return T(1); };
    const vec3<T> color(light.color);
    switch (light.type) {
    case LightType::Ambient: break; // counted once, in compose
    case LightType::Directional:
        add_light(scene, s, -vec3<T>(unit_direction(light.direction)), T(1), color, acc);
        break;
    case LightType::Point: add_positional(scene, s, light, vec3<T>(light.position), color, one, acc); break;
    case LightType::Spot:
        add_positional(scene, s, light, vec3<T>(light.position), color,
                       [&](const vec3<T>& L) { return spot_factor(light, L); }, acc);
        break;
    case LightType::Area: {
        const vec3<T> m = area_emitter_normal<T>(light);
        const vec3<T> sample_color = area_sample_color<T>(light);
        for_each_area_sample<T>(light, [&](const vec3<T>& S) {
            add_positional(scene, s, light, S, sample_color,
                           [&](const vec3<T>& L) { return emitter_factor(m, L); }, acc);
        });
        break;
    }
    }
}

/// Every light's terms (kernel: cls_light_sums); ambient light is in compose.
template <class T>
Sums<T> light_sums(const Scene& scene, const Surface<T>& s) {
    Sums<T> acc;
    for (const Light& light : scene.lights) add_scene_light(scene, s, light, acc);
    return acc;
}

/// The fog blend factor f(z) in [0, 1] (kernel: cls_fog_factor); 1 without fog.
template <class T>
T fog_factor(const Fog& fog, T z) {
    switch (fog.mode) {
    case FogMode::Linear:
        if (fog.end <= fog.start) return z < T(fog.end) ? T(1) : T(0); // start = end: a step
        return std::clamp((T(fog.end) - z) / (T(fog.end) - T(fog.start)), T(0), T(1));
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

/// The lit colour I at one surface point, with fog; no saturation.
template <class T>
vec3<T> shade_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N,
                    std::uint32_t material_index) {
    const Material& m = scene.materials.at(material_index);
    const Surface<T> s = make_surface(scene, P, N, T(m.shininess));
    return compose(scene, m, light_sums(scene, s), s);
}

/// docs/model.md's float output: a result beyond float range saturates to the largest float.
template <class T>
float saturate_to_float(T x) {
    const T big = T(std::numeric_limits<float>::max());
    if (!(x < big)) return std::numeric_limits<float>::max();
    return float(std::max(x, T(0)));
}

/// Reference shading of a whole G-buffer (background pixels get the background).
/// Runs in T and rounds to float at the end.
template <class T>
Image shade_image(const GBuffer& g, const Scene& scene) {
    Image out(g.width, g.height);
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        float* o = &out.rgb[3 * i];
        if (g.is_background(i)) {
            for (int c = 0; c < 3; ++c) o[c] = float(scene.background[c]);
            continue;
        }
        vec3<T> P(T(g.px[i]), T(g.py[i]), T(g.pz[i]));
        vec3<T> N(T(g.nx[i]), T(g.ny[i]), T(g.nz[i]));
        vec3<T> I = shade_point<T>(scene, P, N, g.material_at(i));
        for (int c = 0; c < 3; ++c) o[c] = saturate_to_float(I[c]);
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
Split<T> split_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N, std::uint32_t material_index,
                     const AovRequest& request) {
    const Material& m = scene.materials.at(material_index);
    const Surface<T> s = make_surface(scene, P, N, T(m.shininess));
    const Sums<T> all = light_sums(scene, s);
    Split<T> out;
    out.ambient = vec3<T>(m.ka) * vec3<T>(scene.total_ambient());
    out.diffuse = vec3<T>(m.kd) * all.diffuse;
    out.specular = vec3<T>(m.ks) * all.specular;
    for (std::size_t i : request.lights) {
        Sums<T> one;
        add_scene_light(scene, s, scene.lights.at(i), one);
        out.lights.push_back(vec3<T>(m.kd) * one.diffuse + vec3<T>(m.ks) * one.specular);
    }
    return out;
}

/// Reference split outputs of a whole G-buffer, as Engine::shade returns them (names
/// from aov_layer_names; background pixels 0). Runs in T, rounds to float at the end.
template <class T>
std::vector<Layer> shade_layers(const GBuffer& g, const Scene& scene, const AovRequest& request) {
    const std::vector<std::string> names = aov_layer_names(scene, request);
    std::vector<Layer> layers(names.size());
    for (std::size_t k = 0; k < names.size(); ++k) {
        layers[k].name = names[k];
        layers[k].image = Image(g.width, g.height);
    }
    const std::size_t n = g.pixel_count();
    for (std::size_t i = 0; i < n; ++i) {
        if (g.is_background(i)) continue;
        const vec3<T> P(T(g.px[i]), T(g.py[i]), T(g.pz[i]));
        const vec3<T> N(T(g.nx[i]), T(g.ny[i]), T(g.nz[i]));
        const Split<T> sp = split_point<T>(scene, P, N, g.material_at(i), request);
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
