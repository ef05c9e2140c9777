/* deferred.cl - Phong shading of a G-buffer: the equation at every pixel.
 *
 * Each work-item shades PIXVEC groups of VW consecutive pixels of a row-major
 * G-buffer whose arrays are padded to a multiple of 16 pixels (padding is background).
 * Without culling the dispatch is 1-D over the flat pixel index; with CULL it is 2-D,
 * one work-item per row of a TILE_W x TILE_H tile and a work-group per tile, and the
 * tile's light mask (cull.cl) selects the point and spot lights. */
#include "illumination.cl"

#if GB_FORMAT == 1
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
#if GB_FORMAT == 2
#define GB_NRM_T uint
#else
#define GB_NRM_T float
#define LOAD_NRM(p) VLOAD(0, p)
#define LANE_NRM(p, i) ((p)[(i)])
#endif
#endif

#if GB_FORMAT == 2
/* Octahedral unit-vector decoding (Cigolle et al., "A Survey of Efficient
 * Representations for Independent Unit Vectors", JCGT 2014), 2 x 16 bits. */
CLS_INLINE void cls_oct_decode(uintV packed, floatV* x, floatV* y, floatV* z) {
    floatV u = convert_floatV(packed & 0xffffu) * (2.0f / 65535.0f) - 1.0f;
    floatV v = convert_floatV(packed >> 16) * (2.0f / 65535.0f) - 1.0f;
    floatV w = 1.0f - fabs(u) - fabs(v);
    floatV t = max(-w, 0.0f);
    u += select(t, -t, MASK(u >= 0.0f));
    v += select(t, -t, MASK(v >= 0.0f));
    *x = u; *y = v; *z = w;
}
#endif

CLS_INLINE void cls_store_rgb(__global float* out, size_t first, floatV r, floatV g, floatV b, int count) {
#if VW == 1
    if (count > 0) vstore3((float3)(r, g, b), first, out);
#else
    floatV_lanes lr, lg, lb;
    lr.v = r; lg.v = g; lb.v = b;
    if (count == VW) {
#if VW == 16 && defined(__clang__)
        /* Interleave to RGB in registers: two two-source shuffles per output vector. */
        floatV o0 = __builtin_shufflevector(r, g, 0, 16, -1, 1, 17, -1, 2, 18, -1, 3, 19, -1, 4, 20, -1, 5);
        o0 = __builtin_shufflevector(o0, b, 0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15);
        floatV o1 = __builtin_shufflevector(r, g, 21, -1, 6, 22, -1, 7, 23, -1, 8, 24, -1, 9, 25, -1, 10, 26);
        o1 = __builtin_shufflevector(o1, b, 0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15);
        floatV o2 = __builtin_shufflevector(r, g, -1, 11, 27, -1, 12, 28, -1, 13, 29, -1, 14, 30, -1, 15, 31, -1);
        o2 = __builtin_shufflevector(o2, b, 26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31);
#else
        float tmp[3 * VW];
        for (int k = 0; k < VW; ++k) {
            tmp[3 * k] = lr.s[k];
            tmp[3 * k + 1] = lg.s[k];
            tmp[3 * k + 2] = lb.s[k];
        }
        floatV o0 = VLOAD(0, tmp), o1 = VLOAD(1, tmp), o2 = VLOAD(2, tmp);
#endif
        __global float* dst = out + 3 * first;
#if !CULL && VW == 16 && NT_STORE
        /* Flat dispatch: 3 * first is a multiple of 96 floats, so the stores are 64-byte
         * aligned when the image is (the engine's are; a caller's vector may not be).
         * Streaming stores skip the read-for-ownership of the output lines. */
        if ((((size_t)out) & 63u) == 0u) {
            __builtin_nontemporal_store(o0, (__global floatV*)dst);
            __builtin_nontemporal_store(o1, (__global floatV*)(dst + VW));
            __builtin_nontemporal_store(o2, (__global floatV*)(dst + 2 * VW));
            return;
        }
#endif
        VSTORE(o0, 0, dst); VSTORE(o1, 1, dst); VSTORE(o2, 2, dst);
    } else {
        for (int k = 0; k < count; ++k) {
            out[3 * (first + k)] = lr.s[k];
            out[3 * (first + k) + 1] = lg.s[k];
            out[3 * (first + k) + 2] = lb.s[k];
        }
    }
#endif
}

/* Finite test on the bits, so that fast-relaxed-math cannot assume it away. */
CLS_INLINE intV cls_finite(floatV x) { return MASK((as_intV(x) & 0x7f800000) != 0x7f800000); }

/* One group of VW pixels: its G-buffer values and which lanes are lit. `count` lanes
 * are real (fewer at the right edge of a tiled row, none past it). */
typedef struct {
    floatV px, py, pz, nx, ny, nz;
    floatV nm; /* max(|nx|, |ny|, |nz|) */
    intV lit;
    intV invalid; /* lanes that would be lit but hold NaN or Inf: shaded as background */
    size_t first;
    int count;
} cls_group;

/* Lanes whose six planes are all finite. */
CLS_INLINE intV cls_finite_group(const cls_group* q) {
    return cls_finite(q->px) & cls_finite(q->py) & cls_finite(q->pz) & cls_finite(q->nx) &
           cls_finite(q->ny) & cls_finite(q->nz);
}

/* Whether any lane of the six planes holds NaN or Inf: on AVX-512 one vfpclassps per
 * plane (immune to fast-relaxed-math, like the bit test); elsewhere the bit test. */
#if VW == 16 && defined(__AVX512DQ__) && defined(__clang__)
#define CLS_NONFINITE(x) __builtin_ia32_fpclassps512_mask((x), 0x99 /* NaN, +-Inf */, (ushort)0xffff)
CLS_INLINE int cls_any_nonfinite(const cls_group* q) {
    return (CLS_NONFINITE(q->px) | CLS_NONFINITE(q->py) | CLS_NONFINITE(q->pz) |
            CLS_NONFINITE(q->nx) | CLS_NONFINITE(q->ny) | CLS_NONFINITE(q->nz)) != 0;
}
#else
CLS_INLINE int cls_any_nonfinite(const cls_group* q) { return ANY(~cls_finite_group(q)); }
#endif

/* Lit lanes: a normal that is not exactly zero (and coverage, which `cov` carries).
 * Where a plane holds NaN or Inf, the lanes that would be lit are marked invalid. */
CLS_INLINE void cls_mask_lit(cls_group* q, intV cov) {
    q->nm = max(fabs(q->nx), max(fabs(q->ny), fabs(q->nz)));
    q->lit = cov & MASK(q->nm != 0.0f);
    q->invalid = (intV)0;
    if (cls_any_nonfinite(q)) { /* rare: max() need not see a NaN */
        intV finite = cls_finite_group(q);
        intV lit = cov & MASK(q->nx != 0.0f || q->ny != 0.0f || q->nz != 0.0f);
        q->invalid = lit & ~finite;
        q->lit = lit & finite;
    }
}

CLS_INLINE cls_group cls_load_group(__global const GB_POS_T* gpx, __global const GB_POS_T* gpy,
                                    __global const GB_POS_T* gpz, __global const GB_NRM_T* gnx,
                                    __global const GB_NRM_T* gny, __global const GB_NRM_T* gnz,
                                    __global const float* gcov, size_t first, int count) {
    cls_group q;
    q.first = first;
    q.count = count;
    if (count <= 0) {
        q.px = q.py = q.pz = q.nx = q.ny = q.nz = q.nm = (floatV)0.0f;
        q.lit = (intV)0;
        q.invalid = (intV)0;
        return q;
    }
#if VW > 1
    if (count < VW) {
        /* Partial group at a row's end: lane loads, clamped to the row. */
        floatV_lanes a, b, c, d, e, h, cv;
        #pragma unroll
        for (int k = 0; k < VW; ++k) {
            size_t i = first + (size_t)min(k, count - 1);
            a.s[k] = LANE_POS(gpx, i); b.s[k] = LANE_POS(gpy, i); c.s[k] = LANE_POS(gpz, i);
#if GB_FORMAT == 2
            d.s[k] = as_float(gnx[i]); e.s[k] = 0.0f; h.s[k] = 0.0f;
#else
            d.s[k] = LANE_NRM(gnx, i); e.s[k] = LANE_NRM(gny, i); h.s[k] = LANE_NRM(gnz, i);
#endif
#if HAS_COVERAGE
            cv.s[k] = gcov[i];
#endif
        }
        q.px = a.v; q.py = b.v; q.pz = c.v;
#if GB_FORMAT == 2
        cls_oct_decode(as_uintV(d.v), &q.nx, &q.ny, &q.nz);
#else
        q.nx = d.v; q.ny = e.v; q.nz = h.v;
#endif
        intV_lanes lane;
        #pragma unroll
        for (int k = 0; k < VW; ++k) lane.s[k] = k < count ? -1 : 0;
#if HAS_COVERAGE
        lane.v &= MASK(cv.v > 0.0f);
#endif
        cls_mask_lit(&q, lane.v);
        return q;
    }
#endif
    q.px = LOAD_POS(gpx + first); q.py = LOAD_POS(gpy + first); q.pz = LOAD_POS(gpz + first);
#if GB_FORMAT == 2
    cls_oct_decode(VLOAD(0, gnx + first), &q.nx, &q.ny, &q.nz);
    (void)gny; (void)gnz;
#else
    q.nx = LOAD_NRM(gnx + first); q.ny = LOAD_NRM(gny + first); q.nz = LOAD_NRM(gnz + first);
#endif
    /* Background: no coverage, or a normal that is exactly zero (oct16 carries
     * background in the coverage plane the host writes). */
#if HAS_COVERAGE
    cls_mask_lit(&q, MASK(VLOAD(0, gcov + first) > 0.0f));
#else
    (void)gcov;
    cls_mask_lit(&q, (intV)(-1));
#endif
    return q;
}

/* Shades PIXVEC loaded groups and stores them. */
CLS_INLINE void cls_shade_groups(cls_group* q, const cls_frame* fp, __global const uint* restrict gmat,
                                 __global float* restrict out,
                                 __global const cls_dir_light* restrict dirs,
                                 __global const cls_pos_light* restrict points,
                                 __global const cls_pos_light* restrict spots,
                                 __global const cls_pos_light* restrict areas,
                                 __global const cls_material* restrict mats,
                                 __global const uint* restrict tile_mask,
                                 volatile __global uint* restrict invalid_count) {
    const cls_frame f = *fp;
    intV any_lit = q[0].lit, any_invalid = q[0].invalid;
    #pragma unroll
    for (int h = 1; h < PIXVEC; ++h) {
        any_lit |= q[h].lit;
        any_invalid |= q[h].invalid;
    }
    if (ANY(any_invalid)) { /* rare: count NaN/Inf pixels for the host to report */
        uint n = 0;
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            intV_lanes l;
            l.v = q[h].invalid;
            #pragma unroll
            for (int k = 0; k < VW; ++k) n += l.s[k] != 0 ? 1u : 0u;
        }
        atomic_add(invalid_count, n);
    }

    floatV r[PIXVEC], g[PIXVEC], b[PIXVEC];
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        r[h] = (floatV)f.bg_r; g[h] = (floatV)f.bg_g; b[h] = (floatV)f.bg_b;
    }
    if (ANY(any_lit)) {
        floatV ka_r[PIXVEC], ka_g[PIXVEC], ka_b[PIXVEC], kd_r[PIXVEC], kd_g[PIXVEC], kd_b[PIXVEC];
        floatV ks_r[PIXVEC], ks_g[PIXVEC], ks_b[PIXVEC];
        cls_surface s[PIXVEC];
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            s[h] = cls_make_surface(q[h].px, q[h].py, q[h].pz, q[h].nx, q[h].ny, q[h].nz, q[h].nm, q[h].lit, &f);
#if UNIFORM_MATERIAL
            (void)gmat;
            ka_r[h] = mats[0].ka_ia_r; ka_g[h] = mats[0].ka_ia_g; ka_b[h] = mats[0].ka_ia_b;
            kd_r[h] = mats[0].kd_r; kd_g[h] = mats[0].kd_g; kd_b[h] = mats[0].kd_b;
            ks_r[h] = mats[0].ks_r; ks_g[h] = mats[0].ks_g; ks_b[h] = mats[0].ks_b;
            s[h].shininess = mats[0].shininess;
#else
            floatV_lanes a0, a1, a2, d0, d1, d2, s0, s1, s2, sh;
            #pragma unroll
            for (int k = 0; k < VW; ++k) {
                uint m_index = 0u;
                if (k < q[h].count) m_index = min(gmat[q[h].first + (size_t)k], f.n_materials - 1u);
                __global const cls_material* m = mats + m_index;
                a0.s[k] = m->ka_ia_r; a1.s[k] = m->ka_ia_g; a2.s[k] = m->ka_ia_b;
                d0.s[k] = m->kd_r; d1.s[k] = m->kd_g; d2.s[k] = m->kd_b;
                s0.s[k] = m->ks_r; s1.s[k] = m->ks_g; s2.s[k] = m->ks_b;
                sh.s[k] = m->shininess;
            }
            ka_r[h] = a0.v; ka_g[h] = a1.v; ka_b[h] = a2.v; kd_r[h] = d0.v; kd_g[h] = d1.v; kd_b[h] = d2.v;
            ks_r[h] = s0.v; ks_g[h] = s1.v; ks_b[h] = s2.v; s[h].shininess = sh.v;
#endif
        }
        cls_sums acc[PIXVEC];
        cls_light_sums(s, acc, &f, dirs, points, spots, areas, tile_mask);
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            floatV cr, cg, cb;
            cls_compose(acc + h, s + h, &f, ka_r[h], ka_g[h], ka_b[h], kd_r[h], kd_g[h], kd_b[h],
                        ks_r[h], ks_g[h], ks_b[h], &cr, &cg, &cb);
            r[h] = select(r[h], cr, q[h].lit);
            g[h] = select(g[h], cg, q[h].lit);
            b[h] = select(b[h], cb, q[h].lit);
        }
    }
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) cls_store_rgb(out, q[h].first, r[h], g[h], b[h], q[h].count);
}

/* Work per work-item. On a CPU (VW > 1) a work-group is one work-item that loops over
 * CHUNKS runs of PIXVEC x VW pixels (or over its whole tile with CULL): PoCL then has no
 * work-item loop to split into regions, which would spill the vector state to per-item
 * context arrays. On a GPU (VW = 1) every work-item shades one pixel. */
#ifndef CHUNKS
#define CHUNKS (VW > 1 ? 32 : 1)
#endif

__kernel void shade_deferred(__global const GB_POS_T* restrict gpx, __global const GB_POS_T* restrict gpy,
                             __global const GB_POS_T* restrict gpz, __global const GB_NRM_T* restrict gnx,
                             __global const GB_NRM_T* restrict gny, __global const GB_NRM_T* restrict gnz,
                             __global const uint* restrict gmat, __global const float* restrict gcov,
                             __global float* restrict out, const cls_frame frame,
                             __global const cls_dir_light* restrict dirs,
                             __global const cls_pos_light* restrict points,
                             __global const cls_pos_light* restrict spots,
                             __global const cls_pos_light* restrict areas,
                             __global const cls_material* restrict mats,
                             __global const uint* restrict cull_masks,
                             volatile __global uint* restrict invalid_count) {
    const cls_frame f = frame;
    cls_group q[PIXVEC];
#if CULL
#if VW > 1
    const uint tx = (uint)get_global_id(0), ty = (uint)get_global_id(1);
    if (tx >= f.tiles_x || ty * TILE_H >= f.height) return;
    __global const uint* tile_mask = cull_masks + ((size_t)ty * f.tiles_x + tx) * f.cull_words;
    const uint y_end = min(f.height, (ty + 1) * TILE_H), x_end = min(f.width, (tx + 1) * TILE_W);
    for (uint y = ty * TILE_H; y < y_end; ++y) {
        const size_t row = (size_t)y * f.width;
        for (uint x0 = tx * TILE_W; x0 < x_end; x0 += VW * PIXVEC) {
            #pragma unroll
            for (int h = 0; h < PIXVEC; ++h) {
                int x = (int)x0 + h * VW;
                q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, row + (size_t)x,
                                      min(VW, (int)x_end - x));
            }
            cls_shade_groups(q, &f, gmat, out, dirs, points, spots, areas, mats, tile_mask, invalid_count);
        }
    }
#else
    const uint x0 = (uint)get_global_id(0) * (VW * PIXVEC);
    const uint y = (uint)get_global_id(1);
    if (y >= f.height || x0 >= f.width) return;
    const size_t row = (size_t)y * f.width;
    __global const uint* tile_mask =
        cull_masks + ((size_t)get_group_id(1) * f.tiles_x + get_group_id(0)) * f.cull_words;
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        int x = (int)x0 + h * VW;
        q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, row + (size_t)x,
                              min(VW, (int)f.width - x));
    }
    cls_shade_groups(q, &f, gmat, out, dirs, points, spots, areas, mats, tile_mask, invalid_count);
#endif
#else
    const size_t npix = (size_t)f.width * f.height;
    __global const uint* tile_mask = cull_masks;
    for (int c = 0; c < CHUNKS; ++c) {
        const size_t first = (get_global_id(0) * CHUNKS + (size_t)c) * (VW * PIXVEC);
        if (first >= npix) return;
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            size_t fh = first + (size_t)(h * VW);
            /* Padding lanes of the last group are background (zero normals), so a whole
             * group is loaded; a group wholly past the end is skipped. */
            q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, fh, fh < npix ? VW : 0);
        }
        cls_shade_groups(q, &f, gmat, out, dirs, points, spots, areas, mats, tile_mask, invalid_count);
    }
#endif
}
