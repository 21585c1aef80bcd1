/*
 * cc_lp_f32.c - the float build of cc_lp.c (functions cc_lp_*_f32), as
 * cc_cone_f32.c is of cc_cone.c.  Under -DCC_SINGLE cc_lp.c is already the
 * float build, and this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_lp.c"
#else
typedef int cc_lp_f32_is_cc_lp_c; /* (ISO C wants a declaration in every file) */
#endif
