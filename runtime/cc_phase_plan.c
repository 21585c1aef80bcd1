/*
 * cc_phase_plan.c - planning with the phase-plane integrator: the goal and
 * forward curves and their switch (Sec. V-B), the search along the
 * max-velocity curve (Bobrow), the search for a backward start (Fig 4), and
 * the final check of the knots (cc_plan, cc_config_default).
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_int.h"

/* offsets below the MVC at which the backward curve from a switch point is
 * tried, in turn: on the MVC itself the set is a single point or empty */
static const cc_real mvc_offsets[4] = { CC_R(1e-9), CC_R(1e-6), CC_R(1e-4), CC_R(1e-2) };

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
    cc_knot *Bw; int B_cap;      /* B's storage and its capacity          */
    int B_cut;                   /* B is the previous plan's goal curve from
                                    its crossing on, not yet ended by itself:
                                    extended where a curve needs more     */
    int B_room;                  /* work knots before the retreat's part   */
    int nB_ok;                   /* B[0..nB_ok-1] were checked before     */
    int n_ok_tail;               /* the last n_ok_tail knots of traj were
                                    checked in the previous plan          */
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

static int check_knots(ccp_ctx *c, const cc_knot *kn, int n, int n_adm, int *bad);
static int extend_goal(plan *P, cc_real s_to);
static int add_switch(plan *P, cc_real t, cc_real s, cc_real sd, int kind)
{
    cc_result *r = P->res;
    if (r->n_switch >= CC_MAX_SWITCHES) return CC_MAX_STEPS;
    r->sw[r->n_switch].t = t;
    r->sw[r->n_switch].s = s;
    r->sw[r->n_switch].sd = sd;
    r->sw[r->n_switch].kind = kind;
    r->n_switch++;
    return CC_OK;
}

/* sd - beta(s) for the goal curve; +1 beyond the goal, -1 left of its end. */
static cc_real goal_diff(const plan *P, cc_real s, cc_real sd)
{
    cc_real b, t; int seg;
    if (s >= P->s_goal) return (sd >= P->sd_goal) ? CC_R(1.0) : -CC_R(1.0);
    /* well below the curve: only the sign is used (a crossing's test) */
    if (ccp_curve_below(P->B, P->nB, 0, s, sd)) return -CC_R(1.0);
    if (!ccp_curve_at(P->B, P->nB, -1, 0, s, &b, &t, &seg)) return P->B_rest ? CC_R(1.0) : -CC_R(1.0);
    return sd - b;
}

/* Append the goal curve from the crossing state (s_c, sd_c) at time t_c.
 * sddf: forward policy value at the crossing (left limit). */
static int join_goal(plan *P, cc_real t_c, cc_real s_c, cc_real sd_c, cc_real sddf)
{
    cc_real b, tau, a;
    int seg, i, st;
    cc_knot k;
    if (!ccp_curve_at(P->B, P->nB, -1, 0, s_c, &b, &tau, &seg)) {
        /* crossing exactly at the goal */
        seg = 0; tau = P->B[0].t; b = P->B[0].sd;
    }
    if (P->n + seg + 3 > P->cap) return CC_MAX_STEPS;
    k.t = t_c; k.s = s_c; k.sd = sd_c; k.sdd = sddf;
    P->traj[P->n++] = k;
    st = ccp_eval(P->c, CC_POLICY_MIN, CC_R(0.0), s_c, sd_c, &a);
    if (st != CC_OK) a = P->B[seg].sdd + CC_R(0.0);
    k.sdd = a;
    P->traj[P->n++] = k;
    for (i = seg; i >= 0; --i) {
        k = P->B[i];
        k.t = t_c + (tau - P->B[i].t);
        if (k.t < P->traj[P->n - 1].t) k.t = P->traj[P->n - 1].t;
        P->traj[P->n++] = k;
    }
    P->traj[P->n - 1].s = P->s_goal;
    P->traj[P->n - 1].sd = P->sd_goal;
    P->n_ok_tail = (seg + 1 < P->nB_ok) ? seg + 1 : P->nB_ok;
    return add_switch(P, t_c, s_c, sd_c, CC_SW_ACC_TO_DEC);
}

/* ------------------------------------------------------------------------ */
/* the max-velocity curve (Bobrow)                                          */
/* ------------------------------------------------------------------------ */
/* largest feasible sd at s (bisection); *sdm = feasible lower end. */
static int mvc_sd(plan *P, cc_real s, cc_real sd_hint, cc_real *sdm)
{
    ccp_ctx *c = P->c;
    cc_real lo = CC_R(0.0), hi, a;
    int st, it;
    st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), s, CC_R(0.0), &a);
    if (st != CC_OK) return st;
    hi = (sd_hint > CC_R(0.0)) ? CC_R(2.0) * sd_hint : CC_R(1.0);
    for (;;) {
        st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), s, hi, &a);
        if (st == CC_INFEASIBLE) break;
        if (st != CC_OK) return st;
        lo = hi;
        if (hi >= c->cfg->sd_cap) return CC_NO_SWITCH; /* MVC vanished */
        hi = CC_R(2.0) * hi;
        if (hi > c->cfg->sd_cap) hi = c->cfg->sd_cap;
    }
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        cc_real mid = CC_R(0.5) * (lo + hi);
        /* at the rounding of the bracket: both ends are tested (lo feasible,
         * hi not), another step changes nothing */
        if (mid == lo || mid == hi) break;
        st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), s, mid, &a);
        if (st == CC_OK) lo = mid;
        else if (st == CC_INFEASIBLE) hi = mid;
        else return st;
    }
    *sdm = lo;
    return CC_OK;
}

/* g(s) = a/sd_mvc - d sd_mvc/ds (central difference, step del). */
static int mvc_g(plan *P, cc_real s, cc_real del, cc_real *g, cc_real *sdm)
{
    cc_real sm0, sm1, a;
    int st = mvc_sd(P, s, CC_R(0.0), sdm);
    if (st != CC_OK) return st;
    st = mvc_sd(P, s - del, *sdm, &sm0);
    if (st != CC_OK) return st;
    st = mvc_sd(P, s + del, *sdm, &sm1);
    if (st != CC_OK) return st;
    st = ccp_eval(P->c, CC_POLICY_MAX, CC_R(0.0), s, *sdm, &a);
    if (st != CC_OK) return st;
    if (*sdm <= CC_R(0.0)) return CC_NO_SWITCH;
    *g = a / *sdm - (sm1 - sm0) / (CC_R(2.0) * del);
    return CC_OK;
}

/* The backward curve K[0..nK-1] (from the switch point (ss, sds)) crosses
 * the forward curve traj[f0..n-1] in its step K[nK-1] -> kx: locate the
 * crossing, truncate traj there and append the backward curve (reversed)
 * and the switch point. */
static int mvc_cross(plan *P, int f0, const cc_knot *K, int nK, const cc_knot *kx, cc_real ss, cc_real sds)
{
    ccp_ctx *c = P->c;
    const cc_knot *F = P->traj + f0;
    int nF = P->n - f0, it, i, fseg, seg2 = 0, st, ta = 0, tb = 0;
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, tc, sc, sdc, fsd, ft, fsdd, tau;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        if ((x == a && ta) || (x == b && tb)) break;   /* at rounding: no change */
        ccp_interp(&K[nK - 1], kx, -1, x, &s, &sd, &sdd, &t);
        if ((ccp_curve_at(F, nF, 1, 1, s, &fsd, &ft, &fseg) ? sd - fsd : -CC_R(1.0)) < CC_R(0.0)) { a = x; ta = 1; }
        else { b = x; tb = 1; }
    }
    ccp_interp(&K[nK - 1], kx, -1, b, &sc, &sdc, &sdd, &tau);
    if (!ccp_curve_at(F, nF, 1, 1, sc, &fsd, &tc, &seg2)) return CC_NO_SWITCH;
    /* truncate traj after F[seg2], add crossing knots */
    P->n = f0 + seg2 + 1;
    if (P->n + nK + 4 > P->cap) return CC_MAX_STEPS;
    st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), sc, sdc, &fsdd);
    if (st != CC_OK) fsdd = P->traj[P->n - 1].sdd;
    P->traj[P->n].t = tc; P->traj[P->n].s = sc; P->traj[P->n].sd = sdc;
    P->traj[P->n].sdd = fsdd; P->n++;
    /* the backward curve's value there: evaluated, so that the knot is
     * admissible (the interpolated sdd is off by O(dt^2)) */
    if (ccp_eval(c, CC_POLICY_MIN, CC_R(0.0), sc, sdc, &fsdd) == CC_OK) sdd = fsdd;
    P->traj[P->n] = P->traj[P->n - 1];
    P->traj[P->n].sdd = sdd; P->n++;
    st = add_switch(P, tc, sc, sdc, CC_SW_MVC_TOUCH);
    if (st != CC_OK) return st;
    for (i = nK - 1; i >= 0; --i) {
        cc_knot k = K[i];
        k.t = tc + (tau - K[i].t);
        P->traj[P->n++] = k;
    }
    /* duplicate the switch point with the forward policy's s_ddot */
    st = ccp_eval(c, c->cfg->policy, c->cfg->sdd_fixed, ss, sds, &fsdd);
    if (st != CC_OK) return st;
    P->traj[P->n] = P->traj[P->n - 1];
    P->traj[P->n].sdd = fsdd;
    P->n++;
    return add_switch(P, P->traj[P->n - 1].t, ss, sds, CC_SW_MVC_POINT);
}

/* From a switch point (s*, sd*) on the MVC integrate backward in time with
 * the least s_ddot until the curve meets the forward curve traj[f0..n-1].
 * On success rewrites traj (truncate + append) and returns CC_OK. */
static int mvc_back(plan *P, int f0, cc_real ss, cc_real sds)
{
    ccp_ctx *c = P->c;
    cc_knot *K = P->scratch;
    int nK = 0, st;
    const cc_knot *F = P->traj + f0;
    cc_real dprev = -CC_R(1.0);
    ccp_curve bk;
    ccp_curve_init(&bk, c, -1, CC_POLICY_MIN, CC_R(0.0));
    if (P->scap < 2) return CC_MAX_STEPS;
    K[0].t = CC_R(0.0); K[0].s = ss; K[0].sd = sds;
    st = ccp_eval(c, CC_POLICY_MIN, CC_R(0.0), ss, sds, &K[0].sdd);
    if (st != CC_OK) return st;
    nK = 1;
    for (;;) {
        ccp_step o;
        cc_knot kx;
        cc_real fsd, ft, d1;
        int fseg;
        if (nK >= P->scap) return CC_MAX_STEPS;
        st = ccp_advance(&bk, &K[nK - 1], ccp_trend(K, nK - 1, 0), c->cfg->dt, &o);
        if (st != CC_OK) return st;
        /* the step's own end value when it holds (moving: either side) */
        if (o.a1_ok && o.k1.sd != CC_R(0.0)) { o.k1.sdd = o.a1; st = CC_OK; }
        else st = ccp_eval(c, CC_POLICY_MIN, CC_R(0.0), o.k1.s, o.k1.sd, &o.k1.sdd);
        if (st != CC_OK && st != CC_INFEASIBLE) return st;
        if (st == CC_INFEASIBLE) o.k1.sdd = K[nK - 1].sdd;
        kx = o.k1;                     /* the step's end as seen from its start */
        if (o.cut) kx.sdd = o.a_pre;
        if (o.k1.s < F[0].s) return CC_NO_SWITCH;        /* passed the start */
        d1 = ccp_curve_at(F, P->n - f0, 1, 1, o.k1.s, &fsd, &ft, &fseg) ? (o.k1.sd - fsd) : -CC_R(1.0);
        if (dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            CCP_PROF_IN(pv, CCP_PF_CROSS);
            st = mvc_cross(P, f0, K, nK, &kx, ss, sds);
            CCP_PROF_OUT(pv);
            return st;
        }
        if (st == CC_INFEASIBLE || o.at_rest) return CC_NO_SWITCH;
        dprev = d1;
        if (o.cut) {   /* the left limit at the jump, then the value after it */
            if (nK + 1 >= P->scap) return CC_MAX_STEPS;
            K[nK++] = kx;
        }
        K[nK++] = o.k1;
    }
}

/* A sign change of g on [a, b] (a < b, or a == b at the scan's first point):
 * refine it, and try the backward curve from the MVC there, just below it.
 * Returns CC_OK (traj continues at the switch point), CC_NO_SWITCH to go on
 * scanning, or an error. */
static int mvc_try(plan *P, int f0, cc_real a, cc_real b, int refine)
{
    cc_real m, gm, sdmm, del = CCP_MVC_DEL * P->c->cfg->mvc_ds;
    int it, k, st;
    for (it = 0; refine && it < CCP_MVC_REFINE_ITERS; ++it) {
        CCP_PROF_IN(pv, CCP_PF_MVC_REF);
        m = CC_R(0.5) * (a + b);
        st = mvc_g(P, m, del, &gm, &sdmm);
        CCP_PROF_OUT(pv);
        if (st != CC_OK) break;
        if (gm > CC_R(0.0)) a = m; else b = m;
    }
    st = mvc_sd(P, b, CC_R(0.0), &sdmm);
    if (st != CC_OK) return CC_NO_SWITCH;
    for (k = 0; k < (int)(sizeof mvc_offsets / sizeof mvc_offsets[0]); ++k) {
        int n_save = P->n, nsw = P->res->n_switch;
        CCP_PROF_IN(pv, CCP_PF_MVC_BACK);
        st = mvc_back(P, f0, b, sdmm * (CC_R(1.0) - mvc_offsets[k]));
        CCP_PROF_OUT(pv);
        if (st == CC_OK) return CC_OK;
        P->n = n_save; P->res->n_switch = nsw;
        /* a buffer too short for the backward curve ends the search: a
         * longer one might have found the switch */
        if (st != CC_NO_SWITCH && st != CC_INFEASIBLE) return st;
    }
    return CC_NO_SWITCH;
}

/* Bobrow-style search along the MVC from s_hit; on success traj continues
 * at a switch point (last knot, forward policy s_ddot). */
static int mvc_switch(plan *P, int f0, cc_real s_hit)
{
    const cc_config *cfg = P->c->cfg;
    cc_real ds = cfg->mvc_ds, del = CCP_MVC_DEL * cfg->mvc_ds, gprev = CC_R(0.0), sprev = s_hit, sdm = CC_R(0.0),
            g = CC_R(0.0);
    int j, st, have = 0;
    for (j = 0; j <= cfg->max_switch_search; ++j) {
        cc_real s = s_hit + ds * (cc_real)j;
        if (s + del > cfg->s_max || s > P->s_goal) break;
        st = mvc_g(P, s, del, &g, &sdm);
        if (st != CC_OK) { P->res->fail_s = s; P->res->fail_sd = sdm; return st; }
        if ((j == 0 && g <= CC_R(0.0)) || (have && gprev > CC_R(0.0) && g <= CC_R(0.0))) {
            st = mvc_try(P, f0, sprev, s, j > 0);
            if (st != CC_NO_SWITCH) return st;
        }
        gprev = g; sprev = s; have = 1;
    }
    P->res->fail_s = s_hit;
    return CC_NO_SWITCH;
}

/* ------------------------------------------------------------------------ */
/* the forward curve                                                        */
/* ------------------------------------------------------------------------ */
/* A lower bound on the time from a state below the goal curve at s* (or
 * from rest at r <= s*) to the goal: the goal curve's time from s* to the
 * goal (for the retreats, s* is the start, or the turning point of a start
 * moving forward, which every retreat's rest point r lies below).  The last forward curve, from rest at r, first meets the goal
 * curve at s_c and runs below it before: if s_c <= s* the plan still needs
 * tau_B(s_c) >= tau_B(s*), else it spends at least tau_B(s*) - tau_B(s_c)
 * on [s*, s_c] (its s_dot is below the goal curve's there) plus tau_B(s_c)
 * after.  Where the goal curve ends above s* (at the MVC) the crossing lies
 * above its end and the bound is the time from there; where it came back
 * to rest (the goal is met from any state below its end), 0. */
static cc_real goal_time(const plan *P, cc_real s_star)
{
    cc_real sd, t;
    int seg;
    if (P->B_rest || P->nB < 1) return CC_R(0.0);
    if (!(s_star >= P->B[P->nB - 1].s)) return P->B[P->nB - 1].t;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s_star, &sd, &t, &seg)) return t;
    return CC_R(0.0);
}

/* The forward step k0 -> kx crosses the goal curve: locate the crossing and
 * append the goal curve from there. */
static int goal_cross(plan *P, const cc_knot *k0, const cc_knot *kx)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, bsd, tau;
    int it, st, seg, ta = 0, tb = 0;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        if ((x == a && ta) || (x == b && tb)) break;   /* at rounding: no change */
        ccp_interp(k0, kx, 1, x, &s, &sd, &sdd, &t);
        if (goal_diff(P, s, sd) < CC_R(0.0)) { a = x; ta = 1; } else { b = x; tb = 1; }
    }
    ccp_interp(k0, kx, 1, b, &s, &sd, &sdd, &t);
    if (s > P->s_goal) s = P->s_goal;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s, &bsd, &tau, &seg)) sd = bsd;
    else sd = P->sd_goal;
    st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, s, sd, &sdd);
    if (st != CC_OK) sdd = k0->sdd;
    st = join_goal(P, t, s, sd, sdd);
    if (st != CC_OK) ccp_set_fail(P->res, st, CC_PH_FORWARD, s, sd, c);
    return st;
}

/* The forward curve ran into the empty set at k0 (above the MVC): search
 * the MVC for a switch point (traj then continues there: *f0, *dprev). */
static int mvc_detour(plan *P, int *f0, cc_real s_hit, cc_real *dprev)
{
    int nsw = P->res->n_switch, st = mvc_switch(P, *f0, s_hit);
    if (st != CC_OK) {
        P->res->n_switch = nsw;
        ccp_set_fail(P->res, st, CC_PH_MVC, P->res->fail_s, P->res->fail_sd, P->c);
        return st;
    }
    *f0 = P->n - 1;
    *dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    if (*dprev >= CC_R(0.0)) { /* switch point is above the goal curve */
        ccp_set_fail(P->res, CC_INFEASIBLE, CC_PH_MVC, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, P->c);
        return CC_INFEASIBLE;
    }
    return CC_OK;
}

/* ------------------------------------------------------------------------ */
/* velocity-limit boundary arcs (issue 24)                                  */
/* ------------------------------------------------------------------------ */
/* Where the set ends abruptly above s_dot = sd_v(s) (a joint velocity limit,
 * |q_i'(s)| s_dot <= vmax_i: docs/scene-format.md, "The robot's limits"),
 * the set just below sd_v is an interval of positive width, not the point
 * of the contact bounds' MVC.  A time-optimal curve that meets it rides it
 * (a boundary arc): s_ddot = sd_v sd_v'(s), the curve's own slope, while
 * that value is admissible there.  Where the curve rises faster than the
 * greatest s_ddot the plan leaves it with the forward policy; where it falls
 * faster than the least s_ddot the plan must brake before: the next point
 * where the arc is admissible again is a switch point, and the backward
 * (least s_ddot) curve from there meets the arc or the forward curve
 * (mvc_back).  The arc's knots lie on sd_v (bisection to the last place),
 * their s_ddot is the slope of the parabola through the last three knots
 * (a central difference at the first), and each interval's time is the
 * one whose cubic Hermite integrates to the knots' s increment. */

/* internal: the forward curve left the set at a point that is not on a
 * velocity-limit arc (the set there is a point: the contact MVC) */
#define CCP_NOT_VLC (-2)
/* a set at least this wide, relative to 1 + |lo| + |hi|, just below the
 * curve where it ends is a velocity limit's (the contact MVC's set shrinks
 * to a point: below 1e-7 at a bisection's last place) */
#define CCP_VLC_WIDE CC_R(1e-4)
/* the arc's bracket around its predicted s_dot: 1e-7 relative at first,
 * widened 16 times each time it does not hold the curve */
#define CCP_VLC_BRACKET CC_R(1e-7)
#define CCP_VLC_WIDEN CC_R(16.0)
#define CCP_VLC_TRIES 8
/* the scan for the point where a falling arc becomes admissible again, in
 * steps of mvc_ds, at most max_switch_search of them (as the MVC scan) */

/* feasibility of (s, sd) for the forward policy: 1 feasible, 0 empty set,
 * else the error (negative of nothing: a status > 0 in *st) */
static int vlc_feasible(plan *P, cc_real s, cc_real sd, int *st)
{
    cc_real a;
    *st = ccp_eval(P->c, CC_POLICY_MAX, CC_R(0.0), s, sd, &a);
    if (*st == CC_OK) return 1;
    if (*st == CC_INFEASIBLE) { *st = CC_OK; return 0; }
    return 0;
}

/* sd_v(s): the greatest feasible s_dot, by bisection in a bracket around
 * the guess g (> 0) widened until it holds sd_v; mvc_sd where it does not */
static int vlc_sd(plan *P, cc_real s, cc_real g, cc_real *sdv)
{
    cc_real r = CCP_VLC_BRACKET, lo = CC_R(0.0), hi = CC_R(0.0);
    int k, it, st = CC_OK, fl = 0, fh = 1;
    for (k = 0; k < CCP_VLC_TRIES; ++k, r *= CCP_VLC_WIDEN) {
        lo = g * (CC_R(1.0) - r); hi = g * (CC_R(1.0) + r);
        if (!(r < CC_R(0.5))) break;
        fl = vlc_feasible(P, s, lo, &st);
        if (st != CC_OK) return st;
        fh = vlc_feasible(P, s, hi, &st);
        if (st != CC_OK) return st;
        if (fl && !fh) break;
    }
    if (!(fl && !fh)) return mvc_sd(P, s, g, sdv);
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        cc_real mid = CC_R(0.5) * (lo + hi);
        if (mid == lo || mid == hi) break;
        if (vlc_feasible(P, s, mid, &st)) lo = mid;
        else if (st == CC_OK) hi = mid;
        else return st;
    }
    *sdv = lo;
    return CC_OK;
}

/* the set at (s, sd): its least and greatest s_ddot, and whether it is
 * wide (a velocity-limit arc) */
static int vlc_set(plan *P, cc_real s, cc_real sd, cc_real *lo, cc_real *hi, int *wide)
{
    int st = ccp_eval(P->c, CC_POLICY_MIN, CC_R(0.0), s, sd, lo);
    if (st != CC_OK) return st;
    st = ccp_eval(P->c, CC_POLICY_MAX, CC_R(0.0), s, sd, hi);
    if (st != CC_OK) return st;
    *wide = (*hi - *lo) > CCP_VLC_WIDE * (CC_R(1.0) + CC_FABS(*lo) + CC_FABS(*hi));
    return CC_OK;
}

/* a point of the arc: s, sd_v(s) and the curve's slope sd_v sd_v' there
 * (central difference of step mvc_ds / 4) */
static int vlc_point(plan *P, cc_real s, cc_real g, cc_knot *k)
{
    cc_real del = CCP_MVC_DEL * P->c->cfg->mvc_ds, sm, sp;
    int st = vlc_sd(P, s, g, &k->sd);
    if (st != CC_OK) return st;
    st = vlc_sd(P, s - del, k->sd, &sm);
    if (st != CC_OK) return st;
    st = vlc_sd(P, s + del, k->sd, &sp);
    if (st != CC_OK) return st;
    k->s = s;
    k->sdd = k->sd * (sp - sm) / (CC_R(2.0) * del);
    return CC_OK;
}

/* the time of an arc interval from k0 to k1 (s, sd, sdd set): the h whose
 * Hermite s increment h (sd0 + sd1)/2 + h^2 (sdd0 - sdd1)/12 is k1.s - k0.s */
static cc_real vlc_h(const cc_knot *k0, const cc_knot *k1)
{
    cc_real ds = k1->s - k0->s, b = CC_R(0.5) * (k0->sd + k1->sd), a = (k0->sdd - k1->sdd) / CC_R(12.0);
    cc_real q = b * b + CC_R(4.0) * a * ds;
    if (!(q > CC_R(0.0))) return ds / b;
    return CC_R(2.0) * ds / (b + CC_SQRT(q));
}

/* Where the forward step k0 -> kx (kx infeasible) leaves the set: the last
 * feasible point of the step's Hermite (bisection; its s_ddot unset).
 * CCP_NOT_VLC when that is k0 itself. */
static int vlc_entry(plan *P, const cc_knot *k0, const cc_knot *kx, cc_knot *ke)
{
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, sdd;
    int it, st = CC_OK;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        if (x == a || x == b) break;
        ccp_interp(k0, kx, 1, x, &ke->s, &ke->sd, &sdd, &ke->t);
        if (vlc_feasible(P, ke->s, ke->sd, &st)) a = x;
        else if (st == CC_OK) b = x;
        else return st;
    }
    ccp_interp(k0, kx, 1, a, &ke->s, &ke->sd, &sdd, &ke->t);
    return (ke->s > k0->s) ? CC_OK : CCP_NOT_VLC;
}

/* The arc falls faster than the least s_ddot beyond s_from: scan sd_v for
 * the next point where its slope is admissible again (a switch point),
 * refine it, and try the backward curve from there (mvc_back, as from a
 * contact MVC switch point).  Where the scan meets the contact MVC (a set
 * that is a point) the Bobrow search takes over there. */
static int vlc_brake(plan *P, int f0, cc_real s_from, cc_real sd_from)
{
    const cc_config *cfg = P->c->cfg;
    cc_real a = s_from, b = s_from, g = sd_from, lo, hi, x;
    cc_knot k;
    int j, st, wide, it, found = 0;
    for (j = 1; j <= cfg->max_switch_search && !found; ++j) {
        b = s_from + cfg->mvc_ds * (cc_real)j;
        if (b + CCP_MVC_DEL * cfg->mvc_ds > cfg->s_max || b > P->s_goal) break;
        st = vlc_point(P, b, g, &k);
        if (st == CC_OK) st = vlc_set(P, b, k.sd, &lo, &hi, &wide);
        if (st != CC_OK) return st;
        if (!wide) return mvc_switch(P, f0, a);
        found = ccp_eval(P->c, CC_POLICY_FIXED, k.sdd, b, k.sd, &x) == CC_OK;
        if (!found) { a = b; g = k.sd; }
    }
    if (!found) { P->res->fail_s = b; return CC_NO_SWITCH; }
    for (it = 0; it < CCP_MVC_REFINE_ITERS; ++it) {   /* a: not admissible, b: admissible */
        cc_real m = CC_R(0.5) * (a + b);
        if (m == a || m == b) break;
        st = vlc_point(P, m, g, &k);
        if (st == CC_OK) st = vlc_set(P, m, k.sd, &lo, &hi, &wide);
        if (st != CC_OK) break;
        if (wide && ccp_eval(P->c, CC_POLICY_FIXED, k.sdd, m, k.sd, &x) == CC_OK) b = m; else a = m;
    }
    st = vlc_sd(P, b, g, &g);
    if (st != CC_OK) return st;
    for (j = 0; j < (int)(sizeof mvc_offsets / sizeof mvc_offsets[0]); ++j) {
        int n_save = P->n, nsw = P->res->n_switch;
        st = mvc_back(P, f0, b, g * (CC_R(1.0) - mvc_offsets[j]));
        if (st == CC_OK) return CC_OK;
        P->n = n_save; P->res->n_switch = nsw;
        if (st != CC_NO_SWITCH && st != CC_INFEASIBLE) return st;
    }
    P->res->fail_s = b; P->res->fail_sd = g;
    return CC_NO_SWITCH;
}

/* The next knot of the arc after traj[n-1] (and traj[n-2] when it is on
 * the arc too: narc >= 2): a step of dt's travel in s, sd_v there, and the
 * slope of the parabola through the last three points. */
static int vlc_next(plan *P, int narc, cc_knot *k1)
{
    const cc_knot *K = &P->traj[P->n - 1], *Z = &P->traj[P->n - 2];
    cc_real h = P->c->cfg->dt, smax = (P->s_goal < P->c->cfg->s_max) ? P->s_goal : P->c->cfg->s_max;
    cc_real d1, d0, dv;
    int st;
    k1->s = K->s + K->sd * h + CC_R(0.5) * K->sdd * h * h;
    if (k1->s > smax) k1->s = smax;
    if (!(k1->s > K->s)) return CC_STUCK;
    if (narc < 2 || !(Z->s < K->s)) {
        st = vlc_point(P, k1->s, K->sd + K->sdd * h, k1);
    } else {
        st = vlc_sd(P, k1->s, K->sd + K->sdd * h, &k1->sd);
        d1 = (k1->sd - K->sd) / (k1->s - K->s);
        d0 = (K->sd - Z->sd) / (K->s - Z->s);
        dv = d1 + (d1 - d0) / (k1->s - Z->s) * (k1->s - K->s);
        k1->sdd = k1->sd * dv;
    }
    if (st != CC_OK) return st;
    k1->t = K->t + vlc_h(K, k1);
    return CC_OK;
}

/* Leave the arc at k (its s_ddot the arc's, a left limit) with the forward
 * policy's value hi: the knot pair, and the curve goes on from there. */
static int vlc_leave(plan *P, const cc_knot *k, cc_real hi)
{
    if (P->n + 2 >= P->cap) return CC_MAX_STEPS;
    P->traj[P->n] = *k; P->n++;
    P->traj[P->n] = *k; P->traj[P->n].sdd = hi; P->n++;
    return CC_OK;
}

/* The arc's interval k0 -> k1 crosses the goal curve: locate the crossing
 * (as goal_cross) and append the goal curve from there, the arc's slope
 * (interpolated) the left limit at the switch. */
static int vlc_goal_cross(plan *P, const cc_knot *k0, const cc_knot *k1)
{
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, bsd, tau;
    int it, st, seg, ta = 0, tb = 0;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        if ((x == a && ta) || (x == b && tb)) break;
        ccp_interp(k0, k1, 1, x, &s, &sd, &sdd, &t);
        if (goal_diff(P, s, sd) < CC_R(0.0)) { a = x; ta = 1; } else { b = x; tb = 1; }
    }
    ccp_interp(k0, k1, 1, b, &s, &sd, &sdd, &t);
    if (s > P->s_goal) s = P->s_goal;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s, &bsd, &tau, &seg)) sd = bsd;
    else sd = P->sd_goal;
    st = join_goal(P, t, s, sd, sdd);
    if (st != CC_OK) ccp_set_fail(P->res, st, CC_PH_FORWARD, s, sd, P->c);
    return st;
}

/* Ride the arc from traj[n-1] (on it, s_ddot its slope) until it crosses
 * the goal curve (*done: the plan is complete), becomes steeper than the
 * greatest s_ddot (the forward curve goes on) or falls faster than the
 * least (vlc_brake). */
static int vlc_ride(plan *P, int f0, cc_real *dprev, int *done)
{
    cc_real lo, hi, x, d1;
    int narc = 1, st, wide;
    cc_knot k1;
    for (;;) {
        if (P->n + 3 >= P->cap) return CC_MAX_STEPS;
        st = vlc_next(P, narc, &k1);
        if (st != CC_OK) return st;
        d1 = goal_diff(P, k1.s, k1.sd);
        if (*dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            cc_knot k0 = P->traj[P->n - 1];
            *done = 1;
            return vlc_goal_cross(P, &k0, &k1);
        }
        if (ccp_eval(P->c, CC_POLICY_FIXED, k1.sdd, k1.s, k1.sd, &x) == CC_OK) {
            if (k1.t > P->t_limit) return CCP_SLOWER;
            if (P->t_limit < CCP_BIG && k1.t + goal_time(P, k1.s) * (CC_R(1.0) - CCP_FLOOR_SLACK) > P->t_limit)
                return CCP_SLOWER;
            P->traj[P->n++] = k1;
            *dprev = d1;
            ++narc;
            continue;
        }
        st = vlc_set(P, k1.s, k1.sd, &lo, &hi, &wide);
        if (st != CC_OK) return st;
        if (!wide) return mvc_switch(P, f0, P->traj[P->n - 1].s);
        if (k1.sdd > hi) return vlc_leave(P, &k1, hi);
        return vlc_brake(P, f0, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    }
}

/* From a point k on sd_v whose slope exceeds the greatest s_ddot a (the
 * forward curve's first step left the set: its RK stages overshoot the
 * curve's bend): one Taylor step of dt with s_ddot a, its s_dot held at
 * or below sd_v, and the forward curve goes on from there. */
static int vlc_off(plan *P, const cc_knot *k)
{
    cc_real h = P->c->cfg->dt, sdv, a;
    cc_knot k1;
    int st;
    if (P->n + 1 >= P->cap) return CC_MAX_STEPS;
    k1.t = k->t + h;
    k1.s = k->s + k->sd * h + CC_R(0.5) * k->sdd * h * h;
    k1.sd = k->sd + k->sdd * h;
    st = vlc_sd(P, k1.s, k1.sd, &sdv);
    if (st != CC_OK) return st;
    if (k1.sd > sdv) k1.sd = sdv;
    st = ccp_eval(P->c, CC_POLICY_MAX, CC_R(0.0), k1.s, k1.sd, &a);
    if (st != CC_OK) return st;
    k1.sdd = a;
    P->traj[P->n++] = k1;
    return CC_OK;
}

/* The forward step k0 -> kx left the set (kx infeasible, forward policy
 * MAX).  CCP_NOT_VLC when it left it at the contact MVC (the Bobrow search
 * then runs as before); else the arc is ridden or left as above, and CC_OK
 * with traj continuing (*f0, *dprev as mvc_detour sets them) or the plan
 * complete (*done), or an error. */
static int vlc_detour(plan *P, int *f0, const cc_knot *k0, const cc_knot *kx, cc_real *dprev, int *done)
{
    cc_knot e;
    cc_real lo, hi, x;
    int st, wide, at_k0 = 0;
    *done = 0;
    st = vlc_entry(P, k0, kx, &e);
    if (st == CCP_NOT_VLC) { e = *k0; at_k0 = 1; st = CC_OK; }   /* it left the set at once */
    if (st != CC_OK) return st;
    st = vlc_set(P, e.s, e.sd, &lo, &hi, &wide);
    if (st != CC_OK || !wide) return CCP_NOT_VLC;
    {   /* onto sd_v: its value and slope there */
        cc_real sd = e.sd;
        if (vlc_point(P, e.s, sd, &e) != CC_OK || !isfinite(e.sdd)) return CCP_NOT_VLC;
        if (at_k0 || e.sd < sd) e.sd = sd;
    }
    if (e.sdd < lo && ccp_eval(P->c, CC_POLICY_FIXED, e.sdd, e.s, e.sd, &x) != CC_OK) {
        /* falls faster than the least s_ddot at once: brake before it, or
         * (no switch point found) the Bobrow search as before */
        st = vlc_brake(P, *f0, e.s, e.sd);
        if (st == CC_NO_SWITCH) return CCP_NOT_VLC;
        if (st != CC_OK) return st;
        *f0 = P->n - 1;
        *dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
        return (*dprev >= CC_R(0.0)) ? CC_INFEASIBLE : CC_OK;
    }
    if (P->B_cut) {
        st = P->extend(P, e.s);
        if (st != CC_OK) return st;
    }
    if (!at_k0) {
        cc_knot el = e;
        if (P->n + 1 >= P->cap) return CC_MAX_STEPS;
        el.sdd = hi;
        P->traj[P->n++] = el;
        *dprev = goal_diff(P, e.s, e.sd);
    }
    if (ccp_eval(P->c, CC_POLICY_FIXED, e.sdd, e.s, e.sd, &x) == CC_OK) {
        if (P->n + 1 >= P->cap) return CC_MAX_STEPS;
        P->traj[P->n++] = e;
        st = vlc_ride(P, *f0, dprev, done);
    } else {
        /* steeper than the greatest s_ddot: the forward curve stays below */
        st = at_k0 ? vlc_off(P, &P->traj[P->n - 1]) : CC_OK;
    }
    if (st != CC_OK || *done) return st;
    *f0 = P->n - 1;
    *dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    if (*dprev >= CC_R(0.0)) return CC_INFEASIBLE;
    return CC_OK;
}

/* The goal curve (work[0..*n-1], backward in time, least s_ddot) ran into
 * the empty set: where the set there ends abruptly (a velocity limit's
 * arc, vlc_detour), end it on the arc: a last partial step, Taylor with its
 * last knot's s_ddot, as long as its end is feasible (bisection on its
 * length).  A forward curve riding the arc then meets it there.  At the
 * contact MVC (a set that shrinks to a point) the curve is left as it is. */
static int vlc_goal_end(plan *P, cc_knot *work, int cap, int *n)
{
    const cc_knot *kb = &work[*n - 1];
    cc_real a = CC_R(0.0), b = P->c->cfg->dt, h, lo, hi;
    cc_knot k;
    int it, st = CC_OK, wide;
    if (*n >= cap || !(kb->sd > CC_R(0.0))) return CC_OK;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        h = CC_R(0.5) * (a + b);
        if (h == a || h == b) break;
        if (vlc_feasible(P, kb->s - kb->sd * h + CC_R(0.5) * kb->sdd * h * h, kb->sd - kb->sdd * h, &st)) a = h;
        else if (st == CC_OK) b = h;
        else return CC_OK;
    }
    if (!(a > CC_R(0.0))) return CC_OK;
    k.t = kb->t + a;
    k.s = kb->s - kb->sd * a + CC_R(0.5) * kb->sdd * a * a;
    k.sd = kb->sd - kb->sdd * a;
    if (!(k.sd > CC_R(0.0)) || !(k.s < kb->s)) return CC_OK;
    if (vlc_set(P, k.s, k.sd, &lo, &hi, &wide) != CC_OK || !wide) return CC_OK;
    k.sdd = lo;
    work[(*n)++] = k;
    return CC_OK;
}

/* Forward from traj[n-1] (its sdd = forward policy) to the goal curve. */
static int forward_to_goal(plan *P)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    int f0 = P->n - 1, st, n0 = P->n, nsw = P->res->n_switch;
    ccp_curve fw;
    cc_real dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    P->n_ok_tail = 0;
    ccp_curve_init(&fw, c, 1, cfg->policy, cfg->sdd_fixed);
    if (dprev > CC_R(0.0)) {
        ccp_set_fail(P->res, CC_INFEASIBLE, CC_PH_FORWARD, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, c);
        return CC_INFEASIBLE;
    }
    for (;;) {
        cc_knot k0 = P->traj[P->n - 1], kx;
        ccp_step o;
        int st1;
        cc_real d1;
        if (P->n + 1 >= P->cap) {
            ccp_set_fail(P->res, CC_MAX_STEPS, CC_PH_FORWARD, k0.s, k0.sd, c);
            return CC_MAX_STEPS;
        }
        st = ccp_advance(&fw, &k0, ccp_trend(P->traj, P->n - 1, f0), cfg->dt, &o);
        if (st != CC_OK) { ccp_set_fail(P->res, st, CC_PH_FORWARD, k0.s, k0.sd, c); return st; }
        if (o.a1_ok && o.k1.sd != CC_R(0.0)) { o.k1.sdd = o.a1; st1 = CC_OK; }
        else st1 = ccp_eval(c, cfg->policy, cfg->sdd_fixed, o.k1.s, o.k1.sd, &o.k1.sdd);
        if (st1 != CC_OK) o.k1.sdd = k0.sdd;
        kx = o.k1;                     /* the step's end as seen from its start */
        if (o.cut) kx.sdd = o.a_pre;
        if (st1 == CC_OK && !ccp_interval_ok(&k0, &kx, cfg->dt)) {
            /* a step whose ends contradict each other: too coarse, or a
             * curve chattering at s_dot = 0 (its RK stages on the other
             * side of rest) that would creep on until the buffer is full */
            ccp_set_fail(P->res, CC_COARSE_DT, CC_PH_FORWARD, k0.s, k0.sd, c);
            return CC_COARSE_DT;
        }
        d1 = goal_diff(P, o.k1.s, o.k1.sd);
        if (dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            if (P->B_cut && k0.s < P->B[P->nB - 1].s) {
                /* cc_replan: the reused goal curve is cut above k0 and the
                 * crossing may lie below: extend it to cover the curve's
                 * start (its s never falls below it) and integrate again */
                st = P->extend(P, P->traj[n0 - 1].s);
                if (st != CC_OK) return st;
                P->n = n0; P->res->n_switch = nsw; f0 = n0 - 1;
                ccp_curve_init(&fw, c, 1, cfg->policy, cfg->sdd_fixed);
                dprev = goal_diff(P, P->traj[n0 - 1].s, P->traj[n0 - 1].sd);
                if (dprev > CC_R(0.0)) {
                    ccp_set_fail(P->res, CC_INFEASIBLE, CC_PH_FORWARD, P->traj[n0 - 1].s, P->traj[n0 - 1].sd, c);
                    return CC_INFEASIBLE;
                }
                continue;
            }
            CCP_PROF_IN(pv, CCP_PF_CROSS);
            st = goal_cross(P, &k0, &kx);
            CCP_PROF_OUT(pv);
            return st;
        }
        if (o.at_rest) { ccp_set_fail(P->res, CC_STUCK, CC_PH_FORWARD, o.k1.s, o.k1.sd, c); return CC_STUCK; }
        if (st1 == CC_INFEASIBLE && cfg->policy == CC_POLICY_MAX && k0.sd > CC_R(0.0)) {
            int done = 0;
            CCP_PROF_IN(pv, CCP_PF_MVC_SCAN);
            st = vlc_detour(P, &f0, &k0, &kx, &dprev, &done);
            if (st == CCP_NOT_VLC) st = mvc_detour(P, &f0, k0.s, &dprev);
            else if (st != CC_OK && st != CCP_SLOWER && !done)
                ccp_set_fail(P->res, st, CC_PH_MVC, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, c);
            CCP_PROF_OUT(pv);
            if (st != CC_OK || done) return st;
            fw.tcomp = CC_R(0.0);   /* the curve goes on from the switch point */
            continue;
        }
        if (st1 != CC_OK) { ccp_set_fail(P->res, st1, CC_PH_FORWARD, o.k1.s, o.k1.sd, c); return st1; }
        if (o.k1.t > P->t_limit) return CCP_SLOWER;
        /* a probe that cannot beat the best any more (below the goal curve,
         * the rest takes at least its time from here) */
        if (P->t_limit < CCP_BIG && o.k1.t + goal_time(P, o.k1.s) * (CC_R(1.0) - CCP_FLOOR_SLACK) > P->t_limit)
            return CCP_SLOWER;
        if (o.cut) P->traj[P->n++] = kx;   /* left limit at the jump */
        P->traj[P->n++] = o.k1;
        dprev = d1;
    }
}

/* cc_replan: the reused goal curve (the previous plan's, from its crossing
 * to the goal) continued backward in time with the least s_ddot, as the
 * goal curve of cc_plan goes on, until its lowest knot is at or below s_to
 * or it ends by itself (then B_cut = 0).  A no-op in cc_plan. */
static int extend_goal(plan *P, cc_real s_to)
{
    ccp_ctx *c = P->c;
    ccp_curve gc;
    ccp_seg o;
    int st;
    while (P->B_cut && P->B[P->nB - 1].s > s_to) {
        cc_knot *kn = P->Bw + P->nB - 1;
        CCP_PROF_IN(pv, CCP_PF_GOAL);
        ccp_curve_init(&gc, c, -1, CC_POLICY_MIN, CC_R(0.0));
        st = ccp_segment(&gc, kn->t + CCP_EXT_STEPS * c->cfg->dt, kn, P->B_cap - (P->nB - 1), &o);
        CCP_PROF_OUT(pv);
        if (c->junk) return CC_CB_ERROR;
        if (o.n > 1) P->nB += o.n - 1;
        if (st == CC_OK && o.why == 0) continue;
        P->B_cut = 0;
        if (st == CC_INFEASIBLE) vlc_goal_end(P, P->Bw, P->B_cap, &P->nB);
        if (st == CC_OK || st == CC_INFEASIBLE || st == CC_DOMAIN) { P->B_rest = (st == CC_OK && o.why == 1); break; }
        ccp_set_fail(P->res, st, CC_PH_GOAL, o.fs, o.fsd, c);
        return st;
    }
    return CC_OK;
}

/* ------------------------------------------------------------------------ */
/* the retreat search (a backward start, Fig 4)                             */
/* ------------------------------------------------------------------------ */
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

/* Is knot k of the backward curve A a braking candidate: moving backward
 * (s_dot < 0), not the left-limit knot of a jump, and braking (the greatest
 * s_ddot > 0) admissible there?  Costs one bounds call. */
static int retreat_candidate(ccp_ctx *c, const rsearch *R, int k)
{
    cc_real a;
    int ok;
    if (k + 1 < R->nA && !(R->A[k + 1].t > R->A[k].t)) return 0;
    {
        CCP_PROF_IN(pv, CCP_PF_RCAND);
        ok = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), R->A[k].s, R->A[k].sd, &a) == CC_OK && a > CC_R(0.0);
        CCP_PROF_OUT(pv);
    }
    return ok;
}

/* The first candidate in [from, to), or -1. */
static int retreat_next(ccp_ctx *c, const rsearch *R, int from, int to)
{
    int k;
    for (k = from; k < to; ++k)
        if (retreat_candidate(c, R, k)) return k;
    return -1;
}

/* the next probe after candidate k: one stride on, or the last knot */
static int next_probe(ccp_ctx *c, const rsearch *R, int k)
{
    return retreat_next(c, R, R->kend - k > R->stride ? k + R->stride : R->kend, R->kend);
}

/* The backward part of a retreat that brakes at time tb: A up to its last
 * knot at or before tb (the right limit of a jump pair), then one shortened
 * step of the least s_ddot to tb when tb lies past that knot.  CC_STUCK if
 * the curve is at rest by tb or braking is not admissible there. */
static int retreat_to(plan *P, const rsearch *R, cc_real tb)
{
    ccp_ctx *c = P->c;
    int i, lo = 0, hi = R->nA - 1, st;
    ccp_curve bw;
    ccp_seg o;
    cc_real a;
    while (lo < hi) {              /* the last knot with t <= tb */
        int m = lo + (hi - lo + 1) / 2;
        if (R->A[m].t <= tb) lo = m; else hi = m - 1;
    }
    if (lo + 4 > P->cap) return CC_MAX_STEPS;
    for (i = 0; i <= lo; ++i) P->traj[i] = R->A[i];
    P->n = lo + 1;
    if (tb > R->A[lo].t) {
        ccp_curve_init(&bw, c, 1, CC_POLICY_MIN, CC_R(0.0));
        st = ccp_segment(&bw, tb, P->traj + lo, P->cap - lo, &o);
        if (st != CC_OK) return st;
        if (o.why != 0) return CC_STUCK;          /* at rest before tb */
        P->n = lo + o.n;
    }
    if (!(P->traj[P->n - 1].sd < CC_R(0.0))) return CC_STUCK;
    st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), P->traj[P->n - 1].s, P->traj[P->n - 1].sd, &a);
    if (st != CC_OK) return st;
    return (a > CC_R(0.0)) ? CC_OK : CC_STUCK;
}

/* The rest of a retreat's start: from traj[n-1] (moving backward) brake to
 * rest with the greatest s_ddot; traj then ends at rest with the forward
 * policy's s_ddot, and the caller goes forward to the goal
 * (forward_to_goal is not called from here, so that its deep chain does
 * not stack on this frame). */
static int retreat_brake(plan *P)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    int st;
    ccp_curve br;
    ccp_seg o;
    cc_knot L = P->traj[P->n - 1];
    if (P->n + 3 > P->cap) return CC_MAX_STEPS;
    P->traj[P->n++] = L;                          /* the brake knot */
    add_switch(P, L.t, L.s, L.sd, CC_SW_RETREAT_BRAKE);
    ccp_curve_init(&br, c, 1, CC_POLICY_MAX, CC_R(0.0));
    st = ccp_segment(&br, CC_R(0.0), P->traj + (P->n - 1), P->cap - (P->n - 1), &o);
    if (st != CC_OK || o.why != 1) return (st != CC_OK) ? st : CC_STUCK;
    P->n += o.n - 1;
    /* at rest: continue with the forward policy */
    if (P->n >= P->cap) return CC_MAX_STEPS;
    P->traj[P->n] = P->traj[P->n - 1];
    P->traj[P->n].sd = CC_R(0.0);
    st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, P->traj[P->n].s, CC_R(0.0), &P->traj[P->n].sdd);
    if (st != CC_OK || !(P->traj[P->n].sdd > CC_R(0.0))) return (st != CC_OK) ? st : CC_STUCK;
    P->n++;
    add_switch(P, P->traj[P->n - 1].t, P->traj[P->n - 1].s, CC_R(0.0), CC_SW_REST);
    return CC_OK;
}

/* One whole retreat plan braking at tb; *T its duration (CCP_BIG when it
 * fails or is abandoned as slower than P->t_limit).  A buffer too short for
 * it (CC_MAX_STEPS) fails the search at once: with a longer one this plan
 * might work, and the plan must not depend on the buffers' sizes (the same
 * plan, or CC_MAX_STEPS).  Other failures are remembered in R->last. */
static int try_at(plan *P, rsearch *R, cc_real tb, cc_real *T)
{
    int st;
    P->res->retreat_candidates++;
    P->res->n_switch = 0;
    {
        CCP_PROF_IN(pv, CCP_PF_BRAKE);
        st = retreat_to(P, R, tb);
        if (st == CC_OK && R->krev > 0)
            st = add_switch(P, R->A[R->krev].t, R->A[R->krev].s, CC_R(0.0), CC_SW_REVERSE);
        if (st == CC_OK) st = retreat_brake(P);
        CCP_PROF_OUT(pv);
    }
    if (st == CC_OK) {
        CCP_PROF_IN(pv, CCP_PF_FORWARD);
        st = forward_to_goal(P);
        CCP_PROF_OUT(pv);
    }
    else if (st == CC_MAX_STEPS) ccp_set_fail(P->res, st, CC_PH_BRAKE, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, P->c);
    if (st != CC_OK && st != CC_MAX_STEPS && st != CCP_SLOWER) R->last = st;
    *T = (st == CC_OK) ? P->traj[P->n - 1].t : CCP_BIG;
    return st;
}

/* The probes: every stride-th braking state, stopping where the brake time
 * alone exceeds the best duration (no later brake is faster); a probe's
 * forward curve is abandoned once it is slower than the best.  Records the
 * best probe and the probes around it. */
static int retreat_probe(plan *P, rsearch *R)
{
    ccp_ctx *c = P->c;
    int k, st, prev = -1, after = 0;
    cc_real T, Tprev = CCP_BIG, tau;
    for (k = retreat_next(c, R, R->kbeg, R->kend); k >= 0; k = next_probe(c, R, k)) {
        if (R->A[k].t >= R->T_best) break;
        /* no later brake can beat the best (its duration is at least
         * A[k].t + tau_B(A[k].s) >= A[k].t + tau0: its forward curve passes
         * A[k].s again below the goal curve; both grow with k): stop,
         * unless this probe is the bracket's end after the best one */
        tau = goal_time(P, R->A[k].s);
        if (tau < R->tau0) tau = R->tau0;
        if (!after && R->A[k].t + tau * (CC_R(1.0) - CCP_FLOOR_SLACK) >= R->T_best) break;
        P->t_limit = R->T_best;
        st = try_at(P, R, R->A[k].t, &T);
        if (st == CC_MAX_STEPS) return st;
        if (T < R->T_best) {
            R->T_best = T; R->kb = k; R->kb_prev = prev; R->Ta = Tprev; R->built = 1; after = 1;
        } else {
            if (after) { R->kb_next = k; R->Tb = T; }
            after = 0; R->built = 0;
        }
        prev = k; Tprev = T;
    }
    return CC_OK;
}

/* No probe worked (the working run may lie between two probes, or after the
 * last one): the candidates not probed, in order, as a full scan does; the
 * first that works is the best, bracketed by its neighbouring candidates. */
static int retreat_rest(plan *P, rsearch *R)
{
    ccp_ctx *c = P->c;
    int k, st, p = retreat_next(c, R, R->kbeg, R->kend), kp = -1;
    cc_real T;
    for (k = p; k >= 0; k = retreat_next(c, R, k + 1, R->kend)) {
        if (R->A[k].t >= R->T_best) break;
        if (k == p) { p = next_probe(c, R, p); kp = k; continue; }
        P->t_limit = R->T_best;
        st = try_at(P, R, R->A[k].t, &T);
        if (st == CC_MAX_STEPS) return st;
        if (st == CC_OK) {
            R->T_best = T; R->kb = k; R->kb_prev = kp; R->built = 1;
            R->kb_next = retreat_next(c, R, k + 1, R->kend);
            return CC_OK;
        }
        kp = k;
    }
    return CC_OK;
}

/* The bound on a better plan inside the final bracket [a, b] around x: if
 * T is convex there, T >= fx - |secant slope from a| (b - x) on [x, b] and
 * T >= fx - (secant slope to b) (x - a) on [a, x].  -1 if an end failed. */
static cc_real gap_bound(cc_real a, cc_real x, cc_real b, const cc_real f[3])
{
    cc_real g1, g2;
    if (!(f[0] < CCP_BIG) || !(f[2] < CCP_BIG)) return -CC_R(1.0);
    g1 = (x > a) ? (f[0] - f[1]) / (x - a) * (b - x) : CC_R(0.0);
    g2 = (b > x) ? (f[2] - f[1]) / (b - x) * (x - a) : CC_R(0.0);
    return (g1 > g2) ? g1 : g2;
}

/* Brent's minimisation state over the brake time: the bracket [a, b], the
 * best point x, the second best w, the one before v, their durations, and
 * the last two steps d, e */
typedef struct { cc_real a, b, x, w, v, fa, fx, fb, fw, fv, d, e; } brent;

/* The next trial of Brent's method (parabolic through x, w, v when that
 * step is inside the bracket and shorter than half the step before last,
 * else golden section into the larger part), at least tol1 from x. */
static cc_real brent_next(brent *B, cc_real tol1)
{
    cc_real xm = CC_R(0.5) * (B->a + B->b), p = CC_R(0.0), q = CC_R(0.0), r, etemp, d, u;
    int golden = 1;
    if (CC_FABS(B->e) > tol1 && B->fw < CCP_BIG && B->fv < CCP_BIG) {
        r = (B->x - B->w) * (B->fx - B->fv);
        q = (B->x - B->v) * (B->fx - B->fw);
        p = (B->x - B->v) * q - (B->x - B->w) * r;
        q = CC_R(2.0) * (q - r);
        if (q > CC_R(0.0)) p = -p; else q = -q;
        etemp = B->e;
        golden = !(CC_FABS(p) < CC_FABS(CC_R(0.5) * q * etemp) && p > q * (B->a - B->x) && p < q * (B->b - B->x));
        if (!golden) {
            B->e = B->d;
            d = p / q;
            u = B->x + d;
            if (u - B->a < CC_R(2.0) * tol1 || B->b - u < CC_R(2.0) * tol1) d = (xm >= B->x) ? tol1 : -tol1;
            B->d = d;
        }
    }
    if (golden) {
        B->e = (B->x >= xm) ? B->a - B->x : B->b - B->x;
        B->d = CCP_GOLD * B->e;
    }
    d = B->d;
    if (CC_FABS(d) < tol1) d = (d >= CC_R(0.0)) ? tol1 : -tol1;
    return B->x + d;
}

/* Brent's update with the trial u of duration T */
static void brent_update(brent *B, cc_real u, cc_real T)
{
    if (T < B->fx) {
        if (u >= B->x) { B->a = B->x; B->fa = B->fx; } else { B->b = B->x; B->fb = B->fx; }
        B->v = B->w; B->fv = B->fw; B->w = B->x; B->fw = B->fx; B->x = u; B->fx = T;
        return;
    }
    if (u < B->x) { B->a = u; B->fa = T; } else { B->b = u; B->fb = T; }
    if (T <= B->fw || B->w == B->x) { B->v = B->w; B->fv = B->fw; B->w = u; B->fw = T; }
    else if (T <= B->fv || B->v == B->x || B->v == B->w) { B->v = u; B->fv = T; }
}

/* Brent's minimisation (parabolic steps with golden-section safeguards) of
 * T(tb) on the bracket of the best probe (its neighbouring probes, or the
 * backward curve's ends), in continuous time, until the bracket is
 * retreat_tol wide; a failing plan counts as CCP_BIG.  Reports the bracket
 * and the gap bound; traj holds the best plan on return (rebuilt if the
 * last one tried was not it). */
static int retreat_golden(plan *P, rsearch *R)
{
    const cc_knot *A = R->A;
    cc_real u, T, f[3], tol = P->c->cfg->retreat_tol, tol1 = CC_R(0.25) * tol;
    brent B;
    int it, st;
    P->t_limit = CCP_BIG;          /* the bracket needs true durations */
    B.a = (R->kb_prev >= 0) ? A[R->kb_prev].t : A[R->kb > 1 ? R->kb - 1 : 0].t;
    B.b = (R->kb_next >= 0) ? A[R->kb_next].t : A[R->kend - 1].t;
    B.x = A[R->kb].t;
    B.fa = R->Ta; B.fx = R->T_best; B.fb = R->Tb;
    /* the first parabola through the bracket's ends and the best probe */
    if (B.fa <= B.fb) { B.w = B.a; B.fw = B.fa; B.v = B.b; B.fv = B.fb; }
    else { B.w = B.b; B.fw = B.fb; B.v = B.a; B.fv = B.fa; }
    B.d = B.e = B.b - B.a;
    for (it = 0; it < CCP_GOLD_ITERS && B.b - B.a > tol; ++it) {
        u = brent_next(&B, tol1);
        if (u <= B.a || u >= B.b) u = CC_R(0.5) * (B.a + B.b);   /* tol1 wider than the rest */
        if (!(u > B.a && u < B.b) || u == B.x) break;   /* the bracket is at rounding level */
        st = try_at(P, R, u, &T);
        if (st == CC_MAX_STEPS) return st;
        R->built = (T < B.fx);
        brent_update(&B, u, T);
    }
    f[0] = B.fa; f[1] = B.fx; f[2] = B.fb;
    P->res->retreat_t_lo = B.a;
    P->res->retreat_t_hi = B.b;
    P->res->opt_gap = gap_bound(B.a, B.x, B.b, f);
    R->T_best = B.fx;
    R->tbx = B.x;
    if (R->built || R->coarse) return CC_OK;
    st = try_at(P, R, B.x, &T);               /* rebuild the chosen plan */
    return (st == CC_OK || st == CC_MAX_STEPS) ? st : CC_NO_RETREAT;
}

/* The curvature of T(tb) from the best probe and its neighbours (second
 * divided difference; 0 when a neighbour failed or is missing) */
static cc_real probe_curvature(const rsearch *R, cc_real Tk)
{
    cc_real ta, tk, tb;
    if (R->kb_prev < 0 || R->kb_next < 0 || !(R->Ta < CCP_BIG) || !(R->Tb < CCP_BIG) || !(Tk < CCP_BIG)) return CC_R(0.0);
    ta = R->A[R->kb_prev].t; tk = R->A[R->kb].t; tb = R->A[R->kb_next].t;
    if (!(ta < tk && tk < tb)) return CC_R(0.0);
    return ((R->Tb - Tk) / (tb - tk) - (Tk - R->Ta) / (tk - ta)) / (tb - ta);
}

/* The probes, the candidates between them when none works, then Brent's
 * refinement of the best (at the step of P->c->cfg). */
static int retreat_pass(plan *P, rsearch *R)
{
    int st, direct_ok = (R->T_best < CCP_BIG);
    {
        CCP_PROF_IN(pv, CCP_PF_PROBE);
        st = retreat_probe(P, R);
        CCP_PROF_OUT(pv);
    }
    if (st == CC_OK && R->kb < 0 && R->stride > 1 && !direct_ok) {
        CCP_PROF_IN(pv, CCP_PF_SCAN);
        st = retreat_rest(P, R);
        CCP_PROF_OUT(pv);
    }
    if (st != CC_OK) return st;
    if (R->kb < 0) return CC_NO_RETREAT;
    R->curv = probe_curvature(R, R->T_best);
    {
        CCP_PROF_IN(pv, CCP_PF_GOLDEN);
        st = retreat_golden(P, R);
        CCP_PROF_OUT(pv);
    }
    return st;
}

/* One plan of the polish at brake time tb (within the candidates' times):
 * its duration (CCP_BIG when it fails); *last = tb when it was built. */
static int polish_try(plan *P, rsearch *R, cc_real tb, cc_real *T, cc_real *last)
{
    int st;
    if (tb < R->A[R->kbeg].t) tb = R->A[R->kbeg].t;
    if (tb > R->A[R->kend - 1].t) tb = R->A[R->kend - 1].t;
    st = try_at(P, R, tb, T);
    *last = tb;
    return (st == CC_MAX_STEPS) ? st : CC_OK;
}

/* The three durations f at x - h, x, x + h differ by rounding only: by
 * less than CCP_POLISH_NOISE units in the last place of T (in float T(tb)
 * is noisy at ~1e-6 relative near its minimum; in double the differences
 * over h are ~1e-11 s, above the 3e-14 s this allows) */
static int polish_noise(const cc_real f[3])
{
    cc_real lo = f[0], hi = f[0];
    int k;
    for (k = 1; k < 3; ++k) {
        if (f[k] < lo) lo = f[k];
        if (f[k] > hi) hi = f[k];
    }
    return hi < CCP_BIG && hi - lo <= CCP_POLISH_NOISE * CC_EPS * hi;
}

/* The polish's result: the least of f at x - h, x, x + h (x itself when
 * bracketed), the bracket [x - h, x + h], the gap (the secant bound, or
 * the spread of f where it is rounding only: polish_noise); traj rebuilt
 * when the last plan tried (at last) was not the chosen one. */
static int polish_accept(plan *P, rsearch *R, cc_real x, cc_real h, cc_real f[3], cc_real last, cc_real T_direct)
{
    cc_real xs = x, T;
    int k = 1, st;
    if (f[0] < f[k]) k = 0;
    if (f[2] < f[k]) k = 2;
    xs = x + (cc_real)(k - 1) * h;
    if (!(f[k] < T_direct)) return CC_NO_RETREAT;
    P->res->retreat_t_lo = x - h;
    P->res->retreat_t_hi = x + h;
    P->res->opt_gap = (k == 1) ? gap_bound(x - h, x, x + h, f)
                               : ((f[0] > f[2] ? f[0] : f[2]) - f[k]);
    if (P->res->opt_gap < CC_R(0.0)) P->res->opt_gap = CC_R(0.0);
    R->T_best = f[k];
    if (last == xs) return CC_OK;
    st = try_at(P, R, xs, &T);               /* rebuild the chosen plan */
    return (st == CC_OK || st == CC_MAX_STEPS) ? st : CCP_SLOWER;
}

/* The fine plans around the coarse pass's brake time x (retreat_search):
 * at x -+ h (h = retreat_tol / 2) and x; while x is not the least of the
 * three, a Newton step on the slope (f(x + h) - f(x - h)) / 2h with the
 * curvature c (the probes', then the secant of two slopes), at most
 * CCP_POLISH_ITERS times.  CC_OK with traj holding the plan at x and the
 * result's bracket [x - h, x + h] and gap set; CC_NO_RETREAT when the
 * direct plan (T_direct) is faster; CCP_SLOWER when the polish does not hold
 * (a failing plan, no bracket, or the coarse duration off by more than
 * CCP_COARSE_TRUST): the caller searches again at the fine step. */
static int retreat_polish(plan *P, rsearch *R, cc_real x, cc_real Tc, cc_real c, cc_real T_direct)
{
    cc_real h = CC_R(0.5) * P->c->cfg->retreat_tol, f[3], last = x, g, gp = CC_R(0.0), xp = x, step;
    cc_real span = R->A[R->kend - 1].t - R->A[R->kbeg].t;
    int it, st;
    P->t_limit = CCP_BIG;
    for (it = 0; it < CCP_POLISH_ITERS; ++it) {
        if ((st = polish_try(P, R, x - h, &f[0], &last)) != CC_OK) return st;
        if ((st = polish_try(P, R, x + h, &f[2], &last)) != CC_OK) return st;
        if (!(f[0] < CCP_BIG) || !(f[2] < CCP_BIG)) return CCP_SLOWER;
        if (it == 0) {
            if ((st = polish_try(P, R, x, &f[1], &last)) != CC_OK) return st;
            if (f[0] >= f[1] && f[2] >= f[1]) break;
            if (polish_noise(f)) return polish_accept(P, R, x, h, f, last, T_direct);
        }
        g = (f[2] - f[0]) / (CC_R(2.0) * h);
        if (it > 0 && x != xp && (g - gp) / (x - xp) > CC_R(0.0)) c = CC_R(0.5) * (g - gp) / (x - xp);
        if (c > CC_R(0.0)) step = -g / (CC_R(2.0) * c);
        else if (it == 0) step = (g > CC_R(0.0) ? -CCP_POLISH_PROBE : CCP_POLISH_PROBE) * h;
        else return CCP_SLOWER;
        if (it > 0 && CC_FABS(step) <= h) {
            if ((st = polish_try(P, R, x, &f[1], &last)) != CC_OK) return st;
            break;
        }
        if (!(CC_FABS(step) < span)) return CCP_SLOWER;
        xp = x; gp = g; x += step;
    }
    if (it >= CCP_POLISH_ITERS || !(f[1] < CCP_BIG) || f[0] < f[1] || f[2] < f[1] ||
        !(CC_FABS(f[1] - Tc) <= CCP_COARSE_TRUST * f[1]))
        return CCP_SLOWER;
    return polish_accept(P, R, x, h, f, last, T_direct);
}

/* The search over the brake time.  First a coarse pass: the probes and
 * Brent's refinement with plans at a step of CCP_COARSE_K dt (a quarter
 * of the bounds calls; their durations are off by O((K dt)^4), a smooth
 * function of the brake time, which moves the minimiser by far less than
 * retreat_tol), then the fine plans around its minimiser (retreat_polish).
 * Where that does not hold, the search runs again at dt.  CC_NO_RETREAT
 * when no retreat works or (R->T_best given) none beats the direct plan. */
static int retreat_search(plan *P, rsearch *R)
{
    const cc_config *cfg = P->c->cfg;
    cc_config cc = *cfg;
    cc_real T_direct = R->T_best;
    int st, nc, bad = 0;
    for (R->kend = R->kbeg > 0 ? R->kbeg : 1; R->kend < R->nA && R->A[R->kend].sd < CC_R(0.0); ++R->kend) { }
    nc = R->kend - R->kbeg;
    /* at most retreat_probes probes: the cost stays O(1/dt) */
    if (cfg->retreat_probes > 0 && nc / R->stride > cfg->retreat_probes)
        R->stride = (nc + cfg->retreat_probes - 1) / cfg->retreat_probes;
    cc.dt = CCP_COARSE_K * cfg->dt;
    R->coarse = 1;
    P->c->cfg = &cc;
    st = retreat_pass(P, R);
    P->c->cfg = cfg;
    R->coarse = 0;
    if (st == CC_MAX_STEPS) return st;
    if (st == CC_OK) {
        CCP_PROF_IN(pv, CCP_PF_POLISH);
        st = retreat_polish(P, R, R->tbx, R->T_best, R->curv, T_direct);
        /* the polished plan must pass the final check (a brake time that
         * neither pass sampled before): else the search at dt */
        if (st == CC_OK && (check_knots(P->c, P->traj, P->n, P->n - P->n_ok_tail, &bad) != CC_OK || P->c->junk))
            st = CCP_SLOWER;
        CCP_PROF_OUT(pv);
        if (st != CCP_SLOWER) return st;
    }
    /* the search's state as it began (R->last kept) */
    R->T_best = T_direct; R->kb = R->kb_prev = R->kb_next = -1; R->Ta = R->Tb = CCP_BIG; R->built = 0;
    R->tbx = R->curv = CC_R(0.0);
    return retreat_pass(P, R);
}

/* How far in time the backward curve of the retreats needs to go: a brake
 * time tb of a retreat turning below s* needs tb + goal_time(s*) < T_direct
 * to win (0: no limit, when the direct plan failed; a tiny positive time
 * when nothing can win, which leaves no candidate). */
static cc_real retreat_horizon(const plan *P, cc_real s_star, cc_real T_direct)
{
    cc_real h;
    if (!(T_direct < CCP_BIG)) return CC_R(0.0);
    h = T_direct - goal_time(P, s_star) * (CC_R(1.0) - CCP_FLOOR_SLACK);
    return (h > P->c->cfg->dt) ? h + P->c->cfg->dt : P->c->cfg->dt;
}

/* The backward curve of the retreats from traj[0], in A (capacity acap):
 * the least s_ddot forward in time.  From a start moving forward (s_dot >
 * 0) it first brakes to rest (the least s_ddot stops soonest) and turns
 * there (a knot pair: arrival, departure); from a start at rest or moving
 * backward it starts at once.  *kbeg: the first braking candidate (0 when
 * the start moves backward: braking at once is a plan), *krev: the turning
 * knot (0: none).  Returns the status that closed the curve (*o). */
static int retreat_curve(plan *P, cc_knot *A, int acap, cc_real T_direct, ccp_seg *o, int *kbeg, int *krev)
{
    ccp_ctx *c = P->c;
    ccp_curve bw;
    int st, n1;
    A[0] = P->traj[0];
    ccp_curve_init(&bw, c, 1, CC_POLICY_MIN, CC_R(0.0));
    *krev = 0;
    *kbeg = (A[0].sd < CC_R(0.0)) ? 0 : 1;
    if (!(A[0].sd > CC_R(0.0))) {
        o->n = 0; o->fs = A[0].s; o->fsd = A[0].sd;
        if (P->B_cut && (st = P->extend(P, A[0].s)) != CC_OK) return st;
        return ccp_segment(&bw, retreat_horizon(P, A[0].s, T_direct), A, acap, o);
    }
    st = ccp_segment(&bw, CC_R(0.0), A, acap, o);
    if (st != CC_OK || o->why != 1) return (st != CC_OK) ? st : CC_STUCK;
    n1 = o->n;
    if (n1 + 2 > acap) return CC_MAX_STEPS;
    A[n1] = A[n1 - 1];                 /* the departure knot at the turn */
    A[n1].sd = CC_R(0.0);
    if (P->B_cut && (st = P->extend(P, A[n1].s)) != CC_OK) return st;
    st = ccp_segment(&bw, retreat_horizon(P, A[n1].s, T_direct), A + n1, acap - n1, o);
    o->n += n1;
    *krev = n1;
    *kbeg = n1 + 1;
    return st;
}

/* Search the fastest backward start (docs/integrator.md, Planning): move
 * backward from traj[0] with the least s_ddot (from a start moving forward:
 * brake to rest first), brake to rest at the brake time tb, then go forward
 * to the goal.  Between the reversals the time-optimal s_ddot is extremal
 * (the maximum principle in the phase plane), so such a plan is fixed by tb
 * and its duration T(tb) is a function of one variable; it is sampled at
 * the braking states of the backward curve and its least value refined by
 * golden-section search.  T_direct: the direct plan's duration (CCP_BIG
 * when it failed).  only_now: try braking at tb = 0 only (a start moving
 * backward with CC_RETREAT_NEVER).  A is scratch of acap knots.  CC_OK with
 * traj holding the best retreat; CC_NO_RETREAT when none works, or none
 * beats T_direct (the caller rebuilds the direct plan). */
static int plan_retreat(plan *P, cc_knot *A, int acap, cc_real T_direct, int only_now)
{
    ccp_ctx *c = P->c;
    int st, end_st, kbeg, krev;
    ccp_seg o;
    rsearch R;
    cc_real T;
    {
        CCP_PROF_IN(pv, CCP_PF_RCURVE);
        st = retreat_curve(P, A, acap, T_direct, &o, &kbeg, &krev);
        CCP_PROF_OUT(pv);
    }
    end_st = st;                      /* what closed the backward curve */
    if (st == CC_MAX_STEPS) {         /* cut by the buffer: candidates missing */
        ccp_set_fail(P->res, st, CC_PH_RETREAT, o.fs, o.fsd, c);
        return st;
    }
    R.A = A; R.nA = o.n; R.kbeg = kbeg; R.krev = krev; R.kend = 1; R.stride = c->cfg->retreat_stride;
    R.last = CC_NO_RETREAT;
    R.T_best = T_direct; R.kb = R.kb_prev = R.kb_next = -1; R.Ta = R.Tb = CCP_BIG; R.built = 0;
    R.coarse = 0; R.tbx = CC_R(0.0); R.curv = CC_R(0.0);
    R.tau0 = goal_time(P, A[krev].s);
    if (only_now) {
        st = (o.n < 1) ? CC_NO_RETREAT : try_at(P, &R, A[0].t, &T);
        if (st != CC_OK && st != CC_MAX_STEPS) st = CC_NO_RETREAT;
    } else {
        st = (o.n < 2 || kbeg >= o.n) ? CC_NO_RETREAT : retreat_search(P, &R);
    }
    P->t_limit = CCP_BIG;
    if (st == CC_OK || st == CC_MAX_STEPS) return st;
    P->res->n_switch = 0;
    /* fail state: where the backward curve ended; cb_status: what closed it
     * (CC_INFEASIBLE: max-velocity curve of the backward motion, CC_DOMAIN);
     * retreat_candidates: plans tried. */
    ccp_set_fail(P->res, CC_NO_RETREAT, CC_PH_RETREAT, o.fs, o.fsd, c);
    P->res->cb_status = end_st;
    if (o.n >= 2) P->res->retreat_last = R.last;
    return CC_NO_RETREAT;
}

/* ------------------------------------------------------------------------ */
/* the check of a plan's knots                                              */
/* ------------------------------------------------------------------------ */
/* Side on which knot i of kn[0..n-1] moves (for the set at s_dot = 0): its
 * s_dot's sign, else the next knot's (leaving rest), else the previous
 * knot's (arriving at rest), else the side its s_ddot pushes to. */
static int knot_side(const cc_knot *kn, int n, int i)
{
    if (ccp_sgn(kn[i].sd) != 0) return ccp_sgn(kn[i].sd);
    if (i + 1 < n && kn[i + 1].t > kn[i].t && ccp_sgn(kn[i + 1].sd) != 0) return ccp_sgn(kn[i + 1].sd);
    if (i > 0 && ccp_sgn(kn[i - 1].sd) != 0) return ccp_sgn(kn[i - 1].sd);
    return ccp_sgn(kn[i].sdd) != 0 ? ccp_sgn(kn[i].sdd) : 1;
}

/* The final check of a plan (CC_COARSE_DT otherwise): every interval
 * integrates (ccp_interval_ok), and every knot's s_ddot is admissible at its
 * state, within the tolerance of a fixed policy (one bounds call per knot;
 * the first knot of a pair holds the left limit of a jump or a switch and
 * is exempt, unless the state is on its side of the jump: then it is
 * checked in place of the second).  *bad receives the first knot that fails. */
static int check_knots(ccp_ctx *c, const cc_knot *kn, int n, int n_adm, int *bad)
{
    int i;
    cc_real a;
    for (i = 0; i < n; ++i) {
        *bad = i;
        if (i + 1 < n && !ccp_interval_ok(&kn[i], &kn[i + 1], c->cfg->dt)) return CC_COARSE_DT;
        if (i + 1 < n && !(kn[i + 1].t > kn[i].t)) continue;   /* a left limit */
        if (i >= n_adm) continue;    /* cc_replan: a knot the previous plan's check passed */
        if (ccp_eval_side(c, CC_POLICY_FIXED, kn[i].sdd, kn[i].s, kn[i].sd, knot_side(kn, n, i), &a) != CC_OK) {
            /* the right limit of a pair whose state lies on the left
             * limit's side of the jump (a curve integrated backward in
             * time, its knots reversed: the goal curve, an MVC backward
             * curve): the left limit must be admissible there instead */
            if (c->junk || !(i > 0 && !(kn[i].t > kn[i - 1].t)) ||
                ccp_eval_side(c, CC_POLICY_FIXED, kn[i - 1].sdd, kn[i].s, kn[i].sd, knot_side(kn, n, i), &a) != CC_OK)
                return c->junk ? CC_CB_ERROR : CC_COARSE_DT;
        }
    }
    return CC_OK;
}

/* ------------------------------------------------------------------------ */
/* public API                                                               */
/* ------------------------------------------------------------------------ */
int cc_config_default(cc_config *cfg, cc_real s_min, cc_real s_max, cc_real dt)
{
    cc_real ls;
    if (cfg == NULL) return CC_BAD_ARG;
    if (!ccp_finite2(s_min, s_max) || !isfinite(dt)) return CC_NONFINITE;
    if (!(s_min < s_max)) return CC_BAD_ARG;
    ls = ccp_least_step(s_min, s_max);
    if (!(dt > ls) || !((s_max - s_min) / (cc_real)CCP_MVC_POINTS * CCP_MVC_DEL > ls)) return CC_BAD_ARG;
    cfg->s_min = s_min;
    cfg->s_max = s_max;
    cfg->dt = dt;
    cfg->policy = CC_POLICY_MAX;
    cfg->sdd_fixed = CC_R(0.0);
    cfg->allow_retreat = CC_RETREAT_ALWAYS;
    cfg->max_switch_search = CCP_MVC_POINTS;
    cfg->mvc_ds = (s_max - s_min) / (cc_real)CCP_MVC_POINTS;
    cfg->sd_cap = CCP_SD_CAP;
    cfg->rest_eps = CCP_REST_EPS;
    cfg->retreat_stride = CCP_RETREAT_STRIDE;
    cfg->retreat_probes = CCP_RETREAT_PROBES;
    cfg->retreat_tol = CCP_RETREAT_TOL;
    cfg->sdd_margin = CC_R(0.0);
    cfg->sdd_margin_frac = CC_R(0.0);
    return CC_OK;
}

/* cc_plan's arguments: CC_OK, or the status that refuses them */
/* A problem's ends: (s, s_dot) at the start and at the goal. */
typedef struct { cc_real s0, sd0, s1, sd1; } ccp_ends;

static int plan_args(const cc_config *cfg, const ccp_ends *ends, int traj_cap, int work_cap)
{
    int st = ccp_check_cfg(cfg);
    if (st == CC_OK && (!ccp_finite2(ends->s0, ends->sd0) || !ccp_finite2(ends->s1, ends->sd1))) st = CC_NONFINITE;
    if (st == CC_OK && (traj_cap < CCP_MIN_CAP || work_cap < CCP_MIN_CAP)) st = CC_BAD_ARG;
    if (st == CC_OK && (ends->s0 < cfg->s_min || ends->s0 > cfg->s_max ||
                        ends->s1 < cfg->s_min || ends->s1 > cfg->s_max)) st = CC_DOMAIN;
    /* a goal apart from the start, reached moving towards it or at rest */
    if (st == CC_OK && (!(ends->s1 != ends->s0) || (ends->s1 > ends->s0 ? ends->sd1 < CC_R(0.0) : ends->sd1 > CC_R(0.0))))
        st = CC_BAD_ARG;
    return st;
}

/* 0. The ends' admissible sets, before any search: CC_START_INFEASIBLE
 * where the planner's set (the callback's, shrunk by the margins) at the
 * start is empty, then CC_GOAL_INFEASIBLE where the goal's is.  A state at
 * rest is asked for the set at s_dot = 0 itself (side 0): in the consistent
 * mode the union of backward sliding, sticking and forward sliding, so a
 * static equilibrium (s_ddot = 0 admissible) is not infeasible.  Only the
 * callback's INFEASIBLE (or a set the margins empty) is decided here; any
 * other status goes on to the search as before (which reports it where it
 * stops), so that every plan that was found before is found unchanged. */
static int ends_feasible(plan *P, cc_real s_start, cc_real sd_start)
{
    cc_real a;
    int last = P->c->last_cb;   /* kept: the probes do not change cb_status */
    int st = ccp_eval_side(P->c, CC_POLICY_MAX, CC_R(0.0), s_start, sd_start, 0, &a);
    if (st == CC_INFEASIBLE) {
        ccp_set_fail(P->res, CC_START_INFEASIBLE, CC_PH_NONE, s_start, sd_start, P->c);
        return CC_START_INFEASIBLE;
    }
    st = ccp_eval_side(P->c, CC_POLICY_MAX, CC_R(0.0), P->s_goal, P->sd_goal, 0, &a);
    if (st == CC_INFEASIBLE) {
        ccp_set_fail(P->res, CC_GOAL_INFEASIBLE, CC_PH_NONE, P->s_goal, P->sd_goal, P->c);
        return CC_GOAL_INFEASIBLE;
    }
    P->c->last_cb = last;
    return CC_OK;
}

/* 1. The goal curve: backward in time from the goal with the least s_ddot,
 * in the first half of work.  It must end by itself (MVC, domain, rest): cut
 * by the buffer, the forward curve could miss the part that is not there. */
static int plan_goal(plan *P, cc_knot *work, int work_cap)
{
    ccp_ctx *c = P->c;
    ccp_curve gc;
    ccp_seg o;
    int st;
    work[0].t = CC_R(0.0); work[0].s = P->s_goal; work[0].sd = P->sd_goal; work[0].sdd = CC_R(0.0);
    ccp_curve_init(&gc, c, -1, CC_POLICY_MIN, CC_R(0.0));
    st = ccp_segment(&gc, CC_R(0.0), work, work_cap / 2, &o);
    if (c->junk) return CC_CB_ERROR;
    if (o.n < 2 || (st != CC_OK && st != CC_INFEASIBLE && st != CC_DOMAIN)) {
        if (st == CC_OK) st = CC_STUCK;
        ccp_set_fail(P->res, st, CC_PH_GOAL, o.fs, o.fsd, c);
        return st;
    }
    if (!(work[1].sd > CC_R(0.0))) {
        /* the least s_ddot at the goal is >= 0: it cannot be reached from
         * below (s < s_goal) with s_dot >= 0 */
        ccp_set_fail(P->res, CC_INFEASIBLE, CC_PH_GOAL, P->s_goal, P->sd_goal, c);
        return CC_INFEASIBLE;
    }
    if (st == CC_INFEASIBLE) vlc_goal_end(P, work, work_cap / 2, &o.n);
    P->B = work; P->nB = o.n; P->B_room = o.n;
    P->scratch = work + o.n; P->scap = work_cap - o.n;
    P->B_rest = (st == CC_OK && o.why == 1);
    return CC_OK;
}

/* 2. The direct forward attempt from (s_start, sd_start). */
static int plan_direct(plan *P, cc_real s_start, cc_real sd_start)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    cc_real a;
    int st;
    P->traj[0].t = CC_R(0.0); P->traj[0].s = s_start; P->traj[0].sd = sd_start; P->traj[0].sdd = CC_R(0.0);
    if (sd_start < CC_R(0.0)) {
        /* moving away from the goal: no direct plan (it must brake first) */
        ccp_set_fail(P->res, CC_STUCK, CC_PH_FORWARD, s_start, sd_start, c);
        return CC_STUCK;
    }
    st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, s_start, sd_start, &a);
    if (st == CC_OK && (sd_start > CC_R(0.0) || a > CC_R(0.0))) {
        P->traj[0].sdd = a;
        P->n = 1;
        return forward_to_goal(P);
    }
    if (st == CC_OK) st = CC_STUCK;
    ccp_set_fail(P->res, st, CC_PH_FORWARD, s_start, sd_start, c);
    return st;
}

/* A plan with two reversals: the direct curve came to rest at (fs, 0)
 * beyond the start and no retreat from the start works; does one from
 * there?  CC_TWO_REVERSALS if so (such plans are not returned: going
 * forward to the stall point is not shown to be the fastest first leg),
 * else CC_NO_RETREAT. */
static int two_reversals(plan *P, cc_knot *A, int acap, cc_real fs)
{
    int st;
    P->traj[0].t = CC_R(0.0); P->traj[0].s = fs; P->traj[0].sd = CC_R(0.0); P->traj[0].sdd = CC_R(0.0);
    P->n = 1;
    P->res->n_switch = 0;
    st = plan_retreat(P, A, acap, CCP_BIG, 0);
    P->res->n_switch = 0;
    if (st == CC_MAX_STEPS) return st;
    return (st == CC_OK) ? CC_TWO_REVERSALS : CC_NO_RETREAT;
}

/* 3. The retreat search after a direct attempt that ended with st: move
 * backward, brake to rest, then go forward (in the rest of work, halved
 * between the backward curve and the MVC scratch).  When the direct plan
 * worked (CC_RETREAT_ALWAYS) and no retreat is faster, it is rebuilt.
 * only_now: a start moving backward with CC_RETREAT_NEVER (brake at once). */
static int plan_backward_start(plan *P, cc_knot *work, int work_cap, int st, int only_now)
{
    cc_result *res = P->res;
    int nB = P->B_room, half = (work_cap - nB) / 2, st2, phase = res->phase, cb = res->cb_status;
    cc_real fs = res->fail_s, fsd = res->fail_sd;   /* the direct attempt's failure */
    cc_real T_direct = (st == CC_OK) ? P->traj[P->n - 1].t : CCP_BIG;
    cc_knot k0 = P->traj[0], *save = NULL;
    int n_dir = P->n, nsw_dir = res->n_switch, tail_dir = P->n_ok_tail, i;
    if (st == CC_OK && P->nB_ok > 0 && n_dir + nsw_dir <= (work_cap - nB) / 4) {
        /* cc_replan: the direct plan is kept in the top of work (its knots,
         * then its switches as knots: t, s, s_dot, kind) to be restored
         * instead of rebuilt */
        work_cap -= n_dir + nsw_dir;
        save = work + work_cap;
        for (i = 0; i < n_dir; ++i) save[i] = P->traj[i];
        for (i = 0; i < nsw_dir; ++i) {
            save[n_dir + i].t = res->sw[i].t; save[n_dir + i].s = res->sw[i].s;
            save[n_dir + i].sd = res->sw[i].sd; save[n_dir + i].sdd = (cc_real)res->sw[i].kind;
        }
        half = (work_cap - nB) / 2;
    }
    P->scratch = work + nB + half; P->scap = work_cap - nB - half;
    P->n = 1;
    res->n_switch = 0;
    st2 = plan_retreat(P, work + nB, half, T_direct, only_now);
    if (st2 == CC_OK) { res->status = CC_OK; res->phase = CC_PH_NONE; return CC_OK; }
    if (st == CC_STUCK && st2 == CC_NO_RETREAT && !only_now && phase == CC_PH_FORWARD &&
        fsd == CC_R(0.0) && fs > k0.s) {
        int last = res->retreat_last;
        cc_real rs = res->fail_s, rsd = res->fail_sd;
        int rcb = res->cb_status;
        st2 = two_reversals(P, work + nB, half, fs);
        res->retreat_last = last;
        if (st2 == CC_TWO_REVERSALS) {
            ccp_set_fail(res, CC_TWO_REVERSALS, CC_PH_RETREAT, fs, CC_R(0.0), P->c);
            return st2;
        }
        if (st2 == CC_MAX_STEPS) return st2;
        res->fail_s = rs; res->fail_sd = rsd; res->cb_status = rcb; res->phase = CC_PH_RETREAT;
    }
    if (st == CC_OK && st2 == CC_NO_RETREAT) {
        /* the direct plan is the fastest: rebuild it (the search overwrote
         * traj and the scratch part of work) */
        P->scratch = work + nB; P->scap = work_cap - nB;
        P->traj[0] = k0; P->n = 1;
        res->n_switch = 0;
        res->retreat_t_lo = res->retreat_t_hi = res->opt_gap = CC_R(0.0);
        if (save != NULL) {
            for (i = 0; i < n_dir; ++i) P->traj[i] = save[i];
            for (i = 0; i < nsw_dir; ++i)
                (void)add_switch(P, save[n_dir + i].t, save[n_dir + i].s, save[n_dir + i].sd, (int)save[n_dir + i].sdd);
            P->n = n_dir; P->n_ok_tail = tail_dir;
            return CC_OK;
        }
        {
            CCP_PROF_IN(pt, CCP_PF_REBUILD);
            CCP_PROF_IN(pv, CCP_PF_FORWARD);
            st2 = forward_to_goal(P);
            CCP_PROF_OUT(pv);
            CCP_PROF_OUT(pt);
        }
        return st2;
    }
    if (st == CC_COARSE_DT && st2 == CC_NO_RETREAT) {
        /* no retreat works either, and the direct curve's steps
         * contradicted each other: report that (lower dt) */
        res->phase = phase; res->fail_s = fs; res->fail_sd = fsd; res->cb_status = cb;
        return st;
    }
    return st2;
}

/* 4. The result: the knots must integrate each other and be admissible. */
static int plan_finish(plan *P)
{
    cc_result *res = P->res;
    int bad = 0, st;
    {
        CCP_PROF_IN(pv, CCP_PF_CHECK);
        st = check_knots(P->c, P->traj, P->n, P->n - P->n_ok_tail, &bad);
        CCP_PROF_OUT(pv);
    }
    if (P->c->junk) return ccp_junk_fail(res, P->c);
    if (st != CC_OK) {
        ccp_set_fail(res, st, CC_PH_CHECK, P->traj[bad].s, P->traj[bad].sd, P->c);
        res->n_switch = 0;
        return st;
    }
    res->status = CC_OK;
    res->phase = CC_PH_NONE;
    res->n_knots = P->n;
    res->duration = P->traj[P->n - 1].t;
    return CC_OK;
}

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

/* A plan with s_goal > s_start; ends = (s_start, sd_start, s_goal, sd_goal);
 * prev: the previous plan (cc_replan) or NULL (cc_plan). */
static int plan_up(const cc_config *cfg, cc_bounds_fn bf, const void *ctx, const ccp_ends *ends,
                   const plan_bufs *b, const prev_plan *prev, cc_result *res)
{
    ccp_ctx c;
    plan P;
    cc_knot *work = b->work;
    cc_real s_start = ends->s0, sd_start = ends->sd0;
    int st, work_cap = b->work_cap;
    ccp_ctx_init(&c, cfg, bf, ctx, s_start, sd_start);
    P.c = &c; P.traj = b->traj; P.cap = b->traj_cap; P.n = 0;
    P.B = NULL; P.nB = 0; P.scratch = NULL; P.scap = 0; P.B_rest = 0;
    P.s_goal = ends->s1; P.sd_goal = ends->sd1; P.res = res; P.t_limit = CCP_BIG;
    P.Bw = NULL; P.B_cap = 0; P.B_cut = 0; P.B_room = 0; P.nB_ok = 0; P.n_ok_tail = 0; P.extend = NULL;
    {
        CCP_PROF_IN(pt, CCP_PF_DIRECT);
        CCP_PROF_IN(pv, CCP_PF_ENDS);
        st = ends_feasible(&P, s_start, sd_start);
        CCP_PROF_OUT(pv);
        (void)pt;
    }
    if (c.junk) return ccp_junk_fail(res, &c);
    if (st != CC_OK) { res->n_knots = 0; return st; }
    if (prev == NULL || !prev->goal(&P, work, work_cap, prev)) {
        CCP_PROF_IN(pf, CCP_PF_GOAL);
        st = plan_goal(&P, work, work_cap);
        CCP_PROF_OUT(pf);
    }
    if (c.junk) return ccp_junk_fail(res, &c);
    if (st != CC_OK) return st;
    {
        CCP_PROF_IN(pf, CCP_PF_FORWARD);
        st = plan_direct(&P, s_start, sd_start);
        CCP_PROF_OUT(pf);
    }
    res->direct_status = st;
    if (sd_start < CC_R(0.0) && prev != NULL && cfg->allow_retreat != CC_RETREAT_NEVER &&
        prev->brake(&P, prev, work + P.B_room, work_cap - P.B_room) == CC_OK)
        st = CC_OK;               /* cc_replan: braking onto the previous plan's braking curve */
    else if (sd_start < CC_R(0.0))     /* moving backward: brake first (the retreat family) */
        st = plan_backward_start(&P, work, work_cap, st, cfg->allow_retreat == CC_RETREAT_NEVER);
    else if (cfg->allow_retreat != CC_RETREAT_NEVER &&
        (st == CC_STUCK || st == CC_INFEASIBLE || st == CC_NO_SWITCH || st == CC_COARSE_DT ||
         (st == CC_OK && cfg->allow_retreat == CC_RETREAT_ALWAYS)))
        st = plan_backward_start(&P, work, work_cap, st, 0);
    if (c.junk) {   /* malformed data somewhere: never a result built on it */
        res->n_knots = 0;
        return ccp_junk_fail(res, &c);
    }
    if (st != CC_OK) { res->status = st; res->n_knots = 0; return st; }
    return plan_finish(&P);
}

/* A goal below the start: the same problem in sigma = -s (time unchanged),
 * whose admissible set at (sigma, sigma_dot) is the callback's at (-sigma,
 * -sigma_dot), negated: [lo, hi] -> [-hi, -lo], the intervals in reverse
 * order.  This is a change of variables, exact for any bounds (it does not
 * assume them symmetric); the one-sided limit at rest is taken on the side
 * the motion is on in either variable. */
typedef struct { cc_bounds_fn bf; const void *ctx; } mirror_ctx;

static int mirror_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const mirror_ctx *m = (const mirror_ctx *)ctx;
    cc_real iv[CC_MAX_INTERVALS][2];
    int k, nn = 0, st = m->bf(m->ctx, CC_R(0.0) - s, CC_R(0.0) - sd, iv, &nn);
    *n = nn;
    if (st != 0 || nn < 0 || nn > CC_MAX_INTERVALS) return st;   /* checked by the caller */
    for (k = 0; k < nn; ++k) {
        lohi[k][0] = CC_R(0.0) - iv[nn - 1 - k][1];
        lohi[k][1] = CC_R(0.0) - iv[nn - 1 - k][0];
    }
    return 0;
}

/* back from sigma to s: every state (s, s_dot, s_ddot) changes sign */
static void unmirror(cc_knot *traj, int n, cc_result *res)
{
    int i;
    for (i = 0; i < n; ++i) {
        traj[i].s = CC_R(0.0) - traj[i].s;
        traj[i].sd = CC_R(0.0) - traj[i].sd;
        traj[i].sdd = CC_R(0.0) - traj[i].sdd;
    }
    res->fail_s = CC_R(0.0) - res->fail_s;
    res->fail_sd = CC_R(0.0) - res->fail_sd;
    for (i = 0; i < res->n_switch && i < CC_MAX_SWITCHES; ++i) {
        res->sw[i].s = CC_R(0.0) - res->sw[i].s;
        res->sw[i].sd = CC_R(0.0) - res->sw[i].sd;
    }
}

/* A plan (the arguments checked), in -s when the goal lies below the start. */
static int plan_any(const cc_config *cfg, cc_bounds_fn bf, const void *ctx, const ccp_ends *ends,
                    const plan_bufs *b, const prev_plan *pv, cc_result *res)
{
    ccp_ends mends;
    cc_config mc;
    mirror_ctx m;
    int st;
    if (ends->s1 > ends->s0) return plan_up(cfg, bf, ctx, ends, b, pv, res);
    mc = *cfg;
    mc.s_min = CC_R(0.0) - cfg->s_max;
    mc.s_max = CC_R(0.0) - cfg->s_min;
    mc.sdd_fixed = CC_R(0.0) - cfg->sdd_fixed;
    m.bf = bf; m.ctx = ctx;
    mends.s0 = CC_R(0.0) - ends->s0; mends.sd0 = CC_R(0.0) - ends->sd0;
    mends.s1 = CC_R(0.0) - ends->s1; mends.sd1 = CC_R(0.0) - ends->sd1;
    st = plan_up(&mc, mirror_bounds, &m, &mends, b, pv, res);
    unmirror(b->traj, (st == CC_OK) ? res->n_knots : 0, res);
    return st;
}

int cc_plan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
            cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
            cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
            cc_result *res)
{
    ccp_ends ends;
    plan_bufs b;
    int st;
    if (cfg == NULL || bf == NULL || traj == NULL || work == NULL || res == NULL) return CC_BAD_ARG;
    ccp_res_init(res);
    ends.s0 = s_start; ends.sd0 = sd_start; ends.s1 = s_goal; ends.sd1 = sd_goal;
    st = plan_args(cfg, &ends, traj_cap, work_cap);
    if (st != CC_OK) { res->status = st; res->fail_s = s_start; res->fail_sd = sd_start; return st; }
    b.traj = traj; b.traj_cap = traj_cap; b.work = work; b.work_cap = work_cap;
    return plan_any(cfg, bf, ctx, &ends, &b, NULL, res);
}

/* ------------------------------------------------------------------------ */
/* warm-started replanning (cc_replan; docs/integrator.md, "Replanning from */
/* a measured state")                                                       */
/* ------------------------------------------------------------------------ */
/* a start moving backward is near the previous plan's backward part when a
 * knot of that part lies within CCP_NEAR_S of the domain's length in s and
 * within CCP_NEAR_SD of the part's greatest |s_dot| in s_dot (2.5 and 2
 * times the perturbations of bench/bench_plan.c); farther, the brake time
 * is searched as cc_plan searches it */
#define CCP_NEAR_S CC_R(0.05)
#define CCP_NEAR_SD CC_R(0.1)
/* the backward curve and the braking curve's continuation are integrated
 * this many steps at a time (each piece costs one bounds call more) */
#define CCP_WARM_CHUNK CC_R(32.0)
/* the plan at the brake time tb_x so found is checked against the plans
 * (at CCP_COARSE_K dt) braking CCP_WARM_H dt earlier and later: kept when
 * neither is faster (where T is smooth, a better brake time then lies
 * within dt of tb_x and gains at most T'' dt^2 / 2, 5e-6 s at T'' = 10
 * s/s^2 and dt = 1 ms; on fig4 T is not smooth at its minimum: a corner,
 * or the plans braking earlier fail); else a local search (at most
 * CCP_WARM_WALK doublings of the bracket downhill, then Brent's
 * minimisation down to a bracket CCP_WARM_TOL dt wide), and the plan at its
 * minimiser at dt */
#define CCP_WARM_H CC_R(2.0)
/* the warm start's coarse plans are at this many times dt */
#ifndef CCP_WARM_K
#define CCP_WARM_K CC_R(8.0)
#endif
#define CCP_WARM_WALK 12
/* ... and always searched when tb_x lies within CCP_WARM_EDGE steps h of
 * the start (braking at once is a plan: fig4's T is rough there) */
#define CCP_WARM_EDGE CC_R(4.0)
#define CCP_WARM_TOL CC_R(0.05)
/* internal (warm_meet): the start is at or below the family already */
#define CCP_BELOW (-3)

/* 1'. The goal curve from the previous plan: the knots after its last
 * switch to the goal curve (CC_SW_ACC_TO_DEC), reversed into work, their
 * times counted back from the goal as plan_goal's are.  B_cut: the part
 * below the crossing is not there; extend_goal integrates it where a curve
 * needs it.  0 when the previous plan has no such tail (plan_goal then
 * integrates the goal curve). */
static int warm_goal(plan *P, cc_knot *work, int work_cap, const prev_plan *pv)
{
    const cc_knot *K = pv->K;
    int k, i, j, ic = -1, nB;
    cc_real T = K[pv->n - 1].t, tc;
    for (k = pv->nsw - 1; k >= 0 && (int)pv->sw[k].sdd != CC_SW_ACC_TO_DEC; --k) { }
    if (k < 0) return 0;
    tc = pv->sw[k].t;
    /* the crossing: a knot pair at its time (the forward policy's s_ddot,
     * then the goal curve's); the goal curve's knots follow */
    for (i = pv->n - 1; i >= 1 && ic < 0; --i)
        if (K[i].t <= tc && K[i - 1].t == K[i].t && K[i - 1].s == K[i].s && K[i - 1].sd == K[i].sd) ic = i;
    nB = pv->n - 1 - ic;
    if (ic < 0 || nB < 2 || nB > work_cap / 4) return 0;
    for (j = 0; j < nB; ++j) {
        work[j] = K[pv->n - 1 - j];
        work[j].t = T - K[pv->n - 1 - j].t;
    }
    work[0].t = CC_R(0.0);
    if (!(work[1].sd > CC_R(0.0))) return 0;
    P->B = P->Bw = work; P->nB = nB; P->nB_ok = nB; P->B_cap = work_cap / 4; P->B_cut = 1; P->B_rest = 0;
    P->extend = extend_goal;
    P->B_room = work_cap / 4;
    P->scratch = work + P->B_room; P->scap = work_cap - P->B_room;
    return 1;
}

/* the braking curves that end at the previous plan's rest point: its
 * braking curve C (knots of the previous plan, forward in time, s
 * decreasing, from the brake point at tb0 to rest) and E, C continued
 * backward in time from the brake point (the greatest s_ddot; s increasing,
 * times counted back from the brake point), integrated here */
typedef struct {
    const cc_knot *C; int nC; cc_real tb0;
    cc_knot *E; int nE, ecap, e_end;   /* e_end: E ended by itself */
} brake_family;

/* The family's s_dot at s and the time from the brake point (tau: after it
 * on C, before it on E, negative); *seg the interval, *onE which curve. */
static int family_at(const brake_family *F, cc_real s, cc_real *sd, cc_real *tau, int *seg, int *onE)
{
    cc_real t;
    if (s <= F->C[0].s) {
        if (!ccp_curve_at(F->C, F->nC, 1, 0, s, sd, &t, seg)) return 0;
        *tau = t - F->tb0; *onE = 0;
        return 1;
    }
    if (!ccp_curve_at(F->E, F->nE, -1, 1, s, sd, &t, seg)) return 0;
    *tau = CC_R(0.0) - t; *onE = 1;
    return 1;
}

/* E continued until it reaches s_to or ends by itself. */
static int family_extend(plan *P, brake_family *F, cc_real s_to)
{
    ccp_curve cv;
    ccp_seg o;
    int st;
    while (!F->e_end && F->E[F->nE - 1].s < s_to) {
        cc_knot *kn = F->E + F->nE - 1;
        CCP_PROF_IN(pv, CCP_PF_BRAKE);
        ccp_curve_init(&cv, P->c, -1, CC_POLICY_MAX, CC_R(0.0));
        st = ccp_segment(&cv, kn->t + CCP_WARM_CHUNK * P->c->cfg->dt, kn, F->ecap - (F->nE - 1), &o);
        CCP_PROF_OUT(pv);
        if (P->c->junk) return CC_CB_ERROR;
        if (o.n > 1) F->nE += o.n - 1;
        if (st == CC_MAX_STEPS) return st;
        if (st != CC_OK || o.why != 0) F->e_end = 1;
    }
    return CC_OK;
}

/* Is the start near the previous plan's knots K[0..ir] (CCP_NEAR_*)? */
static int warm_near(const plan *P, const prev_plan *pv, int ir)
{
    const cc_config *cfg = P->c->cfg;
    cc_real s = P->traj[0].s, sd = P->traj[0].sd, ds = CCP_NEAR_S * (cfg->s_max - cfg->s_min), m = CC_R(0.0);
    int i;
    for (i = 0; i <= ir; ++i)
        if (CC_FABS(pv->K[i].sd) > m) m = CC_FABS(pv->K[i].sd);
    m *= CCP_NEAR_SD;
    for (i = 0; i <= ir; ++i)
        if (CC_FABS(pv->K[i].s - s) <= ds && CC_FABS(pv->K[i].sd - sd) <= m) return 1;
    return 0;
}

/* The previous plan's braking curve: its knots C = K[ib..ir] (CC_OK), or
 * CCP_SLOWER when it has no brake switch followed by a rest. */
static int warm_family(const prev_plan *pv, brake_family *F, int *kb, int *ib)
{
    const cc_knot *K = pv->K;
    int i, ir = -1;
    cc_real tr0;
    for (*kb = 0; *kb + 1 < pv->nsw; ++*kb)
        if ((int)pv->sw[*kb].sdd == CC_SW_RETREAT_BRAKE && (int)pv->sw[*kb + 1].sdd == CC_SW_REST) break;
    if (*kb + 1 >= pv->nsw) return CCP_SLOWER;
    F->tb0 = pv->sw[*kb].t; tr0 = pv->sw[*kb + 1].t;
    for (*ib = -1, i = 0; i + 1 < pv->n && *ib < 0; ++i)
        if (K[i].t == F->tb0 && K[i + 1].t == F->tb0) *ib = i + 1;
    for (i = (*ib > 0 ? *ib : pv->n); i < pv->n && ir < 0; ++i)
        if (K[i].t >= tr0) ir = i;
    if (*ib < 0 || ir < *ib + 1) return CCP_SLOWER;
    F->C = K + *ib; F->nC = ir - *ib + 1;
    if (!(F->C[0].s > F->C[F->nC - 1].s) || !(F->C[0].sd < CC_R(0.0))) return CCP_SLOWER;
    return CC_OK;
}

/* The backward curve A from the start (the least s_ddot, piece by piece)
 * until it meets the family from above (slower than the family there):
 * *k, the first knot at or below it (A[*k - 1] above).  CCP_SLOWER when
 * the start is at or below the family already, or A ends or passes the
 * rest point without meeting it. */
static int warm_meet(plan *P, const brake_family *F, cc_knot *A, int acap, int *nA, int *k)
{
    ccp_ctx *c = P->c;
    ccp_curve bw;
    ccp_seg o;
    cc_real sd, tau;
    int i = 0, inside = 0, ended = 0, seg, onE, st;
    A[0] = P->traj[0];
    *nA = 1;
    ccp_curve_init(&bw, c, 1, CC_POLICY_MIN, CC_R(0.0));
    for (;;) {
        for (; i < *nA; ++i) {
            if (!family_at(F, A[i].s, &sd, &tau, &seg, &onE)) {
                if (inside) return CCP_SLOWER;
                continue;
            }
            if (!(A[i].sd > sd)) {
                if (!inside) return (i == 0) ? CCP_BELOW : CCP_SLOWER;
                *k = i;
                return CC_OK;
            }
            inside = 1;
        }
        if (ended || A[*nA - 1].s < F->C[F->nC - 1].s) return CCP_SLOWER;
        {
            CCP_PROF_IN(pv, CCP_PF_RCURVE);
            st = ccp_segment(&bw, A[*nA - 1].t + CCP_WARM_CHUNK * c->cfg->dt, A + *nA - 1, acap - (*nA - 1), &o);
            CCP_PROF_OUT(pv);
        }
        if (c->junk) return CC_CB_ERROR;
        if (o.n > 1) *nA += o.n - 1;
        ended = (st != CC_OK || o.why != 0);
    }
}

/* The crossing of A's step A[k-1] -> A[k] with the family (bisection on
 * the step's Hermite, as goal_cross), on the family: *X. */
static int warm_cross(const brake_family *F, const cc_knot *A, int k, cc_knot *X, cc_real *tau, int *seg, int *onE)
{
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, fsd;
    int it, ta = 0, tb = 0;
    if (A[k].t > A[k - 1].t)
        for (it = 0; it < CCP_BISECT_ITERS; ++it) {
            x = CC_R(0.5) * (a + b);
            if ((x == a && ta) || (x == b && tb)) break;
            ccp_interp(&A[k - 1], &A[k], 1, x, &s, &sd, &sdd, &t);
            if (family_at(F, s, &fsd, tau, seg, onE) && sd > fsd) { a = x; ta = 1; } else { b = x; tb = 1; }
        }
    ccp_interp(&A[k - 1], &A[k], 1, b, &X->s, &X->sd, &X->sdd, &X->t);
    if (!family_at(F, X->s, &fsd, tau, seg, onE)) return CCP_SLOWER;
    X->sd = fsd;
    return CC_OK;
}

/* Append knot k at time t to traj; the first after the brake pair (nx
 * knots) is left out where it would share the pair's time (rounding: it
 * would read as a jump pair). */
static void warm_push(plan *P, cc_knot k, cc_real t, int nx)
{
    k.t = t;
    if (P->n == nx && !(k.t > P->traj[P->n - 1].t)) return;
    P->traj[P->n++] = k;
}

/* A retreat plan braking at tb on the step of P->c->cfg: its duration *T
 * (CCP_BIG when it fails); CC_MAX_STEPS ends the search. */
static int warm_T(plan *P, rsearch *R, cc_real tb, cc_real *T, cc_real limit)
{
    int st;
    P->t_limit = limit;
    st = try_at(P, R, tb, T);
    return (st == CC_MAX_STEPS) ? st : CC_OK;
}

/* The local search from the bracket B (a <= x <= b, their durations at
 * CCP_COARSE_K dt): walked downhill until x is the least of the three,
 * Brent's minimisation, then the plan at x at dt (traj), whose duration must
 * be the coarse one's within CCP_COARSE_TRUST.  CCP_SLOWER when it does not
 * hold. */
static int warm_search(plan *P, rsearch *R, brent *B, cc_real tb_max)
{
    const cc_config *cfg = P->c->cfg;
    cc_config cc = *cfg;
    cc_real tol = CCP_WARM_TOL * cfg->dt, u, T;
    int it, st = CC_OK;
    cc.dt = CCP_WARM_K * cfg->dt;
    P->c->cfg = &cc;
    for (it = 0; st == CC_OK && it < CCP_WARM_WALK; ++it) {
        if (B->fa < B->fx && B->a < B->x) {            /* downhill: earlier */
            B->b = B->x; B->fb = B->fx; B->x = B->a; B->fx = B->fa;
            B->a = B->x - CC_R(2.0) * (B->b - B->x);
            if (B->a < CC_R(0.0)) B->a = CC_R(0.0);
            if (B->a < B->x) st = warm_T(P, R, B->a, &B->fa, CCP_BIG);
            else B->fa = B->fx;
        } else if (B->fb < B->fx && B->b < tb_max) {   /* downhill: later */
            B->a = B->x; B->fa = B->fx; B->x = B->b; B->fx = B->fb;
            B->b = B->x + CC_R(2.0) * (B->x - B->a);
            if (B->b > tb_max) B->b = tb_max;
            st = warm_T(P, R, B->b, &B->fb, CCP_BIG);
        } else break;
    }
    if (st == CC_OK && (!(B->fx < CCP_BIG) || B->fa < B->fx || B->fb < B->fx)) st = CCP_SLOWER;
    if (B->fa <= B->fb) { B->w = B->a; B->fw = B->fa; B->v = B->b; B->fv = B->fb; }
    else { B->w = B->b; B->fw = B->fb; B->v = B->a; B->fv = B->fa; }
    B->d = B->e = B->b - B->a;
    for (it = 0; st == CC_OK && it < CCP_GOLD_ITERS && B->b - B->a > tol; ++it) {
        u = brent_next(B, CC_R(0.25) * tol);
        if (u <= B->a || u >= B->b) u = CC_R(0.5) * (B->a + B->b);
        if (!(u > B->a && u < B->b) || u == B->x) break;
        st = warm_T(P, R, u, &T, CCP_BIG);
        if (st == CC_OK) brent_update(B, u, T);
    }
    P->c->cfg = cfg;
    if (st != CC_OK) return st;
    st = try_at(P, R, B->x, &T);
    if (st != CC_OK) return (st == CC_MAX_STEPS) ? st : CCP_SLOWER;
    if (!(CC_FABS(T - B->fx) <= CCP_COARSE_TRUST * T)) return CCP_SLOWER;
    P->res->retreat_t_lo = B->a;
    P->res->retreat_t_hi = B->b;
    P->res->opt_gap = -CC_R(1.0);
    return CC_OK;
}

/* The plan braking at the crossing X (family time tau, on E or C, interval
 * seg) of A's step A[k-1] -> A[k]: A to the crossing, the brake pair, the
 * family from there and the previous plan from its rest point, moved in
 * time.  CCP_SLOWER where it does not fit or braking is not admissible. */
static int warm_reuse(plan *P, const prev_plan *pv, const brake_family *F, int kb, int ib,
                      const cc_knot *A, int k, cc_knot X, cc_real tau, int seg, int onE)
{
    ccp_ctx *c = P->c;
    cc_real a, shift;
    int i, st, nx, nk;
    if (k + 2 + (onE ? seg : 0) + (pv->n - ib) > P->cap) return CCP_SLOWER;
    for (P->n = 0, i = 0; i < k; ++i) P->traj[P->n++] = A[i];
    if (ccp_eval(c, CC_POLICY_MIN, CC_R(0.0), X.s, X.sd, &a) == CC_OK) X.sdd = a;
    if (X.t < P->traj[P->n - 1].t) X.t = P->traj[P->n - 1].t;
    P->traj[P->n++] = X;
    st = ccp_eval(c, CC_POLICY_MAX, CC_R(0.0), X.s, X.sd, &a);
    if (st != CC_OK || !(a > CC_R(0.0))) return CCP_SLOWER;
    X.sdd = a;
    P->traj[P->n++] = X;
    P->res->n_switch = 0;
    (void)add_switch(P, X.t, X.s, X.sd, CC_SW_RETREAT_BRAKE);
    /* then the family: E's knots after the crossing, C and the rest of the
     * previous plan (a family time tau is the plan's time shift + tau) */
    shift = X.t - tau;
    nx = P->n;
    if (onE)
        for (i = seg; i >= 1; --i) warm_push(P, F->E[i], shift - F->E[i].t, nx);
    nk = P->n;
    for (i = onE ? ib : ib + seg + 1; i < pv->n; ++i) warm_push(P, pv->K[i], shift + (pv->K[i].t - F->tb0), nx);
    P->n_ok_tail = P->n - nk;
    for (i = kb + 1; i < pv->nsw; ++i)
        if (add_switch(P, pv->sw[i].t + (shift - F->tb0), pv->sw[i].s * pv->sg, pv->sw[i].sd * pv->sg,
                       (int)pv->sw[i].sdd) != CC_OK) return CCP_SLOWER;
    P->res->retreat_t_lo = P->res->retreat_t_hi = X.t;
    P->res->opt_gap = -CC_R(1.0);
    return CC_OK;
}

/* 3'. A start moving backward near the previous plan's backward part:
 * follow the least s_ddot until the braking curve through the previous
 * plan's rest point (C, or its continuation E) is met, brake there along it,
 * and go on as the previous plan did from its rest point (its knots, moved
 * in time).  By the principle of optimality that brake time tb_x is the
 * optimum for a start on the previous plan; for a start nearby it is
 * checked against the plans braking CCP_WARM_H dt earlier and later
 * (CCP_WARM_EXCESS), else searched locally from there (warm_search), as it
 * is from tb = 0 when the start is at or below the family already.
 * CCP_SLOWER when none of this applies (the caller searches as cc_plan
 * does); on CC_OK traj holds the plan (plan_finish checks the knots not
 * taken from the previous plan).  A and the rest of work (cap knots) are
 * scratch. */
static int warm_brake(plan *P, const prev_plan *pv, cc_knot *A, int cap)
{
    ccp_ctx *c = P->c;
    brake_family F;
    rsearch R;
    brent B;
    cc_knot X;
    cc_real tau, h = CCP_WARM_H * c->cfg->dt, tb_max;
    int kb, ib, nA = 1, k = 0, seg = 0, onE = 0, st, acap = cap / 3;
    if (warm_family(pv, &F, &kb, &ib) != CC_OK || !warm_near(P, pv, ib + F.nC - 1)) return CCP_SLOWER;
    if (acap < CCP_MIN_CAP) return CCP_SLOWER;
    /* thirds: the backward curve A, the family's E, and the scratch of the
     * MVC's backward curves (the plans tried below may meet the MVC) */
    F.E = A + acap; F.ecap = acap; F.E[0] = F.C[0]; F.E[0].t = CC_R(0.0); F.nE = 1; F.e_end = 0;
    P->scratch = A + 2 * acap; P->scap = cap - 2 * acap;
    if (family_extend(P, &F, P->traj[0].s) != CC_OK) return CCP_SLOWER;
    st = warm_meet(P, &F, A, acap, &nA, &k);
    if (st == CC_OK) st = warm_cross(&F, A, k, &X, &tau, &seg, &onE);
    if (c->junk || (st != CC_OK && st != CCP_BELOW)) return CCP_SLOWER;
    R.A = A; R.nA = nA; R.kbeg = 0; R.kend = nA; R.krev = 0; R.stride = 1; R.last = CC_NO_RETREAT;
    R.T_best = CCP_BIG; R.kb = R.kb_prev = R.kb_next = -1; R.Ta = R.Tb = CCP_BIG; R.built = 0;
    R.coarse = 1; R.tbx = CC_R(0.0); R.curv = CC_R(0.0); R.tau0 = CC_R(0.0);
    tb_max = CC_R(2.0) * pv->K[pv->n - 1].t;
    B.x = (st == CC_OK) ? X.t : CC_R(0.0);
    B.a = (B.x > h) ? B.x - h : CC_R(0.0);
    B.b = B.x + h;
    B.fx = CCP_BIG;
    if (st == CC_OK) {
        /* the plan at the crossing, at dt: its duration is fx */
        if (warm_reuse(P, pv, &F, kb, ib, A, k, X, tau, seg, onE) != CC_OK) return CCP_SLOWER;
        B.fx = P->traj[P->n - 1].t;
    }
    {
        /* the plans around it (only whether they are faster matters until
         * one is: slower ones are abandoned) */
        const cc_config *cfg = c->cfg;
        cc_config cc = *cfg;
        cc.dt = CCP_WARM_K * cfg->dt;
        c->cfg = &cc;
        st = (B.a < B.x) ? warm_T(P, &R, B.a, &B.fa, B.fx) : CC_OK;
        if (st == CC_OK) st = warm_T(P, &R, B.b, &B.fb, B.fx);
        if (st == CC_OK && !(B.a < B.x)) st = warm_T(P, &R, B.x, &B.fx, CCP_BIG);
        c->cfg = cfg;
    }
    if (st != CC_OK) return st;
    if (!(B.a < B.x)) B.fa = B.fx;
    else if (B.fx <= B.fa && B.fx <= B.fb && B.x >= CCP_WARM_EDGE * h)
        return warm_reuse(P, pv, &F, kb, ib, A, k, X, tau, seg, onE);   /* traj again */
    return warm_search(P, &R, &B, tb_max);
}


/* The previous plan is of use: planned OK (n_knots knots, finite, in time
 * order) towards the same goal, which lies on the same side of its start as
 * of the new one. */
static int prev_usable(const cc_knot *prev, int n_prev, const cc_result *pr, const ccp_ends *ends, int work_cap)
{
    cc_real sg = (ends->s1 > ends->s0) ? CC_R(1.0) : -CC_R(1.0);
    int i;
    if (prev == NULL || pr == NULL || pr->status != CC_OK || n_prev < 2 || n_prev != pr->n_knots ||
        pr->n_switch < 0 || pr->n_switch > CC_MAX_SWITCHES || work_cap - n_prev - pr->n_switch < 4 * CCP_MIN_CAP)
        return 0;
    if (!(prev[n_prev - 1].s == ends->s1 && prev[n_prev - 1].sd == ends->sd1 && sg * (ends->s1 - prev[0].s) > CC_R(0.0)))
        return 0;
    /* its knots finite, in time order from 0 (they are reused unchecked) */
    for (i = 0; i < n_prev; ++i)
        if (!ccp_finite2(prev[i].t, prev[i].s) || !ccp_finite2(prev[i].sd, prev[i].sdd) ||
            !(i > 0 ? prev[i].t >= prev[i - 1].t : prev[i].t == CC_R(0.0)))
            return 0;
    for (i = 0; i < pr->n_switch; ++i)
        if (!ccp_finite2(pr->sw[i].t, pr->sw[i].s) || !isfinite(pr->sw[i].sd)) return 0;
    return 1;
}

int cc_replan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
              const cc_knot *prev, int n_prev, const cc_result *prev_res,
              cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
              cc_knot *traj, int traj_cap, cc_knot *work, int work_cap, cc_result *res)
{
    ccp_ends ends;
    prev_plan pv;
    plan_bufs b;
    cc_knot *K, *SW;
    int st, i, W;
    if (cfg == NULL || bf == NULL || traj == NULL || work == NULL || res == NULL) return CC_BAD_ARG;
    ends.s0 = s_start; ends.sd0 = sd_start; ends.s1 = s_goal; ends.sd1 = sd_goal;
    if (plan_args(cfg, &ends, traj_cap, work_cap) != CC_OK || !prev_usable(prev, n_prev, prev_res, &ends, work_cap))
        return cc_plan(cfg, bf, ctx, s_start, sd_start, s_goal, sd_goal, traj, traj_cap, work, work_cap, res);
    /* the previous plan into the top of work, in the planning variable, and
     * its switches after it (prev may be traj itself, and prev_res res:
     * read before anything is written) */
    pv.sg = (s_goal > s_start) ? CC_R(1.0) : -CC_R(1.0);
    pv.nsw = prev_res->n_switch;
    W = work_cap - n_prev - pv.nsw;
    K = work + W;
    SW = K + n_prev;
    for (i = 0; i < pv.nsw; ++i) {
        SW[i].t = prev_res->sw[i].t; SW[i].s = prev_res->sw[i].s; SW[i].sd = prev_res->sw[i].sd;
        SW[i].sdd = (cc_real)prev_res->sw[i].kind;
    }
    for (i = 0; i < n_prev; ++i) {
        K[i] = prev[i];
        K[i].s *= pv.sg; K[i].sd *= pv.sg; K[i].sdd *= pv.sg;
    }
    pv.K = K; pv.n = n_prev; pv.sw = SW;
    pv.goal = warm_goal; pv.brake = warm_brake;
    ccp_res_init(res);
    b.traj = traj; b.traj_cap = traj_cap; b.work = work; b.work_cap = W;
    st = plan_any(cfg, bf, ctx, &ends, &b, &pv, res);
    /* the warm start's parts of work are smaller than cc_plan's */
    if (st == CC_MAX_STEPS)
        st = cc_plan(cfg, bf, ctx, s_start, sd_start, s_goal, sd_goal, traj, traj_cap, work, work_cap, res);
    return st;
}
