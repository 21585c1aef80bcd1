/*
 * cc_scene_f32.c - the float build of cc_scene.c (functions cc_scene_*_f32),
 * as cc_cone_f32.c is of cc_cone.c.  Under -DCC_SINGLE cc_scene.c is already
 * the float build, and this file adds nothing.
 */
#ifndef CC_SINGLE
#define CC_CONE_SINGLE
#include "cc_scene.c"
#else
typedef int cc_scene_f32_is_cc_scene_c; /* (ISO C wants a declaration in every file) */
#endif
