/* illumination.cl - Phong's multi-light sum at VW surface points at once (docs/model.md):
 *   I = ka Ia + kd * sum_j w_j I_j max(n.L_j, 0) + ks * sum_j w_j I_j spec_j,
 * w_j = att_j * spot_j * vis_j (vis_j: shadow.cl). kd and ks are per pixel and the same for every light, so the
 * light loop accumulates two RGB sums and the material is applied once at the end. */
#ifndef CLSHADE_ILLUMINATION_CL
#define CLSHADE_ILLUMINATION_CL

#include "lights.cl"
#include "aov.cl"
#include "shadow.cl"

/* The integer shininess of binary powering (mathlib.cl cls_spec_pow), 0: none: the
 * compiled-in SPEC_INT, or in the general program (SPEC_INT -1) the material record's,
 * so that it takes the branch the specialised program compiles. */
#if SPEC_INT < 0
#define CLS_SPEC_INT(s) ((s)->spec_int)
#else
#define CLS_SPEC_INT(s) SPEC_INT
#endif

/* Whether the lobe's cosine is formed cancellation-free (1 - t, t = |e|^2 / 2): precise
 * math with a general shininess (cls_add_light). */
#if MATH_MODE == CLS_MATH_PRECISE
#define CLS_SPEC_CANCEL_FREE(s) (CLS_SPEC_INT(s) == 0)
#else
#define CLS_SPEC_CANCEL_FREE(s) 0
#endif

/* One material at every pixel (UNIFORM_MATERIAL, no colour planes) and no split outputs:
 * kd and ks are then the same scalars for every pixel, and the light loop folds them
 * into each light's colour, kd I_j and ks I_j, accumulating one RGB sum
 *   sum_j w_j (kd I_j max(n.L_j, 0) + ks I_j spec_j)
 * instead of two. The same six FMAs per light, but three sums fewer per group of
 * pixels to keep in registers (with PIXVEC groups of two sums each, they would not all
 * fit, and the loop would store and reload them at every light). FOLD_MATERIAL is the
 * host's decision (ProgramKey::fold_material()). */

typedef struct {
    cls_rgbV diffuse;  /* sum of w I max(n.L, 0); FOLD_MATERIAL: the whole sum, kd and ks folded in */
    cls_rgbV specular; /* sum of w I spec (not with FOLD_MATERIAL) */
#if AOV_LIGHTS > 0
    cls_aov_lights split; /* aov.cl: the per-light layers asked for */
#endif
} cls_sums;

#if FOLD_MATERIAL
/* acc + x * kc for one channel, kc = k * c the material coefficient times the light's
 * colour (the record's kd_*, ks_*: src/engine/records.cpp). `finite` (a constant): x is
 * known finite; otherwise x may be +Inf (a light at 1e-20) and kc = 0 must add nothing,
 * as cls_scale gives k * sum = 0 for k = 0 without folding. */
CLS_INLINE floatV cls_fold_fma(floatV x, float kc, floatV acc, const int finite) {
    if (!finite && kc == 0.0f) return acc;
    return fma(x, kc, acc);
}
#endif

/* Surface set-up: unit normal and view vector by the robust normalisation (mathlib.cl:
 * any finite length, denormals included), and the eye distance. nm = max |N_i|.
 * Background lanes (lit = 0) carry whatever their inputs give, NaN included: every
 * result is selected by lit in the end. */
CLS_INLINE cls_surface cls_make_surface(cls_vec3V P, cls_vec3V N, floatV nm, intV lit, const cls_frame* f) {
    cls_surface s;
    s.lit = lit;
    s.p = P;
    if (!cls_direct(nm, lit)) N = cls_scale3(N, cls_rescale_for(nm));
    floatV n2, inv_n;
    s.n = cls_unit(N, &n2, &inv_n);

    cls_vec3V V = CLS_HILO_MINUS(f->ex, f->ey, f->ez, f->elx, f->ely, f->elz, P);
    floatV m = cls_max_abs3(V);
    floatV w2, inv_w;
    if (cls_direct(m, lit)) {
        s.v = cls_unit(V, &w2, &inv_w);
        s.z = w2 * inv_w;
    } else {
        floatV sc;
        cls_vec3V w = cls_rescaled(V, m, &sc);
        w2 = cls_dot3(w, w);
        inv_w = cls_rsqrt(w2);
        intV at_eye = MASK(m == 0.0f);                  /* E = P: take V = n */
        s.v = cls_vec3(select(w.x * inv_w, s.n.x, at_eye), select(w.y * inv_w, s.n.y, at_eye),
                       select(w.z * inv_w, s.n.z, at_eye));
        s.z = select(cls_length_rescaled(w2, inv_w, sc), (floatV)0.0f, at_eye);
    }
    s.ndv = cls_dot3(s.n, s.v);
    floatV ndv2 = s.ndv + s.ndv;
    s.rv = cls_vec3(fma(ndv2, s.n.x, -s.v.x), fma(ndv2, s.n.y, -s.v.y), fma(ndv2, s.n.z, -s.v.z));
    return s;
}

/* What the light loop needs of PIXVEC surfaces beyond cls_make_surface, once their
 * shininess is known: the cosine below which the lobe is exactly 0 (a general shininess
 * only), and a lit lane's position in every background lane, so that a background
 * lane (whatever its inputs) never sends the group off the direct path of
 * cls_add_positional. Call only when some lane is lit. */
CLS_INLINE void cls_prepare_surfaces(cls_surface* s) {
    intV all_lit = s[0].lit;
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
#if HAS_SPECULAR && SPEC_INT <= 0
        s[h].spec_min = cls_spec_skip_below(s[h].shininess);
#else
        s[h].spec_min = (floatV)0.0f;
#endif
        all_lit &= s[h].lit;
    }
    if (ALL(all_lit)) return;
    /* Rare (image edges, holes): the last group's first lit lane, or an earlier group's. */
    float px = 0.0f, py = 0.0f, pz = 0.0f;
    /* Unrolled over the groups (constant indices), or s[] would have to live in
     * memory on the common path too. */
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        floatV_lanes x, y, z;
        intV_lanes l;
        x.v = s[h].p.x; y.v = s[h].p.y; z.v = s[h].p.z; l.v = s[h].lit;
        for (int k = VW - 1; k >= 0; --k)
            if (l.s[k] != 0) { px = x.s[k]; py = y.s[k]; pz = z.s[k]; }
    }
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h)
        s[h].p = cls_select3(cls_vec3((floatV)px, (floatV)py, (floatV)pz), s[h].p, s[h].lit);
}

/* One light's terms (docs/model.md section 2): adds w I max(n.L, 0) and w I spec to the sums
 * (FOLD_MATERIAL: w (kd I) max(n.L, 0) + w (ks I) spec to the one sum, kd I and ks I
 * from `fold`, the record's kd_r .. ks_b), for the direction L = D * inv_d to the light
 * (D any length, inv_d = 1/|D|; a unit D with inv_d = 1 for directional lights and the
 * rare path), weight w = att * spot and colour I = (r, g, b); with split outputs, also to
 * the light's layer `slot` (aov.cl). L itself is formed only where a formula needs it:
 * n.L = (n.D) inv_d and, for an integer shininess, R.V = (D . rv) inv_d. `w_finite` (a
 * constant): w is known to be finite, so a zero specular factor needs no select of its own. */
CLS_INLINE void cls_add_light(const cls_surface* s, cls_vec3V D, floatV inv_d, floatV w, float r, float g, float b,
                              __global const float* fold, float slot, cls_sums* acc, const int w_finite) {
    floatV nd = cls_dot3(s->n, D);
    floatV ndl = nd * inv_d;
    /* w may be +Inf (a light at 1e-20): multiply only where the factor is positive. */
    intV front = MASK(nd > 0.0f);
    floatV a = select((floatV)0.0f, w * ndl, front);
#if FOLD_MATERIAL
    acc->diffuse = cls_rgb(cls_fold_fma(a, fold[0], acc->diffuse.r, w_finite),
                           cls_fold_fma(a, fold[1], acc->diffuse.g, w_finite),
                           cls_fold_fma(a, fold[2], acc->diffuse.b, w_finite));
#elif COLOR_SCALE
    /* A colour beyond float range: c_hi (r, g, b) times the record's scales s^2 (fold:
     * kd_r .. kd_b), after the weight, so that the product saturates as the true one. */
    acc->diffuse = cls_rgb(acc->diffuse.r + CLS_CS(a * r, fold[0]), acc->diffuse.g + CLS_CS(a * g, fold[1]),
                           acc->diffuse.b + CLS_CS(a * b, fold[2]));
#else
    (void)fold;
    acc->diffuse = cls_rgb_fma(a, r, g, b, acc->diffuse);
#endif
#if HAS_SPECULAR
#if SPEC_BLINN
    cls_vec3V L = cls_scale3(D, inv_d);
    cls_vec3V h = cls_add3(L, s->v);
    floatV h2 = cls_dot3(h, h);
    intV has_h = MASK(h2 > 1e-30f);                 /* L + V = 0: no specular */
    floatV inv_h = cls_rsqrt(max(h2, 1e-30f));
    floatV x, t;
    if (CLS_SPEC_CANCEL_FREE(s)) {
        /* 1 - n.H = |n - H|^2 / 2: no cancellation near the highlight's peak. */
        /* n - H component by component, in one expression each (the compiler contracts
         * n - h * inv_h into one fma, as it always has). */
        cls_vec3V e = cls_vec3(s->n.x - h.x * inv_h, s->n.y - h.y * inv_h, s->n.z - h.z * inv_h);
        t = 0.5f * cls_dot3(e, e);
        x = 1.0f - t;
    } else {
        x = (ndl + s->ndv) * inv_h;
        t = 1.0f - x;
    }
    floatV sp = select((floatV)0.0f, cls_spec_pow(x, t, s->shininess, s->spec_min, front, CLS_SPEC_INT(s)), has_h);
#else
    /* R . V = (2 (n.L) n - L) . V = L . rv, rv = 2 (n.V) n - V the mirrored view vector
     * (set up once per pixel). */
    floatV x, t;
    if (CLS_SPEC_CANCEL_FREE(s)) {
        /* 1 - R.V = |R - V|^2 / 2 = |L - rv|^2 / 2 (the mirror keeps lengths): no
         * cancellation at shininess 1e6. */
        cls_vec3V e = cls_sub3(cls_scale3(D, inv_d), s->rv);
        t = 0.5f * cls_dot3(e, e);
        x = 1.0f - t;
    } else {
        /* Also precise with an integer shininess <= 64: x^s of a rounded cosine is then
         * off by at most ~s ulp (relative 4e-6), within the mode's 1e-5. */
        x = cls_dot3(D, s->rv) * inv_d;
        t = 1.0f - x;
    }
    floatV sp = cls_spec_pow(x, t, s->shininess, s->spec_min, front, CLS_SPEC_INT(s));
#endif
    intV spec_on = w_finite ? front : front & MASK(sp > 0.0f);
    floatV bw = select((floatV)0.0f, w * sp, spec_on); /* back-facing: nothing */
#if FOLD_MATERIAL
    acc->diffuse = cls_rgb(cls_fold_fma(bw, fold[3], acc->diffuse.r, w_finite),
                           cls_fold_fma(bw, fold[4], acc->diffuse.g, w_finite),
                           cls_fold_fma(bw, fold[5], acc->diffuse.b, w_finite));
#elif COLOR_SCALE
    acc->specular = cls_rgb(acc->specular.r + CLS_CS(bw * r, fold[0]), acc->specular.g + CLS_CS(bw * g, fold[1]),
                            acc->specular.b + CLS_CS(bw * b, fold[2]));
#else
    acc->specular = cls_rgb_fma(bw, r, g, b, acc->specular);
#endif
#else
    const floatV bw = (floatV)0.0f;
#endif
#if AOV_LIGHTS > 0
    cls_aov_add_light(&acc->split, slot, a, bw, r, g, b, fold, w_finite);
#else
    (void)slot; (void)bw;
#endif
}

/* The kinds of positional light records (cls_add_positional). */
#define CLS_KIND_POINT 0
#define CLS_KIND_SPOT 1
#define CLS_KIND_AREA 2

/* The spot or emitter factor of a light, the shadow, then the light's terms for one
 * group: D = S - P, inv_d = 1/|D| (unit D and inv_d = 1 from the rare path). */
CLS_INLINE void cls_add_positional_terms(const cls_surface* s, __global const cls_pos_light* l, const int kind,
                                         cls_vec3V D, floatV inv_d, floatV w, cls_sums* acc, const int w_finite) {
    if (kind == CLS_KIND_SPOT) {
        floatV c = cls_spot_factor(l, cls_scale3(D, inv_d));
        w = select((floatV)0.0f, w * c, MASK(c > 0.0f));
    }
    if (kind == CLS_KIND_AREA) {
        floatV c = cls_emitter_factor(l, cls_scale3(D, inv_d));
        w = select((floatV)0.0f, w * c, MASK(c > 0.0f));
    }
    w = CLS_SHADOWED(s, l->vis_plane, w); /* vis_j */
    cls_add_light(s, D, inv_d, w, l->r, l->g, l->b, &l->kd_r, l->aov_slot, acc, w_finite);
}

/* A point light, spot or area sample at all PIXVEC groups: D = S - P and |D|^2 for
 * each, then one test for all of them. In the ordinary case (every lane's |D|^2 a
 * normal float) 1/|D| and the attenuation follow directly; otherwise every group takes
 * the rescaling path (cls_positional_rare). `kind` is a constant. */
CLS_INLINE void cls_add_positional(const cls_surface* s, __global const cls_pos_light* l, const int kind,
                                   cls_sums* acc) {
    cls_vec3V D[PIXVEC];
    floatV d2[PIXVEC];
    cls_odd_mask odd = CLS_NO_ODD;
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        D[h] = CLS_HILO_MINUS(l->sx, l->sy, l->sz, l->slx, l->sly, l->slz, s[h].p);
        d2[h] = cls_dot3(D[h], D[h]);
        odd |= cls_odd_d2(d2[h]);
    }
    if (cls_none_odd(odd)) {
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            floatV inv_d = cls_rsqrt_light(d2[h]);
            floatV w = cls_attenuation(l, d2[h] * inv_d, d2[h], inv_d, 0);
            cls_add_positional_terms(s + h, l, kind, D[h], inv_d, w, acc + h, !ATT_GENERAL);
        }
    } else {
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            cls_vec3V L;
            floatV w = cls_positional_rare(l, s + h, D[h], &L);
            cls_add_positional_terms(s + h, l, kind, L, (floatV)1.0f, w, acc + h, 0);
        }
    }
}

/* Fog blend factor f(z) (docs/model.md, section 8). */
CLS_INLINE floatV cls_fog_linear(floatV z, const cls_frame* f) {
    /* fog_b2 = 1/(end-start), 0 for start = end: a step at end. Negative (or -0): the
     * affine form f = fog_a + fog_b2 z of a fog whose end or 1/(end-start) float cannot
     * hold (records.cpp). */
    if (signbit(f->fog_b2)) return clamp(fma(z, (floatV)f->fog_b2, (floatV)f->fog_a), 0.0f, 1.0f);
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
#if FOG_MODE == CLS_FOG_LINEAR
    return cls_fog_linear(z, f);
#elif FOG_MODE == CLS_FOG_EXP
    return cls_fog_exp(z, f);
#elif FOG_MODE == CLS_FOG_EXP2
    return cls_fog_exp2(z, f);
#elif FOG_MODE == CLS_FOG_RUNTIME
    switch (f->fog_mode) {
    case CLS_FOG_LINEAR: return cls_fog_linear(z, f);
    case CLS_FOG_EXP: return cls_fog_exp(z, f);
    case CLS_FOG_EXP2: return cls_fog_exp2(z, f);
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
        acc[h].diffuse = acc[h].specular = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
#if AOV_LIGHTS > 0
        cls_aov_clear(&acc[h].split);
#endif
    }
#if N_DIR != 0
    for (int j = 0; j < COUNT_OF(N_DIR, f->n_dir); ++j) {
        __global const cls_dir_light* l = dirs + j;
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h)
            cls_add_light(s + h, cls_vec3((floatV)l->lx, (floatV)l->ly, (floatV)l->lz), (floatV)1.0f,
                          CLS_SHADOWED(s + h, l->vis_plane, (floatV)1.0f), l->r, l->g, l->b, &l->kd_r, l->aov_slot,
                          acc + h, 1);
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
            if (j < np) cls_add_positional(s, points + j, CLS_KIND_POINT, acc);
            else cls_add_positional(s, spots + (j - np), CLS_KIND_SPOT, acc);
        }
    }
#else
    (void)tile_mask;
#if N_POINT != 0
    for (int j = 0; j < COUNT_OF(N_POINT, f->n_point); ++j) cls_add_positional(s, points + j, CLS_KIND_POINT, acc);
#endif
#if N_SPOT != 0
    for (int j = 0; j < COUNT_OF(N_SPOT, f->n_spot); ++j) cls_add_positional(s, spots + j, CLS_KIND_SPOT, acc);
#endif
#endif
#if N_AREA != 0
    for (int j = 0; j < COUNT_OF(N_AREA, f->n_area); ++j) cls_add_positional(s, areas + j, CLS_KIND_AREA, acc);
#endif
}

/* Material, saturation and fog: the final colour of lit lanes. A sum may be +Inf (a
 * result beyond float range); k * sum then saturates, and k = 0 gives 0, never NaN. */
CLS_INLINE floatV cls_scale(floatV k, floatV sum) { return select(k * sum, (floatV)0.0f, MASK(k == 0.0f)); }

/* a + k * sum and the fog blend min(f I + (1 - f) far, FLT_BIG), channel after channel
 * (each channel's operations together, in the order the compiler has always seen: under
 * fast-relaxed-math a different order can round differently). */
CLS_INLINE cls_rgbV cls_add_scaled(cls_rgbV a, cls_rgbV k, cls_rgbV sum) {
    return cls_rgb(a.r + cls_scale(k.r, sum.r), a.g + cls_scale(k.g, sum.g), a.b + cls_scale(k.b, sum.b));
}
/* i (an unsaturated sum) and far (a fog colour beyond float range) may be +Inf: a zero
 * factor selects the other term instead of multiplying the Inf (the same bits as
 * fma(fo, i, go * far) wherever both are finite). */
CLS_INLINE floatV cls_blend(floatV fo, floatV go, floatV i, float far) {
    floatV gf = select(go * far, (floatV)0.0f, MASK(go == 0.0f));
    return min(select(fma(fo, i, gf), gf, MASK(fo == 0.0f)), FLT_BIG);
}

/* compose: I = ka Ia + kd * diffuse + ks * specular, then fogged (f I + (1 - f)
 * far_colour), saturated: a sum beyond float range (+Inf) stays saturated under fog. */
CLS_INLINE cls_rgbV cls_compose(const cls_sums* acc, const cls_surface* s, const cls_frame* f,
                                const cls_materialV* m) {
#if FOLD_MATERIAL
    cls_rgbV I = cls_rgb_add(m->ka, acc->diffuse); /* kd and ks are in the sum */
#else
    cls_rgbV I = cls_add_scaled(m->ka, m->kd, acc->diffuse);
#if HAS_SPECULAR
    I = cls_add_scaled(I, m->ks, acc->specular);
#endif
#endif
#if FOG_MODE != CLS_FOG_NONE
    floatV fo = cls_fog_factor(s->z, f);
    floatV go = 1.0f - fo;
    I = cls_rgb(cls_blend(fo, go, I.r, f->fog_r), cls_blend(fo, go, I.g, f->fog_g), cls_blend(fo, go, I.b, f->fog_b));
#else
    I = cls_rgb_min(I, FLT_BIG);
    (void)s;
#endif
    return I;
}

#endif /* CLSHADE_ILLUMINATION_CL */
