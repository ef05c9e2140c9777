/* shadow.cl - visibility vis_j (docs/model.md section 7): the fraction of light j that
 * reaches the point past the scene's occluders.
 *
 * The host computes it (src/engine/shadows.cpp: ray casting, exact or fast) into one
 * plane per shadowed light record (a point, spot or directional light, or one area-light
 * sample): a byte per pixel, 0 hidden .. 255 visible, planes vis_stride bytes apart. A
 * record's vis_plane names its plane; CLS_NO_SHADOW marks a light that is not shadowed.
 * With HAS_SHADOWS 0 (no occluders, or every light with shadows off) none of this is
 * compiled. */
#ifndef CLSHADE_SHADOW_CL
#define CLSHADE_SHADOW_CL

#include "lights.cl"

#if HAS_SHADOWS
/* vis_j at the surface's VW pixels, from plane `plane`. */
CLS_INLINE floatV cls_shadow_visibility(const cls_surface* s, uint plane) {
    __global const uchar* p = s->vis + (size_t)plane * s->vis_stride;
#if VW == 1
    return (float)p[0] * (1.0f / 255.0f);
#else
    return convert_floatV(CAT(vload, VW)(0, p)) * (1.0f / 255.0f);
#endif
}

/* w * vis_j for a light record's plane: exactly 0 where the light is hidden (w may be
 * +Inf, a light at 1e-20: select, never multiply, the zero in). */
CLS_INLINE floatV cls_shadowed(const cls_surface* s, uint plane, floatV w) {
    if (plane == CLS_NO_SHADOW) return w;
    floatV v = cls_shadow_visibility(s, plane);
    return select((floatV)0.0f, w * v, MASK(v > 0.0f));
}
#define CLS_SHADOWED(s, plane, w) cls_shadowed((s), (plane), (w))
#else
#define CLS_SHADOWED(s, plane, w) (w)
#endif

#endif /* CLSHADE_SHADOW_CL */
