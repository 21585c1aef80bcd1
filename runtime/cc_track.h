/*
 * cc_track.h - a tracking controller for a planned time-scaling: each tick it
 * filters the measured object state, predicts it across the measurement's
 * latency, advances the plan's clock by time-scaling feedback and gives the
 * robot's command through the scene's controls callback, checked against the
 * scene's bounds callback.  C99, no heap, no recursion, no VLAs, no mutable
 * globals; all state in the caller's cc_track_state; every function returns a
 * status (CC_* of cc_phase.h).  Equations, API and limits: docs/tracking.md.
 *
 *   cc_track_config cfg;  cc_track_state ts;  cc_track_meas m;  cc_track_out o;
 *   cc_track_config_default(&cfg, 1e-3);
 *   cc_track_init(&ts, &cfg, traj, res.n_knots, NAME_cc_bounds_prepared, &bctx,
 *                 NAME_cc_controls_prepared, &bctx, NAME_NQ_R);
 *   optional, the controllable sets (Pham and Pham): cc_track_table_grid,
 *   cc_track_table_build, cc_track_set_table (docs/tracking.md, "The table")
 *   every period:  m.s = angle; m.t = stamp; m.has_sd = 0;
 *                  st = cc_track_tick(&ts, &m, now, &o);   -> o.qr, o.dqr, o.ddqr, o.flags
 */
#ifndef CC_TRACK_H
#define CC_TRACK_H

#include "cc_phase.h" /* cc_real, cc_knot, cc_bounds_fn, cc_controls_fn, CC_* statuses */

#ifdef __cplusplus
extern "C" {
#endif

#define CC_TRACK_MAX_NQ 16 /* most robot joints a command holds */
#define CC_TRACK_MAGIC 0x7472616b /* "trak": cc_track_state.magic once initialised */

/* ---- cc_track_out.flags: what the tick saw (bits, OR-ed) ---------------- */
#define CC_TRACK_DONE       1   /* the plan clock reached the plan's end: the
                                   command is the goal's (s_end, sd_end, 0)   */
#define CC_TRACK_BOUNDS     2   /* commanded s'' outside the admissible set at
                                   the commanded (s, s_dot) by more than
                                   bounds_tol (excess in out.bounds_excess)   */
#define CC_TRACK_MVC        4   /* admissible set empty at the commanded
                                   (s, s_dot): above the max-velocity curve   */
#define CC_TRACK_BOUNDS_ERR 8   /* bounds callback failed (out.bounds_status)  */
#define CC_TRACK_OFF_PLAN   16  /* |predicted s - plan's s at tau| > track_tol */
#define CC_TRACK_HOLD       32  /* the output is the safe hold (last commanded
                                   q_r, zero q_r_dot and q_r_ddot)            */
#define CC_TRACK_RATE_SAT   64  /* the rate law was clipped at rate_min or
                                   rate_max (or by the slew limit)            */
#define CC_TRACK_NO_MEAS    128 /* the measurement's timestamp equals the last
                                   one: no filter update, prediction only     */
#define CC_TRACK_CLIPPED    256 /* (cfg.clip) the commanded s'' was outside the
                                   admissible set and was clipped to its
                                   nearest admissible value by the rate's
                                   change                                     */
#define CC_TRACK_TABLE_CLIP 512 /* (table attached, clip) the commanded s''
                                   was moved so that the next state lies in
                                   the controllable set of the grid point
                                   ahead (Pham and Pham's projection), to a
                                   value other than the plain clip's (which
                                   sets CC_TRACK_CLIPPED)                     */
#define CC_TRACK_UNCTRL     1024 /* (table) the commanded state is outside the
                                   controllable sets: no admissible s'' puts
                                   the next state in K_j (by more than
                                   table tol); with clip the command is the
                                   admissible s'' whose next state is nearest
                                   K_j (above it: the hardest braking)       */
#define CC_TRACK_MEAS_OUT   2048 /* (table) the measured state (s_hat,
                                   sd_hat^2) lies outside K interpolated at
                                   s_hat by more than tol: with clip the
                                   command is the hardest admissible braking
                                   (above K) or acceleration (below K)       */
#define CC_TRACK_ACT        4096 /* never set by the tick: cc_track_act_update's
                                   answer that the response policy fired (the
                                   firmware stops or replans), OR-ed with the
                                   bits of the violation it counted           */

typedef struct {
    cc_real period;        /* nominal command period (s), > 0                  */
    cc_real dt_max;        /* longest accepted time between ticks (s), >= period
                              (default 10 periods); longer: CC_BAD_ARG         */
    cc_real time_constant; /* T of the rate law (s), > 0 (default 0.05)        */
    cc_real rate_min;      /* the rate law's target in [rate_min, rate_max],   */
    cc_real rate_max;      /*   0 <= rate_min <= 1 <= rate_max (0.5, 2); the
                              rate itself stays in [0, rate_max]            */
    cc_real rate_slew;     /* > 0: the rate law's |d rate / dt| at most this
                              (1/s; default 20; a clip may exceed it)       */
    cc_real speed_floor;   /* >= 0: no lead where |s_dot_plan| < this (0.05)   */
    cc_real alpha, beta;   /* alpha-beta filter gains: 0 < alpha <= 1,
                              0 <= beta < 4 - 2 alpha (defaults 0.1, 0.005,
                              Benedict-Bordner for a 1 kHz sensor)            */
    cc_real gamma;         /* in [0, 1]: weight of a measured s_dot (has_sd)   */
    cc_real latency;       /* >= 0: known delay added to now - t_meas (s; 0)   */
    cc_real latency_max;   /* > 0: oldest accepted measurement, now - t_meas +
                              latency (s; default 0.1); older: CC_BAD_ARG      */
    cc_real track_tol;     /* > 0: |s_hat - s_plan(tau)| above this sets
                              CC_TRACK_OFF_PLAN (default 0.05)                */
    cc_real bounds_tol;    /* >= 0: s'' outside the admissible set by more
                              than this sets CC_TRACK_BOUNDS (default 0)       */
    int clip;              /* 1 (default): clip s'' into the admissible set
                              through d rate/dt where |s_dot_plan| >=
                              speed_floor; 0: report only                   */
} cc_track_config;

/* One measurement of the object's path coordinate. */
typedef struct {
    cc_real s;     /* measured s                                             */
    cc_real sd;    /* measured s_dot (read only when has_sd != 0)            */
    cc_real t;     /* when it was measured (s, the clock of now)             */
    int has_sd;    /* 1: sd is a measurement, blended with weight gamma      */
} cc_track_meas;

/* The controller's state: written only by cc_track_init and cc_track_tick. */
typedef struct {
    cc_track_config cfg;
    const cc_knot *plan;
    int n;
    cc_bounds_fn bf;
    const void *bctx;
    cc_controls_fn cf;
    const void *cctx;
    int nq_r;
    int magic;             /* set by cc_track_init                             */
    int started;           /* 0 until the first accepted tick                  */
    long ticks;            /* accepted ticks                                   */
    cc_real tau;           /* plan clock                                       */
    cc_real rate;          /* d tau / dt at the last tick                      */
    cc_real rdot;          /* d rate / dt chosen at the last tick              */
    cc_real now;           /* time of the last accepted tick                   */
    cc_real t_meas;        /* timestamp of the filter state                    */
    cc_real x, v;          /* filtered s and s_dot at t_meas                   */
    cc_real a_cmd;         /* last commanded s'' (the filter's input)          */
    cc_real s_cmd;         /* last commanded s                                 */
    cc_real q_hold[CC_TRACK_MAX_NQ]; /* last commanded q_r                     */
    const struct cc_track_table_s *table; /* cc_track_set_table (NULL: none)   */
    cc_real table_t0;      /* plan time from which the table applies         */
} cc_track_state;

typedef struct {
    int flags;             /* CC_TRACK_* bits                                  */
    cc_real tau, rate;     /* plan clock and its rate                          */
    cc_real s, sd, sdd;    /* commanded phase state (s, s_dot, s'')            */
    cc_real s_hat, sd_hat; /* filtered measurement predicted to now            */
    cc_real lead;          /* e: the object's lead over the plan in time (s)   */
    cc_real track_err;     /* s_hat - s_plan(tau)                              */
    int bounds_status;     /* the bounds callback's status                     */
    cc_real bounds_excess; /* distance of sdd outside the admissible set (0
                              inside; +inf where the set is empty)            */
    /* the command: entries 0..nq_r-1 (a tick writes no others, the hold all) */
    cc_real qr[CC_TRACK_MAX_NQ], dqr[CC_TRACK_MAX_NQ], ddqr[CC_TRACK_MAX_NQ];
    /* with a table (else 0): distance in x = s_dot^2 of the best next state
     * outside K_j (commanded state), and of (s_hat, sd_hat^2) outside K at
     * s_hat (interpolated); table_j the grid point ahead (-1: not applied) */
    cc_real table_excess, meas_excess;
    int table_j;
} cc_track_out;

/* ---- the response policy (docs/tracking.md, "When to act") -------------
 * The tick reports what it sees and acts on nothing.  A firmware that must
 * know when to stop or replan calls cc_track_act_update after every tick
 * with the tick's status and output: a tick whose status is not CC_OK (its
 * output is the safe hold), or whose flags hold a bit of mask, continues a
 * run of violating ticks; any other tick ends the run.  When the run
 * reaches `ticks`, *act is CC_TRACK_ACT OR-ed with the bits seen over the
 * run (CC_TRACK_HOLD for a failed tick), `fired` counts it, and a new run
 * starts: the firmware acts once per `ticks` violating ticks.  Not called
 * by the tick (no cost in it); state in the caller's struct. */
typedef struct {
    int mask;              /* CC_TRACK_* bits that count (default OFF_PLAN |
                              MVC | UNCTRL); bits of the tick's flags only    */
    int ticks;             /* >= 1: consecutive violating ticks to act
                              (default 20: 20 ms at 1 kHz)                   */
    int run;               /* violating ticks in the current run             */
    int seen;              /* the bits seen over the current run             */
    long fired;            /* times the policy fired                         */
} cc_track_act;

/* mask and ticks the defaults, the counters 0.  CC_OK, CC_BAD_ARG (NULL). */
int cc_track_act_default(cc_track_act *a);

/* After a tick: *act = 0, or CC_TRACK_ACT | the run's bits (above).
 * CC_OK; CC_BAD_ARG (NULL, ticks < 1, mask 0 or with a bit that is not one
 * of the tick's flags, a negative counter: *act = 0 when act is valid, the
 * counters unchanged). */
int cc_track_act_update(cc_track_act *a, int tick_status, const cc_track_out *o, int *act);

/* Replanning (the planner's moving start: cc_replan from out.s_hat,
 * out.sd_hat): after cc_track_init of ts on the new plan, takes the filter
 * and clock state of from (the state that tracked the old plan: its last
 * tick's time, measurement time, filtered s and s_dot and last commanded
 * s''), so that the next tick continues the filter at the new plan's start
 * with rate 1.  ts and from may be the same object only if initialised
 * (then nothing changes).  CC_OK; CC_BAD_ARG (NULL, either not
 * initialised, other periods).  No callback, no allocation. */
int cc_track_take_filter(cc_track_state *ts, const cc_track_state *from);

/* ---- controllable sets (Pham and Pham; docs/tracking.md, "The table") ---
 * Over a grid s_0..s_N strictly monotone towards the goal (dir = sign of
 * s_N - s_0), K_i = [x_lo_i, x_hi_i] in x = s_dot^2 (s_dot of sign dir):
 * the states at s_i from which one s'' admissible at (s_i, dir sqrt(x))
 * (and at the state it reaches: cfg ends) reaches K_{i+1} at s_{i+1},
 * x_{i+1} = x + 2 s'' (s_{i+1} - s_i); K_N is the goal set.  Found backward by bisection on s_dot with the bounds
 * callback: every stored end is a state that passed that test.          */
typedef struct {
    cc_real sd_cap;        /* > 0: largest s_dot searched (default 50)        */
    cc_real sd_tol;        /* > 0: bisection stops at this width in s_dot
                              (default 1e-6)                                  */
    cc_real rest_eps;      /* > 0: x below rest_eps^2 is evaluated at s_dot =
                              dir rest_eps, the one-sided limit (1e-9)       */
    int n_verify;          /* 0..64: interior points of each K_i tested after
                              the bisection (default 4)                      */
    cc_real tol;           /* >= 0: the tick flags CC_TRACK_UNCTRL and
                              CC_TRACK_MEAS_OUT when a distance in x exceeds
                              tol (1 + x_hi) (default 0.02)                  */
    int ends;              /* 1 (default): each step's s'' admissible at both
                              its ends, (s_i, x) and (s_{i+1}, x + 2 s'' d);
                              0: at (s_i, x) only (TOPP-RA's collocation,
                              which overestimates braking arcs by O(d))    */
} cc_track_table_config;

typedef struct cc_track_table_s {
    const cc_real *s;      /* the grid (the caller's, n points)               */
    const cc_real *x_lo, *x_hi; /* the sets (the caller's buffers)            */
    int n;                 /* N + 1 >= 2                                       */
    int dir;               /* +1: s increases towards the goal, -1 decreases   */
    cc_real tol;           /* the configuration's tol                         */
    int fail_index;        /* grid index of a failed set (-1 when none)       */
    long bounds_calls;     /* callback calls the build made                   */
    int magic;             /* set by a successful build                       */
} cc_track_table;

int cc_track_table_config_default(cc_track_table_config *tc);

/* n_grid points s[0..n_grid-1] evenly over the plan's last monotone segment:
 * from the last knot before the goal whose s_dot is zero or points away from
 * the goal (the start, a rest, a reversal) to the goal.  *t_begin is that
 * knot's time (cc_track_set_table's t_begin).  CC_BAD_ARG (NULL, n < 2,
 * n_grid < 2, a segment of zero length), CC_NONFINITE, CC_MAX_STEPS (cap <
 * n_grid). */
int cc_track_table_grid(const cc_knot *plan, int n, int n_grid, cc_real *s, int cap, cc_real *t_begin);

/* The sets over grid s[0..n_grid-1] for goal set [x_goal_lo, x_goal_hi]
 * into x_lo, x_hi (capacity cap each; s, x_lo, x_hi must outlive tab).
 * CC_OK; CC_BAD_ARG (NULL, n_grid < 2 (N = 0), the grid not strictly
 * monotone (tab->fail_index the first bad point), a bad goal set or
 * configuration); CC_NONFINITE (a non-finite grid point, goal or field);
 * CC_MAX_STEPS (cap < n_grid); CC_INFEASIBLE (K_i empty: fail_index i);
 * a callback's failure status (fail_index i; malformed data CC_CB_ERROR).
 * No allocation; about 2 log2(sd_cap / sd_tol) + n_verify + 4 one-step
 * tests per point, each one callback call (ends = 0) or 2 to 7 (ends = 1). */
int cc_track_table_build(cc_track_table *tab, const cc_track_table_config *tc,
                         cc_bounds_fn bf, const void *bctx,
                         const cc_real *s, int n_grid, cc_real x_goal_lo, cc_real x_goal_hi,
                         cc_real *x_lo, cc_real *x_hi, int cap);

/* Attaches a built table to an initialised state (NULL detaches): the tick
 * applies it from plan time t_begin on, where the commanded s lies on the
 * grid before s_N.  The table must outlive the state.  CC_BAD_ARG (state not
 * initialised, table not built), CC_NONFINITE (t_begin). */
int cc_track_set_table(cc_track_state *ts, const cc_track_table *tab, cc_real t_begin);

/* Defaults for command period `period` (> 0, finite; else CC_BAD_ARG /
 * CC_NONFINITE, and cfg is filled with period 1e-3). */
int cc_track_config_default(cc_track_config *cfg, cc_real period);

/* CC_OK, CC_NONFINITE (a non-finite field) or CC_BAD_ARG (NULL, a field out
 * of its range: see cc_track_config). */
int cc_track_config_check(const cc_track_config *cfg);

/* Checks cfg and the plan (n >= 2 knots, finite, times non-decreasing, the
 * last after the first), copies cfg, keeps the pointers (plan, bctx and cctx
 * must outlive the state) and calls cf once at the plan's start (s0, 0, 0)
 * for the first hold command (its status passes through; nq_r in
 * 1..CC_TRACK_MAX_NQ). */
int cc_track_init(cc_track_state *ts, const cc_track_config *cfg,
                  const cc_knot *plan, int n,
                  cc_bounds_fn bf, const void *bctx,
                  cc_controls_fn cf, const void *cctx, int nq_r);

/* One control tick at time now with measurement m.  out is always written
 * when ts and out are valid.  Returns CC_OK (flags say what happened),
 * CC_NONFINITE (non-finite now / m->t: state unchanged; non-finite m->s or
 * used m->sd: the plan clock stops, the filter keeps its state; out is the
 * hold), CC_BAD_ARG (NULL, uninitialised state, now not after the last
 * tick, now - last > dt_max, m->t after now or before the last measurement,
 * a new measurement less than period / 16 after the last, now - m->t +
 * latency > latency_max: state unchanged, out is the hold), or the controls
 * callback's status (out is the hold, the plan clock stops). */
int cc_track_tick(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *out);

#ifdef __cplusplus
}
#endif
#endif /* CC_TRACK_H */
