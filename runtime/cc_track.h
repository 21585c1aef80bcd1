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
 *                 NAME_cc_controls, &cctx, NAME_NQ_R);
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
} cc_track_out;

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
