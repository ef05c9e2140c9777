/* mathlib.cl - the few transcendental functions the model needs, written so that
 * they vectorise (PoCL's implicit vectoriser does not vectorise pow/exp2/log2), with
 * their accuracy stated. MATH_MODE picks the variant:
 *   CLS_MATH_PRECISE: Cephes-style logf/expf (about 2 ulp each), an accurate 1/sqrt.
 *   CLS_MATH_NATIVE:  OpenCL native_* builtins.
 * References: S. L. Moshier, Cephes Math Library (logf.c, expf.c), the polynomials
 * of which are the classic single-precision minimax fits. */
#ifndef CLSHADE_MATHLIB_CL
#define CLSHADE_MATHLIB_CL

#include "common.cl"

#define LN2_HI 0.693359375f
#define LN2_LO -2.12194440e-4f
#define LOG2E 1.44269504088896341f
#define SQRT_HALF 0.70710678118654752f

/* Round to the nearest integer for |x| < 2^22, as a float and as an int: adding
 * 1.5 * 2^23 leaves the integer in the low mantissa bits. PoCL 3.1's rint() on vectors
 * is a dozen instructions; this is two. (Not under -cl-fast-relaxed-math, which may
 * fold (x + M) - M into x.) */
#define ROUND_MAGIC 12582912.0f
CLS_INLINE floatV cls_round(floatV x, intV* n) {
    floatV t = x + ROUND_MAGIC;
    *n = as_intV(t) - 0x4b400000;
    return t - ROUND_MAGIC;
}

/* 2^k for integer k in [-126, 127], from the exponent bits. */
CLS_INLINE floatV cls_pow2i(intV k) { return as_floatV((k + 127) << 23); }

/* A power of two that brings max(|x|,|y|,|z|) = m (m > 0, denormal included) into
 * [1, 4): used to normalise vectors of any length without overflow or underflow. */
CLS_INLINE floatV cls_rescale_for(floatV m) {
    intV e = (as_intV(m) >> 23) & 0xff;        /* biased exponent, 0 for denormals */
    intV field = clamp(254 - e, (intV)1, (intV)254);
    return as_floatV(field << 23);
}
/* The exact reciprocal of a cls_rescale_for() result (a power of two in [2^-126, 2^127]):
 * from the exponent bits, no division; 2^-127 is the denormal 0x00400000. */
CLS_INLINE floatV cls_unscale(floatV sc) {
    intV field = (as_intV(sc) >> 23) & 0xff;
    intV inv = 254 - field;
    return select(as_floatV(inv << 23), as_floatV((intV)0x00400000), MASK(inv == 0));
}

#if MATH_MODE == CLS_MATH_NATIVE
CLS_INLINE floatV cls_rsqrt(floatV x) { return native_rsqrt(x); }
CLS_INLINE floatV cls_recip(floatV x) { return native_recip(x); }
#elif VW == 16 && defined(__AVX512F__) && defined(__clang__)
/* AVX-512's 14-bit estimate (vrsqrt14ps) and one Newton step, e = 1 - x y^2 with one
 * rounding: |rel. error| < 1.5 * 2^-28 + rounding (about an ulp), at
 * a fraction of the cost of vsqrtps + vdivps. x must be a positive normal float (every
 * caller's is: normals and vectors are rescaled first, or the lane is masked). */
CLS_INLINE floatV cls_rsqrt(floatV x) {
    floatV y = __builtin_ia32_rsqrt14ps512_mask(x, (floatV)0.0f, (ushort)0xffff);
    floatV e = fma(-x * y, y, 1.0f);
    return fma(0.5f * y, e, y);
}
CLS_INLINE floatV cls_recip(floatV x) { return 1.0f / x; }
#else
/* Correctly rounded sqrt and divide (vsqrtps + vdivps). */
CLS_INLINE floatV cls_rsqrt(floatV x) { return 1.0f / sqrt(x); }
CLS_INLINE floatV cls_recip(floatV x) { return 1.0f / x; }
#endif

/* 1/sqrt(x) for a light's distance in cls_add_positional's direct path. */
CLS_INLINE floatV cls_rsqrt_light(floatV x) { return cls_rsqrt(x); }

/* Robust normalisation, the one way every direction is made unit (normal, view, light).
 * Vectors whose largest |component| m lies in [CLS_DIRECT_MIN, CLS_DIRECT_MAX] in every
 * lit lane are normalised directly: their squared length is then a normal float, and
 * components too small to square exactly do not matter (below 2^-46 of the length).
 * Any other finite vector, denormal components included, is first scaled by the power
 * of two cls_rescale_for(m), which brings m into [1, 4). */
#define CLS_DIRECT_MIN 0x1p-40f
#define CLS_DIRECT_MAX 0x1p40f
CLS_INLINE int cls_direct(floatV m, intV lit) {
    return !ANY(lit & ~MASK(m >= CLS_DIRECT_MIN && m <= CLS_DIRECT_MAX));
}
/* v / |v| for a v whose squared length *v2 is a normal float; *inv = 1 / |v|. */
CLS_INLINE cls_vec3V cls_unit(cls_vec3V v, floatV* v2, floatV* inv) {
    *v2 = cls_dot3(v, v);
    *inv = cls_rsqrt(*v2);
    return cls_scale3(v, *inv);
}
/* Any finite v with m = max |v_i| > 0: v * *sc, *sc = cls_rescale_for(m), has its
 * largest component in [1, 4) and so a normal squared length; cls_unit of it is the
 * direction of v, and |v| is cls_length_rescaled (m = 0 gives garbage: callers select
 * it away). */
CLS_INLINE cls_vec3V cls_rescaled(cls_vec3V v, floatV m, floatV* sc) {
    *sc = cls_rescale_for(m);
    return cls_scale3(v, *sc);
}
/* |v| from w = v * sc: w2 = |w|^2, inv = 1 / |w| (may be denormal). */
CLS_INLINE floatV cls_length_rescaled(floatV w2, floatV inv, floatV sc) { return (w2 * inv) * cls_unscale(sc); }

/* The Cephes logf polynomial's part of ln(1 + f) beyond f - f^2/2, for the reduced
 * argument f in [sqrt(1/2) - 1, sqrt(2) - 1): f^3 p(f), |rel. error| < 2e-7 on that
 * range. Both logs below take it (the same operations, so the same bits). */
CLS_INLINE floatV cls_log_poly(floatV f) {
    floatV z = f * f;
    floatV p = 7.0376836292e-2f;
    p = fma(p, f, -1.1514610310e-1f);
    p = fma(p, f, 1.1676998740e-1f);
    p = fma(p, f, -1.2420140846e-1f);
    p = fma(p, f, 1.4249322787e-1f);
    p = fma(p, f, -1.6668057665e-1f);
    p = fma(p, f, 2.0000714765e-1f);
    p = fma(p, f, -2.4999993993e-1f);
    p = fma(p, f, 3.3333331174e-1f);
    return f * z * p;
}

/* ln(x) for x = 1 - t in (0, 1], given t exactly: for x >= sqrt(1/2) the reduced
 * argument x - 1 is -t itself, so ln(1 - t) keeps full relative accuracy when t is
 * tiny (a cosine near 1 at shininess 1e6: 1 - cos = |R - V|^2 / 2, no cancellation).
 * x must be >= FLT_MIN. Cephes logf polynomial, |rel. error| < 2e-7 on the reduced range. */
CLS_INLINE floatV cls_log1m(floatV t, floatV x) {
    intV bits = as_intV(x);
    intV e = ((bits >> 23) & 0xff) - 126;           /* x = 2^e * m, m in [0.5, 1) */
    floatV m = as_floatV((bits & 0x007fffff) | 0x3f000000);
    intV small = MASK(m < SQRT_HALF);                      /* m in [sqrt(1/2), sqrt(2)) after: */
    e = select(e, e - 1, small);
    m = select(m, m + m, small);
    floatV f = m - 1.0f;                             /* exact (Sterbenz) */
    intV near1 = MASK(x >= SQRT_HALF);                     /* then e == 0 and f = -t */
    f = select(f, -t, near1);
    e = select(e, (intV)0, near1);
    floatV fe = convert_floatV(e);
    floatV z = f * f;
    floatV y = cls_log_poly(f);
    y = fma(fe, LN2_LO, y);
    y = fma(-0.5f, z, y);
    return f + y + fe * LN2_HI;
}

/* e^y for y <= 0; 0 below -87.3 (results under FLT_MIN flush to zero).
 * Cephes expf: |rel. error| < 2e-7. */
CLS_INLINE floatV cls_exp_neg(floatV y) {
    intV under = MASK(y < -87.33f);
    y = max(y, -87.33f);
    intV ni;
    floatV n = cls_round(y * LOG2E, &ni);
    floatV r = fma(n, -LN2_HI, y);
    r = fma(n, -LN2_LO, r);
    floatV p = 1.9875691500e-4f;
    p = fma(p, r, 1.3981999507e-3f);
    p = fma(p, r, 8.3334519073e-3f);
    p = fma(p, r, 4.1665795894e-2f);
    p = fma(p, r, 1.6666665459e-1f);
    p = fma(p, r, 5.0000001201e-1f);
    floatV er = fma(p, r * r, r) + 1.0f;
    floatV res = er * cls_pow2i(ni);
    return select(res, (floatV)0.0f, under);
}

/* x^s for a cosine x = 1 - t (t = 1 - x known accurately), docs/model.md's rules:
 * x <= 0 gives 0 for s > 0; x^0 = 1 for every x >= 0. */
CLS_INLINE floatV cls_pow_cos(floatV x, floatV t, floatV s) {
    intV zero_s = MASK(s == 0.0f);
    intV lit = MASK(x > 0.0f);
    floatV xs = max(x, 1.17549435e-38f);
#if MATH_MODE == CLS_MATH_NATIVE
    floatV r = native_powr(xs, s);
#else
    floatV r = cls_exp_neg(s * cls_log1m(t, xs));
#endif
    r = select((floatV)0.0f, r, lit);
    return select(r, (floatV)1.0f, zero_s);
}

/* ln(1 - t) for x = 1 - t >= sqrt(1/2): cls_log1m's own path there (e = 0, f = -t),
 * the same operations, so the same bits. */
CLS_INLINE floatV cls_log1m_near1(floatV t) {
    floatV f = -t;
    floatV z = f * f;
    floatV y = cls_log_poly(f);
    y = fma(-0.5f, z, y);
    return f + y;
}

/* The cosine below which x^s is exactly 0 in cls_pow_cos (its exp flushes e^y to 0 for
 * y < -87.33): x < e^(-88/s) gives s ln x < -88, with a margin far beyond the log's
 * rounding. Shininess 0 (x^0 = 1 everywhere): -2, below every cosine. Once per pixel. */
CLS_INLINE floatV cls_spec_skip_below(floatV s) {
    floatV s_pos = max(s, 1e-30f);
    return select(cls_exp_neg(-88.0f / s_pos), (floatV)-2.0f, MASK(s == 0.0f));
}

/* The specular lobe x^s, for the lanes `on` (others get any finite value or 0). With one
 * material whose shininess is a small integer (SPEC_INT = s, 1..64) the host compiles s
 * in (`spec_int`; the general program reads it from the material record, the same
 * multiplications) and x^s is a chain of at most 11 multiplications (binary powering): relative error
 * <= (2 log2(s)) ulp, about s times cheaper to tolerate than to compute exp(s ln x).
 * Otherwise cls_pow_cos, where some lane needs it: a lane with x <= x_min
 * (cls_spec_skip_below) is exactly 0, and a narrow lobe (s = 2000: x > 0.957) leaves most
 * groups of pixels with no lane to compute; where every such lane has x >= sqrt(1/2),
 * the log takes its near-1 path alone. */
CLS_INLINE floatV cls_spec_pow(floatV x, floatV t, floatV s, floatV x_min, intV on, const int spec_int) {
    if (spec_int > 0) { /* a constant, but in the general program (SPEC_INT -1) */
        /* Seven steps cover 1..64, straight-line code whether spec_int is a constant or
         * not (a loop with a run-time count would not unroll): a step past the top bit
         * (e = 0) changes nothing. */
        floatV base = max(x, 0.0f), result = (floatV)1.0f;
        int e = spec_int;
#define CLS_POW_STEP \
        if (e & 1) result *= base; \
        if (e > 1) base *= base; \
        e >>= 1;
        CLS_POW_STEP CLS_POW_STEP CLS_POW_STEP CLS_POW_STEP CLS_POW_STEP CLS_POW_STEP CLS_POW_STEP
#undef CLS_POW_STEP
        return result;
    }
    intV need = on & MASK(x > x_min);
    if (!ANY(need)) return (floatV)0.0f;
#if MATH_MODE == CLS_MATH_PRECISE
    if (ALL(~need | MASK(x >= SQRT_HALF)))
        return select((floatV)0.0f, cls_exp_neg(s * cls_log1m_near1(t)), need);
#endif
    return select((floatV)0.0f, cls_pow_cos(x, t, s), need);
}

/* max(c, 0)^e for the spot fall-off (c a cosine, e >= 0; e = 0 gives 1). */
CLS_INLINE floatV cls_pow_pos(floatV c, float e) {
    floatV t = 1.0f - c;
    return cls_pow_cos(c, t, (floatV)e);
}

#endif /* CLSHADE_MATHLIB_CL */
