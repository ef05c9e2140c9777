/* common.cl - compile-time options, vector types and small helpers.
 *
 * Every option has its default here, so each .cl file compiles on its own
 * (clang -x cl -cl-std=CL1.2 -I kernels kernels/deferred.cl). The host writes a prolog
 * of #defines chosen from the scene's features (src/engine/features.cpp) and builds
 * the program in src/engine/engine.cpp (Engine::Impl::program_for). */
#ifndef CLSHADE_COMMON_CL
#define CLSHADE_COMMON_CL

#include "types.h"

/* Every option's default, together (CLBlast's level1.opencl keeps them so). The host's
 * prolog (src/engine/features.cpp, Features::defines) sets each of them; the codes and
 * constants come from types.h, which the host compiles too. */

/* Pixels per work-item: 16 fills an AVX-512 register; 1 suits GPUs. */
#ifndef VW
#define VW 16
#endif
/* Groups of VW pixels per work-item (independent chains for the out-of-order core). */
#ifndef PIXVEC
#define PIXVEC 2
#endif
/* Math: CLS_MATH_PRECISE (own accurate exp/log/rsqrt, mathlib.cl) or CLS_MATH_NATIVE
 * (native_* builtins). */
#ifndef MATH_MODE
#define MATH_MODE CLS_MATH_PRECISE
#endif
/* G-buffer: CLS_GB_FLOAT, CLS_GB_HALF or CLS_GB_OCT16 (gbuffer.cl). */
#ifndef GB_FORMAT
#define GB_FORMAT CLS_GB_FLOAT
#endif
/* Light counts: -1 = given at run time (generic); >= 0 compiled in. */
#ifndef N_DIR
#define N_DIR -1
#endif
#ifndef N_POINT
#define N_POINT -1
#endif
#ifndef N_SPOT
#define N_SPOT -1
#endif
#ifndef N_AREA
#define N_AREA -1
#endif
#ifndef HAS_SPECULAR
#define HAS_SPECULAR 1
#endif
/* 0 Phong (R.V), 1 Blinn-Phong (n.H) */
#ifndef SPEC_BLINN
#define SPEC_BLINN 0
#endif
/* One material whose shininess is an integer 1..64, compiled in (mathlib.cl
 * cls_spec_pow); 0: any shininess, read per pixel; -1 (the general program): the
 * material record's spec_int, the same operations at run time. */
#ifndef SPEC_INT
#define SPEC_INT 0
#endif
/* General attenuation (kc, kl, radius); 0: every light is 1/d^2 with r = 0. ATT_GENERAL
 * and HAS_RANGE -1 (the general program): each record's tier bits choose (lights.cl). */
#ifndef ATT_GENERAL
#define ATT_GENERAL 1
#endif
#ifndef HAS_RANGE
#define HAS_RANGE 1
#endif
/* Spot cones with a soft edge (any theta_i < theta_o) and with an exponent. */
#ifndef SPOT_SOFT
#define SPOT_SOFT 1
#endif
#ifndef SPOT_EXPONENT
#define SPOT_EXPONENT 1
#endif
/* Shadows: lights whose record has a vis_plane read their visibility (shadow.cl). */
#ifndef HAS_SHADOWS
#define HAS_SHADOWS 1
#endif
/* CLS_FOG_NONE, _LINEAR, _EXP, _EXP2; CLS_FOG_RUNTIME: the frame's fog_mode (generic). */
#ifndef FOG_MODE
#define FOG_MODE CLS_FOG_RUNTIME
#endif
#ifndef UNIFORM_MATERIAL
#define UNIFORM_MATERIAL 0
#endif
#ifndef HAS_COVERAGE
#define HAS_COVERAGE 1
#endif
/* Alpha coverage and per-pixel colour planes (coverage.cl): off unless the G-buffer has them. */
#ifndef HAS_ALPHA
#define HAS_ALPHA 0
#endif
#ifndef ALPHA_COMPOSITE
#define ALPHA_COMPOSITE 0
#endif
#ifndef KD_PLANE
#define KD_PLANE 0
#endif
#ifndef KS_PLANE
#define KS_PLANE 0
#endif
/* Tiled light culling of point/spot lights with a cull radius (cull.cl). */
#ifndef CULL
#define CULL 0
#endif
/* Split outputs (aov.cl): the layers asked for; all 0: no AOV code. */
#ifndef AOV_AMBIENT
#define AOV_AMBIENT 0
#endif
#ifndef AOV_DIFFUSE
#define AOV_DIFFUSE 0
#endif
#ifndef AOV_SPECULAR
#define AOV_SPECULAR 0
#endif
#ifndef AOV_LIGHTS
#define AOV_LIGHTS 0
#endif
/* AOV_DIRECT: each per-light layer is one light record, none culled (aov.cl). */
#ifndef AOV_DIRECT
#define AOV_DIRECT 0
#endif
#ifndef AOV_HALF
#define AOV_HALF 0
#endif
/* Colour records scaled beyond float range (aov.cl, records.cpp). */
#ifndef COLOR_SCALE
#define COLOR_SCALE 0
#endif

/* The layout, decided by the host from the options above (src/engine/program_key.hpp,
 * ProgramKey::prolog); the defaults are those of the defaults above. The kernels derive
 * no option macros of their own. */
/* Culling tiles of TILE_W x TILE_H pixels, one work-group each: a work-group is
 * TILE_W / (VW * PIXVEC) x TILE_H work-items; TILE_W = max(CLS_TILE_W_MIN, VW * PIXVEC). */
#ifndef TILE_H
#define TILE_H CLS_TILE_H
#endif
#ifndef TILE_W
#define TILE_W 32
#endif
/* Work per work-item without culling (deferred.cl). On a CPU (VW > 1) a work-group is
 * one work-item that loops over CHUNKS runs of PIXVEC x VW pixels: PoCL then has no
 * work-item loop to split into regions, which would spill the vector state to
 * per-item context arrays. On a GPU (VW = 1) every work-item shades one pixel (CHUNKS 1). */
#ifndef CHUNKS
#define CHUNKS CLS_CHUNKS_CPU
#endif
/* Split-output layers (aov.cl): AOV_COUNT in all, AOV_KEPT of them kept to the end of the
 * pass (without the per-light layers that AOV_DIRECT stores from the light loop). */
#ifndef AOV_COUNT
#define AOV_COUNT 0
#endif
#ifndef AOV_KEPT
#define AOV_KEPT 0
#endif
/* The flat dispatch of 16-wide groups (no CULL, VW 16): groups start at multiples of 16
 * pixels, so layers are stored group by group (aov.cl). */
#ifndef AOV_GROUPED
#define AOV_GROUPED 1
#endif
/* One material for every lane and no colour planes (aov.cl). */
#ifndef AOV_UNIFORM
#define AOV_UNIFORM 0
#endif
/* That material folded into each light's colour, with no layers and no colour scale
 * (illumination.cl). */
#ifndef FOLD_MATERIAL
#define FOLD_MATERIAL 0
#endif

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)

#if VW == 1
typedef float floatV;
typedef int intV;
typedef uint uintV;
#define VLOAD(i, p) ((p)[(i)])
#define VSTORE(v, i, p) ((p)[(i)] = (v))
#define VLOAD_HALF(i, p) vload_half((i), (p))
#define ANY(c) (c)
#define ALL(c) (c)
#define convert_floatV convert_float
#define convert_intV convert_int
#define convert_uintV convert_uint
#define as_floatV as_float
#define as_intV as_int
#define as_uintV as_uint
#define VW_SUFFIX
/* Comparison results as 0 / -1 masks in scalar code too, so ~, & and | work. */
#define MASK(c) (-(int)(c))
#else
typedef CAT(float, VW) floatV;
typedef CAT(int, VW) intV;
typedef CAT(uint, VW) uintV;
#define VLOAD(i, p) CAT(vload, VW)((i), (p))
#define VSTORE(v, i, p) CAT(vstore, VW)((v), (i), (p))
#define VLOAD_HALF(i, p) CAT(vload_half, VW)((i), (p))
/* any()/all() of a 0/-1 mask. PoCL 3.1's any()/all() test lane after lane with
 * branches; the reduction builtins let LLVM use one mask test (kortest). */
#if defined(__clang__) && __clang_major__ >= 14
#define ANY(c) (__builtin_reduce_or((intV)(c)) != 0)
#define ALL(c) (__builtin_reduce_or(~(intV)(c)) == 0)
#else
#define ANY(c) any(c)
#define ALL(c) all(c)
#endif
#define convert_floatV CAT(convert_float, VW)
#define convert_intV CAT(convert_int, VW)
#define convert_uintV CAT(convert_uint, VW)
#define as_floatV CAT(as_float, VW)
#define as_intV CAT(as_int, VW)
#define as_uintV CAT(as_uint, VW)
#define VW_SUFFIX VW
#define MASK(c) (c)
#endif

/* Lane access for the rare per-lane paths (gathers, partial stores). */
typedef union { floatV v; float s[VW]; } floatV_lanes;
typedef union { uintV v; uint s[VW]; } uintV_lanes;
typedef union { intV v; int s[VW]; } intV_lanes;

/* Everything on the hot path is inlined: a call passes 16-wide vectors through memory.
 * PoCL 3.1 runs no loop unrolling of its own, so every short constant loop on the hot
 * path (over PIXVEC groups, lanes, powering steps) carries `#pragma unroll`: left rolled,
 * its arrays stay in memory. */
#define CLS_INLINE inline __attribute__((always_inline))

#define FLT_BIG 3.402823466e+38f

/* Small vector types: a 3-vector and an RGB triple of VW lanes each. Their helpers keep
 * the order of operations that the kernels had written out by hand (the dot product is
 * fma(x, x', fma(y, y', z * z'))), so the images stay bit-identical. */
typedef struct { floatV x, y, z; } cls_vec3V;
typedef struct { floatV r, g, b; } cls_rgbV;

CLS_INLINE cls_vec3V cls_vec3(floatV x, floatV y, floatV z) {
    cls_vec3V v;
    v.x = x; v.y = y; v.z = z;
    return v;
}
CLS_INLINE cls_vec3V cls_add3(cls_vec3V a, cls_vec3V b) { return cls_vec3(a.x + b.x, a.y + b.y, a.z + b.z); }
CLS_INLINE cls_vec3V cls_sub3(cls_vec3V a, cls_vec3V b) { return cls_vec3(a.x - b.x, a.y - b.y, a.z - b.z); }
CLS_INLINE cls_vec3V cls_scale3(cls_vec3V a, floatV k) { return cls_vec3(a.x * k, a.y * k, a.z * k); }
CLS_INLINE floatV cls_dot3(cls_vec3V a, cls_vec3V b) { return fma(a.x, b.x, fma(a.y, b.y, a.z * b.z)); }
/* max(|x|, |y|, |z|) */
CLS_INLINE floatV cls_max_abs3(cls_vec3V a) { return max(fabs(a.x), max(fabs(a.y), fabs(a.z))); }
CLS_INLINE cls_vec3V cls_select3(cls_vec3V a, cls_vec3V b, intV c) {
    return cls_vec3(select(a.x, b.x, c), select(a.y, b.y, c), select(a.z, b.z, c));
}

CLS_INLINE cls_rgbV cls_rgb(floatV r, floatV g, floatV b) {
    cls_rgbV c;
    c.r = r; c.g = g; c.b = b;
    return c;
}
/* acc + k * (r, g, b), one fma per channel, for a light's colour (the same at every
 * lane; three floats, not a struct: the x86-64 ABI would pack a small struct into a
 * <2 x float> and a float, and the code would no longer be the same). */
CLS_INLINE cls_rgbV cls_rgb_fma(floatV k, float r, float g, float b, cls_rgbV acc) {
    return cls_rgb(fma(k, r, acc.r), fma(k, g, acc.g), fma(k, b, acc.b));
}
CLS_INLINE cls_rgbV cls_rgb_add(cls_rgbV a, cls_rgbV b) { return cls_rgb(a.r + b.r, a.g + b.g, a.b + b.b); }
CLS_INLINE cls_rgbV cls_rgb_min(cls_rgbV a, float m) { return cls_rgb(min(a.r, m), min(a.g, m), min(a.b, m)); }
CLS_INLINE cls_rgbV cls_rgb_select(cls_rgbV a, cls_rgbV b, intV c) {
    return cls_rgb(select(a.r, b.r, c), select(a.g, b.g, c), select(a.b, b.b, c));
}

/* A material at VW pixels (ka premultiplied by the total ambient, as in cls_material). */
typedef struct { cls_rgbV ka, kd, ks; } cls_materialV;

#endif /* CLSHADE_COMMON_CL */
