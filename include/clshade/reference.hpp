// clshade/reference.hpp - the scalar reference: docs/model.md written out in C++.
//
// This is the definition the kernels are held to. It favours clarity over speed;
// instantiate it with double to judge a device, with float to see float's own error.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <clshade/gbuffer.hpp>
#include <clshade/image.hpp>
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

/// att(d) = window(d) / (kc + kl de + kq de^2), de = max(d, r).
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

/// Diffuse and specular weights of one light direction L (unit, towards the light).
template <class T>
void brdf_weights(const Scene& scene, const vec3<T>& n, const vec3<T>& V, const vec3<T>& L,
                  T shininess, T& diffuse, T& specular) {
    T ndotl = glm::dot(n, L);
    diffuse = std::max(ndotl, T(0));
    specular = T(0);
    if (ndotl <= T(0)) return; // a back-facing light adds nothing, whatever s is
    if (scene.specular == SpecularModel::Phong) {
        vec3<T> R = T(2) * ndotl * n - L;
        specular = pow_clamped(glm::dot(R, V), shininess);
    } else {
        vec3<T> h = L + V;
        T len = glm::length(h);
        if (len == T(0)) return; // L + V = 0: no specular
        specular = pow_clamped(glm::dot(n, h / len), shininess);
    }
}

/// The lit colour I at one surface point, with fog; no saturation.
template <class T>
vec3<T> shade_point(const Scene& scene, const vec3<T>& P, const vec3<T>& N,
                    std::uint32_t material_index) {
    const Material& m = scene.materials.at(material_index);
    const vec3<T> ka(m.ka), kd(m.kd), ks(m.ks);
    const T s = T(m.shininess);
    const vec3<T> E(scene.eye);
    const vec3<T> n = glm::normalize(N);
    const vec3<T> toEye = E - P;
    const T z = glm::length(toEye);
    const vec3<T> V = z > T(0) ? toEye / z : n; // E = P: take V = n

    vec3<T> I = ka * vec3<T>(scene.total_ambient());
    auto add = [&](const vec3<T>& L, T weight, const vec3<T>& color) {
        T diffuse, specular;
        brdf_weights(scene, n, V, L, s, diffuse, specular);
        I += weight * color * (kd * diffuse + ks * specular);
    };
    auto add_positional = [&](const Light& light, const vec3<T>& S, const vec3<T>& color,
                              auto&& extra_factor) {
        vec3<T> D = S - P;
        T d = glm::length(D);
        if (d == T(0)) return; // the light sits on the point: adds nothing
        vec3<T> L = D / d;
        T w = attenuation(light, d) * extra_factor(L);
        if (w > T(0)) add(L, w, color);
    };

    for (const Light& light : scene.lights) {
        const vec3<T> color(light.color);
        switch (light.type) {
        case LightType::Ambient: break; // counted once, in total_ambient()
        case LightType::Directional:
            add(-glm::normalize(vec3<T>(light.direction)), T(1), color);
            break;
        case LightType::Point:
            add_positional(light, vec3<T>(light.position), color, [](const vec3<T>&) { return T(1); });
            break;
        case LightType::Spot: {
            const vec3<T> axis = glm::normalize(vec3<T>(light.direction));
            const T pi = T(3.14159265358979323846);
            const T cos_o = std::cos(T(light.outer_angle) * pi / T(180));
            const T cos_i = std::cos(T(light.inner_angle) * pi / T(180));
            const T e = T(light.exponent);
            add_positional(light, vec3<T>(light.position), color, [&](const vec3<T>& L) {
                T c = -glm::dot(L, axis);
                T cone = light.inner_angle >= light.outer_angle ? (c > cos_o ? T(1) : T(0))
                                                               : smoothstep(cos_o, cos_i, c);
                return pow_clamped(c, e) * cone;
            });
            break;
        }
        case LightType::Area: {
            const vec3<T> U(light.u), W(light.v), C(light.position);
            const vec3<T> mnorm = glm::normalize(glm::cross(U, W));
            const int k = light.samples;
            const vec3<T> sample_color = color / T(k * k);
            for (int a = 0; a < k; ++a)
                for (int b = 0; b < k; ++b) {
                    T fu = (T(a) + T(0.5)) / T(k) - T(0.5);
                    T fw = (T(b) + T(0.5)) / T(k) - T(0.5);
                    vec3<T> S = C + fu * U + fw * W;
                    add_positional(light, S, sample_color, [&](const vec3<T>& L) {
                        return std::max(glm::dot(mnorm, -L), T(0)); // Lambertian emitter
                    });
                }
            break;
        }
        }
    }

    const Fog& fog = scene.fog;
    if (fog.mode != FogMode::None) {
        T f = T(1);
        switch (fog.mode) {
        case FogMode::Linear:
            if (fog.end <= fog.start) f = z < T(fog.end) ? T(1) : T(0);
            else f = std::clamp((T(fog.end) - z) / (T(fog.end) - T(fog.start)), T(0), T(1));
            break;
        case FogMode::Exp: f = std::exp(-T(fog.density) * z); break;
        case FogMode::Exp2: { T x = T(fog.density) * z; f = std::exp(-x * x); break; }
        case FogMode::None: break;
        }
        I = f * I + (T(1) - f) * vec3<T>(fog.color);
    }
    return I;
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

} // namespace reference
} // namespace clshade
