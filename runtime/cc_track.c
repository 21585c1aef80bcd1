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

#define CC_TRACK_MAGIC 0x7472616b /* "trak": set by cc_track_init */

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

/* one bounds call at the commanded (s, sd): flags, status and excess of sdd;
 * with cfg.clip and authority (|sd_p| >= speed_floor) an sdd outside the set
 * becomes its nearest admissible value u, and *rdot the rate change that
 * gives it, sdd_p rate^2 + sd_p rdot = u, where that slows the clock (rdot
 * decreases): speeding it up to meet a lower bound (a braking arc at its
 * limit) would take the state above the plan's braking curve, outside the
 * controllable set, so that is only reported (CC_TRACK_BOUNDS) */
static int bounds_check(const cc_track_state *ts, const cc_knot *k, cc_real rate, cc_real *rdot,
                        cc_track_out *o)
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
    if (ex > CC_R(0.0) && ts->cfg.clip && k != NULL && CC_FABS(k->sd) >= ts->cfg.speed_floor &&
        k->sd != CC_R(0.0)) {
        cc_real w = (u - k->sdd * rate * rate) / k->sd;
        if (w < *rdot) {   /* only a slower clock: a faster one can leave the controllable set */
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
    int st, i, flags;
    if (ts == NULL || o == NULL) return CC_BAD_ARG;
    if (ts->magic != CC_TRACK_MAGIC) {
        for (i = 0; i < CC_TRACK_MAX_NQ; ++i) { o->qr[i] = CC_R(0.0); o->dqr[i] = CC_R(0.0); o->ddqr[i] = CC_R(0.0); }
        o->flags = CC_TRACK_HOLD; o->tau = o->rate = o->s = o->sd = o->sdd = CC_R(0.0);
        o->s_hat = o->sd_hat = o->lead = o->track_err = o->bounds_excess = CC_R(0.0);
        o->bounds_status = CC_BAD_ARG;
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
    flags |= bounds_check(ts, (flags & CC_TRACK_DONE) ? NULL : &k, rate, &rdot, o);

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
