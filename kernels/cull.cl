/* cull.cl - tiled light culling (issue: "leave out what a scene does not need").
 *
 * One work-item per TILE_W x TILE_H tile: the bounding box of the tile's lit positions,
 * loaded VW pixels at a time by the G-buffer loader the shading kernel uses
 * (gbuffer.cl), so the lit pixels are the same in every GB_FORMAT; then a
 * sphere-vs-box test for every point/spot light with a cull radius (its range, exact
 * since the range window is 0 beyond it; or a threshold radius). The result is a bit
 * mask per tile: bit j set = light j may reach the tile. Lights without a cull radius
 * are always set. Empty tiles get an empty mask. */
#include "gbuffer.cl"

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

__kernel void cull_tiles(__global const GB_POS_T* restrict gpx, __global const GB_POS_T* restrict gpy,
                         __global const GB_POS_T* restrict gpz, __global const GB_NRM_T* restrict gnx,
                         __global const GB_NRM_T* restrict gny, __global const GB_NRM_T* restrict gnz,
                         __global const float* restrict gcov, __global const float* restrict galpha,
                         const cls_frame frame,
                         __global const cls_pos_light* restrict points,
                         __global const cls_pos_light* restrict spots,
                         __global uint* restrict masks) {
    const uint tx = (uint)get_global_id(0), ty = (uint)get_global_id(1);
    const uint tiles_y = (frame.height + TILE_H - 1) / TILE_H;
    if (tx >= frame.tiles_x || ty >= tiles_y) return;
    cls_vec3V lo = cls_vec3((floatV)INFINITY, (floatV)INFINITY, (floatV)INFINITY);
    cls_vec3V hi = cls_vec3((floatV)-INFINITY, (floatV)-INFINITY, (floatV)-INFINITY);
    const uint y_end = min(frame.height, (ty + 1) * TILE_H), x_end = min(frame.width, (tx + 1) * TILE_W);
    for (uint y = ty * TILE_H; y < y_end; ++y) {
        const size_t row = (size_t)y * frame.width;
        for (uint x = tx * TILE_W; x < x_end; x += VW) {
            /* A partial group at the row's end is loaded lane by lane: nothing outside
             * the row is read. */
            cls_group q = cls_load_group(gpx, gpy, gpz, gnx, gny, gnz, gcov, galpha, row + x, min(VW, (int)(x_end - x)));
            lo.x = select(lo.x, fmin(lo.x, q.p.x), q.lit); hi.x = select(hi.x, fmax(hi.x, q.p.x), q.lit);
            lo.y = select(lo.y, fmin(lo.y, q.p.y), q.lit); hi.y = select(hi.y, fmax(hi.y, q.p.y), q.lit);
            lo.z = select(lo.z, fmin(lo.z, q.p.z), q.lit); hi.z = select(hi.z, fmax(hi.z, q.p.z), q.lit);
        }
    }
    const float bx0 = cls_hmin(lo.x), by0 = cls_hmin(lo.y), bz0 = cls_hmin(lo.z);
    const float bx1 = cls_hmax(hi.x), by1 = cls_hmax(hi.y), bz1 = cls_hmax(hi.z);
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
