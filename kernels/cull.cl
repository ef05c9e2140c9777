/* cull.cl - tiled light culling (issue: "leave out what a scene does not need").
 *
 * One work-item per TILE_W x TILE_H tile: the bounding box of the tile's lit positions
 * (VW pixels at a time), then a sphere-vs-box test for every point/spot light with a
 * cull radius (its range, exact since the range window is 0 beyond it; or a threshold
 * radius). The result is a bit mask per tile: bit j set = light j may reach the tile.
 * Lights without a cull radius are always set. Empty tiles get an empty mask. */
#include "common.cl"

CLS_INLINE float cls_hmin(floatV v) {
#if VW == 1
    return v;
#else
    return __builtin_reduce_min(v);
#endif
}
CLS_INLINE float cls_hmax(floatV v) {
#if VW == 1
    return v;
#else
    return __builtin_reduce_max(v);
#endif
}

__kernel void cull_tiles(__global const float* restrict gpx, __global const float* restrict gpy,
                         __global const float* restrict gpz, __global const float* restrict gnx,
                         __global const float* restrict gny, __global const float* restrict gnz,
                         __global const float* restrict gcov, const cls_frame frame,
                         __global const cls_pos_light* restrict points,
                         __global const cls_pos_light* restrict spots,
                         __global uint* restrict masks) {
    const uint tx = (uint)get_global_id(0), ty = (uint)get_global_id(1);
    const uint tiles_y = (frame.height + TILE_H - 1) / TILE_H;
    if (tx >= frame.tiles_x || ty >= tiles_y) return;
    floatV lo_x = (floatV)INFINITY, lo_y = (floatV)INFINITY, lo_z = (floatV)INFINITY;
    floatV hi_x = (floatV)-INFINITY, hi_y = (floatV)-INFINITY, hi_z = (floatV)-INFINITY;
    const uint y_end = min(frame.height, (ty + 1) * TILE_H);
    intV_lanes lane;
    for (int k = 0; k < VW; ++k) lane.s[k] = k;
    for (uint y = ty * TILE_H; y < y_end; ++y) {
        for (uint x = tx * TILE_W; x < min(frame.width, (tx + 1) * TILE_W); x += VW) {
            /* The last vector of the last row may reach past the padded arrays' end by
             * less than VW: clamp its start and mask the lanes outside the tile. */
            const size_t row = (size_t)y * frame.width;
            const size_t total = (size_t)frame.width * frame.height;
            const size_t padded = (total + 15u) / 16u * 16u; /* host: padded_pixels() */
            size_t i = row + x;
            int shift = 0;
            if (i + VW > padded) {
                shift = (int)(i + VW - padded);
                i -= (size_t)shift;
            }
            floatV px = VLOAD(0, gpx + i), py = VLOAD(0, gpy + i), pz = VLOAD(0, gpz + i);
            floatV nx = VLOAD(0, gnx + i), ny = VLOAD(0, gny + i), nz = VLOAD(0, gnz + i);
            intV k = lane.v - shift;
            intV lit = MASK(k >= 0) & MASK(k < (int)min((uint)VW, frame.width - x)) &
                       MASK(nx != 0.0f || ny != 0.0f || nz != 0.0f);
#if HAS_COVERAGE
            lit &= MASK(VLOAD(0, gcov + i) > 0.0f);
#else
            (void)gcov;
#endif
            lo_x = select(lo_x, fmin(lo_x, px), lit); hi_x = select(hi_x, fmax(hi_x, px), lit);
            lo_y = select(lo_y, fmin(lo_y, py), lit); hi_y = select(hi_y, fmax(hi_y, py), lit);
            lo_z = select(lo_z, fmin(lo_z, pz), lit); hi_z = select(hi_z, fmax(hi_z, pz), lit);
        }
    }
    const float bx0 = cls_hmin(lo_x), by0 = cls_hmin(lo_y), bz0 = cls_hmin(lo_z);
    const float bx1 = cls_hmax(hi_x), by1 = cls_hmax(hi_y), bz1 = cls_hmax(hi_z);
    __global uint* mask = masks + ((size_t)ty * frame.tiles_x + tx) * frame.cull_words;
    for (uint w = 0; w < frame.cull_words; ++w) mask[w] = 0u;
    if (!(bx0 <= bx1)) return; /* no lit pixel in this tile */
    const uint n = frame.n_point + frame.n_spot;
    uint word = 0u;
    for (uint j = 0; j < n; ++j) {
        __global const cls_pos_light* l = j < frame.n_point ? points + j : spots + (j - frame.n_point);
        bool reach = true;
        if (l->cull_radius > 0.0f) {
            /* Distance from the light to the box, in float: the radius is widened by a
             * relative margin so rounding never culls a light that reaches. */
            float sx = l->sx + l->slx, sy = l->sy + l->sly, sz = l->sz + l->slz;
            float dx = fmax(fmax(bx0 - sx, sx - bx1), 0.0f);
            float dy = fmax(fmax(by0 - sy, sy - by1), 0.0f);
            float dz = fmax(fmax(bz0 - sz, sz - bz1), 0.0f);
            float r = l->cull_radius * 1.0001f + 1e-6f * (fabs(sx) + fabs(sy) + fabs(sz));
            reach = dx * dx + dy * dy + dz * dz <= r * r;
        }
        if (reach) word |= 1u << (j & 31u);
        if ((j & 31u) == 31u || j + 1 == n) {
            mask[j >> 5] = word;
            word = 0u;
        }
    }
}
