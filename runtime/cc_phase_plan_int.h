/*
 * cc_phase_plan_int.h - declarations shared by the planner's files (private:
 * not for callers; the API is cc_phase.h, the integrator's own declarations
 * are in cc_phase_int.h).
 *
 *   cc_phase_plan.c          cc_plan and cc_config_default: the arguments, the
 *                            direct plan, the backward start's choice, the
 *                            mirror for a goal below the start, the final check
 *                            of the knots
 *   cc_phase_plan_goal.c     the goal curve, the forward curve to it and their
 *                            switch (Sec. V-B), the search along the MVC (Bobrow)
 *   cc_phase_plan_retreat.c  the retreat search (a backward start, Fig 4)
 *   cc_phase_plan_warm.c     warm-started replanning (cc_replan)
 *   cc_phase_plan_vlc.c      velocity-limit arcs, and the MVC's corners at
 *                            a zero of a joint's q_i'(s) (singular points)
 */
#ifndef CC_PHASE_PLAN_INT_H
#define CC_PHASE_PLAN_INT_H

#include "cc_phase_int.h"

/* ------------------------------------------------------------------------ */
/* planner state                                                            */
/* ------------------------------------------------------------------------ */
typedef struct plan_s {
    ccp_ctx *c;
    cc_knot *traj; int cap; int n;
    const cc_knot *B; int nB;   /* goal curve, reversed time, s decreasing */
    cc_knot *scratch; int scap;  /* for MVC backward curves               */
    cc_real s_goal, sd_goal;
    int B_rest;                  /* goal curve came back to rest          */
    cc_real t_limit;             /* a forward curve past this time stops
                                    with CCP_SLOWER (a retreat probe that is
                                    already slower than the best plan)    */
    cc_result *res;
    /* cc_replan (all 0 in cc_plan, where B_room = nB): */
    cc_knot *Bw;                 /* B's storage (its capacity: B_room)    */
    int B_cut;                   /* B is the previous plan's goal curve from
                                    its crossing on, not yet ended by itself:
                                    extended where a curve needs more     */
    int B_room;                  /* work knots before the retreat's part   */
    int nB_ok;                   /* B[0..nB_ok-1] were checked before     */
    int n_ok_tail;               /* the last n_ok_tail knots of traj were
                                    checked in the previous plan (or in the
                                    retreat search)                       */
    int n_head;                  /* each knot of traj[0..n_head-1] that
                                    moves holds an end of the set (or the
                                    fixed policy's value) at its own state:
                                    a retreat's curves before its crossing
                                    of the goal curve (ccp_try_at), the
                                    polish's check skips them           */
    int (*extend)(struct plan_s *P, cc_real s_to); /* extend_goal where B_cut
                                    (set by warm_goal: cc_plan alone does not
                                    link it)                              */
} plan;

/* the reused goal curve is extended this many steps at a time */
#define CCP_EXT_STEPS CC_R(32.0)

/* internal: a retreat probe abandoned because it is slower than the best
 * plan so far (never returned by the API) */
#define CCP_SLOWER (-1)
/* the duration of a retreat that fails */
#define CCP_BIG CC_R(1e30)
/* golden-section ratio 2 - phi */
#define CCP_GOLD CC_R(0.3819660112501051)
/* the lower bound of retreat_floor is used with this relative slack (the
 * rounding and the O(dt^4) quadrature of two curves' times; far above) */
#define CCP_FLOOR_SLACK CC_R(1e-6)
/* golden-section steps at most (the bracket shrinks by 0.618 per step) */
#define CCP_GOLD_ITERS 200
/* the retreat search's coarse pass plans at this many times dt ... */
#define CCP_COARSE_K CC_R(4.0)
/* ... and its duration at the minimiser must be the fine plan's within 1e-3
 * (relative; the O((K dt)^4) error is ~1e-6 at dt = 1 ms) */
#define CCP_COARSE_TRUST CC_R(1e-3)
/* the polish's Newton steps at most */
#define CCP_POLISH_ITERS 6
/* ... the first of them, without a curvature from the probes, 8 h long */
#define CCP_POLISH_PROBE CC_R(8.0)
/* durations within 256 ulps of each other differ by rounding (polish_noise) */
#define CCP_POLISH_NOISE CC_R(256.0)

/* the backward curve A[0..nA-1], its braking candidates before kend, and
 * the search's state: the best plan so far and its neighbouring probes */
typedef struct {
    const cc_knot *A;
    int nA, kbeg, kend, stride; /* candidates: A[kbeg..kend-1]             */
    int krev;             /* > 0: A[krev] is the rest point where a start
                             moving forward (s_dot > 0) turned backward  */
    int last;             /* status of the last failed candidate           */
    cc_real T_best;       /* the best duration so far (CCP_BIG: none)      */
    int kb, kb_prev, kb_next;  /* best probe, the probes before and after it */
    cc_real Ta, Tb;       /* their durations (CCP_BIG: failed, or none)    */
    cc_real tau0;         /* a lower bound on the time every retreat needs
                             after its brake time (goal_time)         */
    int built;            /* traj holds the best plan                      */
    int coarse;           /* the coarse pass (retreat_search): no rebuild  */
    cc_real tbx;          /* the brake time of the best plan (Brent's x)   */
    cc_real curv;         /* T's curvature from the best probe's neighbours */
} rsearch;

/* Brent's minimisation state over the brake time: the bracket [a, b], the
 * best point x, the second best w, the one before v, their durations, and
 * the last two steps d, e */
typedef struct { cc_real a, b, x, w, v, fa, fx, fb, fw, fv, d, e; } brent;

/* A problem's ends: (s, s_dot) at the start and at the goal. */
typedef struct { cc_real s0, sd0, s1, sd1; } ccp_ends;

/* the buffers cc_plan was given */
typedef struct { cc_knot *traj; int traj_cap; cc_knot *work; int work_cap; } plan_bufs;

/* cc_replan: the previous plan in the planning variable (mirrored when the
 * goal lies below the start: a copy in work), its switches as given */
typedef struct prev_plan_s prev_plan;
struct prev_plan_s {
    const cc_knot *K; int n;       /* its knots                                */
    const cc_knot *sw; int nsw;    /* its switches, as knots in work (t, s,
                                      s_dot in the caller's variable, kind) */
    cc_real sg;                    /* +1, or -1 when mirrored                 */
    /* the warm start's steps (warm_goal, warm_brake), called through these
     * so that a firmware calling cc_plan only does not link them */
    int (*goal)(plan *P, cc_knot *work, int work_cap, const prev_plan *pv);
    int (*brake)(plan *P, const prev_plan *pv, cc_knot *A, int cap);
};

/* ---- cc_phase_plan_goal.c ------------------------------------------------ */
/* offsets below the MVC at which the backward curve from a switch point is
 * tried, in turn: on the MVC itself the set is a single point or empty */
#define CCP_MVC_OFFSETS { CC_R(1e-9), CC_R(1e-6), CC_R(1e-4), CC_R(1e-2) }
/* a backward curve's step that contradicts its ends is halved at most this
 * many times (ccp_mvc_back) */
#define CCP_BACK_HALVINGS 40
/* mvc_try looks for a corner of the MVC (ccp_mvc_vertex) when the backward
 * curves from the first this many offsets fail */
#define CCP_VERTEX_AFTER 2
int ccp_add_switch(plan *P, cc_real t, cc_real s, cc_real sd, int kind);
int ccp_fail(const plan *P, int st, int ph, cc_real s, cc_real sd);
cc_real ccp_goal_time(const plan *P, cc_real s_star);
int ccp_goal_cross(plan *P, const cc_knot *k0, const cc_knot *kx);
int ccp_forward_to_goal(plan *P);
int ccp_extend_goal(plan *P, cc_real s_to);
cc_real ccp_goal_diff(const plan *P, cc_real s, cc_real sd);
int ccp_join_goal(plan *P, cc_real t_c, cc_real s_c, cc_real sd_c, cc_real sddf);
int ccp_mvc_sd(plan *P, cc_real s, cc_real sd_hint, cc_real *sdm);
int ccp_mvc_back(plan *P, int f0, cc_real ss, cc_real sds);
int ccp_mvc_switch(plan *P, int f0, cc_real s_hit);

/* ---- cc_phase_plan_vlc.c ------------------------------------------------- */
/* ccp_vlc_detour's answer where the forward curve left the set at a point
 * that is not on a velocity-limit arc (the set there is a point: the contact
 * MVC); the caller then searches the MVC */
#define CCP_NOT_VLC (-2)
int ccp_vlc_detour(plan *P, int *f0, const cc_knot *k0, const cc_knot *kx, cc_real *dprev, int *done);
int ccp_vlc_goal_end(plan *P, cc_knot *work, int cap, int *n);
int ccp_mvc_vertex(plan *P, int f0, cc_real b);

/* ---- cc_phase_plan_retreat.c --------------------------------------------- */
int ccp_try_at(plan *P, rsearch *R, cc_real tb, cc_real *T);
cc_real ccp_brent_next(brent *B, cc_real tol1);
void ccp_brent_update(brent *B, cc_real u, cc_real T);
int ccp_plan_retreat(plan *P, cc_knot *A, int acap, cc_real T_direct, int only_now);

/* ---- cc_phase_plan.c ----------------------------------------------------- */
int ccp_check_knots(ccp_ctx *c, const cc_knot *kn, int n, int n_lo, int n_adm, int *bad);
int ccp_plan_args(const cc_config *cfg, const ccp_ends *ends, int traj_cap, int work_cap);
int ccp_plan_goal(plan *P, cc_knot *work, int work_cap);
int ccp_plan_finish(plan *P);
int ccp_plan_any(const cc_config *cfg, cc_bounds_fn bf, const void *ctx, const ccp_ends *ends,
                 const plan_bufs *b, const prev_plan *pv, cc_result *res);

#endif /* CC_PHASE_PLAN_INT_H */
