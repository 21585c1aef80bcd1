/*
 * cc_phase_plan_goal.c - the goal curve (backward from the goal), the forward
 * curve to it and their switch (Sec. V-B), and the search along the
 * max-velocity curve (Bobrow) when the forward curve meets it.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_plan_int.h"

static const cc_real mvc_offsets[4] = CCP_MVC_OFFSETS;

int ccp_add_switch(plan *P, cc_real t, cc_real s, cc_real sd, int kind)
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
cc_real ccp_goal_diff(const plan *P, cc_real s, cc_real sd)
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
int ccp_join_goal(plan *P, cc_real t_c, cc_real s_c, cc_real sd_c, cc_real sddf)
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
    return ccp_add_switch(P, t_c, s_c, sd_c, CC_SW_ACC_TO_DEC);
}

/* ------------------------------------------------------------------------ */
/* the max-velocity curve (Bobrow)                                          */
/* ------------------------------------------------------------------------ */
/* largest feasible sd at s (bisection); *sdm = feasible lower end. */
int ccp_mvc_sd(plan *P, cc_real s, cc_real sd_hint, cc_real *sdm)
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
    int st = ccp_mvc_sd(P, s, CC_R(0.0), sdm);
    if (st != CC_OK) return st;
    st = ccp_mvc_sd(P, s - del, *sdm, &sm0);
    if (st != CC_OK) return st;
    st = ccp_mvc_sd(P, s + del, *sdm, &sm1);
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
    st = ccp_add_switch(P, tc, sc, sdc, CC_SW_MVC_TOUCH);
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
    return ccp_add_switch(P, P->traj[P->n - 1].t, ss, sds, CC_SW_MVC_POINT);
}

/* Do the backward curve's step from k (its start) to kx (its end, the
 * s_ddot seen from the start) integrate each other, in the plan's order
 * (kx first)?  The plan's own check (ccp_interval_ok, the times negated),
 * its tolerances scaled by the step's length h (dt: the plan's check). */
static int back_ok(const cc_knot *kx, const cc_knot *k, cc_real dt)
{
    cc_knot a = *kx, b = *k;
    a.t = CC_R(0.0) - kx->t;
    b.t = CC_R(0.0) - k->t;
    return ccp_interval_ok(&a, &b, dt);
}

/* One step of the backward curve bk from K[nK-1], *h long (dt, or less after
 * a halved step): o as ccp_advance sets it, its end's least s_ddot in
 * o->k1.sdd (the start's where the end is infeasible: *st_end), kx the end
 * as seen from the start.  A step whose ends contradict each other (back_ok
 * at the step's own length: a halved step is held to its own scale) is
 * taken again with half the length, up to CCP_BACK_HALVINGS times: where
 * the set changes faster than dt resolves (next to a zero of a joint's
 * q_i'(s), where its acceleration row bounds s_dot alone and the least
 * s_ddot below it grows as 1 / q_i', a singular point of the MVC) the curve
 * is stiff, stable backward, and a step of dt jumps across it.  A step of
 * dt that passes is the step as before. */
static int back_step(ccp_curve *bk, const cc_knot *K, int nK, cc_real *h, ccp_step *o, cc_knot *kx, int *st_end)
{
    ccp_ctx *c = bk->c;
    const ccp_curve save = *bk;
    int st, j;
    for (j = 0;; ++j) {
        st = ccp_advance(bk, &K[nK - 1], ccp_trend(K, nK - 1, 0), *h, o);
        if (st != CC_OK) return st;
        /* the step's own end value when it holds (moving: either side) */
        if (o->a1_ok && o->k1.sd != CC_R(0.0)) { o->k1.sdd = o->a1; st = CC_OK; }
        else st = ccp_eval(c, CC_POLICY_MIN, CC_R(0.0), o->k1.s, o->k1.sd, &o->k1.sdd);
        if (st != CC_OK && st != CC_INFEASIBLE) return st;
        if (st == CC_INFEASIBLE) o->k1.sdd = K[nK - 1].sdd;
        *kx = o->k1;                   /* the step's end as seen from its start */
        if (o->cut) kx->sdd = o->a_pre;
        *st_end = st;
        if (st != CC_OK || j >= CCP_BACK_HALVINGS || back_ok(kx, &K[nK - 1], *h)) return CC_OK;
        *bk = save;
        *h *= CC_R(0.5);
    }
}

/* From a switch point (s*, sd*) on the MVC integrate backward in time with
 * the least s_ddot until the curve meets the forward curve traj[f0..n-1].
 * On success rewrites traj (truncate + append) and returns CC_OK. */
int ccp_mvc_back(plan *P, int f0, cc_real ss, cc_real sds)
{
    ccp_ctx *c = P->c;
    cc_knot *K = P->scratch;
    int nK = 0, st, st_end = CC_OK;
    const cc_knot *F = P->traj + f0;
    cc_real dprev = -CC_R(1.0), h = c->cfg->dt;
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
        st = back_step(&bk, K, nK, &h, &o, &kx, &st_end);
        if (st != CC_OK) return st;
        st = st_end;
        /* after a halved step the next one is at most twice as long */
        h = (h < c->cfg->dt && CC_R(2.0) * h < c->cfg->dt) ? CC_R(2.0) * h : c->cfg->dt;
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
    st = ccp_mvc_sd(P, b, CC_R(0.0), &sdmm);
    if (st != CC_OK) return CC_NO_SWITCH;
    for (k = 0; k < (int)(sizeof mvc_offsets / sizeof mvc_offsets[0]); ++k) {
        int n_save = P->n, nsw = P->res->n_switch;
        if (k == CCP_VERTEX_AFTER) {
            /* none just below the MVC: a singular point of it, where it has
             * a corner (cc_phase_plan_vlc.c), before the deeper offsets */
            st = ccp_mvc_vertex(P, f0, b);
            if (st != CC_NO_SWITCH) return st;
        }
        CCP_PROF_IN(pv, CCP_PF_MVC_BACK);
        st = ccp_mvc_back(P, f0, b, sdmm * (CC_R(1.0) - mvc_offsets[k]));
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
int ccp_mvc_switch(plan *P, int f0, cc_real s_hit)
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
cc_real ccp_goal_time(const plan *P, cc_real s_star)
{
    cc_real sd, t;
    int seg;
    if (P->B_rest || P->nB < 1) return CC_R(0.0);
    if (!(s_star >= P->B[P->nB - 1].s)) return P->B[P->nB - 1].t;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s_star, &sd, &t, &seg)) return t;
    return CC_R(0.0);
}

/* The plan fails with st in phase ph at (s, sd): recorded, st returned. */
int ccp_fail(const plan *P, int st, int ph, cc_real s, cc_real sd)
{
    ccp_set_fail(P->res, st, ph, s, sd, P->c);
    return st;
}

/* The forward step k0 -> kx crosses the goal curve: locate the crossing and
 * append the goal curve from there. */
int ccp_goal_cross(plan *P, const cc_knot *k0, const cc_knot *kx)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, bsd, tau;
    int it, st, seg, ta = 0, tb = 0;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        if ((x == a && ta) || (x == b && tb)) break;   /* at rounding: no change */
        ccp_interp(k0, kx, 1, x, &s, &sd, &sdd, &t);
        if (ccp_goal_diff(P, s, sd) < CC_R(0.0)) { a = x; ta = 1; } else { b = x; tb = 1; }
    }
    ccp_interp(k0, kx, 1, b, &s, &sd, &sdd, &t);
    if (s > P->s_goal) s = P->s_goal;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s, &bsd, &tau, &seg)) sd = bsd;
    else sd = P->sd_goal;
    st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, s, sd, &sdd);
    if (st != CC_OK) sdd = k0->sdd;
    st = ccp_join_goal(P, t, s, sd, sdd);
    return (st != CC_OK) ? ccp_fail(P, st, CC_PH_FORWARD, s, sd) : st;
}

/* The forward curve ran into the empty set at k0 (above the MVC): search
 * the MVC for a switch point (traj then continues there: *f0, *dprev). */
static int mvc_detour(plan *P, int *f0, cc_real s_hit, cc_real *dprev)
{
    int nsw = P->res->n_switch, st = ccp_mvc_switch(P, *f0, s_hit);
    if (st != CC_OK) {
        P->res->n_switch = nsw;
        return ccp_fail(P, st, CC_PH_MVC, P->res->fail_s, P->res->fail_sd);
    }
    *f0 = P->n - 1;
    *dprev = ccp_goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    if (*dprev >= CC_R(0.0)) { /* switch point is above the goal curve */
        return ccp_fail(P, CC_INFEASIBLE, CC_PH_MVC, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    }
    return CC_OK;
}

/* Forward from traj[n-1] (its sdd = forward policy) to the goal curve. */
int ccp_forward_to_goal(plan *P)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    int f0 = P->n - 1, st, n0 = P->n, nsw = P->res->n_switch;
    ccp_curve fw;
    cc_real dprev = ccp_goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    P->n_ok_tail = 0;
    ccp_curve_init(&fw, c, 1, cfg->policy, cfg->sdd_fixed);
    if (dprev > CC_R(0.0)) return ccp_fail(P, CC_INFEASIBLE, CC_PH_FORWARD, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    for (;;) {
        cc_knot k0 = P->traj[P->n - 1], kx;
        ccp_step o;
        int st1;
        cc_real d1;
        if (P->n + 1 >= P->cap) return ccp_fail(P, CC_MAX_STEPS, CC_PH_FORWARD, k0.s, k0.sd);
        st = ccp_advance(&fw, &k0, ccp_trend(P->traj, P->n - 1, f0), cfg->dt, &o);
        if (st != CC_OK) return ccp_fail(P, st, CC_PH_FORWARD, k0.s, k0.sd);
        if (o.a1_ok && o.k1.sd != CC_R(0.0)) { o.k1.sdd = o.a1; st1 = CC_OK; }
        else st1 = ccp_eval(c, cfg->policy, cfg->sdd_fixed, o.k1.s, o.k1.sd, &o.k1.sdd);
        if (st1 != CC_OK) o.k1.sdd = k0.sdd;
        kx = o.k1;                     /* the step's end as seen from its start */
        if (o.cut) kx.sdd = o.a_pre;
        if (st1 == CC_OK && !ccp_interval_ok(&k0, &kx, cfg->dt)) {
            /* a step whose ends contradict each other: too coarse, or a
             * curve chattering at s_dot = 0 (its RK stages on the other
             * side of rest) that would creep on until the buffer is full */
            return ccp_fail(P, CC_COARSE_DT, CC_PH_FORWARD, k0.s, k0.sd);
        }
        d1 = ccp_goal_diff(P, o.k1.s, o.k1.sd);
        if (dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            if (P->B_cut && k0.s < P->B[P->nB - 1].s) {
                /* cc_replan: the reused goal curve is cut above k0 and the
                 * crossing may lie below: extend it to cover the curve's
                 * start (its s never falls below it) and integrate again */
                st = P->extend(P, P->traj[n0 - 1].s);
                if (st != CC_OK) return st;
                P->n = n0; P->res->n_switch = nsw; f0 = n0 - 1;
                ccp_curve_init(&fw, c, 1, cfg->policy, cfg->sdd_fixed);
                dprev = ccp_goal_diff(P, P->traj[n0 - 1].s, P->traj[n0 - 1].sd);
                if (dprev > CC_R(0.0)) return ccp_fail(P, CC_INFEASIBLE, CC_PH_FORWARD, P->traj[n0 - 1].s, P->traj[n0 - 1].sd);
                continue;
            }
            /* this curve's knots (no detour) extend the retreat's head */
            if (P->n_head == n0 && f0 == n0 - 1) P->n_head = P->n;
            CCP_PROF_IN(pv, CCP_PF_CROSS);
            st = ccp_goal_cross(P, &k0, &kx);
            CCP_PROF_OUT(pv);
            return st;
        }
        if (o.at_rest) return ccp_fail(P, CC_STUCK, CC_PH_FORWARD, o.k1.s, o.k1.sd);
        if (st1 == CC_INFEASIBLE && cfg->policy == CC_POLICY_MAX && k0.sd > CC_R(0.0)) {
            int done = 0;
            CCP_PROF_IN(pv, CCP_PF_MVC_SCAN);
            st = ccp_vlc_detour(P, &f0, &k0, &kx, &dprev, &done);
            if (st == CCP_NOT_VLC) st = mvc_detour(P, &f0, k0.s, &dprev);
            else if (st != CC_OK && st != CCP_SLOWER && !done)
                ccp_set_fail(P->res, st, CC_PH_MVC, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, c);
            CCP_PROF_OUT(pv);
            if (st != CC_OK || done) return st;
            fw.tcomp = CC_R(0.0);   /* the curve goes on from the switch point */
            continue;
        }
        if (st1 != CC_OK) return ccp_fail(P, st1, CC_PH_FORWARD, o.k1.s, o.k1.sd);
        if (o.k1.t > P->t_limit) return CCP_SLOWER;
        /* a probe that cannot beat the best any more (below the goal curve,
         * the rest takes at least its time from here) */
        if (P->t_limit < CCP_BIG && o.k1.t + ccp_goal_time(P, o.k1.s) * (CC_R(1.0) - CCP_FLOOR_SLACK) > P->t_limit)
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
int ccp_extend_goal(plan *P, cc_real s_to)
{
    ccp_ctx *c = P->c;
    ccp_curve gc;
    ccp_seg o;
    int st;
    while (P->B_cut && P->B[P->nB - 1].s > s_to) {
        cc_knot *kn = P->Bw + P->nB - 1;
        CCP_PROF_IN(pv, CCP_PF_GOAL);
        ccp_curve_init(&gc, c, -1, CC_POLICY_MIN, CC_R(0.0));
        st = ccp_segment(&gc, kn->t + CCP_EXT_STEPS * c->cfg->dt, kn, P->B_room - (P->nB - 1), &o);
        CCP_PROF_OUT(pv);
        if (c->junk) return CC_CB_ERROR;
        if (o.n > 1) P->nB += o.n - 1;
        if (st == CC_OK && o.why == 0) continue;
        P->B_cut = 0;
        if (st == CC_INFEASIBLE) ccp_vlc_goal_end(P, P->Bw, P->B_room, &P->nB);
        if (st == CC_OK || st == CC_INFEASIBLE || st == CC_DOMAIN) { P->B_rest = (st == CC_OK && o.why == 1); break; }
        return ccp_fail(P, st, CC_PH_GOAL, o.fs, o.fsd);
    }
    return CC_OK;
}
