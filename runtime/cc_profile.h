/*
 * cc_profile.h - firmware profiles: build options that leave out of the
 * runtime what a firmware does not call (docs/embedded.md, "Firmware
 * profiles").  Included by cc_real.h, so every runtime and scene file sees
 * the same options.  Set one profile for every file of the build (the scene,
 * the runtime, the firmware):
 *
 *   -DCC_PROFILE_TRACK   a tracking firmware: the bounds, cc_track, cc_eval,
 *                        cc_resample; no planner, no force-cap LP, paper mode
 *                        only, the cone's facets always enumerated, no
 *                        controllable-set table in the tick
 *   -DCC_PROFILE_PLAN    a planning firmware: the above with the planner and
 *                        both modes; no force-cap LP, facets enumerated, no
 *                        table, no joint-limit arcs in the planner
 *
 * or the finer options (0 or 1; a profile sets the ones it implies unless
 * they are given, so -DCC_PROFILE_TRACK -DCC_NO_CONSISTENT=0 keeps the
 * consistent mode):
 *
 *   CC_NO_PLANNER     no cc_plan, cc_replan, cc_integrate, cc_plan_size,
 *                     cc_config_default: a call of one fails to link
 *                     (undefined reference to cc_plan_left_out_by_CC_NO_PLANNER,
 *                     ...); cc_eval, cc_resample, cc_track stay
 *   CC_NO_LP          no simplex (runtime/cc_lp.c): with a force cap set (a
 *                     finite margin_fmax > 0) the bounds return
 *                     NAME_BAD_PARAM; without one every result is the full
 *                     build's
 *   CC_NO_CONSISTENT  the bounds in mode NAME_MODE_CONSISTENT return
 *                     NAME_BAD_ARG (no interval); paper mode unchanged
 *   CC_NO_TRACK_TABLE cc_track_set_table refuses a table (CC_BAD_ARG): the
 *                     tick never projects into one (runtime/cc_track.c)
 *   CC_NO_LIMIT_ARCS  the planner leaves out what only the robot's joint limits
 *                     need (runtime/cc_phase_plan_vlc.c): riding a velocity
 *                     limit's arc and switching at a corner of the
 *                     acceleration limits' max-velocity curve; a plan that
 *                     needs one fails with the planner's status (never a
 *                     wrong OK), every other plan is the full build's
 *   CC_COMPACT_TRIG   the float builds call the runtime's cc_sinf and cc_cosf
 *                     (runtime/cc_trig.h) for sin and cos: |x| <= 4096 rad,
 *                     less than one ulp from the exact value, NaN (a status)
 *                     outside; libm's exact reduction of any argument and its
 *                     table (about 2.7 KB on the M4F) are left out.  Results
 *                     differ from the full build's by the two functions'
 *                     rounding (tests/test_embedded.py bounds the difference);
 *                     double builds always call libm
 *   CC_CONE_USE_SIGNS=0  (runtime/cc_cone.c) every cone's facets enumerated,
 *                     not read from the signs: the same intervals to the bit,
 *                     less code and stack, more instructions per bounds call
 *
 * Whatever the other options, every result they keep is the full build's to
 * the bit (tests/test_embedded.py runs each profile under QEMU against the full
 * build, and with -DCC_COMPACT_TRIG=0 on the host to the bit).
 */
#ifndef CC_PROFILE_H
#define CC_PROFILE_H

#if defined(CC_PROFILE_TRACK) && defined(CC_PROFILE_PLAN)
#error "cc_profile.h: CC_PROFILE_TRACK and CC_PROFILE_PLAN are both defined: choose one firmware profile"
#endif

#if defined(CC_PROFILE_TRACK) || defined(CC_PROFILE_PLAN)
#define CC_PROFILE_ANY_ 1
#else
#define CC_PROFILE_ANY_ 0
#endif

#ifndef CC_NO_PLANNER
#ifdef CC_PROFILE_TRACK
#define CC_NO_PLANNER 1
#else
#define CC_NO_PLANNER 0
#endif
#endif

#ifndef CC_NO_LP
#define CC_NO_LP CC_PROFILE_ANY_
#endif

#ifndef CC_NO_CONSISTENT
#ifdef CC_PROFILE_TRACK
#define CC_NO_CONSISTENT 1
#else
#define CC_NO_CONSISTENT 0
#endif
#endif

/* the tick's projection into the controllable-set table (cc_track_set_table then refuses a table
 * with CC_BAD_ARG): out of both profiles, whose flash budgets it would exceed (docs/embedded.md);
 * -DCC_NO_TRACK_TABLE=0 keeps it */
#ifndef CC_NO_TRACK_TABLE
#define CC_NO_TRACK_TABLE CC_PROFILE_ANY_
#endif

/* the planner's joint-limit arcs (cc_phase_plan_vlc.c): out of both profiles;
 * -DCC_NO_LIMIT_ARCS=0 keeps them for a scene with joint velocity or
 * acceleration limits */
#ifndef CC_NO_LIMIT_ARCS
#define CC_NO_LIMIT_ARCS CC_PROFILE_ANY_
#endif

/* the compact sin and cos of runtime/cc_trig.c in float builds: in both profiles;
 * -DCC_COMPACT_TRIG=0 keeps libm's */
#ifndef CC_COMPACT_TRIG
#define CC_COMPACT_TRIG CC_PROFILE_ANY_
#endif

#if CC_PROFILE_ANY_ && !defined(CC_CONE_USE_SIGNS)
#define CC_CONE_USE_SIGNS 0
#endif

/* a planner function called in a build without the planner: a link error
 * that names the option */
#if CC_NO_PLANNER
#define cc_plan cc_plan_left_out_by_CC_NO_PLANNER
#define cc_replan cc_replan_left_out_by_CC_NO_PLANNER
#define cc_integrate cc_integrate_left_out_by_CC_NO_PLANNER
#define cc_plan_size cc_plan_size_left_out_by_CC_NO_PLANNER
#define cc_config_default cc_config_default_left_out_by_CC_NO_PLANNER
#endif

#endif /* CC_PROFILE_H */
