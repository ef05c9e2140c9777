/* deferred.cl - Phong shading of a G-buffer: the equation at every pixel.
 *
 * Each work-item shades PIXVEC groups of VW consecutive pixels of a row-major
 * G-buffer (gbuffer.cl reads it) whose planes are padded to a multiple of
 * CLS_PIXEL_PADDING pixels (padding is background).
 * Without culling the dispatch is 1-D over the flat pixel index; with CULL it is 2-D
 * over TILE_W x TILE_H tiles (on a CPU one work-item per tile, looping over its rows;
 * on a GPU a work-group per tile, a work-item per pixel), and the tile's light mask
 * (cull.cl) selects the point and spot lights. */
#include "gbuffer.cl"
#include "illumination.cl"

/* The interleaved RGB store of `count` pixels from `first`: the shaded image, and the
 * split-output layers outside the flat dispatch (aov.cl). */
CLS_INLINE void cls_store_rgb(__global float* out, size_t first, cls_rgbV c, int count) {
    floatV r = c.r, g = c.g, b = c.b;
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

/* Shades PIXVEC loaded groups and stores them. */
CLS_INLINE void cls_shade_groups(cls_group* q, const cls_frame* fp, __global const uint* restrict gmat,
                                 __global const float* const* colour, __global float* restrict out,
                                 __global float* restrict out_alpha,
                                 __global const cls_dir_light* restrict dirs,
                                 __global const cls_pos_light* restrict points,
                                 __global const cls_pos_light* restrict spots,
                                 __global const cls_pos_light* restrict areas,
                                 __global const cls_material* restrict mats,
                                 __global const uint* restrict tile_mask,
                                 volatile __global uint* restrict invalid_count,
                                 __global const uchar* restrict vis,
                                 __global float* restrict aov_out, const uint aov_stride) {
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

    cls_rgbV c[PIXVEC];
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) c[h] = cls_background(&f);
#if AOV_KEPT > 0
    cls_rgbV layers[PIXVEC][AOV_KEPT]; /* aov.cl: 0 where nothing is lit */
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h)
        #pragma unroll
        for (int k = 0; k < AOV_KEPT; ++k) layers[h][k] = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
#else
    (void)aov_out; (void)aov_stride;
#endif
    if (ANY(any_lit)) {
        cls_materialV m[PIXVEC];
        cls_surface s[PIXVEC];
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            s[h] = cls_make_surface(q[h].p, q[h].n, q[h].nm, q[h].lit, &f);
#if HAS_SHADOWS
            s[h].vis = vis;
            s[h].vis_first = q[h].first;
            s[h].vis_stride = f.vis_stride;
#else
            (void)vis;
#endif
            /* The material: one record for all, or gathered per lane through the
             * material plane (indices clamped; lanes past `count` take material 0). */
#if UNIFORM_MATERIAL
            (void)gmat;
            m[h].ka = cls_rgb((floatV)mats[0].ka_ia_r, (floatV)mats[0].ka_ia_g, (floatV)mats[0].ka_ia_b);
            m[h].kd = cls_rgb((floatV)mats[0].kd_r, (floatV)mats[0].kd_g, (floatV)mats[0].kd_b);
            m[h].ks = cls_rgb((floatV)mats[0].ks_r, (floatV)mats[0].ks_g, (floatV)mats[0].ks_b);
            s[h].shininess = mats[0].shininess;
#if SPEC_INT < 0
            s[h].spec_int = (int)mats[0].spec_int;
#endif
            const floatV ka_kd = (floatV)mats[0].ka_kd;
#else
            floatV_lanes a0, a1, a2, d0, d1, d2, s0, s1, s2, sh, kk;
            #pragma unroll
            for (int k = 0; k < VW; ++k) {
                uint m_index = 0u;
                if (k < q[h].count) m_index = min(gmat[q[h].first + (size_t)k], f.n_materials - 1u);
                __global const cls_material* r = mats + m_index;
                a0.s[k] = r->ka_ia_r; a1.s[k] = r->ka_ia_g; a2.s[k] = r->ka_ia_b;
                d0.s[k] = r->kd_r; d1.s[k] = r->kd_g; d2.s[k] = r->kd_b;
                s0.s[k] = r->ks_r; s1.s[k] = r->ks_g; s2.s[k] = r->ks_b;
                sh.s[k] = r->shininess;
                kk.s[k] = r->ka_kd;
            }
            m[h].ka.r = a0.v; m[h].ka.g = a1.v; m[h].ka.b = a2.v;
            m[h].kd.r = d0.v; m[h].kd.g = d1.v; m[h].kd.b = d2.v;
            m[h].ks.r = s0.v; m[h].ks.g = s1.v; m[h].ks.b = s2.v;
            s[h].shininess = sh.v;
#if SPEC_INT < 0
            s[h].spec_int = 0; /* per-pixel materials: no integer shininess compiled in */
#endif
            const floatV ka_kd = kk.v;
#endif
#if HAS_ALPHA
            const floatV inv_c = q[h].inv_c;
#else
            const floatV inv_c = (floatV)1.0f;
#endif
            cls_pixel_colours(m + h, ka_kd, colour, q[h].first, q[h].count, inv_c);
        }
        cls_sums acc[PIXVEC];
#if AOV_LIGHTS > 0
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            acc[h].split.kd = m[h].kd;
            acc[h].split.ks = m[h].ks;
#if AOV_DIRECT
            /* The per-light layers are stored from the light loop (aov.cl). */
            acc[h].split.out = aov_out;
            acc[h].split.first = q[h].first;
            acc[h].split.stride = aov_stride;
            acc[h].split.count = q[h].count;
            acc[h].split.lit = q[h].lit;
#if HAS_ALPHA
            acc[h].split.cv = select((floatV)0.0f, q[h].c, q[h].lit);
#endif
#endif
        }
#endif
        cls_prepare_surfaces(s);
        cls_light_sums(s, acc, &f, dirs, points, spots, areas, tile_mask);
#if AOV_KEPT > 0
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            cls_aov_layers(layers[h], m + h, acc[h].diffuse, acc[h].specular, q[h].lit
#if AOV_LIGHTS > 0
                           , &acc[h].split
#endif
            );
#if HAS_ALPHA
            /* Premultiplied by the coverage like the beauty (docs/model.md, split outputs). */
            const floatV cv = select((floatV)0.0f, q[h].c, q[h].lit);
            #pragma unroll
            for (int k = 0; k < AOV_KEPT; ++k)
                layers[h][k] = cls_rgb(cv * layers[h][k].r, cv * layers[h][k].g, cv * layers[h][k].b);
#endif
        }
#endif
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) {
            cls_rgbV I = cls_compose(acc + h, s + h, &f, m + h);
#if HAS_ALPHA
            I = cls_apply_coverage(I, q[h].c, &f);
#endif
            c[h] = cls_rgb_select(c[h], I, q[h].lit);
        }
    }
    #pragma unroll
    for (int h = 0; h < PIXVEC; ++h) {
        cls_store_rgb(out, q[h].first, c[h], q[h].count);
#if HAS_ALPHA && !ALPHA_COMPOSITE
        cls_store_plane(out_alpha, q[h].first, select((floatV)0.0f, q[h].c, q[h].lit), q[h].count);
#endif
    }
    (void)out_alpha;
#if AOV_KEPT > 0
    /* Layer after layer (each layer's PIXVEC groups are one run of memory); aov.cl. */
    #pragma unroll
    for (int k = 0; k < AOV_KEPT; ++k)
        #pragma unroll
        for (int h = 0; h < PIXVEC; ++h) cls_aov_store(aov_out, aov_stride, k, q[h].first, layers[h][k], q[h].count);
#endif
#if AOV_DIRECT && AOV_LIGHTS > 0
    /* Nothing lit: the light loop did not run, and its layers are 0 here. */
    if (!ANY(any_lit)) {
        const cls_rgbV zero = cls_rgb((floatV)0.0f, (floatV)0.0f, (floatV)0.0f);
        #pragma unroll
        for (int k = AOV_KEPT; k < AOV_COUNT; ++k)
            #pragma unroll
            for (int h = 0; h < PIXVEC; ++h) cls_aov_store(aov_out, aov_stride, k, q[h].first, zero, q[h].count);
    }
#endif
}

/* Work per work-item: CHUNKS runs of PIXVEC x VW pixels (common.cl) without culling;
 * with CULL, on a CPU (VW > 1) one work-item per tile, looping over its rows. */
__kernel void shade_deferred(__global const GB_POS_T* restrict gpx, __global const GB_POS_T* restrict gpy,
                             __global const GB_POS_T* restrict gpz, __global const GB_NRM_T* restrict gnx,
                             __global const GB_NRM_T* restrict gny, __global const GB_NRM_T* restrict gnz,
                             __global const uint* restrict gmat, __global const float* restrict gcov,
                             __global const float* restrict galpha,
                             __global const float* restrict gkd_r, __global const float* restrict gkd_g,
                             __global const float* restrict gkd_b, __global const float* restrict gks_r,
                             __global const float* restrict gks_g, __global const float* restrict gks_b,
                             __global float* restrict out, __global float* restrict out_alpha,
                             const cls_frame frame,
                             __global const cls_dir_light* restrict dirs,
                             __global const cls_pos_light* restrict points,
                             __global const cls_pos_light* restrict spots,
                             __global const cls_pos_light* restrict areas,
                             __global const cls_material* restrict mats,
                             __global const uint* restrict cull_masks,
                             volatile __global uint* restrict invalid_count,
                             __global const uchar* restrict vis,
                             __global float* restrict aov_out, const uint aov_stride) {
    const cls_frame f = frame;
    cls_group q[PIXVEC];
    __global const float* colour[6] = {gkd_r, gkd_g, gkd_b, gks_r, gks_g, gks_b};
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
                q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, galpha, row + (size_t)x,
                                      min(VW, (int)x_end - x));
            }
            cls_shade_groups(q, &f, gmat, colour, out, out_alpha, dirs, points, spots, areas, mats, tile_mask, invalid_count,
                             vis, aov_out, aov_stride);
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
        q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, galpha, row + (size_t)x,
                              min(VW, (int)f.width - x));
    }
    cls_shade_groups(q, &f, gmat, colour, out, out_alpha, dirs, points, spots, areas, mats, tile_mask, invalid_count,
                     vis, aov_out, aov_stride);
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
            q[h] = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, galpha, fh, fh < npix ? VW : 0);
        }
        cls_shade_groups(q, &f, gmat, colour, out, out_alpha, dirs, points, spots, areas, mats, tile_mask, invalid_count,
                         vis, aov_out, aov_stride);
    }
#endif
}
