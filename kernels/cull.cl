/* cull.cl - tiled light culling (issue: "leave out what a scene does not need").
 *
 * One work-item per TILE_W x TILE_H tile: the bounding box of the tile's lit positions,
 * then a sphere-vs-box test for every point/spot light with a cull radius (its range,
 * exact since the range window is 0 beyond it; or a threshold radius). The result is a
 * bit mask per tile: bit j set = light j may reach the tile. Lights without a cull
 * radius are always set. Empty tiles (all background) get an empty mask. */
#include "common.cl"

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
    float lo_x = INFINITY, lo_y = INFINITY, lo_z = INFINITY;
    float hi_x = -INFINITY, hi_y = -INFINITY, hi_z = -INFINITY;
    const uint x_end = min(frame.width, (tx + 1) * TILE_W), y_end = min(frame.height, (ty + 1) * TILE_H);
    for (uint y = ty * TILE_H; y < y_end; ++y) {
        for (uint x = tx * TILE_W; x < x_end; ++x) {
            size_t i = (size_t)y * frame.width + x;
            bool lit = gnx[i] != 0.0f || gny[i] != 0.0f || gnz[i] != 0.0f;
#if HAS_COVERAGE
            lit = lit && gcov[i] > 0.0f;
#else
            (void)gcov;
#endif
            if (!lit) continue;
            lo_x = fmin(lo_x, gpx[i]); hi_x = fmax(hi_x, gpx[i]);
            lo_y = fmin(lo_y, gpy[i]); hi_y = fmax(hi_y, gpy[i]);
            lo_z = fmin(lo_z, gpz[i]); hi_z = fmax(hi_z, gpz[i]);
        }
    }
    __global uint* mask = masks + ((size_t)ty * frame.tiles_x + tx) * frame.cull_words;
    for (uint w = 0; w < frame.cull_words; ++w) mask[w] = 0u;
    if (!(lo_x <= hi_x)) return; /* no lit pixel in this tile */
    const uint n = frame.n_point + frame.n_spot;
    for (uint j = 0; j < n; ++j) {
        __global const cls_pos_light* l = j < frame.n_point ? points + j : spots + (j - frame.n_point);
        bool reach = true;
        if (l->cull_radius > 0.0f) {
            /* Distance from the light to the box, in float: the box is widened by a
             * relative margin so rounding never culls a light that reaches. */
            float sx = l->sx + l->slx, sy = l->sy + l->sly, sz = l->sz + l->slz;
            float dx = fmax(fmax(lo_x - sx, sx - hi_x), 0.0f);
            float dy = fmax(fmax(lo_y - sy, sy - hi_y), 0.0f);
            float dz = fmax(fmax(lo_z - sz, sz - hi_z), 0.0f);
            float r = l->cull_radius * 1.0001f + 1e-6f * (fabs(sx) + fabs(sy) + fabs(sz));
            reach = dx * dx + dy * dy + dz * dz <= r * r;
        }
        if (reach) mask[j >> 5] |= 1u << (j & 31u);
    }
}
