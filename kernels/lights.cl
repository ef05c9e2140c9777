/* lights.cl - what one light delivers to a surface point: its direction L and the
 * scalar weight att * spot (docs/model.md, sections 3-6). */
#ifndef CLSHADE_LIGHTS_CL
#define CLSHADE_LIGHTS_CL

#include "mathlib.cl"

#define FLT_MIN_NORMAL 1.17549435e-38f

/* The surface point, set up once per pixel (illumination.cl). */
typedef struct {
    floatV px, py, pz;  /* position, relative to the frame origin */
    floatV nx, ny, nz;  /* unit normal */
    floatV vx, vy, vz;  /* unit vector to the eye */
    floatV ndv;         /* n . V */
    floatV z;           /* distance to the eye (fog) */
    floatV shininess;
    intV lit;           /* lanes that are shaded (not background) */
} cls_surface;

/* att(d) * window(d) from d^2 and 1/d (docs/model.md: de = max(d, r)). May be +Inf when the
 * true value is beyond float range (it then saturates the result, as docs/model.md says);
 * cls_add_light never multiplies it by a zero. */
CLS_INLINE floatV cls_attenuation(__global const cls_pos_light* l, floatV d2, floatV inv_d) {
#if ATT_GENERAL
    floatV d = d2 * inv_d;
    floatV de = max(d, l->radius);
    floatV denom = fma(de, fma(de, (floatV)l->kq, (floatV)l->kl), (floatV)l->kc);
    floatV att = cls_recip(denom);
#else
    floatV att = inv_d * inv_d;
#endif
#if HAS_RANGE
    floatV q = d2 * l->inv_range2;
    floatV w = clamp(1.0f - q * q, 0.0f, 1.0f);
    att = att * (w * w);
#endif
    return att;
}

/* Direction and attenuation of a positional light. Fast path for the ordinary case;
 * when any lit lane has |S-P|^2 outside the normal float range (a light at 1e-20 or
 * 1e20), the difference is rescaled by a power of two first. D = 0 exactly (the light
 * on the point) gives weight 0. */
CLS_INLINE floatV cls_positional(__global const cls_pos_light* l, const cls_surface* s,
                             floatV* lx, floatV* ly, floatV* lz) {
#if MATH_MODE == 2
    floatV dx = l->sx - s->px, dy = l->sy - s->py, dz = l->sz - s->pz;
#else
    floatV dx = (l->sx - s->px) + l->slx;
    floatV dy = (l->sy - s->py) + l->sly;
    floatV dz = (l->sz - s->pz) + l->slz;
#endif
    floatV d2 = fma(dx, dx, fma(dy, dy, dz * dz));
    intV ordinary = MASK(d2 >= FLT_MIN_NORMAL && d2 <= FLT_BIG);
    if (ALL(ordinary | ~s->lit)) {
        floatV inv_d = cls_rsqrt(d2);
        *lx = dx * inv_d;
        *ly = dy * inv_d;
        *lz = dz * inv_d;
        return cls_attenuation(l, d2, inv_d);
    }
    /* Rare: rescale D so that its largest component is in [1, 4). */
    floatV m = max(fabs(dx), max(fabs(dy), fabs(dz)));
    floatV sc = cls_rescale_for(m);
    floatV sx = dx * sc, sy = dy * sc, sz = dz * sc;
    floatV s2 = fma(sx, sx, fma(sy, sy, sz * sz));
    floatV inv_s = cls_rsqrt(s2);
    *lx = sx * inv_s;
    *ly = sy * inv_s;
    *lz = sz * inv_s;
    floatV d = (s2 * inv_s) * cls_unscale(sc);      /* may be denormal */
    floatV inv_d = inv_s * sc;                       /* 1/d, finite: sc <= 2^127 */
#if MATH_MODE == 2
    /* fast-relaxed-math assumes no Inf: keep every intermediate finite. */
    d = min(d, 1e18f);
    inv_d = min(inv_d, 1.8e19f);
#endif
    floatV dd = d * d;
    floatV att;
#if ATT_GENERAL
    floatV de = max(d, l->radius);
    floatV denom = fma(de, fma(de, (floatV)l->kq, (floatV)l->kl), (floatV)l->kc);
#if MATH_MODE == 2
    denom = max(denom, 3e-38f);
#endif
    att = cls_recip(denom);                          /* precise: +Inf beyond float range */
#else
    att = inv_d * inv_d;                             /* precise: +Inf beyond float range */
#endif
#if HAS_RANGE
    floatV q = dd * l->inv_range2;
    floatV w = clamp(1.0f - q * q, 0.0f, 1.0f);
    att = select((floatV)0.0f, att * (w * w), MASK(w > 0.0f));
#endif
    intV zero = MASK(m == 0.0f);
    *lx = select(*lx, (floatV)0.0f, zero);
    *ly = select(*ly, (floatV)0.0f, zero);
    *lz = select(*lz, (floatV)0.0f, zero);
    return select(att, (floatV)0.0f, zero | ~s->lit);
}

/* The spot factor max(c,0)^e * smoothstep(cos_o, cos_i, c), c = -L . axis; a hard
 * edge (inv_cos_span = 0) is 1 where c > cos_o, the boundary itself outside. */
CLS_INLINE floatV cls_spot_factor(__global const cls_pos_light* l, floatV lx, floatV ly, floatV lz) {
    floatV c = -fma(lx, l->ax, fma(ly, l->ay, lz * l->az));
    floatV f;
#if SPOT_SOFT
    if (l->inv_cos_span > 0.0f) {
        floatV u = clamp((c - l->cos_outer) * l->inv_cos_span, 0.0f, 1.0f);
        f = u * u * fma(-2.0f, u, 3.0f);
    } else
#endif
    {
        f = select((floatV)0.0f, (floatV)1.0f, c > l->cos_outer);
    }
#if SPOT_EXPONENT
    f = f * cls_pow_pos(c, l->exponent);
#endif
    return f;
}

/* The Lambertian emitter factor of an area-light sample: max(m . (-L), 0). */
CLS_INLINE floatV cls_emitter_factor(__global const cls_pos_light* l, floatV lx, floatV ly, floatV lz) {
    return max(-fma(lx, l->ax, fma(ly, l->ay, lz * l->az)), 0.0f);
}

#endif /* CLSHADE_LIGHTS_CL */
