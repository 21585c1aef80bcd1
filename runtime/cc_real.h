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

#if defined(CC_SINGLE) || defined(CC_CONE_SINGLE)
typedef float cc_real;
#define CC_REAL_IS_FLOAT 1
#else
typedef double cc_real;
#define CC_REAL_IS_FLOAT 0
#endif

#endif /* CC_REAL_H */
