/* gbuffer.cl - reading the G-buffer: its plane formats (GB_FORMAT) and the lit-lane
 * mask. deferred.cl shades what these loaders return, and
 * cull.cl bounds the same lit positions, so both see one decoding in every format.
 * (The material plane, which only the shading reads, is gathered in deferred.cl.)
 *
 * Planes are row-major and padded to a multiple of CLS_PIXEL_PADDING pixels (padding
 * is background). Formats (types.h):
 *   CLS_GB_FLOAT: float positions and normals;
 *   CLS_GB_HALF:  half positions (relative to the frame origin) and unit normals;
 *   CLS_GB_OCT16: float positions, one plane of octahedral 2 x 16-bit unit normals
 *                 (gnx; gny and gnz are not read) and an explicit coverage plane. */
#ifndef CLSHADE_GBUFFER_CL
#define CLSHADE_GBUFFER_CL

#include "common.cl"
#include "coverage.cl"

#if GB_FORMAT == CLS_GB_HALF
#define GB_POS_T half
#define GB_NRM_T half
#define LOAD_POS(p) VLOAD_HALF(0, p)
#define LOAD_NRM(p) VLOAD_HALF(0, p)
#define LANE_POS(p, i) vload_half((i), (p))
#define LANE_NRM(p, i) vload_half((i), (p))
#else
#define GB_POS_T float
#define LOAD_POS(p) VLOAD(0, p)
#define LANE_POS(p, i) ((p)[(i)])
#if GB_FORMAT == CLS_GB_OCT16
#define GB_NRM_T uint
#else
#define GB_NRM_T float
#define LOAD_NRM(p) VLOAD(0, p)
#define LANE_NRM(p, i) ((p)[(i)])
#endif
#endif

#if GB_FORMAT == CLS_GB_OCT16
/* Octahedral unit-vector decoding (Cigolle et al., "A Survey of Efficient
 * Representations for Independent Unit Vectors", JCGT 2014), 2 x 16 bits. The host's
 * encoder is oct_encode in src/engine/engine.cpp. */
CLS_INLINE cls_vec3V cls_oct_decode(uintV packed) {
    floatV u = convert_floatV(packed & 0xffffu) * (2.0f / 65535.0f) - 1.0f;
    floatV v = convert_floatV(packed >> 16) * (2.0f / 65535.0f) - 1.0f;
    floatV w = 1.0f - fabs(u) - fabs(v);
    floatV t = max(-w, 0.0f);
    u += select(t, -t, MASK(u >= 0.0f));
    v += select(t, -t, MASK(v >= 0.0f));
    return cls_vec3(u, v, w);
}
#endif

/* Finite test on the bits, so that fast-relaxed-math cannot assume it away. */
CLS_INLINE intV cls_finite(floatV x) { return MASK((as_intV(x) & 0x7f800000) != 0x7f800000); }

/* One group of VW pixels: its G-buffer values and which lanes are lit. `count` lanes
 * are real (fewer at the right edge of a tiled row, none past it). */
typedef struct {
    cls_vec3V p, n;
    floatV nm; /* max(|nx|, |ny|, |nz|) */
    intV lit;
    intV invalid; /* lanes that would be lit but hold NaN or Inf: shaded as background */
#if HAS_ALPHA
    floatV c, inv_c; /* coverage min(alpha, 1) and 1 / c (1 where not covered) */
#endif
    size_t first;
    int count;
} cls_group;

/* Lanes whose six planes are all finite. */
CLS_INLINE intV cls_finite_group(const cls_group* q) {
    return cls_finite(q->p.x) & cls_finite(q->p.y) & cls_finite(q->p.z) & cls_finite(q->n.x) &
           cls_finite(q->n.y) & cls_finite(q->n.z);
}

/* Whether any lane of the six planes holds NaN or Inf: on AVX-512 one vfpclassps per
 * plane (immune to fast-relaxed-math, like the bit test); elsewhere the bit test. */
#if VW == 16 && defined(__AVX512DQ__) && defined(__clang__)
#define CLS_NONFINITE(x) __builtin_ia32_fpclassps512_mask((x), 0x99 /* NaN, +-Inf */, (ushort)0xffff)
CLS_INLINE int cls_any_nonfinite(const cls_group* q) {
    return (CLS_NONFINITE(q->p.x) | CLS_NONFINITE(q->p.y) | CLS_NONFINITE(q->p.z) |
            CLS_NONFINITE(q->n.x) | CLS_NONFINITE(q->n.y) | CLS_NONFINITE(q->n.z)) != 0;
}
#else
CLS_INLINE int cls_any_nonfinite(const cls_group* q) { return ANY(~cls_finite_group(q)); }
#endif

/* Lit lanes: a normal that is not exactly zero (and coverage, which `cov` carries).
 * Where a plane holds NaN or Inf, the lanes that would be lit are marked invalid. */
CLS_INLINE void cls_mask_lit(cls_group* q, intV cov) {
    q->nm = cls_max_abs3(q->n);
    q->lit = cov & MASK(q->nm != 0.0f);
    q->invalid = (intV)0;
    if (cls_any_nonfinite(q)) { /* rare: max() need not see a NaN */
        intV finite = cls_finite_group(q);
        intV lit = cov & MASK(q->n.x != 0.0f || q->n.y != 0.0f || q->n.z != 0.0f);
        q->invalid = lit & ~finite;
        q->lit = lit & finite;
    }
}

/* The group of `count` pixels from index `first` (count <= 0: an empty group). A
 * partial group (0 < count < VW) is loaded lane by lane, clamped to its last pixel, so
 * nothing past first + count is read. */
CLS_INLINE cls_group cls_load_group(__global const GB_POS_T* gpx, __global const GB_POS_T* gpy,
                                    __global const GB_POS_T* gpz, __global const GB_NRM_T* gnx,
                                    __global const GB_NRM_T* gny, __global const GB_NRM_T* gnz,
                                    __global const float* gcov, __global const float* galpha, size_t first,
                                    int count) {
    cls_group q;
    q.first = first;
    q.count = count;
#if HAS_ALPHA
    q.c = (floatV)0.0f;
    q.inv_c = (floatV)1.0f;
#endif
    if (count <= 0) {
        q.p.x = q.p.y = q.p.z = q.n.x = q.n.y = q.n.z = q.nm = (floatV)0.0f;
        q.lit = (intV)0;
        q.invalid = (intV)0;
        return q;
    }
#if HAS_ALPHA
    /* Alpha decides background (c <= 0, NaN); positions are taken as stored (the host
     * resolved unwritten and filtered ones when it read them). */
    q.c = cls_coverage(cls_load_plane(galpha, first, count));
    const intV covered = MASK(q.c > 0.0f);
    q.inv_c = cls_inv_coverage(q.c);
#else
    (void)galpha;
    const intV covered = (intV)(-1);
#endif
#if VW > 1
    if (count < VW) {
        /* Partial group at a row's end: lane loads, clamped to the row. */
        floatV_lanes a, b, c, d, e, h, cv;
        #pragma unroll
        for (int k = 0; k < VW; ++k) {
            size_t i = first + (size_t)min(k, count - 1);
            a.s[k] = LANE_POS(gpx, i); b.s[k] = LANE_POS(gpy, i); c.s[k] = LANE_POS(gpz, i);
#if GB_FORMAT == CLS_GB_OCT16
            d.s[k] = as_float(gnx[i]); e.s[k] = 0.0f; h.s[k] = 0.0f;
#else
            d.s[k] = LANE_NRM(gnx, i); e.s[k] = LANE_NRM(gny, i); h.s[k] = LANE_NRM(gnz, i);
#endif
#if HAS_COVERAGE
            cv.s[k] = gcov[i];
#endif
        }
        q.p.x = a.v; q.p.y = b.v; q.p.z = c.v;
#if GB_FORMAT == CLS_GB_OCT16
        q.n = cls_oct_decode(as_uintV(d.v));
#else
        q.n.x = d.v; q.n.y = e.v; q.n.z = h.v;
#endif
        intV_lanes lane;
        #pragma unroll
        for (int k = 0; k < VW; ++k) lane.s[k] = k < count ? -1 : 0;
#if HAS_COVERAGE
        lane.v &= MASK(cv.v > 0.0f);
#endif
        cls_mask_lit(&q, lane.v & covered);
        return q;
    }
#endif
    q.p.x = LOAD_POS(gpx + first); q.p.y = LOAD_POS(gpy + first); q.p.z = LOAD_POS(gpz + first);
#if GB_FORMAT == CLS_GB_OCT16
    q.n = cls_oct_decode(VLOAD(0, gnx + first));
    (void)gny; (void)gnz;
#else
    q.n.x = LOAD_NRM(gnx + first); q.n.y = LOAD_NRM(gny + first); q.n.z = LOAD_NRM(gnz + first);
#endif
    /* Background: no coverage, or a normal that is exactly zero (oct16 carries
     * background in the coverage plane the host writes). */
#if HAS_COVERAGE
    cls_mask_lit(&q, MASK(VLOAD(0, gcov + first) > 0.0f) & covered);
#else
    (void)gcov;
    cls_mask_lit(&q, covered);
#endif
    return q;
}

#endif /* CLSHADE_GBUFFER_CL */
