/*
 * cc_cone_f32.c - the float build of cc_cone.c (functions cc_cone_*_f32),
 * so that linking every runtime/cc_*.c gives a float scene its library
 * whatever the build's own precision.  Under -DCC_SINGLE cc_cone.c is
 * already the float build, and this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_cone.c"
#else
typedef int cc_cone_f32_is_cc_cone_c; /* (ISO C wants a declaration in every file) */
#endif
