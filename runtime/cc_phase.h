/*
 * cc_phase.h - scene-independent fixed-step phase-plane integrator.
 *
 * Time-scales a path s(t) using only a callback that returns the admissible
 * set of s_ddot at a phase-plane state (s, s_dot).  C99, no heap, no
 * recursion, no VLAs, no mutable globals; every function returns a status.
 * See docs/integrator.md for the scheme, its order and what is not done.
 *
 * A generated scene NAME ships the adaptors (see docs/c-interface.md):
 * NAME_cc_bounds (a cc_bounds_fn) and NAME_cc_controls (a cc_controls_fn,
 * which refuses an nq_r other than NAME_NQ_R), both with a
 * NAME_cc_ctx { const NAME_params *p; int mode; } as ctx:
 *
 *   NAME_cc_ctx c = { &params, NAME_MODE_PAPER };
 *   st = cc_plan(&cfg, NAME_cc_bounds, &c, s0, sd0, s1, sd1, traj, TCAP, work, WCAP, &res);
 *   st = cc_resample(traj, res.n_knots, period, NAME_cc_controls, &c, NAME_NQ_R,
 *                    samples, qr, dqr, ddqr, cap, &n_samples);
 *
 * The integrator's status codes 1..7 have the same values and meanings as
 * the generated NAME_* codes, so a callback's status passes through as is.
 */
#ifndef CC_PHASE_H
#define CC_PHASE_H

#ifdef __cplusplus
extern "C" {
#endif

/* ---- precision: one typedef ------------------------------------------
 * Define CC_SINGLE (e.g. -DCC_SINGLE) to build the runtime in float; the
 * callbacks then take and return float (use a float build of the scene,
 * e.g. generated/paper_pr_f32).  CC_R(x) spells a literal in cc_real (cc_real.h). */
#include "cc_real.h"
#if defined(CC_SINGLE) ? !CC_REAL_IS_FLOAT : CC_REAL_IS_FLOAT
#error "cc_phase.h and cc_cone.h are included with different precisions (CC_SINGLE)"
#endif

#define CC_MAX_INTERVALS 3   /* admissible s_ddot set: at most 3 intervals */
#define CC_MAX_SWITCHES 16   /* switch points reported in cc_result      */

/* ---- status codes (0..7 shared with the generated code) ---------------- */
#define CC_OK          0  /* success                                        */
#define CC_INFEASIBLE  1  /* admissible set empty (e.g. above the MVC)      */
#define CC_DOMAIN      2  /* state outside the path's domain                */
#define CC_NONFINITE   3  /* NaN / inf input or intermediate                */
#define CC_SINGULAR    4  /* passed through from the callback               */
#define CC_BAD_PARAM   5  /* passed through from the callback               */
#define CC_BAD_ARG     6  /* NULL pointer, bad config, bad capacity         */
#define CC_CONTACT     7  /* passed through from the callback               */
#define CC_MAX_STEPS   8  /* step budget or buffer capacity exhausted       */
#define CC_STUCK       9  /* came to rest (s_dot = 0) short of the goal     */
#define CC_NO_SWITCH  10  /* no switch point found on the max-velocity curve*/
#define CC_CB_ERROR   11  /* callback returned malformed data / unknown code
                             (at any call: cc_plan and cc_integrate then fail
                             even where the call was only a probe)          */
#define CC_NO_RETREAT 12  /* retreat search found no working switch         */
#define CC_COARSE_DT  13  /* the plan's knots contradict each other (s and
                             s_dot do not integrate each other within
                             CC_KNOT_RTOL) or a knot's s_ddot is not
                             admissible: lower dt                         */
#define CC_TWO_REVERSALS 14 /* no plan with at most one backward run from the
                             start exists, but one that goes forward to the
                             direct curve's rest point (fail_s) and retreats
                             from there does (two reversals of s_dot from
                             rest): not planned                           */
#define CC_START_INFEASIBLE 15 /* the admissible set of s_ddot at the start
                             (s_start, sd_start) is empty (at rest: the set
                             at s_dot = 0 itself, which in the consistent
                             mode holds a static equilibrium s_ddot = 0
                             where one exists); checked before any search */
#define CC_GOAL_INFEASIBLE 16 /* the same at the goal (s_goal, sd_goal),
                             after the start                              */
#define CC_BUDGET     17  /* bounds-call budget exhausted: cc_plan or
                             cc_replan would call the bounds more than
                             cfg->max_calls times (the search ends there:
                             no plan, never a partial one)              */

/* ---- policies ---------------------------------------------------------- */
#define CC_POLICY_MAX   0 /* greatest admissible s_ddot                     */
#define CC_POLICY_MIN   1 /* least admissible s_ddot                        */
#define CC_POLICY_FIXED 2 /* a given s_ddot (must be admissible)            */

/* ---- phases (where a failure happened, kind of a switch) --------------- */
#define CC_PH_NONE      0
#define CC_PH_GOAL      1 /* backward-in-time curve from the goal (min)     */
#define CC_PH_FORWARD   2 /* forward curve (policy)                         */
#define CC_PH_MVC       3 /* search along the max-velocity curve            */
#define CC_PH_MVC_BACK  4 /* backward (min) curve from an MVC switch point  */
#define CC_PH_RETREAT   5 /* backward motion from the start (s_dot < 0)     */
#define CC_PH_BRAKE     6 /* braking of the backward motion to rest         */
#define CC_PH_CHECK     7 /* the final check of a plan's knots (CC_COARSE_DT)*/

/* Consistency of a plan's knots (cc_plan returns CC_COARSE_DT otherwise).
 * Over every knot interval [k0, k1] of length h, the increment of s must
 * equal the integral of the cubic Hermite of s_dot that cc_eval uses,
 *   h (sd0 + sd1) / 2 + h^2 (sdd0 - sdd1) / 12,
 * within CC_KNOT_RTOL of the distance a full step dt travels at the
 * interval's speeds, dt (|sd0| + |sd1|) / 2 + dt^2 (|sdd0| + |sdd1|) / 12,
 * plus 64 units in the last place of s.  In the paper's scene the mismatch
 * is below 1e-6 of that at dt <= 20 ms and at most 0.015 at dt = 0.2 s; the
 * self-contradicting plans of dt = 0.3 s and 1 s (s at rest while s_dot
 * grows) are 0.56 to 0.77 off.  And the increment of s_dot must equal the
 * trapezoid h (sdd0 + sdd1) / 2 within CC_KNOT_VTOL of dt (|sdd0| +
 * |sdd1|) / 2 (plus 64 ulps of s_dot): a step whose mean s_ddot lies
 * between its ends' always passes (an Euler step too); one whose s_dot
 * rises by more than a step's worth while both ends say it falls does not
 * (a curve chattering at s_dot = 0, its RK stages on the other side of
 * rest).  Paper plans: at most 0.09 at dt <= 20 ms, 0.8 at 0.2 s; the
 * chatter 1.6.  Every knot's s_ddot must also lie in the callback's set at
 * the knot (within 4096 ulps; the first knot of a pair, a left limit, is
 * exempt, or checked in place of the second where the state lies on its
 * side of the jump: a curve integrated backward in time, reversed). */
#define CC_KNOT_RTOL CC_R(0.1)
#define CC_KNOT_VTOL CC_R(1.0)

/* Admissible s_ddot at (s, sd): writes *n (0..CC_MAX_INTERVALS) disjoint
 * sorted closed intervals lohi[i][0] <= lohi[i][1]; returns 0 when the set
 * is non-empty, 1 (INFEASIBLE, *n = 0) when empty, 2..7 otherwise. */
typedef int (*cc_bounds_fn)(const void *ctx, cc_real s, cc_real sd,
                            cc_real lohi[][2], int *n);

/* Robot commands at (s, sd, sdd): writes nq_r values to each of qr, dqr,
 * ddqr.  nq_r is the capacity of each array, the nq_r given to cc_resample;
 * a callback whose robot has a different number of joints must refuse it
 * (return CC_BAD_ARG, as the generated NAME_cc_controls does when nq_r !=
 * NAME_NQ_R) and write nothing.  Returns 0 on success. */
typedef int (*cc_controls_fn)(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r,
                              cc_real *qr, cc_real *dqr, cc_real *ddqr);

typedef struct { cc_real t, s, sd, sdd; } cc_knot;

typedef struct {
    cc_real s_min, s_max;  /* path domain (the callback may be stricter)     */
    cc_real dt;            /* fixed time step, > 0                           */
    int    policy;        /* forward policy: CC_POLICY_MAX or _FIXED        */
    cc_real sdd_fixed;     /* s_ddot for CC_POLICY_FIXED                     */
    int    allow_retreat; /* CC_RETREAT_* below: when to search the plans
                              that move backward first (default ALWAYS)    */
    int    max_switch_search; /* MVC: scan at most this many s points        */
    cc_real mvc_ds;        /* MVC scan step in s (> 0)                       */
    cc_real sd_cap;        /* bracket for the MVC bisection (> 0)            */
    cc_real rest_eps;      /* > 0: at s_dot = 0 the bounds are evaluated at
                              s_dot = +/-rest_eps on the side the curve
                              moves on (one-sided limit; default 1e-9)     */
    int    retreat_stride; /* retreat search: probe every this many knots of
                              the backward curve, then refine the best
                              (>= 1; 1 with retreat_probes 0 is a full scan;
                              default 16)                                  */
    int    retreat_probes; /* at most this many probes (the stride grows to
                              fit; 0: no limit; default 64), which keeps
                              the search O(1/dt)                           */
    cc_real retreat_tol;   /* > 0: the golden-section search over the brake
                              time stops when its bracket is this narrow (s;
                              default 1e-6)                                */
    cc_real sdd_margin;    /* >= 0 (default 0): a safety margin in s_ddot.  The
                              planner uses the callback's set shrunk at both
                              ends of every interval [lo, hi] by
                                m = sdd_margin + sdd_margin_frac (hi - lo),
                              i.e. [lo + m, hi - m]; an interval narrower
                              than 2 m is dropped (no interval left: the
                              state is INFEASIBLE for the planner, as where
                              the callback's set is empty).  Every curve,
                              the MVC, the retreat and the final check of
                              the knots use the shrunk set; zero margins
                              give exactly the plan without them           */
    cc_real sdd_margin_frac; /* in [0, 0.5) (default 0): the margin's part
                              proportional to each interval's width        */
    int    max_calls;     /* >= 0 (default 0: no cap): cc_plan and cc_replan
                              end with CC_BUDGET at the bounds call that
                              would be the (max_calls + 1)-th of the call
                              (a firmware's bound on a failing search's
                              time); a plan found within it is the plan
                              found without it, bit for bit.  cc_integrate
                              ignores it                                  */
} cc_config;

/* cc_config.allow_retreat.  A retreat is a plan that moves backward from the
 * start with the least s_ddot (a start moving forward first brakes to rest
 * with the least s_ddot and turns), brakes with the greatest s_ddot to
 * rest, then goes forward as the direct plan does; cc_plan takes the fastest
 * over the brake time (docs/integrator.md).  Directions are those towards
 * the goal ("forward") and away from it ("backward"). */
#define CC_RETREAT_NEVER   0 /* the direct plan only                        */
#define CC_RETREAT_IF_STUCK 1 /* retreats only when the direct plan fails   */
#define CC_RETREAT_ALWAYS  2 /* the fastest of the direct plan and every
                                retreat (from rest)                         */

typedef struct {
    cc_real t, s, sd;      /* where the switch happens                       */
    int    kind;          /* CC_SW_* below                                  */
} cc_switch;

#define CC_SW_ACC_TO_DEC   1 /* forward (policy) -> goal curve (min)       */
#define CC_SW_MVC_TOUCH    2 /* forward curve -> backward curve from MVC   */
#define CC_SW_MVC_POINT    3 /* switch point on the MVC: min -> max        */
#define CC_SW_RETREAT_BRAKE 4 /* backward acceleration -> braking (s_dot<0)*/
#define CC_SW_REST         5 /* at rest: braking -> forward                */
#define CC_SW_REVERSE      6 /* at rest: a start moving forward braked to
                                rest (least s_ddot) and turns backward     */

typedef struct {
    int    status;        /* CC_OK or why it failed                         */
    int    phase;         /* CC_PH_* where it failed (CC_PH_NONE on success,
                             and for CC_CB_ERROR, which may come from any
                             phase; fail_s/fail_sd is then the first state
                             at which the callback returned malformed data)*/
    int    cb_status;     /* last non-zero callback status (0 if none); for
                             CC_NO_RETREAT: what closed the backward curve */
    cc_real fail_s, fail_sd; /* state at which it failed                     */
    cc_real duration;      /* total time (valid when status == CC_OK)        */
    int    n_knots;       /* knots written to traj                          */
    int    n_switch;
    cc_switch sw[CC_MAX_SWITCHES];
    int    direct_status; /* status of the direct (no retreat) attempt      */
    int    retreat_candidates; /* retreat plans tried (braking states on the
                              backward curve: every retreat_stride-th, then
                              the golden-section search; rebuilding the
                              chosen plan counts again)                   */
    int    retreat_last;  /* status of the last failed retreat candidate    */
    cc_real retreat_t_lo, retreat_t_hi; /* the final bracket of the brake
                              time around the chosen one (0, 0 when the plan
                              does not retreat)                            */
    cc_real opt_gap;       /* how much faster than the returned plan a retreat
                              braking inside that bracket can be, if its
                              duration is convex there (secant bound; 0 when
                              the plan does not retreat, -1 when a bracket
                              end failed and nothing is bounded)            */
    int    n_calls;       /* bounds calls made (cc_plan, cc_replan and
                              cc_integrate; at most cfg->max_calls when
                              that is > 0 in cc_plan / cc_replan;
                              saturates at INT_MAX)                        */
} cc_result;

/* Fill cfg with defaults for the domain [s_min, s_max] and step dt. */
int cc_config_default(cc_config *cfg, cc_real s_min, cc_real s_max, cc_real dt);

/* Integrate one extremal/fixed curve with RK4 at fixed step dt.
 * dir = +1 forward in time, -1 backward in time; policy CC_POLICY_MAX/MIN/
 * FIXED.  Stops at t_end (last step shortened), at rest (if stop_at_rest and
 * s_dot changes sign: the last step is shortened to land on s_dot = 0), when
 * the set becomes empty, when s leaves [s_min, s_max], or after cap knots.
 * Knot times are |t| from the start (always increasing).  Knot sdd is the
 * policy's s_ddot at the knot.  Returns the stop reason (CC_OK at t_end or at
 * rest); *n receives the number of knots written (>= 1 if the start is ok). */
int cc_integrate(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
                 int dir, int policy, cc_real sdd_fixed,
                 cc_real s0, cc_real sd0, cc_real t_end, int stop_at_rest,
                 cc_knot *knots, int cap, int *n, cc_result *res);

/* Plan a time-scaling from (s_start, sd_start) to (s_goal, sd_goal), with
 * s_goal != s_start, sd_start of either sign, and sd_goal zero or of the
 * sign of s_goal - s_start (else CC_BAD_ARG).  A goal below the start is
 * planned as the same problem in -s (a change of variables of the bounds,
 * exact for any bounds: docs/integrator.md); a start moving away from the
 * goal brakes (at once, or after retreating further: the retreat search;
 * with CC_RETREAT_NEVER at once) and has no direct plan (direct_status
 * CC_STUCK).  traj (capacity traj_cap)
 * receives the knots in time order; work (capacity work_cap) is scratch.
 * res receives the status, the failing state and the switch points.
 * The plan does not depend on the capacities: with enough it is the same
 * plan, with too little CC_MAX_STEPS (at the first curve that does not fit;
 * the goal curve takes at most work_cap / 2).  OK only when the knots pass
 * the check of CC_KNOT_RTOL (else CC_COARSE_DT, phase CC_PH_CHECK or the
 * curve whose step failed).  The configuration is checked first (CC_BAD_ARG:
 * see check_cfg in cc_phase.c and docs/integrator.md). */
int cc_plan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
            cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
            cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
            cc_result *res);

/* Replan from a measured state (s_start, sd_start) near a previous plan
 * prev[0..n_prev-1] with result prev_res (cc_plan's or cc_replan's, OK, to
 * the same goal, with the same cfg, bounds and ctx: the caller's promise),
 * reusing what it knows (docs/integrator.md, "Replanning from a measured
 * state"): its goal curve from its switch to it (continued backward in time
 * only where a curve needs it), and, for a start moving backward near its
 * backward part, its braking curve and the plan from its rest point (the
 * least s_ddot until the braking curve through that rest point, or its
 * continuation, is met; brake there; its knots from there, moved in time).
 * The knots taken from prev are not checked again.  Otherwise the same
 * search as cc_plan's.  A prev that is not of use (NULL, not OK, another
 * goal, a non-finite knot or one out of time order, fewer than 32 knots of
 * work beyond n_prev + its n_switch) gives
 * cc_plan's result; so does a warm start that runs out of buffer
 * (CC_MAX_STEPS: then cc_plan with the whole of work).  prev may be traj
 * itself and prev_res res (replanning in place: both are read before
 * anything is written), but prev must not lie in work, whose top n_prev +
 * n_switch knots receive a copy of it and of its switches.
 * Arguments and statuses as cc_plan's; opt_gap is -1 where the rest point is
 * taken from prev (nothing is bounded), retreat_t_lo = retreat_t_hi the
 * brake time. */
int cc_replan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
              const cc_knot *prev, int n_prev, const cc_result *prev_res,
              cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
              cc_knot *traj, int traj_cap, cc_knot *work, int work_cap, cc_result *res);

/* ---- buffer sizes: a dry run (as CasADi's work-size queries) ----------- */
/* A planning problem: what cc_plan takes besides its buffers. */
typedef struct {
    const cc_config *cfg;
    cc_bounds_fn bf;
    const void *ctx;
    cc_real s_start, sd_start, s_goal, sd_goal;
} cc_problem;

/* The least capacities with which cc_plan solves pb.  Plans pb with the
 * caller's buffers (as large as can be afforded, e.g. on a host), then
 * bisects traj_cap and work_cap.  A plan does not depend on the capacities
 * (cc_plan), so with traj_cap >= *traj_need and work_cap >= *work_need
 * cc_plan returns this same plan, and with one less in either CC_MAX_STEPS.
 * Returns cc_plan's status with the full buffers (CC_MAX_STEPS: they are
 * too small themselves); *traj_need and *work_need are set when it is CC_OK
 * (else 0).  Costs about log2(traj_cap) + log2(work_cap) + 1 plans (the
 * callback must be a function of (s, s_dot) only).  The sizes hold for pb:
 * on a microcontroller, size static buffers from a dry run of each
 * parameter set on the host with the same precision, plus a margin
 * (docs/c-interface.md). */
int cc_plan_size(const cc_problem *pb, cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
                 int *traj_need, int *work_need);

/* State at time t on a planned trajectory (cubic Hermite between knots for s
 * and s_dot, linear for s_ddot within a knot interval).  s_ddot is
 * discontinuous at switches and at detected jumps of the bounds, where two
 * knots share a time and state (left limit first, then right limit); at
 * that time cc_eval returns the right limit, and s_ddot is never
 * interpolated across the pair. */
int cc_eval(const cc_knot *traj, int n, cc_real t, cc_knot *out);

/* Resample at t_k = k * period, k = 0..n_samples-1, up to and including the
 * end time (the last sample is the end point if it does not fall on the
 * grid).  samples[k] receives (t, s, sd, sdd); if cf != NULL, qr/dqr/ddqr
 * (each of cap * nq_r values) receive nq_r values per sample (row k at
 * offset k * nq_r), and cf is told nq_r.  cap is the capacity in samples;
 * CC_MAX_STEPS if too small.  A controls callback's status passes through
 * (NAME_cc_controls: CC_BAD_ARG when nq_r != NAME_NQ_R); one that returns 0
 * with a non-finite value gives CC_CB_ERROR. */
int cc_resample(const cc_knot *traj, int n, cc_real period,
                cc_controls_fn cf, const void *cctx, int nq_r,
                cc_knot *samples, cc_real *qr, cc_real *dqr, cc_real *ddqr,
                int cap, int *n_samples);

/* Human-readable name of a status (static string). */
const char *cc_status_str(int status);

#ifdef __cplusplus
}
#endif
#endif /* CC_PHASE_H */
