/*
 * cc_ik_f32.c - the float build of cc_ik.c (functions cc_ik_*_f32), as
 * cc_spline_f32.c is of cc_spline.c.  Under -DCC_SINGLE cc_ik.c is already the
 * float build, and this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_ik.c"
#else
typedef int cc_ik_f32_is_cc_ik_c; /* (ISO C wants a declaration in every file) */
#endif
