/* vertex.cl - the inputs of the other two shading frequencies.
 *
 * Gouraud shades every vertex: the host hands the vertex arrays to shade_deferred as
 * a one-row "G-buffer". Flat shades every facet once, at its centroid with its facet
 * normal: facet_points builds those points, one work-item per triangle, and
 * shade_deferred then evaluates the equation there. */
#include "common.cl"

__kernel void facet_points(__global const float* restrict vx, __global const float* restrict vy,
                           __global const float* restrict vz, __global const uint* restrict idx,
                           const uint n_tri, __global float* restrict px, __global float* restrict py,
                           __global float* restrict pz, __global float* restrict nx,
                           __global float* restrict ny, __global float* restrict nz) {
    const uint t = (uint)get_global_id(0);
    if (t >= n_tri) return;
    const uint a = idx[3 * t], b = idx[3 * t + 1], c = idx[3 * t + 2];
    const float3 p0 = (float3)(vx[a], vy[a], vz[a]);
    const float3 p1 = (float3)(vx[b], vy[b], vz[b]);
    const float3 p2 = (float3)(vx[c], vy[c], vz[c]);
    /* Centroid (1/3) sum p_i, summed in vertex order: (p0 + p1) + p2, then scaled. */
    const float3 centre = (p0 + p1 + p2) * (1.0f / 3.0f);
    /* Facet normal; its length does not matter (the shader normalises robustly). A
     * degenerate triangle gets a zero normal and so shades as background. */
    const float3 n = cross(p1 - p0, p2 - p0);
    px[t] = centre.x; py[t] = centre.y; pz[t] = centre.z;
    nx[t] = n.x; ny[t] = n.y; nz[t] = n.z;
}
