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
 * AOV_LIGHTS (the number of per-light layers) all 0 leave no code behind. */
#ifndef CLSHADE_AOV_CL
#define CLSHADE_AOV_CL

#include "common.cl"

/* AOV_AMBIENT, AOV_DIFFUSE, AOV_SPECULAR, AOV_LIGHTS: defaults in common.cl. */
#define AOV_COUNT (AOV_AMBIENT + AOV_DIFFUSE + AOV_SPECULAR + AOV_LIGHTS)

#if AOV_LIGHTS > 0
/* The per-light layers of VW pixels, and the material they are taken through. */
typedef struct {
    cls_rgbV kd, ks;
    cls_rgbV light[AOV_LIGHTS];
} cls_aov_lights;

CLS_INLINE void cls_aov_clear(cls_aov_lights* a) {
    #pragma unroll
    for (int j = 0; j < AOV_LIGHTS; ++j) a->light[j] = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
}

/* k * x, 0 where k = 0 (a weight may be +Inf: no NaN from 0 * Inf), as cls_scale. */
CLS_INLINE floatV cls_aov_scale(floatV k, floatV x) { return select(k * x, (floatV)0.0f, MASK(k == 0.0f)); }

/* One light's part of its layer: kd (a I) + ks (bw I), a = w max(n.L, 0) and
 * bw = w spec the light's diffuse and specular weights (cls_add_light). */
CLS_INLINE void cls_aov_add_light(cls_aov_lights* a, float slot, floatV dw, floatV sw, float r, float g, float b) {
    const int j = (int)slot;
    if (j < 0 || j >= AOV_LIGHTS) return;
    cls_rgbV t = cls_rgb(cls_aov_scale(a->kd.r, dw * r) + cls_aov_scale(a->ks.r, sw * r),
                         cls_aov_scale(a->kd.g, dw * g) + cls_aov_scale(a->ks.g, sw * g),
                         cls_aov_scale(a->kd.b, dw * b) + cls_aov_scale(a->ks.b, sw * b));
    /* Constant indices (a branch per layer, the same for every lane): the layers can
     * stay in registers, where a computed index would put them all in memory. */
    #pragma unroll
    for (int k = 0; k < AOV_LIGHTS; ++k)
        if (k == j) a->light[k] = cls_rgb_add(a->light[k], t);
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
#if AOV_LIGHTS > 0
    #pragma unroll
    for (int j = 0; j < AOV_LIGHTS; ++j) layer[k++] = cls_rgb_select(zero, cls_rgb_min(split->light[j], FLT_BIG), lit);
#endif
    (void)m; (void)lit; (void)k;
}
#endif

#endif /* CLSHADE_AOV_CL */
