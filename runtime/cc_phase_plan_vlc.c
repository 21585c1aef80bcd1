/*
 * cc_phase_plan_vlc.c - velocity-limit boundary arcs: the forward curve that
 * meets a set ending abruptly (a joint velocity limit) rides it, leaves it or
 * brakes back onto it, and a goal curve that runs into it ends on it.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_plan_int.h"

#if !CC_NO_LIMIT_ARCS

static const cc_real mvc_offsets[4] = CCP_MVC_OFFSETS;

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
    if (!(fl && !fh)) return ccp_mvc_sd(P, s, g, sdv);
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
        if (!wide) return ccp_mvc_switch(P, f0, a);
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
        st = ccp_mvc_back(P, f0, b, g * (CC_R(1.0) - mvc_offsets[j]));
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
        if (ccp_goal_diff(P, s, sd) < CC_R(0.0)) { a = x; ta = 1; } else { b = x; tb = 1; }
    }
    ccp_interp(k0, k1, 1, b, &s, &sd, &sdd, &t);
    if (s > P->s_goal) s = P->s_goal;
    if (ccp_curve_at(P->B, P->nB, -1, 0, s, &bsd, &tau, &seg)) sd = bsd;
    else sd = P->sd_goal;
    st = ccp_join_goal(P, t, s, sd, sdd);
    return (st != CC_OK) ? ccp_fail(P, st, CC_PH_FORWARD, s, sd) : st;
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
        d1 = ccp_goal_diff(P, k1.s, k1.sd);
        if (*dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            cc_knot k0 = P->traj[P->n - 1];
            *done = 1;
            return vlc_goal_cross(P, &k0, &k1);
        }
        if (ccp_eval(P->c, CC_POLICY_FIXED, k1.sdd, k1.s, k1.sd, &x) == CC_OK) {
            if (k1.t > P->t_limit) return CCP_SLOWER;
            if (P->t_limit < CCP_BIG && k1.t + ccp_goal_time(P, k1.s) * (CC_R(1.0) - CCP_FLOOR_SLACK) > P->t_limit)
                return CCP_SLOWER;
            P->traj[P->n++] = k1;
            *dprev = d1;
            ++narc;
            continue;
        }
        st = vlc_set(P, k1.s, k1.sd, &lo, &hi, &wide);
        if (st != CC_OK) return st;
        if (!wide) return ccp_mvc_switch(P, f0, P->traj[P->n - 1].s);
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
int ccp_vlc_detour(plan *P, int *f0, const cc_knot *k0, const cc_knot *kx, cc_real *dprev, int *done)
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
        *dprev = ccp_goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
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
        *dprev = ccp_goal_diff(P, e.s, e.sd);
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
    *dprev = ccp_goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    if (*dprev >= CC_R(0.0)) return CC_INFEASIBLE;
    return CC_OK;
}

/* The goal curve (work[0..*n-1], backward in time, least s_ddot) ran into
 * the empty set: where the set there ends abruptly (a velocity limit's
 * arc, vlc_detour), end it on the arc: a last partial step, Taylor with its
 * last knot's s_ddot, as long as its end is feasible (bisection on its
 * length).  A forward curve riding the arc then meets it there.  At the
 * contact MVC (a set that shrinks to a point) the curve is left as it is. */
int ccp_vlc_goal_end(plan *P, cc_knot *work, int cap, int *n)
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

/* The forward curve's first steps from a corner of the MVC (traj[n-1], its
 * s_ddot the forward policy's): just beyond the corner the greatest s_ddot
 * grows as 1 / |q_i'| below the MVC, a stiff curve (stable forward) that a
 * step of dt overshoots out of the set.  A step that ends outside the set
 * or contradicts its ends (ccp_interval_ok at its own length) is halved, up
 * to CCP_BACK_HALVINGS times, the next one at most twice the last, until a
 * step of dt holds: the forward curve goes on from there as before.  Ends
 * before a step that would meet the goal curve (the caller's crossing). */
static int vertex_forward(plan *P)
{
    ccp_ctx *c = P->c;
    const cc_config *cfg = c->cfg;
    cc_real h = cfg->dt;
    ccp_curve fw;
    int j, k, st;
    ccp_curve_init(&fw, c, 1, cfg->policy, cfg->sdd_fixed);
    for (k = 0; k < 4 * CCP_BACK_HALVINGS; ++k) {
        const cc_knot k0 = P->traj[P->n - 1];
        cc_knot kx;
        ccp_step o;
        const ccp_curve save = fw;
        if (P->n + 2 >= P->cap) return CC_MAX_STEPS;
        for (j = 0;; ++j) {
            st = ccp_advance(&fw, &k0, ccp_trend(P->traj, P->n - 1, P->n - 1), h, &o);
            if (st != CC_OK) return st;
            st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, o.k1.s, o.k1.sd, &o.k1.sdd);
            if (st != CC_OK && st != CC_INFEASIBLE) return st;
            kx = o.k1;
            if (o.cut) kx.sdd = o.a_pre;
            if (st == CC_OK && ccp_interval_ok(&k0, &kx, h)) break;
            if (j >= CCP_BACK_HALVINGS) return CC_OK;   /* left to the forward curve */
            fw = save;
            h *= CC_R(0.5);
        }
        if (o.at_rest || ccp_goal_diff(P, o.k1.s, o.k1.sd) >= CC_R(0.0)) return CC_OK;
        if (o.cut) P->traj[P->n++] = kx;
        P->traj[P->n++] = o.k1;
        if (!(h < cfg->dt)) return CC_OK;
        h = (CC_R(2.0) * h < cfg->dt) ? CC_R(2.0) * h : cfg->dt;
    }
    return CC_OK;
}

/* The golden-section steps of the search for an MVC corner (the bracket
 * shrinks to 0.618^n of 2 mvc_ds CCP_MVC_DEL: below 1e-10 of it) */
#define CCP_VERTEX_ITERS 48

/* A singular point of the MVC: where a joint's q_i'(s) is zero, its
 * acceleration row (-amax_i <= q_i' s_ddot + q_i'' s_dot^2 <= amax_i)
 * bounds s_dot alone (a velocity limit of the acceleration limits), and
 * the MVC has a corner there: a V, whose left side falls steeply (the least
 * s_ddot grows as 1 / q_i' above sqrt(amax_i / |q_i''|)) and whose right
 * side rises.  g changes sign at the corner, but its central difference
 * (mvc_ds / 4 wide) smears it: mvc_try's refined point lies on a side, from
 * which the backward curve leaves the set at once.  The switch point is the
 * corner itself (the set just below it is wide): the least MVC value within
 * the difference's width of b (golden section), and the backward curve from
 * just below it (mvc_back, the MVC's offsets; its steps halve where they
 * contradict their ends).  CC_NO_SWITCH where the MVC has no such corner
 * there (the scan goes on as before). */
int ccp_mvc_vertex(plan *P, int f0, cc_real b)
{
    const cc_config *cfg = P->c->cfg;
    cc_real del = CCP_MVC_DEL * cfg->mvc_ds, a = b - del, c = b + del, x1, x2, f1, f2, sd, lo, hi;
    int it, st, wide, j;
    if (a < cfg->s_min) a = cfg->s_min;
    if (c > cfg->s_max) c = cfg->s_max;
    if (c > P->s_goal) c = P->s_goal;
    x1 = c - (CC_R(1.0) - CCP_GOLD) * (c - a); x2 = a + (CC_R(1.0) - CCP_GOLD) * (c - a);
    if (ccp_mvc_sd(P, x1, CC_R(0.0), &f1) != CC_OK || ccp_mvc_sd(P, x2, f1, &f2) != CC_OK) return CC_NO_SWITCH;
    for (it = 0; it < CCP_VERTEX_ITERS; ++it) {
        if (f1 <= f2) { c = x2; x2 = x1; f2 = f1; x1 = c - (CC_R(1.0) - CCP_GOLD) * (c - a); st = ccp_mvc_sd(P, x1, f2, &f1); }
        else { a = x1; x1 = x2; f1 = f2; x2 = a + (CC_R(1.0) - CCP_GOLD) * (c - a); st = ccp_mvc_sd(P, x2, f1, &f2); }
        if (st != CC_OK) return CC_NO_SWITCH;
    }
    if (f2 < f1) { x1 = x2; f1 = f2; }
    /* a corner, not the end of the bracket, and a wide set below it */
    if (!(x1 > a && x1 < c) || !(f1 > CC_R(0.0))) return CC_NO_SWITCH;
    st = vlc_set(P, x1, f1, &lo, &hi, &wide);
    if (st != CC_OK || !wide) return CC_NO_SWITCH;
    for (j = 0; j < (int)(sizeof mvc_offsets / sizeof mvc_offsets[0]); ++j) {
        int n_save = P->n, nsw = P->res->n_switch;
        sd = f1 * (CC_R(1.0) - mvc_offsets[j]);
        st = ccp_mvc_back(P, f0, x1, sd);
        if (st == CC_OK) return vertex_forward(P);
        P->n = n_save; P->res->n_switch = nsw;
        if (st != CC_NO_SWITCH && st != CC_INFEASIBLE) return st;
    }
    return CC_NO_SWITCH;
}

#else /* CC_NO_LIMIT_ARCS: the planner as for the contact bounds alone */

int ccp_vlc_detour(plan *P, int *f0, const cc_knot *k0, const cc_knot *kx, cc_real *dprev, int *done)
{
    (void)P; (void)f0; (void)k0; (void)kx; (void)dprev;
    *done = 0;
    return CCP_NOT_VLC;
}

int ccp_vlc_goal_end(plan *P, cc_knot *work, int cap, int *n)
{
    (void)P; (void)work; (void)cap; (void)n;
    return CC_OK;
}

int ccp_mvc_vertex(plan *P, int f0, cc_real b)
{
    (void)P; (void)f0; (void)b;
    return CC_NO_SWITCH;
}

#endif /* CC_NO_LIMIT_ARCS */
