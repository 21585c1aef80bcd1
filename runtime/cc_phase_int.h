/*
 * cc_phase_int.h - declarations shared by the integrator's files (private:
 * not for callers; the API is cc_phase.h).
 *
 *   cc_phase_step.c    stepping and event location: the admissible set and
 *                      the policy, RK4 steps, jumps of the bounds, landing
 *                      at rest, one curve (cc_integrate), dense output
 *   cc_phase_plan*.c   planning: goal and forward curves, the MVC search,
 *                      the retreat search, the check of the knots (cc_plan),
 *                      warm starts (cc_replan); their own declarations are
 *                      in cc_phase_plan_int.h
 *   cc_phase_sample.c  sampling and evaluation (cc_eval, cc_resample)
 *   cc_phase_size.c    the buffer sizes a plan needs (cc_plan_size)
 */
#ifndef CC_PHASE_INT_H
#define CC_PHASE_INT_H

#include "cc_phase.h"

#include <limits.h>
#include <math.h>
#include <stddef.h>

/* ---- thresholds, each with its reason ----------------------------------- */
/* bisections of a crossing, a curve lookup or the MVC: 2^-60 of the
 * bracket, below the last place of any state in double */
#define CCP_BISECT_ITERS 60
/* bisections of a jump's place in a step (about 24 reach the crossing
 * width in double; the cap bounds the float case) */
#define CCP_JUMP_ITERS 40
/* a jump: the policy value departs from its linear trend by more than 4
 * times the trend's own change over the step (O(h^2) when smooth) ... */
#define CCP_JUMP_GAP CC_R(4.0)
/* ... plus 1e-6 (1 + |s_ddot|): departures below are rounding, not jumps */
#define CCP_JUMP_ABS CC_R(1e-6)
/* two jumps in one step: after locating one, look for an earlier one in
 * the part of the step before it, at most this many times (3 jumps within
 * one step of the paper's scene would be bounds rows crossing at one s) */
#define CCP_JUMP_MULTI 3
/* ... at a state 4 crossing widths before the jump found: clear of the
 * numerical layer next to it (about a crossing wide in float) */
#define CCP_JUMP_SEP CC_R(4.0)
/* ... departing there by more than a tenth of the departure at the step's
 * end (less: rounding, or the curve's own bend near rest, not a jump) */
#define CCP_JUMP_EARLIER CC_R(0.1)
/* ... and only behind a departure of 1e-3 (1 + |s_ddot|) or more: far above
 * the rounding of float bounds (3e-6 in the paper's scene near pi/2, which
 * passes the CCP_JUMP_ABS test and would be chased step after step) */
#define CCP_JUMP_MULTI_MIN CC_R(1e-3)
/* a trial is past the jump when it departs by more than half the jump */
#define CCP_JUMP_PAST CC_R(0.5)
/* the value steps by less than a quarter of the departure across the final
 * bracket: a smooth departure (no trend yet), not a jump */
#define CCP_JUMP_SMOOTH CC_R(0.25)
/* the jump's Euler crossing is at least 1e-7 of the step wide: beyond the
 * ~1e-12 numerical layer of a ratio whose denominator changes sign ... */
#define CCP_JUMP_WREL CC_R(1e-7)
/* ... and wide enough to move s, s_dot and t by 16 units in the last place
 * (in float 1e-7 of a step does not move them: the curve would stall) */
#define CCP_JUMP_ULPS CC_R(16.0)
/* kinks of the policy (docs/integrator.md, "Kinks") are detected and the
 * step cut there by default in double (the paper plans' duration errors at
 * dt = 1 ms fall from ~4e-8 to ~2e-9 s, for 1.2 to 1.4 times the bounds calls per plan); in float
 * (CC_SINGLE) not: the bounds' rounding (~3e-6 relative) is far above the
 * test's 1e-9 and would be taken for kinks, and float's own error (~3e-5 s
 * on fig3) is far above what the cuts gain.  -DCC_PHASE_KINKS=0 / 1 forces
 * either (tests/test_kinks.py builds both) */
#ifndef CC_PHASE_KINKS
#ifdef CC_SINGLE
#define CC_PHASE_KINKS 0
#else
#define CC_PHASE_KINKS 1
#endif
#endif
/* a kink (the slope of the policy value jumps: the active row of the max /
 * min changes): the step's chord slope departs from the trend by more than
 * 4 times the trend's own change over the last step (O(h) when smooth, O(1)
 * at a kink) ... */
#define CCP_KINK_GAP CC_R(4.0)
/* ... plus 1e-9 (1 + |s_ddot|) / h: slope changes below are rounding */
#define CCP_KINK_ABS CC_R(1e-9)
/* bisections of a kink's place (2^-20 of the step: then two line fits on
 * either side of it place it to O(h^4)) */
#define CCP_KINK_ITERS 20
/* two-line refinements of a kink's place (each squares its error) */
#define CCP_KINK_REFINE 4
/* a kink closer than 1e-6 of the step to its start is at the start: no cut */
#define CCP_KINK_MIN CC_R(1e-6)
/* a fixed s_ddot (and a knot's, in the final check) is admissible within
 * 4096 units in the last place: the rounding of a bound's evaluation */
#define CCP_FIXED_ULPS CC_R(4096.0)
/* landing on s_dot = 0: regula falsi iterations, and its stop when s_dot is
 * within 64 ulps of the step's start speed or the bracket within 4 ulps */
#define CCP_REST_ITERS 60
#define CCP_REST_ULPS CC_R(64.0)
#define CCP_REST_HULPS CC_R(4.0)
/* a time compensated sum step and a knot check's rounding: 64 ulps */
#define CCP_KNOT_ULPS CC_R(64.0)
/* the least step that moves s: 64 ulps of max(1, |s_min|, |s_max|) */
#define CCP_LEAST_ULPS CC_R(64.0)
/* a Hermite s_dot beyond its knots by more than a quarter of their range
 * (plus 4096 ulps) overshoots in a stiff interval: linear instead */
#define CCP_HERM_OVERSHOOT CC_R(0.25)
/* the MVC's central difference takes a quarter of the scan step */
#define CCP_MVC_DEL CC_R(0.25)
/* bisections of a sign change of g along the MVC (2^-30 of a scan step) */
#define CCP_MVC_REFINE_ITERS 30
/* the least capacity of traj and work: a start, a switch pair, an end */
#define CCP_MIN_CAP 8
/* resampling: more than 1e9 samples is a runaway period; the grid count
 * allows 16 ulps of T / period and the end point 4096 ulps of T */
#define CCP_MAX_SAMPLES CC_R(1e9)
#define CCP_GRID_ULPS CC_R(16.0)
#define CCP_END_ULPS CC_R(4096.0)
/* defaults of cc_config_default: the MVC scanned on a 2000-point grid of
 * the domain, the bracket of its bisection up to s_dot = 1e6, the
 * one-sided limit at rest 1e-9, a retreat probe every 16 knots, at most 64
 * probes (the stride grows to fit: the search stays O(1/dt)), and the
 * golden-section search over the brake time down to a bracket of 1e-6 s */
#define CCP_MVC_POINTS 2000
#define CCP_SD_CAP CC_R(1e6)
#define CCP_REST_EPS CC_R(1e-9)
#define CCP_REST_EPS_MAX CC_R(1e-3)
#define CCP_RETREAT_STRIDE 16
#define CCP_RETREAT_PROBES 64
#define CCP_RETREAT_TOL CC_R(1e-6)
/* a margin's fraction of an interval's width is below one half: at one half
 * or more every interval would shrink to nothing (or a point) */
#define CCP_MARGIN_FRAC_MAX CC_R(0.5)

/* ---- profiling (off by default) -----------------------------------------
 * -DCC_PHASE_PROF builds a profile hook into the planner: at the entry of each
 * part of the algorithm it calls cc_phase_prof(where) (CCP_PF_* below), which
 * a profiling harness defines (bench/bench_plan.c: it counts the bounds calls
 * per part) and which returns the part it replaces, restored on the way out.
 * Without the macro the hooks are empty and the runtime is unchanged. */
#define CCP_PF_ENDS      1  /* the ends' sets                               */
#define CCP_PF_GOAL      2  /* the goal curve                               */
#define CCP_PF_FORWARD   3  /* a forward curve's steps                      */
#define CCP_PF_MVC_SCAN  4  /* the MVC scan (g at each scan point)          */
#define CCP_PF_MVC_REF   5  /* the MVC: refining a sign change of g         */
#define CCP_PF_MVC_BACK  6  /* the MVC: backward curves from switch points  */
#define CCP_PF_RCURVE    7  /* the retreat's backward curve                 */
#define CCP_PF_RCAND     8  /* the retreat: braking-candidate tests         */
#define CCP_PF_BRAKE     9  /* the retreat: partial step, brake to rest     */
#define CCP_PF_CROSS    10  /* crossings (goal, MVC backward curve)         */
#define CCP_PF_CHECK    11  /* the final check of the knots                 */
#define CCP_PF_JUMP     12  /* (step level) jump search in a step           */
#define CCP_PF_REST     13  /* (step level) landing at rest                 */
#define CCP_PF_KINK     14  /* (step level) kink search                     */
#define CCP_PF_N        15
/* the search a part runs in (the hook's where >= 16 sets it) */
#define CCP_PF_DIRECT   16  /* the direct plan                              */
#define CCP_PF_PROBE    32  /* the retreat probes                           */
#define CCP_PF_SCAN     48  /* the retreat: candidates between the probes    */
#define CCP_PF_GOLDEN   64  /* the retreat: golden-section search, rebuild  */
#define CCP_PF_REBUILD  80  /* the direct plan rebuilt after the search     */
#define CCP_PF_POLISH   96  /* the retreat: the fine plans after the coarse pass */
#ifdef CC_PHASE_PROF
int cc_phase_prof(int where);
#define CCP_PROF_IN(v, w) int v = cc_phase_prof(w)
#define CCP_PROF_OUT(v) ((void)cc_phase_prof(v))
#else
#define CCP_PROF_IN(v, w) int v = 0
#define CCP_PROF_OUT(v) ((void)(v))
#endif

static inline int ccp_finite2(cc_real a, cc_real b) { return isfinite(a) && isfinite(b); }
static inline int ccp_sgn(cc_real x) { return (x > CC_R(0.0)) - (x < CC_R(0.0)); }

/* ---- shared state --------------------------------------------------------- */
/* one call's context (lives on the caller's stack) */
typedef struct {
    const cc_config *cfg;
    cc_bounds_fn bf;
    const void *ctx;
    int last_cb;          /* last non-zero status returned by bf           */
    int junk;             /* 1: bf returned malformed data at some call: the
                             result is CC_CB_ERROR whatever else happened
                             (a probe that swallows a failure, e.g. in a
                             bisection, must not swallow this one); 2:
                             the budget cfg->max_calls ran out, and the
                             search ends the same way with CC_BUDGET     */
    cc_real junk_s, junk_sd; /* where it first did                        */
    int *calls;           /* bounds calls so far: the result's n_calls     */
} ccp_ctx;

/* a curve being integrated: time direction, policy, and its compensated
 * time sum (reset where the curve starts anew) */
typedef struct {
    ccp_ctx *c;
    int dir;              /* +1 forward in time, -1 backward               */
    int policy;           /* CC_POLICY_*                                   */
    cc_real fx;           /* s_ddot of CC_POLICY_FIXED                     */
    int stop_at_rest;     /* land on s_dot = 0 and stop there              */
    cc_real tcomp;        /* compensation of the time sum                  */
    cc_real kslope, kt;   /* the trend passed to the last step, its end time */
    int kok;              /* kslope is the trend one step before (kinks)   */
} ccp_curve;

/* one step's end: k1 (its sdd is the step start's), landed at rest, cut at
 * a jump (then a_pre is the value just before it, the left limit) */
typedef struct {
    cc_knot k1;
    int at_rest, cut, kink;   /* kink: the step was shortened to end at one */
    cc_real a_pre;
    int a1_ok;                /* a1 is the policy value at k1 (the step whole) */
    cc_real a1;
} ccp_step;

/* how a segment ended: knots written, why (0: t_end, 1: at rest, -1:
 * failed), and the state where it stopped */
typedef struct {
    int n, why;
    cc_real fs, fsd;
} ccp_seg;

/* ---- cc_phase_step.c ------------------------------------------------------ */
void ccp_ctx_init(ccp_ctx *c, const cc_config *cfg, cc_bounds_fn bf, const void *ctx, cc_real s, cc_real sd, int *calls);
void ccp_curve_init(ccp_curve *cv, ccp_ctx *c, int dir, int policy, cc_real fx);
int ccp_eval_side(ccp_ctx *c, int policy, cc_real sdd_fixed, cc_real s, cc_real sd, int side, cc_real *sdd);
int ccp_eval(ccp_ctx *c, int policy, cc_real sdd_fixed, cc_real s, cc_real sd, cc_real *sdd);
int ccp_motion_side(int dir, cc_real sd, cc_real sdd);
cc_real ccp_trend(const cc_knot *kn, int i, int first);
int ccp_advance(ccp_curve *cv, const cc_knot *k0, cc_real slope, cc_real h, ccp_step *o);
int ccp_segment(ccp_curve *cv, cc_real t_end, cc_knot *kn, int cap, ccp_seg *o);
void ccp_interp(const cc_knot *k0, const cc_knot *k1, int dir, cc_real x,
                cc_real *s, cc_real *sd, cc_real *sdd, cc_real *t);
int ccp_curve_at(const cc_knot *kn, int n, int dir, int inc, cc_real s,
                 cc_real *sd, cc_real *t, int *seg);
int ccp_curve_below(const cc_knot *kn, int n, int inc, cc_real s, cc_real sd);
int ccp_interval_ok(const cc_knot *k0, const cc_knot *k1, cc_real dt);
void ccp_set_fail(cc_result *r, int st, int phase, cc_real s, cc_real sd, const ccp_ctx *c);
int ccp_junk_fail(cc_result *r, const ccp_ctx *c);
void ccp_res_init(cc_result *r);
cc_real ccp_least_step(cc_real s_min, cc_real s_max);
int ccp_check_cfg(const cc_config *cfg);

#endif /* CC_PHASE_INT_H */
