/*
 * cc_cone_f32.c - the float build of the cone library (cc_cone.c,
 * cc_cone_facets.c, cc_cone_rows.c, cc_cone_margins.c: functions
 * cc_cone_*_f32, in one translation unit), so that linking every
 * runtime/cc_*.c gives a float scene its library whatever the build's own
 * precision.  Under -DCC_SINGLE the four are already the float build, and
 * this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_cone.c"
#include "cc_cone_facets.c"
#include "cc_cone_rows.c"
#include "cc_cone_margins.c"
#else
typedef int cc_cone_f32_is_cc_cone_c; /* (ISO C wants a declaration in every file) */
#endif
