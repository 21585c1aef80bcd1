/*
 * cc_phase_plan.c - planning with the phase-plane integrator: cc_plan
 * and cc_config_default (the arguments, the ends' feasibility, the goal
 * curve, the direct plan, the choice of a backward start, the mirror for
 * a goal below the start) and the final check of the knots.  The other
 * jobs of the planner are in cc_phase_plan_goal.c, cc_phase_plan_retreat.c
 * and cc_phase_plan_warm.c (cc_phase_plan_int.h).
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_plan_int.h"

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
 * checked in place of the second).  The knots before n_lo that move (s_dot
 * != 0) hold the value the policy of their curve took at their own state,
 * an end of the set (or the fixed s_ddot found admissible there), which the
 * test passes: the bounds are not called there again (a retreat's curves up
 * to the goal curve: the caller in the retreat search, plan.n_head; the left
 * limits of jumps among them are exempt, their pairs whole).  *bad receives
 * the first knot that fails. */
int ccp_check_knots(ccp_ctx *c, const cc_knot *kn, int n, int n_lo, int n_adm, int *bad)
{
    int i;
    cc_real a;
#ifdef CCP_CHECK_ALL
    n_lo = 0;   /* every knot evaluated (tests/test_plan_skip.py: the same plans) */
#endif
    for (i = 0; i < n; ++i) {
        *bad = i;
        if (i + 1 < n && !ccp_interval_ok(&kn[i], &kn[i + 1], c->cfg->dt)) return CC_COARSE_DT;
        if (i + 1 < n && !(kn[i + 1].t > kn[i].t)) continue;   /* a left limit */
        if (i >= n_adm || (i < n_lo && kn[i].sd != CC_R(0.0))) continue;   /* cc_replan: a knot the previous plan's check passed */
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
    cfg->max_calls = 0;
    return CC_OK;
}

/* cc_plan's arguments: CC_OK, or the status that refuses them */
int ccp_plan_args(const cc_config *cfg, const ccp_ends *ends, int traj_cap, int work_cap)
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
        return ccp_fail(P, CC_START_INFEASIBLE, CC_PH_NONE, s_start, sd_start);
    }
    st = ccp_eval_side(P->c, CC_POLICY_MAX, CC_R(0.0), P->s_goal, P->sd_goal, 0, &a);
    if (st == CC_INFEASIBLE) {
        return ccp_fail(P, CC_GOAL_INFEASIBLE, CC_PH_NONE, P->s_goal, P->sd_goal);
    }
    P->c->last_cb = last;
    return CC_OK;
}

/* 1. The goal curve: backward in time from the goal with the least s_ddot,
 * in the first half of work.  It must end by itself (MVC, domain, rest): cut
 * by the buffer, the forward curve could miss the part that is not there. */
int ccp_plan_goal(plan *P, cc_knot *work, int work_cap)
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
        return ccp_fail(P, st, CC_PH_GOAL, o.fs, o.fsd);
    }
    if (!(work[1].sd > CC_R(0.0))) {
        /* the least s_ddot at the goal is >= 0: it cannot be reached from
         * below (s < s_goal) with s_dot >= 0 */
        return ccp_fail(P, CC_INFEASIBLE, CC_PH_GOAL, P->s_goal, P->sd_goal);
    }
    if (st == CC_INFEASIBLE) ccp_vlc_goal_end(P, work, work_cap / 2, &o.n);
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
    /* moving away from the goal: no direct plan (it must brake first) */
    st = CC_STUCK;
    if (!(sd_start < CC_R(0.0))) {
        st = ccp_eval(c, cfg->policy, cfg->sdd_fixed, s_start, sd_start, &a);
        if (st == CC_OK && (sd_start > CC_R(0.0) || a > CC_R(0.0))) {
            P->traj[0].sdd = a;
            P->n = 1;
            return ccp_forward_to_goal(P);
        }
        if (st == CC_OK) st = CC_STUCK;
    }
    return ccp_fail(P, st, CC_PH_FORWARD, s_start, sd_start);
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
    st = ccp_plan_retreat(P, A, acap, CCP_BIG, 0);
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
    st2 = ccp_plan_retreat(P, work + nB, half, T_direct, only_now);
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
                (void)ccp_add_switch(P, save[n_dir + i].t, save[n_dir + i].s, save[n_dir + i].sd, (int)save[n_dir + i].sdd);
            P->n = n_dir; P->n_ok_tail = tail_dir;
            return CC_OK;
        }
        {
            CCP_PROF_IN(pt, CCP_PF_REBUILD);
            CCP_PROF_IN(pv, CCP_PF_FORWARD);
            st2 = ccp_forward_to_goal(P);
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
int ccp_plan_finish(plan *P)
{
    cc_result *res = P->res;
    int bad = 0, st;
    {
        CCP_PROF_IN(pv, CCP_PF_CHECK);
        st = ccp_check_knots(P->c, P->traj, P->n, 0, P->n - P->n_ok_tail, &bad);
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
    ccp_ctx_init(&c, cfg, bf, ctx, s_start, sd_start, &res->n_calls);
    P.c = &c; P.traj = b->traj; P.cap = b->traj_cap; P.n = 0;
    P.B = NULL; P.nB = 0; P.scratch = NULL; P.scap = 0; P.B_rest = 0;
    P.s_goal = ends->s1; P.sd_goal = ends->sd1; P.res = res; P.t_limit = CCP_BIG;
    P.Bw = NULL; P.B_cut = 0; P.B_room = 0; P.nB_ok = 0; P.n_ok_tail = 0; P.n_head = 0; P.extend = NULL;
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
        st = ccp_plan_goal(&P, work, work_cap);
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
    return ccp_plan_finish(&P);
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
int ccp_plan_any(const cc_config *cfg, cc_bounds_fn bf, const void *ctx, const ccp_ends *ends,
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
    st = ccp_plan_args(cfg, &ends, traj_cap, work_cap);
    if (st != CC_OK) { res->status = st; res->fail_s = s_start; res->fail_sd = sd_start; return st; }
    b.traj = traj; b.traj_cap = traj_cap; b.work = work; b.work_cap = work_cap;
    return ccp_plan_any(cfg, bf, ctx, &ends, &b, NULL, res);
}
