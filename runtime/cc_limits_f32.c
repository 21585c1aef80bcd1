/*
 * cc_limits_f32.c - the float build of cc_limits.c (functions cc_limits_*_f32), as cc_cone_f32.c.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_limits.c"
#else
typedef int cc_limits_f32_is_cc_limits_c; /* (ISO C wants a declaration in every file) */
#endif
