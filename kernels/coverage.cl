/* coverage.cl - alpha coverage and per-pixel colour passes (docs/model.md sections 9, 10).
 *
 * HAS_ALPHA: the G-buffer carries a coverage c = min(alpha, 1) per pixel. Its colour
 * passes are premultiplied by c (a renderer's pixel filter averages them); its
 * positions are not (renderers write them from one sample) and are taken as stored.
 * The loader (gbuffer.cl) makes c <= 0 background; the shading divides the colour
 * passes by c and writes c I and c (ALPHA_COMPOSITE: c I + (1 - c) background, no
 * alpha plane).
 * KD_PLANE / KS_PLANE: kd / ks per pixel from three float planes each. A scene whose
 * G-buffer has none of these compiles none of this. */
#ifndef CLSHADE_COVERAGE_CL
#define CLSHADE_COVERAGE_CL

#include "common.cl"


/* `count` float values from `first` (count < VW: lane by lane, clamped to the last
 * real pixel, so nothing past first + count is read; count <= 0: zeros). */
CLS_INLINE floatV cls_load_plane(__global const float* p, size_t first, int count) {
    if (count <= 0) return (floatV)0.0f;
#if VW > 1
    if (count < VW) {
        floatV_lanes a;
        #pragma unroll
        for (int k = 0; k < VW; ++k) a.s[k] = p[first + (size_t)min(k, count - 1)];
        return a.v;
    }
#endif
    return VLOAD(0, p + first);
}

/* Stores the first `count` lanes of v at first. */
CLS_INLINE void cls_store_plane(__global float* p, size_t first, floatV v, int count) {
#if VW > 1
    if (count == VW) {
        VSTORE(v, 0, p + first);
        return;
    }
    floatV_lanes a;
    a.v = v;
    for (int k = 0; k < count; ++k) p[first + (size_t)k] = a.s[k];
#else
    if (count > 0) p[first] = v;
#endif
}

/* The coverage of alpha values: min(alpha, 1); NaN and c <= 0 are background (the
 * caller masks them by c > 0). */
CLS_INLINE floatV cls_coverage(floatV alpha) { return min(alpha, 1.0f); }

/* 1 / c where c > 0, else 1 (background lanes keep their values; they are not lit). */
CLS_INLINE floatV cls_inv_coverage(floatV c) {
    intV covered = MASK(c > 0.0f);
    return select((floatV)1.0f, 1.0f / select((floatV)1.0f, c, covered), covered);
}

/* The output of lit lanes from the lit colour I: c I (premultiplied) or
 * c I + (1 - c) background (composited). */
CLS_INLINE cls_rgbV cls_apply_coverage(cls_rgbV I, floatV c, const cls_frame* f) {
#if ALPHA_COMPOSITE
    floatV u = 1.0f - c;
    return cls_rgb(fma(c, I.r, u * f->bg_r), fma(c, I.g, u * f->bg_g), fma(c, I.b, u * f->bg_b));
#else
    (void)f;
    return cls_rgb(c * I.r, c * I.g, c * I.b);
#endif
}

/* What a background lane holds: the background colour, or 0 in a premultiplied
 * image with alpha. */
CLS_INLINE cls_rgbV cls_background(const cls_frame* f) {
#if HAS_ALPHA && !ALPHA_COMPOSITE
    (void)f;
    return cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
#else
    return cls_rgb((floatV)f->bg_r, (floatV)f->bg_g, (floatV)f->bg_b);
#endif
}

/* A colour pass at a group (three planes), unpremultiplied by inv_c. */
CLS_INLINE cls_rgbV cls_load_colour(__global const float* r, __global const float* g, __global const float* b,
                                    size_t first, int count, floatV inv_c) {
    cls_rgbV k = cls_rgb(cls_load_plane(r, first, count), cls_load_plane(g, first, count),
                         cls_load_plane(b, first, count));
#if HAS_ALPHA
    k = cls_rgb(k.r * inv_c, k.g * inv_c, k.b * inv_c);
#else
    (void)inv_c;
#endif
    /* Non-finite or negative colours (a background lane's garbage, a bad file) must
     * not reach the sum: max(x, 0) drops NaN and negatives, min saturates. */
    return cls_rgb(min(max(k.r, 0.0f), FLT_BIG), min(max(k.g, 0.0f), FLT_BIG), min(max(k.b, 0.0f), FLT_BIG));
}

/* The per-pixel colours into the material m: kd (and ka where the material follows
 * kd: ka_kd lanes, whose ka holds Ia) and ks. */
CLS_INLINE void cls_pixel_colours(cls_materialV* m, floatV ka_kd, __global const float* const* planes,
                                  size_t first, int count, floatV inv_c) {
#if KD_PLANE
    m->kd = cls_load_colour(planes[0], planes[1], planes[2], first, count, inv_c);
    intV follow = MASK(ka_kd != 0.0f);
    m->ka = cls_rgb(select(m->ka.r, m->ka.r * m->kd.r, follow), select(m->ka.g, m->ka.g * m->kd.g, follow),
                    select(m->ka.b, m->ka.b * m->kd.b, follow));
#else
    (void)ka_kd;
#endif
#if KS_PLANE
    m->ks = cls_load_colour(planes[3], planes[4], planes[5], first, count, inv_c);
#endif
    (void)planes; (void)first; (void)count; (void)inv_c; (void)m;
}

#endif /* CLSHADE_COVERAGE_CL */
