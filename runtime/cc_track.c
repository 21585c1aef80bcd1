/*
 * cc_track.c - the tracking controller of cc_track.h (docs/tracking.md).
 *
 * Per tick: an alpha-beta filter on the measured s (input: the last commanded
 * s''), a prediction across now - t_meas + latency, the plan clock advanced
 * with the rate and its change chosen at the last tick, the rate law (the
 * change of the rate towards clip(1 + e / T, rate_min, rate_max), e = (s_hat
 * - s_plan(tau)) / s_dot_plan(tau), within a slew limit), the command
 * (s_plan, s_dot_plan rate, s''_plan rate^2 + s_dot_plan d rate/dt), one
 * bounds call at the commanded (s, s_dot), with s'' clipped into the
 * admissible set through d rate/dt (cfg.clip), and the controls callback.
 */
#include <math.h>
#include <stddef.h>

#include "cc_track.h"


static int fin(cc_real x) { return isfinite(x) ? 1 : 0; }

int cc_track_config_default(cc_track_config *cfg, cc_real period)
{
    int st = CC_OK;
    if (cfg == NULL) return CC_BAD_ARG;
    if (!fin(period)) st = CC_NONFINITE;
    else if (!(period > CC_R(0.0))) st = CC_BAD_ARG;
    if (st != CC_OK) period = CC_R(1e-3);
    cfg->period = period;
    cfg->dt_max = CC_R(10.0) * period;
    cfg->time_constant = CC_R(0.05);
    cfg->rate_min = CC_R(0.5);
    cfg->rate_max = CC_R(2.0);
    cfg->rate_slew = CC_R(20.0);
    cfg->speed_floor = CC_R(0.05);
    cfg->alpha = CC_R(0.1);
    cfg->beta = CC_R(0.005);
    cfg->gamma = CC_R(0.5);
    cfg->latency = CC_R(0.0);
    cfg->latency_max = CC_R(0.1);
    cfg->track_tol = CC_R(0.05);
    cfg->bounds_tol = CC_R(0.0);
    cfg->clip = 1;
    return st;
}

int cc_track_config_check(const cc_track_config *c)
{
    if (c == NULL) return CC_BAD_ARG;
    if (!fin(c->period) || !fin(c->dt_max) || !fin(c->time_constant) || !fin(c->rate_min) ||
        !fin(c->rate_max) || !fin(c->rate_slew) || !fin(c->speed_floor) || !fin(c->alpha) ||
        !fin(c->beta) || !fin(c->gamma) || !fin(c->latency) || !fin(c->latency_max) ||
        !fin(c->track_tol) || !fin(c->bounds_tol))
        return CC_NONFINITE;
    if (!(c->period > CC_R(0.0)) || c->dt_max < c->period || !(c->time_constant > CC_R(0.0)))
        return CC_BAD_ARG;
    if (c->rate_min < CC_R(0.0) || c->rate_min > CC_R(1.0) || c->rate_max < CC_R(1.0) ||
        !(c->rate_slew > CC_R(0.0)) || c->speed_floor < CC_R(0.0))
        return CC_BAD_ARG;
    if (!(c->alpha > CC_R(0.0)) || c->alpha > CC_R(1.0) || c->beta < CC_R(0.0) ||
        !(c->beta < CC_R(4.0) - CC_R(2.0) * c->alpha) || c->gamma < CC_R(0.0) || c->gamma > CC_R(1.0))
        return CC_BAD_ARG;
    if (c->latency < CC_R(0.0) || !(c->latency_max > c->latency) || !(c->track_tol > CC_R(0.0)) ||
        c->bounds_tol < CC_R(0.0) || (c->clip != 0 && c->clip != 1))
        return CC_BAD_ARG;
    return CC_OK;
}

static int plan_check(const cc_knot *plan, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!fin(plan[i].t) || !fin(plan[i].s) || !fin(plan[i].sd) || !fin(plan[i].sdd)) return CC_NONFINITE;
        if (i > 0 && plan[i].t < plan[i - 1].t) return CC_BAD_ARG;
    }
    return plan[n - 1].t > plan[0].t ? CC_OK : CC_BAD_ARG;
}

int cc_track_init(cc_track_state *ts, const cc_track_config *cfg,
                  const cc_knot *plan, int n,
                  cc_bounds_fn bf, const void *bctx,
                  cc_controls_fn cf, const void *cctx, int nq_r)
{
    cc_real dq[CC_TRACK_MAX_NQ], ddq[CC_TRACK_MAX_NQ];
    int i, st;
    if (ts == NULL) return CC_BAD_ARG;
    ts->magic = 0;
    if (cfg == NULL || plan == NULL || bf == NULL || cf == NULL || n < 2 || nq_r < 1 ||
        nq_r > CC_TRACK_MAX_NQ)
        return CC_BAD_ARG;
    st = cc_track_config_check(cfg);
    if (st == CC_OK) st = plan_check(plan, n);
    if (st != CC_OK) return st;
    ts->cfg = *cfg;
    ts->plan = plan; ts->n = n;
    ts->bf = bf; ts->bctx = bctx; ts->cf = cf; ts->cctx = cctx; ts->nq_r = nq_r;
    ts->started = 0; ts->ticks = 0;
    ts->tau = plan[0].t; ts->rate = CC_R(1.0); ts->rdot = CC_R(0.0);
    ts->now = CC_R(0.0); ts->t_meas = CC_R(0.0);
    ts->x = plan[0].s; ts->v = plan[0].sd;
    ts->a_cmd = CC_R(0.0); ts->s_cmd = plan[0].s;
    ts->table = NULL; ts->table_t0 = CC_R(0.0);
    for (i = 0; i < CC_TRACK_MAX_NQ; ++i) ts->q_hold[i] = CC_R(0.0);
    st = cf(cctx, plan[0].s, CC_R(0.0), CC_R(0.0), nq_r, ts->q_hold, dq, ddq);
    if (st != CC_OK) return st;
    for (i = 0; i < nq_r; ++i)
        if (!fin(ts->q_hold[i])) return CC_CB_ERROR;
    ts->magic = CC_TRACK_MAGIC;
    return CC_OK;
}

/* the safe hold: the last commanded q_r at rest */
static void hold_out(const cc_track_state *ts, cc_track_out *o, int flags)
{
    int i;
    o->flags = flags | CC_TRACK_HOLD;
    o->tau = ts->tau; o->rate = CC_R(0.0);
    o->s = ts->s_cmd; o->sd = CC_R(0.0); o->sdd = CC_R(0.0);
    o->s_hat = ts->x; o->sd_hat = ts->v;
    o->lead = CC_R(0.0); o->track_err = CC_R(0.0);
    o->bounds_status = CC_OK; o->bounds_excess = CC_R(0.0);
    o->table_excess = CC_R(0.0); o->meas_excess = CC_R(0.0); o->table_j = -1;
    for (i = 0; i < CC_TRACK_MAX_NQ; ++i) {
        o->qr[i] = ts->q_hold[i];
        o->dqr[i] = CC_R(0.0);
        o->ddqr[i] = CC_R(0.0);
    }
}

/* the clock has stopped (bad measurement, failed controls): hold from now on */
static int stop_clock(cc_track_state *ts, cc_real now, cc_track_out *o, int st)
{
    if (ts->started) { ts->now = now; ts->rate = CC_R(0.0); ts->rdot = CC_R(0.0); ts->a_cmd = CC_R(0.0); }
    hold_out(ts, o, 0);
    return st;
}

/* timestamps: CC_OK or CC_BAD_ARG; *dt, *dtm the tick's and measurement's steps */
static int check_times(const cc_track_state *ts, const cc_track_meas *m, cc_real now,
                       cc_real *dt, cc_real *dtm)
{
    const cc_track_config *c = &ts->cfg;
    *dt = c->period;
    *dtm = CC_R(0.0);
    if (ts->started) {
        *dt = now - ts->now;
        *dtm = m->t - ts->t_meas;
        if (!(*dt > CC_R(0.0)) || *dt > c->dt_max || *dtm < CC_R(0.0)) return CC_BAD_ARG;
        if (*dtm > CC_R(0.0) && *dtm < c->period / CC_R(16.0)) return CC_BAD_ARG;
    }
    if (m->t > now || (now - m->t) + c->latency > c->latency_max) return CC_BAD_ARG;
    return CC_OK;
}

/* alpha-beta filter with input a (the last commanded s''): *x, *v at m->t */
static int filter(const cc_track_state *ts, const cc_track_meas *m, cc_real dtm,
                  cc_real *x, cc_real *v)
{
    const cc_track_config *c = &ts->cfg;
    cc_real a = ts->a_cmd, xp, vp, r;
    if (!ts->started) {
        *x = m->s;
        *v = m->has_sd ? m->sd : ts->v;
        return 0;
    }
    if (!(dtm > CC_R(0.0))) { *x = ts->x; *v = ts->v; return CC_TRACK_NO_MEAS; }
    xp = ts->x + ts->v * dtm + CC_R(0.5) * a * dtm * dtm;
    vp = ts->v + a * dtm;
    r = m->s - xp;
    *x = xp + c->alpha * r;
    *v = vp + (c->beta / dtm) * r;
    if (m->has_sd) *v = *v + c->gamma * (m->sd - *v);
    return 0;
}

#if !CC_NO_TRACK_TABLE
/* the grid point ahead of the commanded s_c: the first at or beyond the
 * next state's s_n = s_c + sd_c period and strictly beyond s_c; -1 where
 * s_c is not on [s_0, s_N) */
static int table_ahead(const cc_track_table *tb, cc_real s_c, cc_real s_n)
{
    cc_real dir = (cc_real)tb->dir, pc = dir * s_c, pn = dir * s_n;
    int lo = 0, hi = tb->n - 1;
    if (!(pc >= dir * tb->s[0]) || !(pc < dir * tb->s[hi])) return -1;
    if (!(pn > pc)) pn = pc;
    if (dir * tb->s[hi] < pn) return hi;
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (dir * tb->s[mid] >= pn) hi = mid; else lo = mid + 1;
    }
    if (!(dir * tb->s[lo] > pc)) ++lo;   /* s_n = s_c on a grid point: the next one */
    return lo;
}

/* the measured state against K interpolated at s_hat: +1 above (too fast),
 * -1 below, 0 inside within tol (or s_hat off the grid); *ex the distance */
static int table_meas(const cc_track_table *tb, cc_real s, cc_real sd, cc_real *ex)
{
    cc_real dir = (cc_real)tb->dir, p = dir * s, x = dir * sd * CC_FABS(sd), w, lo, hi;
    int a = 0, b = tb->n - 1;
    *ex = CC_R(0.0);
    if (!(p >= dir * tb->s[0]) || !(p <= dir * tb->s[b])) return 0;
    while (b - a > 1) {
        int mid = (a + b) / 2;
        if (dir * tb->s[mid] <= p) a = mid; else b = mid;
    }
    w = (s - tb->s[a]) / (tb->s[b] - tb->s[a]);
    lo = tb->x_lo[a] + w * (tb->x_lo[b] - tb->x_lo[a]);
    hi = tb->x_hi[a] + w * (tb->x_hi[b] - tb->x_hi[a]);
    if (x > hi) *ex = x - hi;
    else if (x < lo) *ex = lo - x;
    if (!(*ex > tb->tol * (CC_R(1.0) + hi))) return 0;
    return x > hi ? 1 : -1;
}

/* Pham and Pham's projection at the commanded state: of the admissible
 * s'' (n intervals lohi), the one whose next state x + 2 u d at grid point
 * j (d = s_j - s_c) is nearest K_j, the nearest to the command among equals;
 * with a measured state outside K (meas = +1 above, -1 below) the hardest
 * braking (acceleration) among equals instead: the hardest that keeps the
 * next state in K_j where one does.  The change goes through *rdot as the plain clip's
 * (cfg.clip, |sd_p| >= speed_floor).  ex: the command's distance outside the
 * admissible set (for CC_TRACK_BOUNDS) */
static int table_clip(const cc_track_state *ts, const cc_track_table *tb, int j, const cc_knot *k,
                      cc_real rate, cc_real *rdot, cc_track_out *o, cc_real lohi[][2], int n,
                      int meas, cc_real ex, cc_real u_plain)
{
    cc_real d = tb->s[j] - o->s, x = o->sd * o->sd, w = o->sdd, best = w;
    cc_real bex = (cc_real)INFINITY, bdw = (cc_real)INFINITY, a, b, t2 = CC_R(2.0) * CC_FABS(d);
    int i, flags = 0, brake = meas * tb->dir > 0;  /* the least s'' brakes */
    a = (tb->x_lo[j] - x) / (CC_R(2.0) * d);
    b = (tb->x_hi[j] - x) / (CC_R(2.0) * d);
    if (a > b) { cc_real v = a; a = b; b = v; }
    for (i = 0; i < n; ++i) {
        cc_real l = lohi[i][0], h = lohi[i][1], lo = l > a ? l : a, hi = h < b ? h : b, u, e, dw;
        if (lo <= hi) {
            e = CC_R(0.0);
            if (meas == 0) u = w < lo ? lo : (w > hi ? hi : w);
            else u = brake ? lo : hi;
        }
        else if (h < a) { u = h; e = (a - h) * t2; }
        else { u = l; e = (l - b) * t2; }
        dw = meas == 0 ? CC_FABS(u - w) : (brake ? u : -u);
        if (e < bex || (e == bex && dw < bdw)) { bex = e; bdw = dw; best = u; }
    }
    if (meas != 0) flags |= CC_TRACK_MEAS_OUT;
    o->table_excess = bex;
    o->table_j = j;
    if (bex > tb->tol * (CC_R(1.0) + tb->x_hi[j])) flags |= CC_TRACK_UNCTRL;
    if (best != w && ts->cfg.clip && CC_FABS(k->sd) >= ts->cfg.speed_floor && k->sd != CC_R(0.0)) {
        *rdot = (best - k->sdd * rate * rate) / k->sd;
        o->sdd = best;
        o->bounds_excess = CC_R(0.0);
        return flags | (best == u_plain && meas == 0 ? CC_TRACK_CLIPPED : CC_TRACK_TABLE_CLIP);
    }
    o->bounds_excess = ex;
    return flags | (ex > ts->cfg.bounds_tol ? CC_TRACK_BOUNDS : 0);
}

#endif /* !CC_NO_TRACK_TABLE */

/* one bounds call at the commanded (s, sd): flags, status and excess of sdd;
 * with cfg.clip and authority (|sd_p| >= speed_floor) an sdd outside the set
 * becomes its nearest admissible value u, and *rdot the rate change that
 * gives it, sdd_p rate^2 + sd_p rdot = u, where that slows the clock (rdot
 * decreases): speeding it up to meet a lower bound (a braking arc at its
 * limit) would take the state above the plan's braking curve, outside the
 * controllable set, so that is only reported (CC_TRACK_BOUNDS); so is a
 * slowing that moves sdd_p rate^2 away from u (the stall, below) */
static int bounds_check(const cc_track_state *ts, const cc_knot *k, cc_real rate, cc_real *rdot,
                        cc_track_out *o, int j, int meas)
{
    cc_real lohi[CC_MAX_INTERVALS][2], ex = CC_R(0.0), u = o->sdd;
    int n = 0, i, st = ts->bf(ts->bctx, o->s, o->sd, lohi, &n);
    o->bounds_status = st;
    o->bounds_excess = CC_R(0.0);
    if (st == CC_INFEASIBLE) { o->bounds_excess = (cc_real)INFINITY; return CC_TRACK_MVC; }
    if (st != CC_OK) return CC_TRACK_BOUNDS_ERR;
    if (n < 1 || n > CC_MAX_INTERVALS) { o->bounds_status = CC_CB_ERROR; return CC_TRACK_BOUNDS_ERR; }
    for (i = 0; i < n; ++i) {
        cc_real lo = lohi[i][0], hi = lohi[i][1], d;
        if (!(lo <= hi) || !fin(lo) || !fin(hi)) { o->bounds_status = CC_CB_ERROR; return CC_TRACK_BOUNDS_ERR; }
        d = o->sdd < lo ? lo - o->sdd : (o->sdd > hi ? o->sdd - hi : CC_R(0.0));
        if (i == 0 || d < ex) { ex = d; u = o->sdd < lo ? lo : (o->sdd > hi ? hi : o->sdd); }
    }
#if !CC_NO_TRACK_TABLE
    if (j >= 0 && k != NULL) return table_clip(ts, ts->table, j, k, rate, rdot, o, lohi, n, meas, ex, u);
#else
    (void)j; (void)meas;
#endif
    if (ex > CC_R(0.0) && ts->cfg.clip && k != NULL && CC_FABS(k->sd) >= ts->cfg.speed_floor &&
        k->sd != CC_R(0.0)) {
        cc_real w = (u - k->sdd * rate * rate) / k->sd;
        /* only a slower clock (a faster one can leave the controllable set), and only
         * where slowing moves the time-scaled plan's own s'', sdd_p rate^2, towards u:
         * (u - sdd) sdd_p <= 0.  Where it moves it away (a braking arc whose least
         * braking is the bound: gravity), each slower tick needs a slower next one and
         * the rate runs to 0 short of the goal (the clip stall: fig4 with margins,
         * tau 1.928 of 1.98 s); that case is reported (CC_TRACK_BOUNDS) */
        if (w < *rdot && (u - o->sdd) * k->sdd <= CC_R(0.0)) {
            *rdot = w;
            o->sdd = u;
            o->bounds_excess = CC_R(0.0);
            return CC_TRACK_CLIPPED;
        }
    }
    o->bounds_excess = ex;
    return ex > ts->cfg.bounds_tol ? CC_TRACK_BOUNDS : 0;
}

/* the rate law at plan state k and clock rate `rate`: the rate's change *rdot
 * towards the target, *lead; returns CC_TRACK_RATE_SAT or 0 */
static int rate_law(const cc_track_config *c, const cc_knot *k, cc_real s_hat, cc_real rate,
                    cc_real *rdot, cc_real *lead)
{
    cc_real e = CC_R(0.0), r, w;
    int flags = 0;
    if (CC_FABS(k->sd) >= c->speed_floor && k->sd != CC_R(0.0)) e = (s_hat - k->s) / k->sd;
    r = CC_R(1.0) + e / c->time_constant;
    if (r < c->rate_min) { r = c->rate_min; flags = CC_TRACK_RATE_SAT; }
    if (r > c->rate_max) { r = c->rate_max; flags = CC_TRACK_RATE_SAT; }
    w = (r - rate) / c->period;
    if (w < -c->rate_slew) { w = -c->rate_slew; flags = CC_TRACK_RATE_SAT; }
    if (w > c->rate_slew) { w = c->rate_slew; flags = CC_TRACK_RATE_SAT; }
    *rdot = w;
    *lead = e;
    return flags;
}

int cc_track_tick(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o)
{
    const cc_track_config *c;
    cc_real dt, dtm, L, x, v, tau, rate, rdot = CC_R(0.0), lead = CC_R(0.0);
    cc_knot k;
    int st, i, flags, j = -1, meas = 0;
    if (ts == NULL || o == NULL) return CC_BAD_ARG;
    if (ts->magic != CC_TRACK_MAGIC) {
        for (i = 0; i < CC_TRACK_MAX_NQ; ++i) { o->qr[i] = CC_R(0.0); o->dqr[i] = CC_R(0.0); o->ddqr[i] = CC_R(0.0); }
        o->flags = CC_TRACK_HOLD; o->tau = o->rate = o->s = o->sd = o->sdd = CC_R(0.0);
        o->s_hat = o->sd_hat = o->lead = o->track_err = o->bounds_excess = CC_R(0.0);
        o->bounds_status = CC_BAD_ARG;
        o->table_excess = o->meas_excess = CC_R(0.0); o->table_j = -1;
        return CC_BAD_ARG;
    }
    c = &ts->cfg;
    if (m == NULL) { hold_out(ts, o, 0); return CC_BAD_ARG; }
    if (!fin(now) || !fin(m->t)) { hold_out(ts, o, 0); return CC_NONFINITE; }
    st = check_times(ts, m, now, &dt, &dtm);
    if (st != CC_OK) { hold_out(ts, o, 0); return st; }
    if (!fin(m->s) || (m->has_sd && !fin(m->sd))) return stop_clock(ts, now, o, CC_NONFINITE);

    flags = filter(ts, m, dtm, &x, &v);
    L = (now - m->t) + c->latency;
    o->s_hat = x + v * L + CC_R(0.5) * ts->a_cmd * L * L;
    o->sd_hat = v + ts->a_cmd * L;

    rate = ts->rate;
    tau = ts->tau;
    if (ts->started) {   /* the clock ran with the rate and change chosen at the last tick */
        rate = ts->rate + ts->rdot * dt;
        if (rate < CC_R(0.0)) rate = CC_R(0.0);
        if (rate > c->rate_max) rate = c->rate_max;
        tau = ts->tau + CC_R(0.5) * (ts->rate + rate) * dt;
    }
    if (tau >= ts->plan[ts->n - 1].t) {
        tau = ts->plan[ts->n - 1].t;
        rate = CC_R(0.0);
        flags |= CC_TRACK_DONE;
        o->s = ts->plan[ts->n - 1].s; o->sd = ts->plan[ts->n - 1].sd; o->sdd = CC_R(0.0);
    } else {
        st = cc_eval(ts->plan, ts->n, tau, &k);
        if (st != CC_OK) return stop_clock(ts, now, o, st);
        flags |= rate_law(c, &k, o->s_hat, rate, &rdot, &lead);
        o->s = k.s;
        o->sd = k.sd * rate;
        o->sdd = k.sdd * rate * rate + k.sd * rdot;
    }
    o->tau = tau; o->rate = rate; o->lead = lead;
    o->track_err = o->s_hat - o->s;
    if (CC_FABS(o->track_err) > c->track_tol) flags |= CC_TRACK_OFF_PLAN;
    o->table_excess = CC_R(0.0); o->meas_excess = CC_R(0.0); o->table_j = -1;
#if !CC_NO_TRACK_TABLE
    if (ts->table != NULL && !(flags & CC_TRACK_DONE) && tau >= ts->table_t0) {
        j = table_ahead(ts->table, o->s, o->s + o->sd * c->period);
        if (j >= 0) meas = table_meas(ts->table, o->s_hat, o->sd_hat, &o->meas_excess);
    }
#endif
    flags |= bounds_check(ts, (flags & CC_TRACK_DONE) ? NULL : &k, rate, &rdot, o, j, meas);

    st = ts->cf(ts->cctx, o->s, o->sd, o->sdd, ts->nq_r, o->qr, o->dqr, o->ddqr);
    for (i = 0; st == CC_OK && i < ts->nq_r; ++i)
        if (!fin(o->qr[i]) || !fin(o->dqr[i]) || !fin(o->ddqr[i])) st = CC_CB_ERROR;
    if (st != CC_OK) return stop_clock(ts, now, o, st);
    o->flags = flags;

    if (!ts->started || dtm > CC_R(0.0)) ts->t_meas = m->t;
    ts->x = x; ts->v = v;
    ts->started = 1; ts->ticks++;
    ts->now = now; ts->tau = tau; ts->rate = rate; ts->rdot = rdot;
    ts->a_cmd = o->sdd; ts->s_cmd = o->s;
    for (i = 0; i < ts->nq_r; ++i) ts->q_hold[i] = o->qr[i];
    return CC_OK;
}

/* ======================================================================
 * Controllable sets (docs/tracking.md, "The table").
 * ==================================================================== */
#define CC_TABLE_MAGIC 0x6b736574 /* "kset": set by cc_track_table_build */

int cc_track_table_config_default(cc_track_table_config *tc)
{
    if (tc == NULL) return CC_BAD_ARG;
    tc->sd_cap = CC_R(50.0);
    tc->sd_tol = CC_R(1e-6);
    tc->rest_eps = CC_R(1e-9);
    tc->n_verify = 4;
    tc->tol = CC_R(0.02);
    tc->ends = 1;
    return CC_OK;
}

static int table_config_check(const cc_track_table_config *tc)
{
    if (!fin(tc->sd_cap) || !fin(tc->sd_tol) || !fin(tc->rest_eps) || !fin(tc->tol)) return CC_NONFINITE;
    if (!(tc->sd_cap > CC_R(0.0)) || !(tc->sd_tol > CC_R(0.0)) || !(tc->rest_eps > CC_R(0.0)) ||
        tc->rest_eps >= tc->sd_cap || tc->n_verify < 0 || tc->n_verify > 64 || tc->tol < CC_R(0.0) ||
        (tc->ends != 0 && tc->ends != 1))
        return CC_BAD_ARG;
    return CC_OK;
}

int cc_track_table_grid(const cc_knot *plan, int n, int n_grid, cc_real *s, int cap, cc_real *t_begin)
{
    cc_real s0, s1, dir;
    int j, k, st;
    if (plan == NULL || s == NULL || t_begin == NULL || n < 2 || n_grid < 2) return CC_BAD_ARG;
    st = plan_check(plan, n);
    if (st != CC_OK) return st;
    if (cap < n_grid) return CC_MAX_STEPS;
    s1 = plan[n - 1].s;
    j = n - 2;
    while (j > 0 && plan[j].s == s1) --j;   /* the goal's own knots (a jump pair) */
    dir = s1 > plan[j].s ? CC_R(1.0) : CC_R(-1.0);
    while (j > 0 && plan[j].sd * dir > CC_R(0.0)) --j;   /* back to a rest or reversal */
    s0 = plan[j].s;
    if (!(s1 != s0)) return CC_BAD_ARG;
    for (k = 0; k < n_grid; ++k) s[k] = s0 + (s1 - s0) * ((cc_real)k / (cc_real)(n_grid - 1));
    s[n_grid - 1] = s1;
    *t_begin = plan[j].t;
    return CC_OK;
}

/* the one-step test of K_i at grid point s against K_{i+1} = [L, H] at
 * grid point s1, distance d = s1 - s (signed) */
typedef struct {
    cc_bounds_fn bf;
    const void *ctx;
    cc_real s, s1, d, L, H, eps, dir;
    int ends;              /* the configuration's ends                        */
    long calls;
    int st;                /* first callback failure (else CC_OK)            */
    cc_real e_lo, e_hi;    /* ends of the last admissible set seen at s       */
    int seen;              /* 1 once a set was seen                           */
    cc_real u_fix;         /* the end-state set's value nearest the last u    */
    int fix;               /* 1 when u_fix is set                             */
} kstep;

/* the admissible set at (s, dir sqrt(x)) (x < rest_eps^2: at rest_eps): 1,
 * or 0 (empty, or a failure kept in k->st) */
static int kbounds(kstep *k, cc_real s, cc_real x, cc_real lohi[][2], int *n)
{
    cc_real sd = x > CC_R(0.0) ? CC_SQRT(x) : CC_R(0.0);
    int r, i;
    if (sd < k->eps) sd = k->eps;
    *n = 0;
    r = k->bf(k->ctx, s, k->dir * sd, lohi, n);
    k->calls++;
    if (r == CC_INFEASIBLE) return 0;
    if (r != CC_OK) { if (k->st == CC_OK) k->st = r; return 0; }
    if (*n < 1 || *n > CC_MAX_INTERVALS) { if (k->st == CC_OK) k->st = CC_CB_ERROR; return 0; }
    for (i = 0; i < *n; ++i)
        if (!fin(lohi[i][0]) || !fin(lohi[i][1]) || !(lohi[i][0] <= lohi[i][1])) {
            if (k->st == CC_OK) k->st = CC_CB_ERROR;
            return 0;
        }
    return 1;
}

/* s'' = u, taken at (s, x), also admissible at the step's end (s1, x + 2 u d)
 * (ends = 1); else k->u_fix the end set's value nearest u */
static int kend_ok(kstep *k, cc_real x, cc_real u)
{
    cc_real lohi[CC_MAX_INTERVALS][2], best = CC_R(0.0), dmin = (cc_real)INFINITY;
    int n = 0, i;
    if (!k->ends) return 1;
    k->fix = 0;
    if (!kbounds(k, k->s1, x + CC_R(2.0) * u * k->d, lohi, &n)) return 0;
    for (i = 0; i < n; ++i) {
        cc_real v = u < lohi[i][0] ? lohi[i][0] : (u > lohi[i][1] ? lohi[i][1] : u);
        if (v == u) return 1;
        if (CC_FABS(v - u) < dmin) { dmin = CC_FABS(v - u); best = v; }
    }
    k->u_fix = best;
    k->fix = 1;
    return 0;
}

/* 1: one s'' admissible at (s, dir sqrt(x)) (and, ends = 1, at the state it
 * reaches) takes x into [L, H]; 0: none found (or a failure, in k->st).
 * Candidates per interval: its top and bottom within the target, then up to
 * three fixed-point steps towards the end state's set */
static int kstep_ok(kstep *k, cc_real x)
{
    cc_real lohi[CC_MAX_INTERVALS][2], a, b, w;
    int n = 0, i, it;
    if (!kbounds(k, k->s, x, lohi, &n)) return 0;
    k->e_lo = lohi[0][0]; k->e_hi = lohi[n - 1][1]; k->seen = 1;
    a = (k->L - x) / (CC_R(2.0) * k->d);
    b = (k->H - x) / (CC_R(2.0) * k->d);
    if (a > b) { w = a; a = b; b = w; }
    for (i = 0; i < n && k->st == CC_OK; ++i) {
        cc_real p = lohi[i][0] > a ? lohi[i][0] : a, q = lohi[i][1] < b ? lohi[i][1] : b;
        if (p > q) continue;
        if (kend_ok(k, x, q)) return 1;
        if (!(q > p)) continue;
        if (kend_ok(k, x, p)) return 1;
        for (it = 0; it < 3 && k->fix && k->st == CC_OK; ++it) {
            cc_real u = k->u_fix < p ? p : (k->u_fix > q ? q : k->u_fix);
            if (kend_ok(k, x, u)) return 1;
        }
    }
    return 0;
}

static int kset_try(kstep *k, cc_real cap2, cc_real x, cc_real *xs)
{
    if (!(x >= CC_R(0.0)) || !(x <= cap2) || k->st != CC_OK) return 0;
    if (!kstep_ok(k, x)) return 0;
    *xs = x;
    return 1;
}

/* a state of K_i: the goal-side candidates; then the states from which an
 * end e of the last admissible set seen lands on an end or the middle of
 * K_{i+1}, x = target - 2 e d (a fixed-point iteration: exact in one step
 * where the set does not depend on s_dot); then a scan down from sd_cap by
 * factors 0.8 */
static int kset_seed(kstep *k, const cc_track_table_config *tc, cc_real *xs)
{
    cc_real cap2 = tc->sd_cap * tc->sd_cap, mid = CC_R(0.5) * (k->L + k->H), sd = tc->sd_cap;
    int it, i;
    if (kset_try(k, cap2, k->H, xs) || kset_try(k, cap2, k->L, xs) || kset_try(k, cap2, mid, xs) ||
        kset_try(k, cap2, CC_R(0.0), xs))
        return 1;
    for (it = 0; it < 8 && k->seen && k->st == CC_OK; ++it) {
        cc_real e[2], g[3];
        e[0] = k->e_lo; e[1] = k->e_hi; g[0] = k->H; g[1] = k->L; g[2] = mid;
        for (i = 0; i < 6; ++i)
            if (kset_try(k, cap2, g[i % 3] - CC_R(2.0) * e[i / 3] * k->d, xs)) return 1;
    }
    for (i = 0; i < 200 && k->st == CC_OK && sd > tc->rest_eps; ++i, sd *= CC_R(0.8))
        if (kset_try(k, cap2, sd * sd, xs)) return 1;
    return 0;
}

/* bisection on s_dot between a passing a and a failing b: the passing end */
static cc_real kset_bisect(kstep *k, const cc_track_table_config *tc, cc_real a, cc_real b)
{
    int it;
    for (it = 0; it < 64 && CC_FABS(b - a) > tc->sd_tol && k->st == CC_OK; ++it) {
        cc_real m = CC_R(0.5) * (a + b);
        if (m == a || m == b) break;
        if (kstep_ok(k, m * m)) a = m; else b = m;
    }
    return a;
}

/* K_i = [*lo, *hi]: bisection from a seed, then n_verify interior points in
 * s_dot, the set cut back to the passing points around the seed */
static int kset(kstep *k, const cc_track_table_config *tc, cc_real *lo, cc_real *hi)
{
    cc_real xs, ss, sa, sb, last, cap = tc->sd_cap;
    int j, m = tc->n_verify;
    if (!kset_seed(k, tc, &xs)) return k->st != CC_OK ? k->st : CC_INFEASIBLE;
    ss = CC_SQRT(xs);
    sb = kstep_ok(k, cap * cap) ? cap : kset_bisect(k, tc, ss, cap);
    sa = (xs == CC_R(0.0) || kstep_ok(k, CC_R(0.0))) ? CC_R(0.0) : kset_bisect(k, tc, ss, CC_R(0.0));
    last = ss;
    for (j = 1; j <= m && k->st == CC_OK; ++j) {   /* upward from the seed */
        cc_real v = sa + (sb - sa) * ((cc_real)j / (cc_real)(m + 1));
        if (v <= ss) continue;
        if (!kstep_ok(k, v * v)) { sb = last; break; }
        last = v;
    }
    last = ss;
    for (j = m; j >= 1 && k->st == CC_OK; --j) {   /* downward from the seed */
        cc_real v = sa + (sb - sa) * ((cc_real)j / (cc_real)(m + 1));
        if (v >= ss) continue;
        if (!kstep_ok(k, v * v)) { sa = last; break; }
        last = v;
    }
    if (k->st != CC_OK) return k->st;
    *lo = sa * sa;
    *hi = sb * sb;
    if (sa == CC_R(0.0)) *lo = CC_R(0.0);
    if (xs < *lo) *lo = xs;     /* rounding of sqrt: the seed itself passed */
    if (xs > *hi) *hi = xs;
    return CC_OK;
}

static int table_grid_check(cc_track_table *tab, const cc_real *s, int n)
{
    int i;
    for (i = 0; i < n; ++i)
        if (!fin(s[i])) { tab->fail_index = i; return CC_NONFINITE; }
    for (i = 1; i < n; ++i)
        if (!((s[i] - s[i - 1]) * (cc_real)tab->dir > CC_R(0.0))) { tab->fail_index = i; return CC_BAD_ARG; }
    return CC_OK;
}

int cc_track_table_build(cc_track_table *tab, const cc_track_table_config *tc,
                         cc_bounds_fn bf, const void *bctx,
                         const cc_real *s, int n_grid, cc_real x_goal_lo, cc_real x_goal_hi,
                         cc_real *x_lo, cc_real *x_hi, int cap)
{
    kstep k;
    int i, st;
    if (tab == NULL) return CC_BAD_ARG;
    tab->magic = 0; tab->fail_index = -1; tab->bounds_calls = 0; tab->n = 0;
    if (tc == NULL || bf == NULL || s == NULL || x_lo == NULL || x_hi == NULL || n_grid < 2) return CC_BAD_ARG;
    st = table_config_check(tc);
    if (st != CC_OK) return st;
    if (!fin(x_goal_lo) || !fin(x_goal_hi)) return CC_NONFINITE;
    if (x_goal_lo < CC_R(0.0) || x_goal_hi < x_goal_lo) return CC_BAD_ARG;
    if (cap < n_grid) return CC_MAX_STEPS;
    tab->dir = s[n_grid - 1] > s[0] ? 1 : -1;
    st = table_grid_check(tab, s, n_grid);
    if (st != CC_OK) return st;
    x_lo[n_grid - 1] = x_goal_lo;
    x_hi[n_grid - 1] = x_goal_hi;
    k.bf = bf; k.ctx = bctx; k.eps = tc->rest_eps; k.dir = (cc_real)tab->dir; k.ends = tc->ends;
    k.calls = 0; k.st = CC_OK; k.seen = 0; k.e_lo = k.e_hi = CC_R(0.0); k.u_fix = CC_R(0.0); k.fix = 0;
    for (i = n_grid - 2; i >= 0; --i) {
        k.s = s[i]; k.s1 = s[i + 1]; k.d = s[i + 1] - s[i]; k.L = x_lo[i + 1]; k.H = x_hi[i + 1];
        st = kset(&k, tc, &x_lo[i], &x_hi[i]);
        if (st != CC_OK) { tab->fail_index = i; tab->bounds_calls = k.calls; return st; }
    }
    tab->s = s; tab->x_lo = x_lo; tab->x_hi = x_hi; tab->n = n_grid;
    tab->tol = tc->tol; tab->bounds_calls = k.calls;
    tab->magic = CC_TABLE_MAGIC;
    return CC_OK;
}

int cc_track_set_table(cc_track_state *ts, const cc_track_table *tab, cc_real t_begin)
{
    if (ts == NULL || ts->magic != CC_TRACK_MAGIC) return CC_BAD_ARG;
    if (tab != NULL && (tab->magic != CC_TABLE_MAGIC || CC_NO_TRACK_TABLE)) return CC_BAD_ARG;
    if (!fin(t_begin)) return CC_NONFINITE;
    ts->table = tab;
    ts->table_t0 = t_begin;
    return CC_OK;
}
