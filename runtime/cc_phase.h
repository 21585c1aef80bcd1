/*
 * cc_phase.h - scene-independent fixed-step phase-plane integrator.
 *
 * Time-scales a path s(t) using only a callback that returns the admissible
 * set of s_ddot at a phase-plane state (s, s_dot).  C99, no heap, no
 * recursion, no VLAs, no mutable globals; every function returns a status.
 * See docs/integrator.md for the scheme, its order and what is not done.
 *
 * Adapting a generated scene NAME (see docs/c-interface.md):
 *
 *   typedef struct { const NAME_params *p; int mode; } NAME_cc_ctx;
 *   static int NAME_cc_bounds(const void *ctx, double s, double sd,
 *                             double lohi[][2], int *n) {
 *       const NAME_cc_ctx *c = (const NAME_cc_ctx *)ctx;
 *       NAME_interval iv[NAME_MAX_INTERVALS]; int i, st;
 *       st = NAME_bounds(c->p, c->mode, s, sd, iv, n);
 *       for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = iv[i].lo; lohi[i][1] = iv[i].hi; }
 *       return st;
 *   }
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
 * e.g. generated/paper_pr_f32).  CC_R(x) spells a literal in cc_real. */
#ifdef CC_SINGLE
typedef float cc_real;
#define CC_R(x) (x##f)
#define CC_FABS fabsf
#define CC_SQRT sqrtf
#define CC_FLOOR floorf
#define CC_EPS 1.1920929e-07f      /* FLT_EPSILON */
#else
typedef double cc_real;
#define CC_R(x) (x)
#define CC_FABS fabs
#define CC_SQRT sqrt
#define CC_FLOOR floor
#define CC_EPS 2.220446049250313e-16 /* DBL_EPSILON */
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

/* Admissible s_ddot at (s, sd): writes *n (0..CC_MAX_INTERVALS) disjoint
 * sorted closed intervals lohi[i][0] <= lohi[i][1]; returns 0 when the set
 * is non-empty, 1 (INFEASIBLE, *n = 0) when empty, 2..7 otherwise. */
typedef int (*cc_bounds_fn)(const void *ctx, cc_real s, cc_real sd,
                            cc_real lohi[][2], int *n);

/* Robot commands at (s, sd, sdd); each array holds nq_r doubles (the
 * integrator passes the nq_r given to cc_resample).  Returns 0 on success. */
typedef int (*cc_controls_fn)(const void *ctx, cc_real s, cc_real sd, cc_real sdd,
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
                              the backward curve, then bisect (>= 1; 1 is a
                              full scan; default 16)                       */
    int    retreat_probes; /* at most this many probes (the stride grows to
                              fit; 0: no limit; default 64), which keeps
                              the search O(1/dt)                           */
    cc_real retreat_tol;   /* > 0: the golden-section search over the brake
                              time stops when its bracket is this narrow (s;
                              default 1e-6)                                */
} cc_config;

/* cc_config.allow_retreat.  A retreat is a plan that moves backward from the
 * start at rest with the least s_ddot, brakes with the greatest s_ddot to
 * rest, then goes forward as the direct plan does; cc_plan takes the fastest
 * over the brake time (docs/integrator.md). */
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

/* Plan a time-scaling from (s_start, sd_start) to (s_goal, sd_goal) with
 * s_goal > s_start, sd_start >= 0, sd_goal >= 0.  traj (capacity traj_cap)
 * receives the knots in time order; work (capacity work_cap) is scratch.
 * res receives the status, the failing state and the switch points. */
int cc_plan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
            cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
            cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
            cc_result *res);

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
 * receive nq_r values per sample (row k at offset k * nq_r).  cap is the
 * capacity in samples; CC_MAX_STEPS if too small.  A controls callback that
 * returns 0 with a non-finite value gives CC_CB_ERROR. */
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
