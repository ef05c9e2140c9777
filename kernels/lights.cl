/* lights.cl - what one light delivers to a surface point: its direction L and the
 * scalar weight att * spot (docs/model.md, sections 3-6). The scalar
 * reference (include/clshade/reference.hpp) has a function of the same name for each. */
#ifndef CLSHADE_LIGHTS_CL
#define CLSHADE_LIGHTS_CL

#include "mathlib.cl"

#define FLT_MIN_NORMAL 1.17549435e-38f

/* The surface point, set up once per pixel (illumination.cl). */
typedef struct {
    cls_vec3V p;        /* position, relative to the frame origin */
    cls_vec3V n;        /* unit normal */
    cls_vec3V v;        /* unit vector to the eye */
    floatV ndv;         /* n . V */
    cls_vec3V rv;       /* V mirrored about n, 2 (n.V) n - V: R . V = L . rv (cls_add_light) */
    floatV z;           /* distance to the eye (fog) */
    floatV shininess;
    floatV spec_min;    /* cosines below this give x^s = 0 exactly (cls_spec_skip_below) */
    intV lit;           /* lanes that are shaded (not background) */
#if SPEC_INT < 0
    int spec_int;       /* the material record's spec_int (general program) */
#endif
#if HAS_SHADOWS
    __global const uchar* vis; /* the visibility input (shadow.cl) */
    size_t vis_first;          /* this group's first pixel in it */
    uint vis_stride;           /* bytes between its planes */
#endif
} cls_surface;

/* A point given as hi/lo float pairs (types.h), minus P: (hi - P) + lo, accurate to
 * about a float ulp of the difference. A macro, not a function:
 * the fields are then loaded where they are used, as the compiler always saw them
 * (loaded up front as arguments, PoCL schedules the code differently). */
#define CLS_HILO_MINUS(hx, hy, hz, lx, ly, lz, P) \
    cls_vec3(((hx) - (P).x) + (lx), ((hy) - (P).y) + (ly), ((hz) - (P).z) + (lz))

/* att(d) = window(d) / (kc + kl de + kq de^2), de = max(d, r) (docs/model.md section 4),
 * from d, d^2 and 1/d; window = clamp(1 - (d^2 / R^2)^2, 0, 1)^2. May be +Inf when the
 * true value is beyond float range (it then saturates the result, as docs/model.md section 11 says);
 * cls_add_light never multiplies it by a zero. `rare` (a constant): the rescaled path
 * of cls_positional, where d may be denormal or huge: the window's zero is selected
 * (not multiplied into an Inf). */
/* The general attenuation 1 / (kc + kl de + kq de^2), de = max(d, r). */
CLS_INLINE floatV cls_att_general(__global const cls_pos_light* l, floatV d) {
    floatV de = max(d, l->radius);
    floatV denom = fma(de, fma(de, (floatV)l->kq, (floatV)l->kl), (floatV)l->kc);
    return cls_recip(denom);                         /* precise: +Inf beyond float range */
}

/* att times the range window. */
CLS_INLINE floatV cls_att_window(__global const cls_pos_light* l, floatV d2, floatV att, const int rare) {
    floatV q = d2 * l->inv_range2;
    floatV w = clamp(1.0f - q * q, 0.0f, 1.0f);
    if (rare) return select((floatV)0.0f, att * (w * w), MASK(w > 0.0f));
    return att * (w * w);
}

/* A feature of the general program (ATT_GENERAL or HAS_RANGE -1): the record's copy of
 * the scene's flag (cls_pos_light.tier), so that it runs the code the specialised
 * program compiles in. */
#define CLS_TIER_ON(l, bit) (((l)->tier & (bit)) != 0u)

CLS_INLINE floatV cls_attenuation(__global const cls_pos_light* l, floatV d, floatV d2, floatV inv_d,
                                  const int rare) {
    floatV att;
#if ATT_GENERAL < 0
    if (CLS_TIER_ON(l, CLS_TIER_ATT_GENERAL)) att = cls_att_general(l, d);
    else att = inv_d * inv_d;
#elif ATT_GENERAL
    (void)inv_d;
    att = cls_att_general(l, d);
#else
    (void)d;
    att = inv_d * inv_d;                             /* precise: +Inf beyond float range */
#endif
#if HAS_RANGE < 0
    if (CLS_TIER_ON(l, CLS_TIER_HAS_RANGE)) att = cls_att_window(l, d2, att, rare);
#elif HAS_RANGE
    att = cls_att_window(l, d2, att, rare);
#else
    (void)d2; (void)rare;
#endif
    return att;
}

/* The direct path of a positional light (cls_add_positional) takes every lane of a
 * group whose |S-P|^2 is a normal float; then 1/d <= 2^63 and, for 1/d^2 attenuation,
 * w <= 2^126 stays finite. Background lanes carry a lit lane's position
 * (cls_prepare_surfaces), so they never send a group off this path. */
CLS_INLINE intV cls_ordinary_d2(floatV d2) { return MASK(d2 >= FLT_MIN_NORMAL && d2 <= FLT_BIG); }

/* The same test for the groups of a work-item, accumulated: cls_odd_d2 marks the lanes
 * whose d2 is not ordinary, cls_none_odd says whether no lane of any group was marked.
 * On AVX-512 one vfpclassps per group, every class but a positive normal float (zero,
 * denormal, negative, Inf, NaN) into a 16-bit lane mask, instead of two compares and
 * their mask arithmetic; it also frees the two constants' registers in the light loop. */
#if VW == 16 && defined(__AVX512DQ__) && defined(__clang__)
typedef ushort cls_odd_mask;
#define CLS_NO_ODD ((ushort)0)
CLS_INLINE cls_odd_mask cls_odd_d2(floatV d2) { return __builtin_ia32_fpclassps512_mask(d2, 0xff, (ushort)0xffff); }
CLS_INLINE int cls_none_odd(cls_odd_mask m) { return m == 0; }
#else
typedef intV cls_odd_mask;
#define CLS_NO_ODD ((intV)0)
CLS_INLINE cls_odd_mask cls_odd_d2(floatV d2) { return ~cls_ordinary_d2(d2); }
CLS_INLINE int cls_none_odd(cls_odd_mask m) { return !ANY(m); }
#endif

/* The rare path of a positional light: when any lane has |D|^2 = |S-P|^2 outside the
 * normal float range (a light at 1e-20 or 1e20), the robust normalisation (mathlib.cl)
 * rescales D first. Unit direction in *L, attenuation returned; S = P exactly (the
 * light on the point) gives weight 0. */
CLS_INLINE floatV cls_positional_rare(__global const cls_pos_light* l, const cls_surface* s, cls_vec3V D,
                                      cls_vec3V* L) {
    /* Rescale D so that its largest component is in [1, 4). */
    floatV m = cls_max_abs3(D);
    floatV sc, s2, inv_s;
    cls_vec3V u = cls_unit(cls_rescaled(D, m, &sc), &s2, &inv_s);
    floatV d = cls_length_rescaled(s2, inv_s, sc);  /* may be denormal */
    floatV inv_d = inv_s * sc;                       /* 1/d, finite: sc <= 2^127 */
    floatV att = cls_attenuation(l, d, d * d, inv_d, 1);
    intV zero = MASK(m == 0.0f);
    *L = cls_select3(u, cls_vec3((floatV)0.0f, (floatV)0.0f, (floatV)0.0f), zero);
    return select(att, (floatV)0.0f, zero | ~s->lit);
}

/* The light's axis (spot) or emitter normal (area), broadcast. */
CLS_INLINE cls_vec3V cls_light_axis(__global const cls_pos_light* l) {
    return cls_vec3((floatV)l->ax, (floatV)l->ay, (floatV)l->az);
}

/* The spot factor max(c,0)^e * smoothstep(cos_o, cos_i, c), c = -L . axis; a hard
 * edge (inv_cos_span = 0) is 1 where c > cos_o, the boundary itself outside. */
CLS_INLINE floatV cls_spot_factor(__global const cls_pos_light* l, cls_vec3V L) {
    floatV c = -cls_dot3(L, cls_light_axis(l));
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
CLS_INLINE floatV cls_emitter_factor(__global const cls_pos_light* l, cls_vec3V L) {
    return max(-cls_dot3(L, cls_light_axis(l)), 0.0f);
}

#endif /* CLSHADE_LIGHTS_CL */
