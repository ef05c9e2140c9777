/* common.cl - compile-time options, vector types and small helpers.
 *
 * Every option has a default here, so each .cl file compiles on its own
 * (clang -x cl -I kernels kernels/deferred.cl). The host writes a prolog of
 * #defines chosen from the scene's features (host/program_cache.cpp). */
#ifndef CLSHADE_COMMON_CL
#define CLSHADE_COMMON_CL

#include "types.h"

/* Pixels per work-item: 16 fills an AVX-512 register; 1 suits GPUs. */
#ifndef VW
#define VW 16
#endif
/* Math: 0 precise (own accurate exp/log/rsqrt), 1 native_* builtins, 2 fast. */
#ifndef MATH_MODE
#define MATH_MODE 0
#endif
/* G-buffer: 0 float SoA, 1 half positions + normals, 2 float positions + oct16 normals. */
#ifndef GB_FORMAT
#define GB_FORMAT 0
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
/* General attenuation (kc, kl, radius); 0: every light is 1/d^2 with r = 0. */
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
/* 0 none, 1 linear, 2 exp, 3 exp2; -1: the frame's fog_mode at run time (generic) */
#ifndef FOG_MODE
#define FOG_MODE -1
#endif
#ifndef UNIFORM_MATERIAL
#define UNIFORM_MATERIAL 0
#endif
#ifndef HAS_COVERAGE
#define HAS_COVERAGE 1
#endif
/* Tiled light culling of point/spot lights with a cull radius. */
#ifndef CULL
#define CULL 0
#endif
/* Streaming (non-temporal) stores of the output image in the flat dispatch. */
#ifndef NT_STORE
#define NT_STORE 1
#endif
/* Groups of VW pixels per work-item (independent chains for the out-of-order core). */
#ifndef PIXVEC
#define PIXVEC 2
#endif
/* Culling tiles of TILE_W x TILE_H pixels, one work-group each: a work-group is
 * TILE_W / (VW * PIXVEC) x TILE_H work-items. */
#ifndef TILE_H
#define TILE_H 16
#endif
#ifndef TILE_W
#define TILE_W (VW * PIXVEC > 16 ? VW * PIXVEC : 16)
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
 * its arrays stay in memory (measured: 0.7 ms of a 3.2 ms 1-light frame). */
#define CLS_INLINE inline __attribute__((always_inline))

#define FLT_BIG 3.402823466e+38f

#endif /* CLSHADE_COMMON_CL */
