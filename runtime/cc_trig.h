/*
 * cc_trig.h - compact single-precision sine and cosine for firmware builds
 * (docs/embedded.md, "Firmware profiles").
 *
 * libm's sinf and cosf reduce any finite argument modulo pi/2 exactly, with a
 * table of 2/pi's bits: on the Cortex-M4F that reduction and its table are
 * about 2.7 KB of the 4.3 KB of libm a firmware links.  cc_sinf and cc_cosf
 * reduce with a three-part pi/2 (Cody and Waite), exact for the arguments they
 * accept, |x| <= CC_TRIG_MAX rad, and evaluate Taylor polynomials of degree 9
 * and 10 on [-pi/4, pi/4] with the reduction's tail: less than one unit in the
 * last place from the exact value (tests/test_trig.py compares every float of
 * [2^-12, 4] and a sample up to CC_TRIG_MAX with the double sin and cos).
 * Outside that range, and for NaN and infinities, they return NaN, which the
 * bounds and the planner report as a status (never a silent number).
 *
 * With CC_COMPACT_TRIG (1 in both firmware profiles, cc_profile.h) the float
 * builds of the scene and the runtime call them in place of sinf and cosf
 * (CC_SINF, CC_COSF below, and CC_SIN, CC_COS of cc_real.h); double builds
 * always call libm.
 */
#ifndef CC_TRIG_H
#define CC_TRIG_H

#include "cc_profile.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CC_TRIG_MAX 4096.0f /* largest |x| (rad) cc_sinf and cc_cosf accept */

float cc_sinf(float x); /* sin(x); NaN where |x| > CC_TRIG_MAX or x is NaN */
float cc_cosf(float x); /* cos(x); NaN where |x| > CC_TRIG_MAX or x is NaN */

#if CC_COMPACT_TRIG
#define CC_SINF cc_sinf
#define CC_COSF cc_cosf
#else
#define CC_SINF sinf
#define CC_COSF cosf
#endif

#ifdef __cplusplus
}
#endif

#endif /* CC_TRIG_H */
