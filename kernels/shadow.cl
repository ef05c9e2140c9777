/* shadow.cl - visibility vis_j (docs/model.md section 7): the fraction of light j that
 * reaches the point past the scene's occluders.
 *
 * The host computes it (src/engine/shadows.cpp: ray casting, exact or fast) into one
 * plane per shadowed light record (a point, spot or directional light, or one area-light
 * sample): a bit per pixel, 1 visible, 0 hidden (bit k of byte j: pixel 8 j + k), planes
 * vis_stride bytes apart. A record's vis_plane names its plane; CLS_NO_SHADOW marks a
 * light that is not shadowed. With HAS_SHADOWS 0 (no occluders, or every light with
 * shadows off) none of this is compiled. */
#ifndef CLSHADE_SHADOW_CL
#define CLSHADE_SHADOW_CL

#include "lights.cl"

#if HAS_SHADOWS
#if VW != 1 && VW != 16
#error "shadow.cl: the lane bits of cls_shadowed are written for VW 1 and 16"
#endif
/* The visibility bits of the surface's VW pixels in plane `plane`: bit k is pixel
 * vis_first + k. A group may start at any pixel (tiles), so the bits are taken from the
 * bytes that hold them (the planes' padding covers the last group's bytes). */
CLS_INLINE uint cls_shadow_bits(const cls_surface* s, uint plane) {
    __global const uchar* p = s->vis + (size_t)plane * s->vis_stride + (s->vis_first >> 3);
    const uint shift = (uint)(s->vis_first & 7u);
#if VW == 1
    return (uint)p[0] >> shift;
#else /* VW <= 16: 16 + 7 bits at most, three bytes */
    return ((uint)p[0] | ((uint)p[1] << 8) | ((uint)p[2] << 16)) >> shift;
#endif
}

/* w * vis_j for a light record's plane: w where the light reaches the pixel, exactly 0
 * where it is hidden (w may be +Inf, a light at 1e-20: select, never multiply, the zero
 * in). */
CLS_INLINE floatV cls_shadowed(const cls_surface* s, uint plane, floatV w) {
    if (plane == CLS_NO_SHADOW) return w;
    const uint bits = cls_shadow_bits(s, plane);
#if VW == 1
    return (bits & 1u) != 0u ? w : 0.0f;
#else
    const uintV lane_bit = (uintV)(1u << 0, 1u << 1, 1u << 2, 1u << 3, 1u << 4, 1u << 5, 1u << 6, 1u << 7,
                                   1u << 8, 1u << 9, 1u << 10, 1u << 11, 1u << 12, 1u << 13, 1u << 14, 1u << 15);
    return select((floatV)0.0f, w, MASK(((uintV)bits & lane_bit) != (uintV)0u));
#endif
}
#define CLS_SHADOWED(s, plane, w) cls_shadowed((s), (plane), (w))
#else
#define CLS_SHADOWED(s, plane, w) (w)
#endif

#endif /* CLSHADE_SHADOW_CL */
