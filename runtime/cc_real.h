/*
 * cc_real.h - the one floating-point type of the runtime (cc_phase, cc_cone).
 *
 * cc_real is float where CC_SINGLE (or CC_CONE_SINGLE, the cone library's own
 * switch) is defined at the first inclusion, double otherwise. cc_phase.h and
 * cc_cone.h both include this header, and each refuses (#error) a translation
 * unit in which it would need the other precision.
 */
#ifndef CC_REAL_H
#define CC_REAL_H

#include "cc_profile.h" /* firmware profiles: CC_PROFILE_TRACK, CC_PROFILE_PLAN, CC_NO_* */
#include "cc_trig.h"   /* CC_SINF, CC_COSF: libm's or the compact ones (CC_COMPACT_TRIG) */

#if defined(CC_SINGLE) || defined(CC_CONE_SINGLE)
typedef float cc_real;
#define CC_REAL_IS_FLOAT 1
#else
typedef double cc_real;
#define CC_REAL_IS_FLOAT 0
#endif

/* One text for both precisions (the runtime, the generated scenes): a literal
 * CC_R(0.5) is (0.5f) or (0.5) (pasted, so exactly the literal of the precision),
 * CC_SIN(x) is CC_SINF(x) (sinf, or cc_sinf with CC_COMPACT_TRIG) or sin(x), CC_EPS the type's epsilon.  Use <math.h>. */
#if CC_REAL_IS_FLOAT
#define CC_R(x) (x##f)
#define CC_EPS 1.1920929e-07f /* FLT_EPSILON */
#define CC_FLOOR floorf
#define CC_SIN CC_SINF
#define CC_COS CC_COSF
#define CC_TAN tanf
#define CC_ASIN asinf
#define CC_ACOS acosf
#define CC_ATAN atanf
#define CC_ATAN2 atan2f
#define CC_SQRT sqrtf
#define CC_EXP expf
#define CC_LOG logf
#define CC_FABS fabsf
#define CC_POW powf
#else
#define CC_R(x) (x)
#define CC_EPS 2.220446049250313e-16 /* DBL_EPSILON */
#define CC_FLOOR floor
#define CC_SIN sin
#define CC_COS cos
#define CC_TAN tan
#define CC_ASIN asin
#define CC_ACOS acos
#define CC_ATAN atan
#define CC_ATAN2 atan2
#define CC_SQRT sqrt
#define CC_EXP exp
#define CC_LOG log
#define CC_FABS fabs
#define CC_POW pow
#endif

#endif /* CC_REAL_H */
