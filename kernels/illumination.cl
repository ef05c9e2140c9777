/* illumination.cl - Phong's multi-light sum at VW surface points at once (docs/model.md):
 *   I = ka Ia + kd * sum_j w_j I_j max(n.L_j, 0) + ks * sum_j w_j I_j spec_j,
 * w_j = att_j * spot_j. kd and ks are per pixel and the same for every light, so the
 * light loop accumulates two RGB sums and the material is applied once at the end. */
#ifndef CLSHADE_ILLUMINATION_CL
#define CLSHADE_ILLUMINATION_CL

#include "lights.cl"

typedef struct {
    floatV dr, dg, db; /* sum of w I max(n.L, 0) */
    floatV sr, sg, sb; /* sum of w I spec */
} cls_sums;

/* Vectors whose largest |component| m lies in this range in every lit lane are
 * normalised directly: their squared length is then a normal float and components too
 * small to square exactly do not matter (below 2^-46 of the length). */
#define CLS_DIRECT_MIN 0x1p-40f
#define CLS_DIRECT_MAX 0x1p40f
CLS_INLINE int cls_direct(floatV m, intV lit) {
    return !ANY(lit & ~MASK(m >= CLS_DIRECT_MIN && m <= CLS_DIRECT_MAX));
}

/* Surface set-up: robust unit normal and view vector (any finite length, denormals
 * included: outside the direct range a power-of-two rescale comes first), and the eye
 * distance. nm = max(|nx|, |ny|, |nz|). Background lanes (lit = 0) carry whatever
 * their inputs give, NaN included: every result is selected by lit in the end. */
CLS_INLINE cls_surface cls_make_surface(floatV px, floatV py, floatV pz, floatV nx, floatV ny,
                                        floatV nz, floatV nm, intV lit, const cls_frame* f) {
    cls_surface s;
    s.lit = lit;
    s.px = px; s.py = py; s.pz = pz;
    if (!cls_direct(nm, lit)) {
        floatV sc = cls_rescale_for(nm);
        nx *= sc; ny *= sc; nz *= sc;
    }
    floatV inv_n = cls_rsqrt(fma(nx, nx, fma(ny, ny, nz * nz)));
    s.nx = nx * inv_n; s.ny = ny * inv_n; s.nz = nz * inv_n;

#if MATH_MODE == 2
    floatV vx = f->ex - px, vy = f->ey - py, vz = f->ez - pz;
#else
    floatV vx = (f->ex - px) + f->elx;
    floatV vy = (f->ey - py) + f->ely;
    floatV vz = (f->ez - pz) + f->elz;
#endif
    floatV m2 = max(fabs(vx), max(fabs(vy), fabs(vz)));
    if (cls_direct(m2, lit)) {
        floatV w2 = fma(vx, vx, fma(vy, vy, vz * vz));
        floatV inv_w = cls_rsqrt(w2);
        s.vx = vx * inv_w; s.vy = vy * inv_w; s.vz = vz * inv_w;
        s.z = w2 * inv_w;
    } else {
        floatV vsc = cls_rescale_for(m2);
        floatV wx = vx * vsc, wy = vy * vsc, wz = vz * vsc;
        floatV w2 = fma(wx, wx, fma(wy, wy, wz * wz));
        floatV inv_w = cls_rsqrt(w2);
        intV at_eye = MASK(m2 == 0.0f);                 /* E = P: take V = n */
        s.vx = select(wx * inv_w, s.nx, at_eye);
        s.vy = select(wy * inv_w, s.ny, at_eye);
        s.vz = select(wz * inv_w, s.nz, at_eye);
        s.z = select((w2 * inv_w) * cls_unscale(vsc), (floatV)0.0f, at_eye);
    }
    s.ndv = fma(s.nx, s.vx, fma(s.ny, s.vy, s.nz * s.vz));
    return s;
}

/* Adds one light of unit direction L and weight w (att * spot) to the sums. */
CLS_INLINE void cls_add_light(const cls_surface* s, floatV lx, floatV ly, floatV lz, floatV w,
                          float r, float g, float b, cls_sums* acc) {
    floatV ndl = fma(s->nx, lx, fma(s->ny, ly, s->nz * lz));
    /* w may be +Inf (a light at 1e-20): multiply only where the factor is positive. */
    intV front = MASK(ndl > 0.0f);
    floatV a = select((floatV)0.0f, w * ndl, front);
    acc->dr = fma(a, r, acc->dr);
    acc->dg = fma(a, g, acc->dg);
    acc->db = fma(a, b, acc->db);
#if HAS_SPECULAR
#if SPEC_BLINN
    floatV hx = lx + s->vx, hy = ly + s->vy, hz = lz + s->vz;
    floatV h2 = fma(hx, hx, fma(hy, hy, hz * hz));
    intV has_h = MASK(h2 > 1e-30f);                 /* L + V = 0: no specular */
    floatV inv_h = cls_rsqrt(max(h2, 1e-30f));
#if MATH_MODE == 0 && SPEC_INT == 0
    /* 1 - n.H = |n - H|^2 / 2: no cancellation near the highlight's peak. */
    floatV ex = s->nx - hx * inv_h, ey = s->ny - hy * inv_h, ez = s->nz - hz * inv_h;
    floatV t = 0.5f * fma(ex, ex, fma(ey, ey, ez * ez));
    floatV x = 1.0f - t;
#else
    floatV x = (ndl + s->ndv) * inv_h;
    floatV t = 1.0f - x;
#endif
    floatV sp = select((floatV)0.0f, cls_spec_pow(x, t, s->shininess), has_h);
#else
#if MATH_MODE == 0 && SPEC_INT == 0
    /* 1 - R.V = |R - V|^2 / 2, R = 2 (n.L) n - L: no cancellation at shininess 1e6. */
    floatV two_ndl = ndl + ndl;
    floatV ex = fma(two_ndl, s->nx, -lx) - s->vx;
    floatV ey = fma(two_ndl, s->ny, -ly) - s->vy;
    floatV ez = fma(two_ndl, s->nz, -lz) - s->vz;
    floatV t = 0.5f * fma(ex, ex, fma(ey, ey, ez * ez));
    floatV x = 1.0f - t;
#else
    floatV ldv = fma(lx, s->vx, fma(ly, s->vy, lz * s->vz));
    /* Also precise with an integer shininess <= 64: x^s of a rounded cosine is then off
     * by at most ~s ulp (relative 4e-6), within the mode's 1e-5. */
    floatV x = fma(ndl + ndl, s->ndv, -ldv);
    floatV t = 1.0f - x;
#endif
    floatV sp = cls_spec_pow(x, t, s->shininess);
#endif
    floatV bw = select((floatV)0.0f, w * sp, front & MASK(sp > 0.0f)); /* back-facing: nothing */
    acc->sr = fma(bw, r, acc->sr);
    acc->sg = fma(bw, g, acc->sg);
    acc->sb = fma(bw, b, acc->sb);
#endif
}

CLS_INLINE void cls_add_positional(const cls_surface* s, __global const cls_pos_light* l,
                               int kind, cls_sums* acc) {
    floatV lx, ly, lz;
    floatV w = cls_positional(l, s, &lx, &ly, &lz);
    if (kind == 1) {
        floatV c = cls_spot_factor(l, lx, ly, lz);
        w = select((floatV)0.0f, w * c, MASK(c > 0.0f));
    }
    if (kind == 2) {
        floatV c = cls_emitter_factor(l, lx, ly, lz);
        w = select((floatV)0.0f, w * c, MASK(c > 0.0f));
    }
    cls_add_light(s, lx, ly, lz, w, l->r, l->g, l->b, acc);
}

/* Fog blend factor f(z) (docs/model.md, section 8). */
CLS_INLINE floatV cls_fog_linear(floatV z, const cls_frame* f) {
    /* fog_b2 = 1/(end-start), 0 for start = end: a step at end. */
    floatV lin = clamp((f->fog_a - z) * f->fog_b2, 0.0f, 1.0f);
    floatV step = select((floatV)0.0f, (floatV)1.0f, MASK(z < f->fog_a));
    return f->fog_b2 > 0.0f ? lin : step;
}
CLS_INLINE floatV cls_fog_exp(floatV z, const cls_frame* f) { return cls_exp_neg(-f->fog_a * z); }
CLS_INLINE floatV cls_fog_exp2(floatV z, const cls_frame* f) {
    floatV x = f->fog_a * z;
    return cls_exp_neg(-(x * x));
}
CLS_INLINE floatV cls_fog_factor(floatV z, const cls_frame* f) {
#if FOG_MODE == 1
    return cls_fog_linear(z, f);
#elif FOG_MODE == 2
    return cls_fog_exp(z, f);
#elif FOG_MODE == 3
    return cls_fog_exp2(z, f);
#elif FOG_MODE < 0
    switch (f->fog_mode) {
    case 1: return cls_fog_linear(z, f);
    case 2: return cls_fog_exp(z, f);
    case 3: return cls_fog_exp2(z, f);
    default: return (floatV)1.0f;
    }
#else
    (void)z; (void)f;
    return (floatV)1.0f;
#endif
}

/* Light counts: compiled in when N_X >= 0, from the frame otherwise. */
#define COUNT_OF(N, runtime) ((N) >= 0 ? (N) : (int)(runtime))

/* The lighting sums of PIXVEC groups of VW surface points. Each light's chain of
 * dependent operations (rsqrt, log, exp) is long; shading independent groups in the
 * same iteration gives the out-of-order core work to overlap, and shares the light's
 * broadcast loads. tile_mask: the tile's point/spot light mask (CULL). */
CLS_INLINE void cls_light_sums(const cls_surface* s, cls_sums* acc, const cls_frame* f,
                               __global const cls_dir_light* dirs,
                               __global const cls_pos_light* points,
                               __global const cls_pos_light* spots,
                               __global const cls_pos_light* areas,
                               __global const uint* tile_mask) {
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        acc[h].dr = acc[h].dg = acc[h].db = (floatV)0.0f;
        acc[h].sr = acc[h].sg = acc[h].sb = (floatV)0.0f;
    }
#if N_DIR != 0
    for (int j = 0; j < COUNT_OF(N_DIR, f->n_dir); ++j) {
        __global const cls_dir_light* l = dirs + j;
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h)
            cls_add_light(s + h, (floatV)l->lx, (floatV)l->ly, (floatV)l->lz, (floatV)1.0f,
                          l->r, l->g, l->b, acc + h);
    }
#endif
#if CULL
    /* Point lights are bits [0, n_point), spots [n_point, n_point + n_spot). */
    const int np = COUNT_OF(N_POINT, f->n_point);
    for (uint wi = 0; wi < f->cull_words; ++wi) {
        uint word = tile_mask[wi];
        while (word != 0u) {
            int bit = 31 - (int)clz(word & (~word + 1u));
            word &= word - 1u;
            int j = (int)(wi * 32u) + bit;
            if (j < np) {
                #pragma unroll
                for (int h = 0; h < PIXVEC; ++h) cls_add_positional(s + h, points + j, 0, acc + h);
            } else {
                #pragma unroll
                for (int h = 0; h < PIXVEC; ++h) cls_add_positional(s + h, spots + (j - np), 1, acc + h);
            }
        }
    }
#else
    (void)tile_mask;
#if N_POINT != 0
    for (int j = 0; j < COUNT_OF(N_POINT, f->n_point); ++j)
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) cls_add_positional(s + h, points + j, 0, acc + h);
#endif
#if N_SPOT != 0
    for (int j = 0; j < COUNT_OF(N_SPOT, f->n_spot); ++j)
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) cls_add_positional(s + h, spots + j, 1, acc + h);
#endif
#endif
#if N_AREA != 0
    for (int j = 0; j < COUNT_OF(N_AREA, f->n_area); ++j)
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) cls_add_positional(s + h, areas + j, 2, acc + h);
#endif
}

/* Material, saturation and fog: the final colour of lit lanes. A sum may be +Inf (a
 * result beyond float range); k * sum then saturates, and k = 0 gives 0, never NaN. */
CLS_INLINE floatV cls_scale(floatV k, floatV sum) { return select(k * sum, (floatV)0.0f, MASK(k == 0.0f)); }

CLS_INLINE void cls_compose(const cls_sums* acc, const cls_surface* s, const cls_frame* f,
                            floatV ka_r, floatV ka_g, floatV ka_b, floatV kd_r, floatV kd_g,
                            floatV kd_b, floatV ks_r, floatV ks_g, floatV ks_b,
                            floatV* r, floatV* g, floatV* b) {
    floatV ir = ka_r + cls_scale(kd_r, acc->dr);
    floatV ig = ka_g + cls_scale(kd_g, acc->dg);
    floatV ib = ka_b + cls_scale(kd_b, acc->db);
#if HAS_SPECULAR
    ir += cls_scale(ks_r, acc->sr);
    ig += cls_scale(ks_g, acc->sg);
    ib += cls_scale(ks_b, acc->sb);
#else
    (void)ks_r; (void)ks_g; (void)ks_b;
#endif
    ir = min(ir, FLT_BIG); ig = min(ig, FLT_BIG); ib = min(ib, FLT_BIG);
#if FOG_MODE != 0
    floatV fo = cls_fog_factor(s->z, f);
    floatV go = 1.0f - fo;
    ir = min(fma(fo, ir, go * f->fog_r), FLT_BIG);
    ig = min(fma(fo, ig, go * f->fog_g), FLT_BIG);
    ib = min(fma(fo, ib, go * f->fog_b), FLT_BIG);
#else
    (void)s;
#endif
    *r = ir; *g = ig; *b = ib;
}

#endif /* CLSHADE_ILLUMINATION_CL */
