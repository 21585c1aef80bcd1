/*
 * cc_spline_f32.c - the float build of cc_spline.c (functions cc_spline_*_f32),
 * as cc_scene_f32.c is of cc_scene.c.  Under -DCC_SINGLE cc_spline.c is already
 * the float build, and this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_spline.c"
#else
typedef int cc_spline_f32_is_cc_spline_c; /* (ISO C wants a declaration in every file) */
#endif
