/* aov.cl - split outputs (AOVs, docs/model.md "Split outputs"), from the same pass as
 * the beauty:
 *   ambient  = ka Ia
 *   diffuse  = kd * sum_j w_j I_j max(n.L_j, 0)
 *   specular = ks * sum_j w_j I_j spec_j
 *   light_j  = kd * w_j I_j max(n.L_j, 0) + ks * w_j I_j spec_j   (the lights asked for)
 * They add up to the beauty before fog; background pixels are 0. The layers lie one
 * after the other in one output buffer, aov_stride floats apart (3 per pixel, padded),
 * in the order ambient, diffuse, specular (those asked for), then the lights in the
 * order of their records' aov_slot.
 *
 * Compiled only when asked for: AOV_AMBIENT, AOV_DIFFUSE, AOV_SPECULAR (0/1) and
 * AOV_LIGHTS (the number of per-light layers) all 0 leave no code behind.
 *
 * AOV_HALF (AovRequest::half): the layers are stored as IEEE half (the bits, ushort),
 * rounded to nearest even as OpenEXR's float-to-half conversion does, aov_stride
 * halves apart: half the bytes of float layers.
 *
 * AOV_GROUPED (the host's, ProgramKey::aov_grouped()): in the flat dispatch of VW 16,
 * whose groups start at multiples of 16 pixels, a layer's group of VW pixels is stored
 * planar, its VW reds, VW greens, VW blues (three whole vectors, no interleave: the host
 * interleaves them when it copies the layers out), one region a layer, float or half. */
#ifndef CLSHADE_AOV_CL
#define CLSHADE_AOV_CL

#include "common.cl"

/* COLOR_SCALE (some light colour channel lies beyond float range, records.cpp): a record's r, g, b are c_hi and its kd_r, kd_g, kd_b the
 * scales s, the colour c_hi s^2. CLS_CS(x, s) is x's product with s^2, rounded twice:
 * exact below float range, +Inf (saturated at the end) beyond it, as the true value. */
#if COLOR_SCALE
#define CLS_CS(x, s) (((x) * (s)) * (s))
#else
#define CLS_CS(x, s) (x)
#endif

/* AOV_AMBIENT, AOV_DIFFUSE, AOV_SPECULAR, AOV_LIGHTS and the layout the host derives
 * from them (AOV_COUNT layers, AOV_KEPT of them kept to the end of the pass, AOV_GROUPED):
 * defaults in common.cl, values from the host (src/engine/program_key.hpp). */
#if AOV_COUNT > 0
/* Where layer k's channels of the VW pixels from `first` begin in the layer buffer,
 * in floats (halves with AOV_HALF): pixel first + i's channel c lies 3 i + c further,
 * or c VW + i with AOV_GROUPED. */
CLS_INLINE size_t cls_aov_at(int k, size_t first, uint stride) { return (size_t)k * stride + 3 * first; }

/* k * x, 0 where k = 0 (a weight may be +Inf: no NaN from 0 * Inf), as cls_scale. */
CLS_INLINE floatV cls_aov_scale(floatV k, floatV x) { return select(k * x, (floatV)0.0f, MASK(k == 0.0f)); }
#endif

#if AOV_COUNT > 0
/* The store of a float RGB group (deferred.cl). */
CLS_INLINE void cls_store_rgb(__global float* out, size_t first, cls_rgbV c, int count);
/* Stores layer k of the VW pixels from `first` (below). */
CLS_INLINE void cls_aov_store(__global float* aov, uint stride, int k, size_t first, cls_rgbV c, int count);
#endif

/* AOV_UNIFORM (the host's): one material for every lane, no colour planes: kd I and ks I
 * are scalars of the light. */

#if AOV_LIGHTS > 0
/* The per-light layers of VW pixels, and the material they are taken through.
 * AOV_DIRECT (the host sets it where every layer asked for is exactly one light record
 * and no light is culled): a light's layer is its own terms alone, so it is saturated
 * and stored as soon as that light is done, and nothing is kept across the light loop
 * (an accumulator per layer is 3 x PIXVEC vectors: 72 for 8 lights, more than the
 * registers). Otherwise the layers are accumulated and stored with the others. */
typedef struct {
    cls_rgbV kd, ks;
#if AOV_DIRECT
    __global float* out; /* the layer buffer (ushort bits with AOV_HALF) */
    size_t first;
    uint stride;
    int count;
    intV lit;
#if HAS_ALPHA
    floatV cv; /* the coverage of lit lanes: layers are premultiplied as the beauty */
#endif
#else
    cls_rgbV light[AOV_LIGHTS];
#endif
} cls_aov_lights;

CLS_INLINE void cls_aov_clear(cls_aov_lights* a) {
#if AOV_DIRECT
    (void)a;
#else
    #pragma unroll
    for (int j = 0; j < AOV_LIGHTS; ++j) a->light[j] = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
#endif
}

/* One light's part of its layer: kd (a I) + ks (bw I), a = w max(n.L, 0) and
 * bw = w spec the light's diffuse and specular weights (cls_add_light). */
CLS_INLINE void cls_aov_add_light(cls_aov_lights* a, float slot, floatV dw, floatV sw, float r, float g, float b,
                                  __global const float* fold, const int w_finite) {
    const int j = (int)slot;
    if (j < 0 || j >= AOV_LIGHTS) return;
    const cls_rgbV zero = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
    cls_rgbV t;
#if !(AOV_DIRECT && AOV_UNIFORM) && !COLOR_SCALE
    (void)fold;
#endif
    (void)w_finite;
#if COLOR_SCALE
    const float csr = fold[0], csg = fold[1], csb = fold[2]; /* the colour's scales (records.cpp) */
#endif
#if AOV_DIRECT && AOV_UNIFORM && !COLOR_SCALE
    /* dw (kd I) + sw (ks I) with the products of the light and the material from its
     * record (`fold`: kd_r .. ks_b, each float product rounded once on the host, as
     * CLS_FOLD_MATERIAL uses them): two vector operations a channel where kd (dw I) +
     * ks (sw I) takes four and two selects. A zero product gives 0 (w may be +Inf: no
     * 0 x Inf); one past float's range (kd I = Inf) takes the general formula below, as
     * it rounds differently. */
    const float kr = fold[0], kg = fold[1], kb = fold[2];
    const float sr = fold[3], sg = fold[4], sb = fold[5];
    if (w_finite || (isfinite(kr + kg + kb + sr + sg + sb) && ALL(isfinite(dw + sw)))) {
        /* dw, sw finite (`w_finite`, a constant; or tested for the group: dw + sw is
         * finite only where both are, so general attenuation, whose w may be +Inf, takes
         * this path for every group whose weights are finite) and the products finite (kd,
         * ks in [0, 1] times a finite colour, or tested): no 0 x Inf, so no zero tests,
         * and the lanes' lit select once, on the saturated sum. The same bits as below
         * where lit (a zero kd I or ks I gives +0 either way). */
        t = cls_rgb(fma(dw, kr, sw * sr), fma(dw, kg, sw * sg), fma(dw, kb, sw * sb));
        t = cls_rgb_select(zero, cls_rgb_min(t, FLT_BIG), a->lit);
    } else if (isfinite(kr + kg + kb + sr + sg + sb)) {
        const floatV d = select((floatV)0.0f, dw, a->lit), e = select((floatV)0.0f, sw, a->lit);
        /* Explicit fmas: the same rounding in every program (a float and a half build
         * must give the same layer before its store, whatever fast math contracts). */
        t = cls_rgb(fma(kr != 0.0f ? d : (floatV)0.0f, kr, (sr != 0.0f ? e : (floatV)0.0f) * sr),
                    fma(kg != 0.0f ? d : (floatV)0.0f, kg, (sg != 0.0f ? e : (floatV)0.0f) * sg),
                    fma(kb != 0.0f ? d : (floatV)0.0f, kb, (sb != 0.0f ? e : (floatV)0.0f) * sb));
        t = cls_rgb_min(t, FLT_BIG);
    } else
#endif
#if AOV_DIRECT && !KD_PLANE && !KS_PLANE && !COLOR_SCALE
    if (w_finite) {
        /* dw (kd I) + sw (ks I) by explicit fmas (as above), with no test for zeros: a
         * material's kd, ks lie in [0, 1] (scene validation) and a light's colour is a
         * finite float (records.cpp saturates it), so kd I and ks I are finite and 0
         * where k = 0, and with dw, sw finite (`w_finite`, a constant) no 0 x Inf can
         * arise. Two products a channel and an fma, where the general formula below
         * takes three and two zero tests. Unlit lanes (any inputs) are 0 by the select. */
        t = cls_rgb(fma(dw, a->kd.r * r, sw * (a->ks.r * r)), fma(dw, a->kd.g * g, sw * (a->ks.g * g)),
                    fma(dw, a->kd.b * b, sw * (a->ks.b * b)));
        t = cls_rgb_select(zero, cls_rgb_min(t, FLT_BIG), a->lit);
    } else
#endif
    {
#if COLOR_SCALE
        /* Each term scaled before kd (ks) multiplies it: kd (dw I) with I = c_hi s^2. */
        t = cls_rgb(cls_aov_scale(a->kd.r, CLS_CS(dw * r, csr)) + cls_aov_scale(a->ks.r, CLS_CS(sw * r, csr)),
                    cls_aov_scale(a->kd.g, CLS_CS(dw * g, csg)) + cls_aov_scale(a->ks.g, CLS_CS(sw * g, csg)),
                    cls_aov_scale(a->kd.b, CLS_CS(dw * b, csb)) + cls_aov_scale(a->ks.b, CLS_CS(sw * b, csb)));
#elif AOV_DIRECT
        /* kd (dw I) + ks (sw I), 0 where k = 0, by explicit fmas (as above). */
        t = cls_rgb(fma(a->kd.r, select(dw * r, (floatV)0.0f, MASK(a->kd.r == 0.0f)), cls_aov_scale(a->ks.r, sw * r)),
                    fma(a->kd.g, select(dw * g, (floatV)0.0f, MASK(a->kd.g == 0.0f)), cls_aov_scale(a->ks.g, sw * g)),
                    fma(a->kd.b, select(dw * b, (floatV)0.0f, MASK(a->kd.b == 0.0f)), cls_aov_scale(a->ks.b, sw * b)));
#else
        t = cls_rgb(cls_aov_scale(a->kd.r, dw * r) + cls_aov_scale(a->ks.r, sw * r),
                    cls_aov_scale(a->kd.g, dw * g) + cls_aov_scale(a->ks.g, sw * g),
                    cls_aov_scale(a->kd.b, dw * b) + cls_aov_scale(a->ks.b, sw * b));
#endif
#if AOV_DIRECT
        /* What cls_aov_layers makes of an accumulated layer: saturated, 0 where unlit. */
        t = cls_rgb_select(zero, cls_rgb_min(t, FLT_BIG), a->lit);
#endif
    }
    (void)zero;
#if AOV_DIRECT
#if HAS_ALPHA
    t = cls_rgb(a->cv * t.r, a->cv * t.g, a->cv * t.b);
#endif
    cls_aov_store(a->out, a->stride, AOV_KEPT + j, a->first, t, a->count);
#else
    /* Constant indices (a branch per layer, the same for every lane): the layers can
     * stay in registers, where a computed index would put them all in memory. */
    #pragma unroll
    for (int k = 0; k < AOV_LIGHTS; ++k)
        if (k == j) a->light[k] = cls_rgb_add(a->light[k], t);
#endif
}
#endif

#if AOV_COUNT > 0
/* The layers of VW lit lanes (0 elsewhere), saturated as the beauty is.
 * diffuse, specular: the light sums; split: the per-light layers (AOV_LIGHTS). */
#if AOV_LIGHTS > 0
#define CLS_AOV_SPLIT_ARG , const cls_aov_lights* split
#else
#define CLS_AOV_SPLIT_ARG
#endif
CLS_INLINE void cls_aov_layers(cls_rgbV* layer, const cls_materialV* m, cls_rgbV diffuse, cls_rgbV specular,
                               intV lit CLS_AOV_SPLIT_ARG) {
    const cls_rgbV zero = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
    int k = 0;
    (void)diffuse; (void)specular;
#if AOV_AMBIENT
    layer[k++] = cls_rgb_select(zero, cls_rgb_min(m->ka, FLT_BIG), lit);
#endif
#if AOV_DIFFUSE
    layer[k++] = cls_rgb_select(zero, cls_rgb_min(cls_rgb(cls_aov_scale(m->kd.r, diffuse.r),
                                                          cls_aov_scale(m->kd.g, diffuse.g),
                                                          cls_aov_scale(m->kd.b, diffuse.b)), FLT_BIG), lit);
#endif
#if AOV_SPECULAR
#if HAS_SPECULAR
    layer[k++] = cls_rgb_select(zero, cls_rgb_min(cls_rgb(cls_aov_scale(m->ks.r, specular.r),
                                                          cls_aov_scale(m->ks.g, specular.g),
                                                          cls_aov_scale(m->ks.b, specular.b)), FLT_BIG), lit);
#else
    layer[k++] = zero;
#endif
#endif
#if AOV_LIGHTS > 0 && !AOV_DIRECT
    #pragma unroll
    for (int j = 0; j < AOV_LIGHTS; ++j) layer[k++] = cls_rgb_select(zero, cls_rgb_min(split->light[j], FLT_BIG), lit);
#endif
#if AOV_LIGHTS > 0
    (void)split;
#endif
    (void)m; (void)lit; (void)k;
}
#endif

#if AOV_COUNT > 0 && AOV_HALF
/* Stores `count` pixels of c as interleaved half RGB from dst, rounded to nearest even
 * (vstore_half's and OpenEXR's rounding; overflow gives Inf). Not AOV_GROUPED: the
 * culled dispatch's groups start anywhere in a row. */
CLS_INLINE void cls_store_rgb_half(__global ushort* dst, cls_rgbV c, int count) {
#if VW == 16 && defined(__clang__)
    if (count == VW) {
        /* One conversion instruction a vector (F16C's vcvtps2ph on x86), then the RGB
         * interleave of cls_store_rgb (deferred.cl) on the half bits. */
        typedef half cls_half16 __attribute__((ext_vector_type(16)));
        const ushort16 hr = as_ushort16(__builtin_convertvector(c.r, cls_half16));
        const ushort16 hg = as_ushort16(__builtin_convertvector(c.g, cls_half16));
        const ushort16 hb = as_ushort16(__builtin_convertvector(c.b, cls_half16));
        ushort16 o0 = __builtin_shufflevector(hr, hg, 0, 16, -1, 1, 17, -1, 2, 18, -1, 3, 19, -1, 4, 20, -1, 5);
        o0 = __builtin_shufflevector(o0, hb, 0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15);
        ushort16 o1 = __builtin_shufflevector(hr, hg, 21, -1, 6, 22, -1, 7, 23, -1, 8, 24, -1, 9, 25, -1, 10, 26);
        o1 = __builtin_shufflevector(o1, hb, 0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15);
        ushort16 o2 = __builtin_shufflevector(hr, hg, -1, 11, 27, -1, 12, 28, -1, 13, 29, -1, 14, 30, -1, 15, 31, -1);
        o2 = __builtin_shufflevector(o2, hb, 26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31);
        vstore16(o0, 0, dst); vstore16(o1, 1, dst); vstore16(o2, 2, dst);
        return;
    }
#endif
#if VW == 1
    if (count > 0) vstore_half3((float3)(c.r, c.g, c.b), 0, (__global half*)dst);
#else
    floatV_lanes lr, lg, lb;
    lr.v = c.r; lg.v = c.g; lb.v = c.b;
    for (int k = 0; k < count; ++k)
        vstore_half3((float3)(lr.s[k], lg.s[k], lb.s[k]), (size_t)k, (__global half*)dst);
#endif
}
#endif

#if AOV_COUNT > 0 && AOV_HALF && AOV_GROUPED && defined(__clang__)
/* The half bits of 16 floats, rounded to nearest even: one conversion instruction
 * (F16C's vcvtps2ph); with AVX-512 by its intrinsic, whose result is a vector of
 * integers. */
CLS_INLINE ushort16 cls_half_bits16(floatV x) {
#if defined(__AVX512F__)
    return as_ushort16(__builtin_ia32_vcvtps2ph512_mask(x, 0 /* nearest even */, (short16)0, (ushort)0xffffu));
#else
    typedef half cls_half16 __attribute__((ext_vector_type(16)));
    return as_ushort16(__builtin_convertvector(x, cls_half16));
#endif
}
#endif

#if AOV_COUNT > 0
/* Layer k of the VW pixels from `first` (cls_aov_at), `count` of them. */
CLS_INLINE void cls_aov_store(__global float* aov, uint stride, int k, size_t first, cls_rgbV c, int count) {
#if AOV_GROUPED
    /* Planar: three whole vectors (every region starts on a cache line and a group on a
     * multiple of 96 bytes: 64-byte float and 32-byte half stores aligned). */
    floatV_lanes lr, lg, lb;
#if AOV_HALF
    __global ushort* dst = (__global ushort*)aov + cls_aov_at(k, first, stride);
#if defined(__clang__)
    /* One conversion instruction a vector (F16C's vcvtps2ph on x86), whole or not: a
     * short group (none in the flat dispatch, whose groups are whole or skipped) stores
     * its lanes' bits, with no per-lane conversion code (vstore_half's is long, and
     * its registers spilled the light loop's). */
    const ushort16 hr = cls_half_bits16(c.r), hg = cls_half_bits16(c.g), hb = cls_half_bits16(c.b);
    if (count == VW) {
        vstore16(hr, 0, dst); vstore16(hg, 1, dst); vstore16(hb, 2, dst);
        return;
    }
    for (int i = 0; i < count; ++i) {
        dst[i] = hr[i];
        dst[VW + i] = hg[i];
        dst[2 * VW + i] = hb[i];
    }
    (void)lr; (void)lg; (void)lb;
#else
    lr.v = c.r; lg.v = c.g; lb.v = c.b;
    for (int i = 0; i < count; ++i) {
        vstore_half(lr.s[i], (size_t)i, (__global half*)dst);
        vstore_half(lg.s[i], (size_t)(VW + i), (__global half*)dst);
        vstore_half(lb.s[i], (size_t)(2 * VW + i), (__global half*)dst);
    }
#endif
#else
    __global float* dst = aov + cls_aov_at(k, first, stride);
    if (count == VW) {
        VSTORE(c.r, 0, dst); VSTORE(c.g, 1, dst); VSTORE(c.b, 2, dst);
        return;
    }
    lr.v = c.r; lg.v = c.g; lb.v = c.b;
    for (int i = 0; i < count; ++i) {
        dst[i] = lr.s[i];
        dst[VW + i] = lg.s[i];
        dst[2 * VW + i] = lb.s[i];
    }
#endif
#elif AOV_HALF
    cls_store_rgb_half((__global ushort*)aov + cls_aov_at(k, first, stride), c, count);
#else
    cls_store_rgb(aov + (size_t)k * stride, first, c, count); /* deferred.cl */
#endif
}
#endif

#endif /* CLSHADE_AOV_CL */
