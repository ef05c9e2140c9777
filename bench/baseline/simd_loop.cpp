// simd_loop.cpp - see simd_loop.hpp.
#include "simd_loop.hpp"

#include <array>
#include <cmath>
#include <utility>
#include <cstddef>
#include <vector>

#include <clshade/aligned.hpp>

#ifndef SIMD_LOOP_FLAGS
#define SIMD_LOOP_FLAGS "(unknown)"
#endif

namespace clshade::bench::simd_loop {

const char* flags() { return SIMD_LOOP_FLAGS; }

namespace {

// One light over one row. NB = the number of bits of the shininess s, a compile-time
// constant so that GCC unrolls the repeated squaring and vectorises the row loop (with
// a run-time trip count it vectorises nothing: "number of iterations cannot be
// computed"); the bits of s themselves stay run-time values (uniform selects).
using RowLight = void (*)(std::size_t, const float*, const float*, const float*, const float*, const float*,
                          const float*, const float*, const float*, const float*, const float*, float, float,
                          float, float, float, float, unsigned, float*, float*, float*, float*, float*, float*);

template <int NB>
void row_light_n(std::size_t W, const float* __restrict Px, const float* __restrict Py, const float* __restrict Pz,
                 const float* __restrict ux, const float* __restrict uy, const float* __restrict uz,
                 const float* __restrict vx, const float* __restrict vy, const float* __restrict vz,
                 const float* __restrict ndv, float Sx, float Sy, float Sz, float cr, float cg, float cb,
                 unsigned s, float* __restrict dr, float* __restrict dg, float* __restrict db,
                 float* __restrict sr, float* __restrict sg, float* __restrict sb) {
#pragma omp simd
    for (std::size_t x = 0; x < W; ++x) {
        const float Lx = Sx - Px[x], Ly = Sy - Py[x], Lz = Sz - Pz[x];
        const float rd = 1.0f / std::sqrt(Lx * Lx + Ly * Ly + Lz * Lz);
        const float ndl = (ux[x] * Lx + uy[x] * Ly + uz[x] * Lz) * rd;
        const float ldv = (vx[x] * Lx + vy[x] * Ly + vz[x] * Lz) * rd;
        const float rdv = 2.0f * ndl * ndv[x] - ldv;
        float b = rdv > 0.0f ? rdv : 0.0f, p = 1.0f;
        for (int k = 0; k < NB; ++k) { // integer power by repeated squaring
            if ((s >> k) & 1u) p *= b;
            b *= b;
        }
        const float att = ndl > 0.0f ? rd * rd : 0.0f;
        const float d = att * ndl, sp = att * p;
        dr[x] += cr * d, dg[x] += cg * d, db[x] += cb * d;
        sr[x] += cr * sp, sg[x] += cg * sp, sb[x] += cb * sp;
    }
}

// The same loop for a shininess that is not a small integer: std::pow, which GCC
// vectorises under -ffast-math with glibc's libmvec (_ZGVeN16vv_powf).
void row_light_pow(std::size_t W, const float* __restrict Px, const float* __restrict Py, const float* __restrict Pz,
                   const float* __restrict ux, const float* __restrict uy, const float* __restrict uz,
                   const float* __restrict vx, const float* __restrict vy, const float* __restrict vz,
                   const float* __restrict ndv, float Sx, float Sy, float Sz, float cr, float cg, float cb,
                   float s, float* __restrict dr, float* __restrict dg, float* __restrict db,
                   float* __restrict sr, float* __restrict sg, float* __restrict sb) {
#pragma omp simd
    for (std::size_t x = 0; x < W; ++x) {
        const float Lx = Sx - Px[x], Ly = Sy - Py[x], Lz = Sz - Pz[x];
        const float rd = 1.0f / std::sqrt(Lx * Lx + Ly * Ly + Lz * Lz);
        const float ndl = (ux[x] * Lx + uy[x] * Ly + uz[x] * Lz) * rd;
        const float ldv = (vx[x] * Lx + vy[x] * Ly + vz[x] * Lz) * rd;
        const float rdv = 2.0f * ndl * ndv[x] - ldv;
        const float p = rdv > 0.0f ? std::pow(rdv, s) : 0.0f;
        const float att = ndl > 0.0f ? rd * rd : 0.0f;
        const float d = att * ndl, sp = att * p;
        dr[x] += cr * d, dg[x] += cg * d, db[x] += cb * d;
        sr[x] += cr * sp, sg[x] += cg * sp, sb[x] += cb * sp;
    }
}

template <std::size_t... I>
constexpr std::array<RowLight, sizeof...(I)> row_light_table(std::index_sequence<I...>) {
    return {&row_light_n<int(I)>...};
}

constexpr auto kRowLight = row_light_table(std::make_index_sequence<8>{});

int bit_count(unsigned s) {
    int n = 0;
    for (; s; s >>= 1) ++n;
    return n;
}

} // namespace


void shade(const GBuffer& g, const Scene& scene, float* out) {
    std::vector<float> lx, ly, lz, lr, lg, lb;
    for (const Light& l : scene.lights)
        if (l.type == LightType::Point) {
            lx.push_back(float(l.position.x)), ly.push_back(float(l.position.y)), lz.push_back(float(l.position.z));
            lr.push_back(float(l.color.x)), lg.push_back(float(l.color.y)), lb.push_back(float(l.color.z));
        }
    const Material& m = scene.materials.at(0);
    const dvec3 amb = scene.total_ambient();
    const float ar = float(m.ka.x * amb.x), ag = float(m.ka.y * amb.y), ab = float(m.ka.z * amb.z);
    const float kdr = float(m.kd.x), kdg = float(m.kd.y), kdb = float(m.kd.z);
    const float ksr = float(m.ks.x), ksg = float(m.ks.y), ksb = float(m.ks.z);
    const float bgr = float(scene.background.x), bgg = float(scene.background.y), bgb = float(scene.background.z);
    const float ex = float(scene.eye.x), ey = float(scene.eye.y), ez = float(scene.eye.z);
    // An integer shininess up to 64 by repeated squaring (the rule clshade's own
    // specialisation uses), any other with std::pow.
    const bool int_pow = m.shininess >= 0 && m.shininess <= 64 && m.shininess == std::floor(m.shininess);
    const unsigned s = int_pow ? unsigned(m.shininess) : 0u;
    const float s_pow = float(m.shininess);
    const RowLight row_light = kRowLight[std::size_t(bit_count(s))];
    const int W = g.width, H = g.height, nl = int(lx.size());
    const float *px = g.px.data(), *py = g.py.data(), *pz = g.pz.data();
    const float *nx = g.nx.data(), *ny = g.ny.data(), *nz = g.nz.data();

#pragma omp parallel
    {
        AlignedVector<float> row(std::size_t(W) * 13);
        float* __restrict ux = row.data();
        float* __restrict uy = ux + W;
        float* __restrict uz = uy + W;
        float* __restrict vx = uz + W;
        float* __restrict vy = vx + W;
        float* __restrict vz = vy + W;
        float* __restrict ndv = vz + W;
        float* __restrict dr = ndv + W;
        float* __restrict dg = dr + W;
        float* __restrict db = dg + W;
        float* __restrict sr = db + W;
        float* __restrict sg = sr + W;
        float* __restrict sb = sg + W;
#pragma omp for schedule(static)
        for (int y = 0; y < H; ++y) {
            const std::size_t o = std::size_t(y) * std::size_t(W);
            const float *Px = px + o, *Py = py + o, *Pz = pz + o;
#pragma omp simd
            for (int x = 0; x < W; ++x) {
                const float n2 = nx[o + x] * nx[o + x] + ny[o + x] * ny[o + x] + nz[o + x] * nz[o + x];
                const float rn = n2 > 0.0f ? 1.0f / std::sqrt(n2) : 0.0f;
                ux[x] = nx[o + x] * rn, uy[x] = ny[o + x] * rn, uz[x] = nz[o + x] * rn;
                const float wx = ex - Px[x], wy = ey - Py[x], wz = ez - Pz[x];
                const float rv = 1.0f / std::sqrt(wx * wx + wy * wy + wz * wz);
                vx[x] = wx * rv, vy[x] = wy * rv, vz[x] = wz * rv;
                ndv[x] = ux[x] * vx[x] + uy[x] * vy[x] + uz[x] * vz[x];
                dr[x] = dg[x] = db[x] = sr[x] = sg[x] = sb[x] = 0.0f;
            }
            for (int j = 0; j < nl; ++j) {
                const std::size_t k = std::size_t(j);
                if (int_pow)
                    row_light(std::size_t(W), Px, Py, Pz, ux, uy, uz, vx, vy, vz, ndv, lx[k], ly[k], lz[k], lr[k],
                              lg[k], lb[k], s, dr, dg, db, sr, sg, sb);
                else
                    row_light_pow(std::size_t(W), Px, Py, Pz, ux, uy, uz, vx, vy, vz, ndv, lx[k], ly[k], lz[k],
                                  lr[k], lg[k], lb[k], s_pow, dr, dg, db, sr, sg, sb);
            }
            float* __restrict rgb = out + 3 * o;
#pragma omp simd
            for (int x = 0; x < W; ++x) {
                const bool lit = ux[x] != 0.0f || uy[x] != 0.0f || uz[x] != 0.0f;
                rgb[3 * x] = lit ? ar + kdr * dr[x] + ksr * sr[x] : bgr;
                rgb[3 * x + 1] = lit ? ag + kdg * dg[x] + ksg * sg[x] : bgg;
                rgb[3 * x + 2] = lit ? ab + kdb * db[x] + ksb * sb[x] : bgb;
            }
        }
    }
}

} // namespace clshade::bench::simd_loop
