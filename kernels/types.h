/* types.h - the records that cross from the host to the kernels.
 *
 * Included by OpenCL C and by C++ (src/engine/engine.cpp), which static_asserts sizes and
 * offsets against this one definition. Only 32-bit float/uint fields, so layouts
 * agree without packing pragmas.
 *
 * Positions travel as hi/lo float pairs of a double: P - S_hi is exact when P and
 * S_hi are close (Sterbenz), and adding S_lo then gives a difference accurate to
 * about one float ulp even at 1e6 from the origin.
 */
#ifndef CLSHADE_TYPES_H
#define CLSHADE_TYPES_H

#ifdef __OPENCL_C_VERSION__
typedef uint cls_uint;
#else
#include <cstdint>
typedef std::uint32_t cls_uint;
#endif

/* Constants and option codes shared by the host and the kernels: the host emits the
 * option macros of common.cl (MATH_MODE, GB_FORMAT, FOG_MODE, TILE_H, CHUNKS, ...) with
 * these values, and the kernels compare against these names, never bare numbers. */
#define CLS_PIXEL_PADDING 16 /* planes hold a multiple of this many pixels; padding is background */
#define CLS_TILE_H 16        /* culling tile height in pixels */
#define CLS_TILE_W_MIN 16    /* culling tile width: max(this, VW * PIXVEC) */
#define CLS_CHUNKS_CPU 32    /* runs of VW * PIXVEC pixels per work-item without culling, VW > 1 */
#define CLS_NO_SHADOW 0xFFFFFFFFu /* a light record's vis_plane when the light is not shadowed */
#define CLS_VIS_PAD 64       /* bytes past each visibility plane's padded pixels (vector loads at row ends) */

/* MATH_MODE */
#define CLS_MATH_PRECISE 0
#define CLS_MATH_NATIVE 1
/* GB_FORMAT */
#define CLS_GB_FLOAT 0 /* float SoA positions and normals */
#define CLS_GB_HALF 1  /* half positions (relative to the frame origin) and unit normals */
#define CLS_GB_OCT16 2 /* float positions, octahedral 2 x 16-bit unit normals */
/* FOG_MODE (and cls_frame.fog_mode) */
#define CLS_FOG_RUNTIME (-1) /* the frame's fog_mode, read at run time (generic kernel) */
#define CLS_FOG_NONE 0
#define CLS_FOG_LINEAR 1
#define CLS_FOG_EXP 2
#define CLS_FOG_EXP2 3

/* cls_pos_light.tier: what the specialised program of the scene compiles in, so that the
 * general program (its ATT_GENERAL and HAS_RANGE -1) computes the same operations. */
#define CLS_TIER_ATT_GENERAL 1u
#define CLS_TIER_HAS_RANGE 2u

/* A directional light: L = -normalize(D), colour. 16 floats. */
typedef struct {
    float lx, ly, lz; /* unit vector towards the light */
    float r, g, b;    /* colour */
    cls_uint vis_plane; /* its plane of the visibility input (shadow.cl); CLS_NO_SHADOW: unshadowed */
    float aov_slot;     /* its split-output layer among the lights asked for (aov.cl); -1: none */
    float kd_r, kd_g, kd_b; /* colour times the uniform material's kd, ks (illumination.cl */
    float ks_r, ks_g, ks_b; /* FOLD_MATERIAL; 0 without one uniform material) */
    float pad2, pad3;
} cls_dir_light;

/* A positional light: point, spot, or one area-light sample. 32 floats.
 * att(d) = window(d) / (kc + kl de + kq de^2), de = max(d, radius);
 * window = clamp(1 - (d^2 inv_range2)^2, 0, 1)^2, inv_range2 = 0: no range. */
typedef struct {
    float sx, sy, sz;          /* position (hi part), relative to the frame origin */
    float slx, sly, slz;       /* position (lo part) */
    float r, g, b;             /* colour (area: per sample) */
    float kc, kl, kq;          /* attenuation coefficients */
    float radius;              /* de = max(d, radius) */
    float inv_range2;          /* 1 / range^2, 0 without a range */
    float ax, ay, az;          /* spot: unit axis (the way light travels); area: emitter normal m */
    float cos_outer;           /* spot: cos theta_o */
    float inv_cos_span;        /* spot: 1 / (cos theta_i - cos theta_o); 0: hard edge */
    float exponent;            /* spot: fall-off exponent e */
    float cull_radius;         /* range, or the threshold-culling radius; 0 = unbounded */
    cls_uint vis_plane;        /* its plane of the visibility input (shadow.cl); CLS_NO_SHADOW: unshadowed */
    cls_uint tier;             /* CLS_TIER_* bits: the scene's features, read by the general program */
    float aov_slot;            /* its split-output layer among the lights asked for (aov.cl); -1: none */
    float kd_r, kd_g, kd_b;    /* colour times the uniform material's kd, ks (illumination.cl */
    float ks_r, ks_g, ks_b;    /* FOLD_MATERIAL; 0 without one uniform material) */
    float pad2, pad3;
} cls_pos_light;

/* One material, ka premultiplied by the total ambient Ia (in double, on the host).
 * ka_kd = 1: ka follows a per-pixel kd (KD_PLANE), and ka_ia holds Ia itself. */
typedef struct {
    float ka_ia_r, ka_ia_g, ka_ia_b;
    float kd_r, kd_g, kd_b;
    float ks_r, ks_g, ks_b;
    float shininess;
    float ka_kd;
    cls_uint spec_int;         /* the integer shininess a specialised program compiles in (SPEC_INT), 0: none */
} cls_material;

/* Per-frame constants. */
typedef struct {
    float ex, ey, ez;          /* eye (hi), relative to the frame origin */
    float elx, ely, elz;       /* eye (lo) */
    float bg_r, bg_g, bg_b;    /* background colour */
    float fog_r, fog_g, fog_b; /* fog far colour */
    float fog_a, fog_b2;       /* linear: end, 1/(end-start) (0: step); exp/exp2: density */
    cls_uint width, height;    /* G-buffer size in pixels */
    cls_uint n_dir, n_point, n_spot, n_area; /* record counts (area: samples) */
    cls_uint n_materials;
    cls_uint tiles_x;          /* culling: tiles per row */
    cls_uint cull_words;       /* culling: 32-bit mask words per tile */
    cls_uint fog_mode;         /* a CLS_FOG_* code (read when FOG_MODE = CLS_FOG_RUNTIME) */
    cls_uint vis_stride;       /* bytes between planes of the visibility input (shadow.cl) */
} cls_frame;

#endif /* CLSHADE_TYPES_H */
