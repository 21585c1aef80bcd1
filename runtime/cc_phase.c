/*
 * cc_phase.c - scene-independent fixed-step phase-plane integrator.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase.h"

#include <math.h>
#include <stddef.h>

/* ------------------------------------------------------------------------ */
/* internal context (lives on the caller's stack for one call)              */
/* ------------------------------------------------------------------------ */
typedef struct {
    const cc_config *cfg;
    cc_bounds_fn bf;
    const void *ctx;
    int last_cb;          /* last non-zero status returned by bf           */
    int junk;             /* bf returned malformed data at some call: the
                             result is CC_CB_ERROR whatever else happened
                             (a probe that swallows a failure, e.g. in a
                             bisection, must not swallow this one)       */
    cc_real junk_s, junk_sd; /* where it first did                        */
} ictx;

#define BISECT_ITERS 60

static int finite2(cc_real a, cc_real b) { return isfinite(a) && isfinite(b); }

static int sgn(cc_real x) { return (x > CC_R(0.0)) - (x < CC_R(0.0)); }

/* The callback returned malformed data at (s, sd): remember the first. */
static int mark_junk(ictx *c, cc_real s, cc_real sd)
{
    if (!c->junk) { c->junk = 1; c->junk_s = s; c->junk_sd = sd; }
    return CC_CB_ERROR;
}

/* Admissible-set evaluation and policy selection.
 *
 * At rest (sd == 0 exactly) the set of a mode whose friction edges follow
 * the sign of s_dot is the union of the sets of every motion (forward,
 * backward, static).  A curve that arrives at or leaves rest on one side
 * moves with that side's edges, so the set it must use there is the
 * one-sided limit s_dot -> 0+ (side > 0) or 0- (side < 0).  The callback is
 * then called at s_dot = side * rest_eps; side = 0 asks for the set at rest
 * itself.  This keeps the integrator scene-agnostic: it knows only that the
 * callback may be discontinuous at s_dot = 0. */
static int policy_eval_side(ictx *c, int policy, cc_real sdd_fixed,
                            cc_real s, cc_real sd, int side, cc_real *sdd)
{
    cc_real iv[CC_MAX_INTERVALS][2];
    int n = 0, st, i;
    if (!finite2(s, sd)) return CC_NONFINITE;
    if (s < c->cfg->s_min || s > c->cfg->s_max) return CC_DOMAIN;
    if (sd == CC_R(0.0) && side != 0) sd = (cc_real)side * c->cfg->rest_eps;
    st = c->bf(c->ctx, s, sd, iv, &n);
    if (st != 0) {
        c->last_cb = st;
        if (st >= 1 && st <= 7) return st;
        return mark_junk(c, s, sd);
    }
    if (n < 1 || n > CC_MAX_INTERVALS) return mark_junk(c, s, sd);
    for (i = 0; i < n; ++i) {
        if (!finite2(iv[i][0], iv[i][1]) || iv[i][0] > iv[i][1] ||
            (i > 0 && iv[i - 1][1] > iv[i][0]))
            return mark_junk(c, s, sd);
    }
    switch (policy) {
    case CC_POLICY_MAX: *sdd = iv[n - 1][1]; return CC_OK;
    case CC_POLICY_MIN: *sdd = iv[0][0]; return CC_OK;
    case CC_POLICY_FIXED: {
        cc_real tol = CC_R(4096.0) * CC_EPS * (CC_R(1.0) + CC_FABS(sdd_fixed));
        for (i = 0; i < n; ++i)
            if (sdd_fixed >= iv[i][0] - tol && sdd_fixed <= iv[i][1] + tol) {
                *sdd = sdd_fixed;
                return CC_OK;
            }
        return CC_INFEASIBLE;
    }
    default: return CC_BAD_ARG;
    }
}

/* The usual case: a state on a curve moving forward (s_dot >= 0). */
static int policy_eval(ictx *c, int policy, cc_real sdd_fixed,
                       cc_real s, cc_real sd, cc_real *sdd)
{
    return policy_eval_side(c, policy, sdd_fixed, s, sd, 1, sdd);
}

/* Side of the motion of a curve at knot (sd, sdd) integrated in time
 * direction dir: the sign of s_dot, or at rest the side it leaves to. */
static int motion_side(int dir, cc_real sd, cc_real sdd)
{
    int sg = sgn(sd);
    if (sg != 0) return sg;
    sg = dir * sgn(sdd);
    return sg != 0 ? sg : 1;
}

/* Policy value at a rest point (s, 0) from which a curve of time direction
 * dir leaves: the preferred side is the one the policy pushes to (MAX
 * forward in time and MIN backward in time leave to s_dot > 0); if the
 * value there does not leave to that side, the other side is tried. */
static int rest_depart(ictx *c, int dir, int policy, cc_real fx, cc_real s, cc_real *sdd)
{
    int pref, st, st2;
    cc_real a = CC_R(0.0), b = CC_R(0.0);
    if (policy == CC_POLICY_MAX) pref = dir;
    else if (policy == CC_POLICY_MIN) pref = -dir;
    else pref = (dir * sgn(fx) != 0) ? dir * sgn(fx) : 1;
    st = policy_eval_side(c, policy, fx, s, CC_R(0.0), pref, &a);
    if (st == CC_OK && dir * sgn(a) == pref) { *sdd = a; return CC_OK; }
    st2 = policy_eval_side(c, policy, fx, s, CC_R(0.0), -pref, &b);
    if (st2 == CC_OK && dir * sgn(b) == -pref) { *sdd = b; return CC_OK; }
    if (st == CC_OK) { *sdd = a; return CC_OK; }
    return st;
}

/* One classical RK4 step of  s' = dir*sd,  sd' = dir*a(s, sd)  with step h.
 * a0 is the policy value at the start.  When an inner stage is outside the
 * admissible set or the domain, falls back to an explicit Euler step (first
 * order locally; documented).  Returns CC_OK or a hard error. */
static int rk4_step(ictx *c, int dir, int policy, cc_real fx,
                    cc_real s, cc_real sd, cc_real a0, cc_real h,
                    cc_real *s1, cc_real *sd1)
{
    cc_real d = (cc_real)dir;
    cc_real k1s = d * sd, k1v = d * a0, k2s, k2v, k3s, k3v, k4s, k4v, a;
    int st, side = motion_side(dir, sd, a0);
    st = policy_eval_side(c, policy, fx, s + CC_R(0.5) * h * k1s, sd + CC_R(0.5) * h * k1v, side, &a);
    if (st != CC_OK) goto fallback;
    k2s = d * (sd + CC_R(0.5) * h * k1v); k2v = d * a;
    st = policy_eval_side(c, policy, fx, s + CC_R(0.5) * h * k2s, sd + CC_R(0.5) * h * k2v, side, &a);
    if (st != CC_OK) goto fallback;
    k3s = d * (sd + CC_R(0.5) * h * k2v); k3v = d * a;
    st = policy_eval_side(c, policy, fx, s + h * k3s, sd + h * k3v, side, &a);
    if (st != CC_OK) goto fallback;
    k4s = d * (sd + h * k3v); k4v = d * a;
    *s1 = s + h / CC_R(6.0) * (k1s + CC_R(2.0) * k2s + CC_R(2.0) * k3s + k4s);
    *sd1 = sd + h / CC_R(6.0) * (k1v + CC_R(2.0) * k2v + CC_R(2.0) * k3v + k4v);
    return finite2(*s1, *sd1) ? CC_OK : CC_NONFINITE;
fallback:
    if (st == CC_INFEASIBLE || st == CC_DOMAIN) {
        *s1 = s + h * k1s;
        *sd1 = sd + h * k1v;
        return finite2(*s1, *sd1) ? CC_OK : CC_NONFINITE;
    }
    return st;
}

/* Advance k0 by h (k0->sdd must hold the policy at k0).  If stop_at_rest and
 * s_dot changes sign, the step is shortened (Illinois regula falsi on h) to
 * land on s_dot = 0, and *at_rest is set.  k1->sdd is not set. */
#define JUMP_ITERS 40

/* Trend of the policy value along a curve (d s_ddot / dt) from the knot
 * before k0, or 0 at the start of a curve. */
static cc_real trend(const cc_knot *kn, int i, int first)
{
    int j = i - 1;
    cc_real h;
    /* skip the knot that closes a jump or a switch (same time as kn[i]) */
    while (j >= first && !(kn[i].t > kn[j].t)) --j;
    if (j < first) return CC_R(0.0);
    h = kn[i].t - kn[j].t;
    return (kn[i].sdd - kn[j].sdd) / h;
}

/* Discontinuity of the bounds inside a step (e.g. where a constraint row's
 * s_ddot coefficient changes sign, theta_crit in the paper's scene).  RK4
 * across a jump is first order, and the error is amplified along unstable
 * extremals.  A jump is declared when the policy value at the step's end
 * departs from the linear trend by more than 4 times the trend's own change
 * over the step (plus a tiny absolute term); for a smooth policy that gap is
 * O(h^2).  The step is then cut at the jump (bisection on the step length,
 * each trial a full RK4 step from k0) and crosses it with an Euler step of
 * the bisection's final width, at least 1e-7 h.  The step ends there, off
 * the time grid.  Returns 1 if it cut the step (s1, sd1, *h, *a_pre set). */
/* Least width of the Euler step that crosses a jump: 1e-7 of the step (see
 * below), and enough to move the state off its start by many units in the
 * last place.  In double the first term decides; in float (CC_SINGLE) a
 * crossing of 1e-7 h leaves s, s_dot and t unchanged, the next step finds
 * the same jump at the same state, and the curve stalls there. */
static cc_real jump_wmin(const cc_knot *k0, cc_real h)
{
    cc_real u = CC_R(16.0) * CC_EPS, w = CC_R(1e-7) * h, ws, wv, wt;
    cc_real as = CC_FABS(k0->sd), av = CC_FABS(k0->sdd);
    /* relative: 16 ulps of s, of s_dot and of t (no absolute floor, so that
     * in double the 1e-7 h decides whatever the scale of the state) */
    ws = (as > CC_R(0.0)) ? u * CC_FABS(k0->s) / as : h;
    wv = (av > CC_R(0.0)) ? u * as / av : h;
    if (wv < ws) ws = wv;          /* moving s or s_dot is enough (the
                                      caller checks that the end is past
                                      the jump) ...                       */
    wt = u * CC_FABS(k0->t);
    if (ws < wt) ws = wt;          /* ... and the time must move too       */
    if (w < ws) w = ws;
    return (w < h) ? w : h;
}

static int cut_at_jump(ictx *c, int dir, int policy, cc_real fx, const cc_knot *k0,
                       cc_real slope, cc_real *h, cc_real *s1, cc_real *sd1, cc_real *a_pre)
{
    /* (hg, sb, sdb): the nearest far end of the bracket whose evaluation
     * succeeded, past the jump (at first the full step's end) */
    cc_real sb = *s1, sdb = *sd1, hg = *h, a1, big, wmin, ha = CC_R(0.0), hb = *h, sa = k0->s, sda = k0->sd,
            aa = k0->sdd, ab;
    int it, st, hb_ok = 1;
    st = policy_eval_side(c, policy, fx, *s1, *sd1, motion_side(dir, *sd1, k0->sdd), &a1);
    if (st != CC_OK) return 0;
    big = CC_FABS(a1 - (k0->sdd + slope * *h));
    if (!(big > CC_R(4.0) * CC_FABS(slope * *h) + CC_R(1e-6) * (CC_R(1.0) + CC_FABS(k0->sdd))))
        return 0;
    ab = a1;
    wmin = jump_wmin(k0, *h);
    for (it = 0; it < JUMP_ITERS && hb - ha > CC_R(0.5) * wmin; ++it) {
        cc_real hm = CC_R(0.5) * (ha + hb), sm, sdm, am;
        st = rk4_step(c, dir, policy, fx, k0->s, k0->sd, k0->sdd, hm, &sm, &sdm);
        if (st == CC_OK)
            st = policy_eval_side(c, policy, fx, sm, sdm, motion_side(dir, sdm, k0->sdd), &am);
        if (st != CC_OK) { hb = hm; hb_ok = 0; continue; }
        if (CC_FABS(am - (k0->sdd + slope * hm)) > CC_R(0.5) * big) {
            hb = hm; ab = am; hb_ok = 1; hg = hm; sb = sm; sdb = sdm;
        }
        else { ha = hm; sa = sm; sda = sdm; aa = am; }
    }
    if (!(ha > CC_R(0.0))) return 0;   /* jump at the start: nothing to cut */
    /* no step in the value across the bracket: the departure was smooth (e.g.
     * no trend yet at the start of a curve), not a jump; keep the full step */
    if (hb_ok && CC_FABS(ab - aa) < CC_R(0.25) * big) return 0;
    {
        /* cross with at least 1e-7 of the step: a bound computed as a ratio
         * whose denominator changes sign can pass through a numerical layer
         * (~1e-12 wide in s in the paper's scene) on the far side of the
         * jump; the knot after the jump must lie beyond it.  The Euler
         * crossing costs at most w * |jump| in s_dot (~2e-9 at dt = 1 ms). */
        cc_real w = hb - ha, d = (cc_real)dir;
        if (w < wmin) w = wmin;
        if (ha + w > *h) w = *h - ha;
        *s1 = sa + w * d * sda;
        *sd1 = sda + w * d * aa;
        *h = ha + w;
        *a_pre = aa;
        {
            /* the Euler end must be past the jump (the bisection's own test):
             * where |s_ddot| >> |s_dot| the crossing can move s_dot and leave
             * s on the near side of a jump in s.  Then the step ends at the
             * nearest far end that evaluated past the jump, (hg, sb): its s
             * from the RK4 trial (whose stages before the last are before
             * the jump); its s_dot by Euler from the near end when that far
             * end is the bracket's (the RK4 trial's s_dot is first order
             * across the jump), unless that s_dot is again before the jump
             * (a jump in s_dot), then the RK4 trial's. */
            cc_real ae, sdx;
            int ste = policy_eval_side(c, policy, fx, *s1, *sd1, motion_side(dir, *sd1, k0->sdd), &ae);
            if (ste == CC_OK && CC_FABS(ae - (k0->sdd + slope * *h)) <= CC_R(0.5) * big) {
                *s1 = sb; *sd1 = sdb; *h = hg;
                if (hg - ha <= wmin) {
                    sdx = sda + (hg - ha) * d * aa;
                    ste = policy_eval_side(c, policy, fx, sb, sdx, motion_side(dir, sdx, k0->sdd), &ae);
                    if (ste == CC_OK && CC_FABS(ae - (k0->sdd + slope * hg)) > CC_R(0.5) * big) *sd1 = sdx;
                }
            }
        }
    }
    return 1;
}

/* *cut = 1 when the step was cut at a jump of the bounds; *a_pre is then
 * the policy value just before the jump (the left limit in the curve's time
 * direction).  The caller stores the step end twice, like a switch: first
 * with a_pre, then with the value after the jump, so that nothing
 * (interpolation, resampling, crossing search) interpolates s_ddot across
 * the jump. */
static int advance(ictx *c, int dir, int policy, cc_real fx, const cc_knot *k0,
                   cc_real slope, cc_real h, int stop_at_rest, cc_knot *k1, int *at_rest,
                   int *cut, cc_real *a_pre, cc_real *tcomp)
{
    cc_real s1 = CC_R(0.0), sd1 = CC_R(0.0);
    int st = rk4_step(c, dir, policy, fx, k0->s, k0->sd, k0->sdd, h, &s1, &sd1);
    *at_rest = 0;
    *cut = 0;
    *a_pre = k0->sdd;
    if (st != CC_OK) return st;
    *cut = cut_at_jump(c, dir, policy, fx, k0, slope, &h, &s1, &sd1, a_pre);
    if (stop_at_rest && k0->sd != CC_R(0.0) && sgn(sd1) != sgn(k0->sd)) {
        cc_real ha = CC_R(0.0), fa = k0->sd, hb = h, fb = sd1, hm = h, sm = s1, sdm = sd1;
        int it, side = 0;
        cc_real tol = CC_R(64.0) * CC_EPS * (CC_R(1.0) + CC_FABS(k0->sd));
        if (sd1 != CC_R(0.0)) {
            for (it = 0; it < 60; ++it) {
                hm = hb - fb * (hb - ha) / (fb - fa);
                if (!(hm > ha && hm < hb)) hm = CC_R(0.5) * (ha + hb);
                st = rk4_step(c, dir, policy, fx, k0->s, k0->sd, k0->sdd, hm, &sm, &sdm);
                if (st != CC_OK) return st;
                if (CC_FABS(sdm) <= tol || hb - ha <= CC_R(4.0) * CC_EPS * h) break;
                if (sgn(sdm) == sgn(fa)) {
                    ha = hm; fa = sdm;
                    if (side == -1) fb *= CC_R(0.5);
                    side = -1;
                } else {
                    hb = hm; fb = sdm;
                    if (side == 1) fa *= CC_R(0.5);
                    side = 1;
                }
            }
            h = hm; s1 = sm;
        }
        sd1 = CC_R(0.0);
        *at_rest = 1;
        *cut = 0;   /* the rest point ends the step (rare: rest right at a jump) */
    }
    {   /* compensated sum of the step lengths (Kahan, with Knuth's TwoSum
         * for the error term): in float the plain sum drifts by ~1e-4 s over
         * 1500 steps of 1 ms (each addition rounds by up to half an ulp of
         * t, with the same sign) */
        cc_real y = h - *tcomp, tn = k0->t + y, bp = tn - k0->t, ap = tn - bp;
        *tcomp = -((k0->t - ap) + (y - bp));   /* TwoSum: exact for any y */
        k1->t = (tn < k0->t) ? k0->t : tn;     /* times never decrease  */
    }
    k1->s = s1;
    k1->sd = sd1;
    k1->sdd = k0->sdd;
    return CC_OK;
}

static void set_fail(cc_result *r, int st, int phase, cc_real s, cc_real sd, const ictx *c)
{
    r->status = st;
    r->phase = phase;
    r->fail_s = s;
    r->fail_sd = sd;
    r->cb_status = c->last_cb;
}

/* The result of a curve or plan on which the callback returned junk:
 * CC_CB_ERROR at the first such state, phase CC_PH_NONE (it may come from
 * any phase, including a probe), no switches. */
static int junk_fail(cc_result *r, const ictx *c)
{
    set_fail(r, CC_CB_ERROR, CC_PH_NONE, c->junk_s, c->junk_sd, c);
    r->n_switch = 0;
    return CC_CB_ERROR;
}

/* Integrate a segment from kn[0] (t, s, sd set; sdd is computed here).
 * *why: 0 = t_end reached, 1 = at rest.  Returns CC_OK or the stop reason;
 * *n is the number of valid knots; *fs, *fsd the failing state. */
static int segment(ictx *c, int dir, int policy, cc_real fx, cc_real t_end,
                   int stop_at_rest, cc_knot *kn, int cap, int *n, int *why,
                   cc_real *fs, cc_real *fsd)
{
    int st, at_rest;
    cc_real h, tcomp = CC_R(0.0);
    *n = 0; *why = -1; *fs = kn[0].s; *fsd = kn[0].sd;
    if (kn[0].sd == CC_R(0.0)) st = rest_depart(c, dir, policy, fx, kn[0].s, &kn[0].sdd);
    else st = policy_eval_side(c, policy, fx, kn[0].s, kn[0].sd, sgn(kn[0].sd), &kn[0].sdd);
    if (st != CC_OK) return st;
    *n = 1;
    for (;;) {
        cc_knot k1;
        int cut, clipped = 0;
        cc_real a_pre;
        if (t_end > CC_R(0.0) && kn[*n - 1].t >= t_end) { *why = 0; return CC_OK; }
        if (*n >= cap) return CC_MAX_STEPS;
        h = c->cfg->dt;
        if (t_end > CC_R(0.0) && kn[*n - 1].t + h > t_end) { h = t_end - kn[*n - 1].t; clipped = 1; }
        st = advance(c, dir, policy, fx, &kn[*n - 1], trend(kn, *n - 1, 0),
                      h, stop_at_rest, &k1, &at_rest, &cut, &a_pre, &tcomp);
        if (st != CC_OK) { *fs = kn[*n - 1].s; *fsd = kn[*n - 1].sd; return st; }
        /* end exactly at t_end (the compensated sum can land an ulp past it) */
        if (t_end > CC_R(0.0) && ((clipped && !at_rest && !cut) || k1.t > t_end)) k1.t = t_end;
        if (cut && *n + 1 >= cap) return CC_MAX_STEPS;
        *fs = k1.s; *fsd = k1.sd;
        /* at rest: the limit on the side the curve arrives from */
        st = policy_eval_side(c, policy, fx, k1.s, k1.sd,
                              motion_side(dir, kn[*n - 1].sd, kn[*n - 1].sdd), &k1.sdd);
        if (st != CC_OK) {
            if (at_rest) { k1.sdd = kn[*n - 1].sdd; kn[(*n)++] = k1; *why = 1; return CC_OK; }
            return st;
        }
        if (cut) {   /* the knot before the jump (left limit), then the one after */
            kn[*n] = k1;
            kn[*n].sdd = a_pre;
            (*n)++;
        }
        kn[(*n)++] = k1;
        if (at_rest) { *why = 1; return CC_OK; }
        if (t_end > CC_R(0.0) && k1.t >= t_end) { *why = 0; return CC_OK; }
    }
}

/* ------------------------------------------------------------------------ */
/* Hermite helpers and curve lookup                                         */
/* ------------------------------------------------------------------------ */
static cc_real herm(cc_real p0, cc_real m0, cc_real p1, cc_real m1, cc_real h, cc_real x)
{
    cc_real x2 = x * x, x3 = x2 * x;
    return (CC_R(2.0) * x3 - CC_R(3.0) * x2 + CC_R(1.0)) * p0 + (x3 - CC_R(2.0) * x2 + x) * h * m0 +
           (-CC_R(2.0) * x3 + CC_R(3.0) * x2) * p1 + (x3 - x2) * h * m1;
}

/* State at fraction x of the interval k0 -> k1 of a curve whose time runs in
 * direction dir (ds/dt = dir*sd, dsd/dt = dir*sdd). */
static void interp(const cc_knot *k0, const cc_knot *k1, int dir, cc_real x,
                   cc_real *s, cc_real *sd, cc_real *sdd, cc_real *t)
{
    cc_real h = k1->t - k0->t, d = (cc_real)dir;
    *s = herm(k0->s, d * k0->sd, k1->s, d * k1->sd, h, x);
    *sd = herm(k0->sd, d * k0->sdd, k1->sd, d * k1->sdd, h, x);
    {   /* guard against Hermite overshoot in stiff intervals */
        cc_real lo = (k0->sd < k1->sd) ? k0->sd : k1->sd;
        cc_real hi = (k0->sd < k1->sd) ? k1->sd : k0->sd;
        cc_real m = CC_R(0.25) * (hi - lo) + CC_R(4096.0) * CC_EPS * (CC_R(1.0) + CC_FABS(hi));
        if (*sd < lo - m || *sd > hi + m) *sd = k0->sd + x * (k1->sd - k0->sd);
    }
    *sdd = k0->sdd + x * (k1->sdd - k0->sdd);
    *t = k0->t + x * h;
}

/* Curve kn[0..n-1] with s monotone (increasing if inc) and sd >= 0.  If s is
 * within the curve's s range, sets sd, t (interpolated) and *seg (interval
 * index) and returns 1; else 0. */
static int curve_at(const cc_knot *kn, int n, int dir, int inc, cc_real s,
                    cc_real *sd, cc_real *t, int *seg)
{
    int lo = 0, hi = n - 1, it;
    cc_real a = CC_R(0.0), b = CC_R(1.0), x = CC_R(0.0), ss, sdd;
    if (n < 2) return 0;
    if (inc) { if (s < kn[0].s || s > kn[n - 1].s) return 0; }
    else { if (s > kn[0].s || s < kn[n - 1].s) return 0; }
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if ((inc && kn[mid].s <= s) || (!inc && kn[mid].s >= s)) lo = mid; else hi = mid;
    }
    for (it = 0; it < BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        interp(&kn[lo], &kn[lo + 1], dir, x, &ss, sd, &sdd, t);
        if ((inc && ss < s) || (!inc && ss > s)) a = x; else b = x;
    }
    x = CC_R(0.5) * (a + b);
    interp(&kn[lo], &kn[lo + 1], dir, x, &ss, sd, &sdd, t);
    *seg = lo;
    return 1;
}

/* ------------------------------------------------------------------------ */
/* planner state                                                            */
/* ------------------------------------------------------------------------ */
typedef struct {
    ictx *c;
    cc_knot *traj; int cap; int n;
    const cc_knot *B; int nB;   /* goal curve, reversed time, s decreasing */
    cc_knot *scratch; int scap;  /* for MVC backward curves               */
    cc_real s_goal, sd_goal;
    int B_rest;                  /* goal curve came back to rest          */
    cc_real t_limit;             /* a forward curve past this time stops
                                    with CC_MAX_STEPS (a retreat probe that
                                    is already slower than the best plan) */
    cc_result *res;
} plan;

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
    if (!curve_at(P->B, P->nB, -1, 0, s, &b, &t, &seg)) return P->B_rest ? CC_R(1.0) : -CC_R(1.0);
    return sd - b;
}

/* Append the goal curve from the crossing state (s_c, sd_c) at time t_c.
 * sddf: forward policy value at the crossing (left limit). */
static int join_goal(plan *P, cc_real t_c, cc_real s_c, cc_real sd_c, cc_real sddf)
{
    cc_real b, tau, a;
    int seg, i, st;
    cc_knot k;
    if (!curve_at(P->B, P->nB, -1, 0, s_c, &b, &tau, &seg)) {
        /* crossing exactly at the goal */
        seg = 0; tau = P->B[0].t; b = P->B[0].sd;
    }
    if (P->n + seg + 3 > P->cap) return CC_MAX_STEPS;
    k.t = t_c; k.s = s_c; k.sd = sd_c; k.sdd = sddf;
    P->traj[P->n++] = k;
    st = policy_eval(P->c, CC_POLICY_MIN, CC_R(0.0), s_c, sd_c, &a);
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
    return add_switch(P, t_c, s_c, sd_c, CC_SW_ACC_TO_DEC);
}

/* largest feasible sd at s (bisection); *sdm = feasible lower end. */
static int mvc_sd(plan *P, cc_real s, cc_real sd_hint, cc_real *sdm)
{
    ictx *c = P->c;
    cc_real lo = CC_R(0.0), hi, a;
    int st, it;
    st = policy_eval(c, CC_POLICY_MAX, CC_R(0.0), s, CC_R(0.0), &a);
    if (st != CC_OK) return st;
    hi = (sd_hint > CC_R(0.0)) ? CC_R(2.0) * sd_hint : CC_R(1.0);
    for (;;) {
        st = policy_eval(c, CC_POLICY_MAX, CC_R(0.0), s, hi, &a);
        if (st == CC_INFEASIBLE) break;
        if (st != CC_OK) return st;
        lo = hi;
        if (hi >= c->cfg->sd_cap) return CC_NO_SWITCH; /* MVC vanished */
        hi = CC_R(2.0) * hi;
        if (hi > c->cfg->sd_cap) hi = c->cfg->sd_cap;
    }
    for (it = 0; it < BISECT_ITERS; ++it) {
        cc_real mid = CC_R(0.5) * (lo + hi);
        st = policy_eval(c, CC_POLICY_MAX, CC_R(0.0), s, mid, &a);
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
    st = policy_eval(P->c, CC_POLICY_MAX, CC_R(0.0), s, *sdm, &a);
    if (st != CC_OK) return st;
    if (*sdm <= CC_R(0.0)) return CC_NO_SWITCH;
    *g = a / *sdm - (sm1 - sm0) / (CC_R(2.0) * del);
    return CC_OK;
}

/* From a switch point (s*, sd*) on the MVC integrate backward in time with
 * the least s_ddot until the curve meets the forward curve traj[f0..n-1].
 * On success rewrites traj (truncate + append) and returns CC_OK. */
static int mvc_back(plan *P, int f0, cc_real ss, cc_real sds)
{
    ictx *c = P->c;
    cc_knot *K = P->scratch;
    int nK = 0, nF = P->n - f0, at_rest, st;
    const cc_knot *F = P->traj + f0;
    cc_real dprev = -CC_R(1.0), tcomp = CC_R(0.0);
    if (P->scap < 2) return CC_MAX_STEPS;
    K[0].t = CC_R(0.0); K[0].s = ss; K[0].sd = sds;
    st = policy_eval(c, CC_POLICY_MIN, CC_R(0.0), ss, sds, &K[0].sdd);
    if (st != CC_OK) return st;
    nK = 1;
    for (;;) {
        cc_knot k1, kx;
        cc_real fsd, ft, d1, a_pre;
        int fseg, cut;
        if (nK >= P->scap) return CC_MAX_STEPS;
        st = advance(c, -1, CC_POLICY_MIN, CC_R(0.0), &K[nK - 1], trend(K, nK - 1, 0),
                      c->cfg->dt, 1, &k1, &at_rest, &cut, &a_pre, &tcomp);
        if (st != CC_OK) return st;
        st = policy_eval(c, CC_POLICY_MIN, CC_R(0.0), k1.s, k1.sd, &k1.sdd);
        if (st != CC_OK && st != CC_INFEASIBLE) return st;
        if (st == CC_INFEASIBLE) k1.sdd = K[nK - 1].sdd;
        kx = k1;                       /* the step's end as seen from its start */
        if (cut) kx.sdd = a_pre;
        if (k1.s < F[0].s) return CC_NO_SWITCH;        /* passed the start */
        d1 = curve_at(F, nF, 1, 1, k1.s, &fsd, &ft, &fseg) ? (k1.sd - fsd) : -CC_R(1.0);
        if (dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            /* locate the crossing in this backward step */
            cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t, tc, sc, sdc, fsdd, tau;
            int it, i, seg2 = 0;
            for (it = 0; it < BISECT_ITERS; ++it) {
                x = CC_R(0.5) * (a + b);
                interp(&K[nK - 1], &kx, -1, x, &s, &sd, &sdd, &t);
                if ((curve_at(F, nF, 1, 1, s, &fsd, &ft, &fseg) ? sd - fsd : -CC_R(1.0)) < CC_R(0.0)) a = x;
                else b = x;
            }
            interp(&K[nK - 1], &kx, -1, b, &sc, &sdc, &sdd, &tau);
            if (!curve_at(F, nF, 1, 1, sc, &fsd, &tc, &seg2)) return CC_NO_SWITCH;
            /* truncate traj after F[seg2], add crossing knots */
            P->n = f0 + seg2 + 1;
            if (P->n + nK + 4 > P->cap) return CC_MAX_STEPS;
            st = policy_eval(c, CC_POLICY_MAX, CC_R(0.0), sc, sdc, &fsdd);
            if (st != CC_OK) fsdd = P->traj[P->n - 1].sdd;
            P->traj[P->n].t = tc; P->traj[P->n].s = sc; P->traj[P->n].sd = sdc;
            P->traj[P->n].sdd = fsdd; P->n++;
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
            st = policy_eval(c, c->cfg->policy, c->cfg->sdd_fixed, ss, sds, &fsdd);
            if (st != CC_OK) return st;
            P->traj[P->n] = P->traj[P->n - 1];
            P->traj[P->n].sdd = fsdd;
            P->n++;
            return add_switch(P, P->traj[P->n - 1].t, ss, sds, CC_SW_MVC_POINT);
        }
        if (st == CC_INFEASIBLE || at_rest) return CC_NO_SWITCH;
        dprev = d1;
        if (cut) {   /* the left limit at the jump, then the value after it */
            if (nK + 1 >= P->scap) return CC_MAX_STEPS;
            K[nK++] = kx;
        }
        K[nK++] = k1;
    }
}

/* Bobrow-style search along the MVC from s_hit; on success traj continues
 * at a switch point (last knot, forward policy s_ddot). */
static int mvc_switch(plan *P, int f0, cc_real s_hit)
{
    ictx *c = P->c;
    const cc_config *cfg = c->cfg;
    cc_real ds = cfg->mvc_ds, del = CC_R(0.25) * cfg->mvc_ds, gprev = CC_R(0.0), sprev = s_hit, sdm = CC_R(0.0), g = CC_R(0.0);
    int j, st, have = 0;
    for (j = 0; j <= cfg->max_switch_search; ++j) {
        cc_real s = s_hit + ds * (cc_real)j;
        if (s + del > cfg->s_max || s > P->s_goal) break;
        st = mvc_g(P, s, del, &g, &sdm);
        if (st != CC_OK) { P->res->fail_s = s; P->res->fail_sd = sdm; return st; }
        if ((j == 0 && g <= CC_R(0.0)) || (have && gprev > CC_R(0.0) && g <= CC_R(0.0))) {
            /* refine the sign change of g on [sprev, s] */
            cc_real a = sprev, b = s, m = s, gm, sdmm = sdm;
            int it, k;
            for (it = 0; j > 0 && it < 30; ++it) {
                m = CC_R(0.5) * (a + b);
                st = mvc_g(P, m, del, &gm, &sdmm);
                if (st != CC_OK) break;
                if (gm > CC_R(0.0)) a = m; else b = m;
            }
            st = mvc_sd(P, b, CC_R(0.0), &sdmm);
            if (st == CC_OK) {
                for (k = 0; k < 4; ++k) {
                    cc_real fac = (k == 0) ? CC_R(1e-9) : (k == 1 ? CC_R(1e-6) : (k == 2 ? CC_R(1e-4) : CC_R(1e-2)));
                    int n_save = P->n, nsw = P->res->n_switch;
                    st = mvc_back(P, f0, b, sdmm * (CC_R(1.0) - fac));
                    if (st == CC_OK) return CC_OK;
                    P->n = n_save; P->res->n_switch = nsw;
                    if (st != CC_NO_SWITCH && st != CC_INFEASIBLE && st != CC_MAX_STEPS) return st;
                }
            }
        }
        gprev = g; sprev = s; have = 1;
    }
    P->res->fail_s = s_hit;
    return CC_NO_SWITCH;
}

/* Forward from traj[n-1] (its sdd = forward policy) to the goal curve. */
static int forward_to_goal(plan *P)
{
    ictx *c = P->c;
    const cc_config *cfg = c->cfg;
    int f0 = P->n - 1, at_rest, st;
    cc_real tcomp = CC_R(0.0);
    cc_real dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
    if (dprev > CC_R(0.0)) {
        set_fail(P->res, CC_INFEASIBLE, CC_PH_FORWARD, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, c);
        return CC_INFEASIBLE;
    }
    for (;;) {
        cc_knot k0 = P->traj[P->n - 1], k1, kx;
        int st1, cut;
        cc_real d1, a_pre;
        if (P->n + 1 >= P->cap) {
            set_fail(P->res, CC_MAX_STEPS, CC_PH_FORWARD, k0.s, k0.sd, c);
            return CC_MAX_STEPS;
        }
        st = advance(c, 1, cfg->policy, cfg->sdd_fixed, &k0, trend(P->traj, P->n - 1, f0),
                     cfg->dt, 1, &k1, &at_rest, &cut, &a_pre, &tcomp);
        if (st != CC_OK) { set_fail(P->res, st, CC_PH_FORWARD, k0.s, k0.sd, c); return st; }
        st1 = policy_eval(c, cfg->policy, cfg->sdd_fixed, k1.s, k1.sd, &k1.sdd);
        if (st1 != CC_OK) k1.sdd = k0.sdd;
        kx = k1;                       /* the step's end as seen from its start */
        if (cut) kx.sdd = a_pre;
        d1 = goal_diff(P, k1.s, k1.sd);
        if (dprev < CC_R(0.0) && d1 >= CC_R(0.0)) {
            cc_real a = CC_R(0.0), b = CC_R(1.0), x, s, sd, sdd, t;
            int it;
            for (it = 0; it < BISECT_ITERS; ++it) {
                x = CC_R(0.5) * (a + b);
                interp(&k0, &kx, 1, x, &s, &sd, &sdd, &t);
                if (goal_diff(P, s, sd) < CC_R(0.0)) a = x; else b = x;
            }
            interp(&k0, &kx, 1, b, &s, &sd, &sdd, &t);
            if (s > P->s_goal) s = P->s_goal;
            {
                cc_real bsd, tau; int seg;
                if (curve_at(P->B, P->nB, -1, 0, s, &bsd, &tau, &seg)) sd = bsd;
                else sd = P->sd_goal;
            }
            st = policy_eval(c, cfg->policy, cfg->sdd_fixed, s, sd, &sdd);
            if (st != CC_OK) sdd = k0.sdd;
            st = join_goal(P, t, s, sd, sdd);
            if (st != CC_OK) set_fail(P->res, st, CC_PH_FORWARD, s, sd, c);
            return st;
        }
        if (at_rest) { set_fail(P->res, CC_STUCK, CC_PH_FORWARD, k1.s, k1.sd, c); return CC_STUCK; }
        if (st1 == CC_INFEASIBLE && cfg->policy == CC_POLICY_MAX && k0.sd > CC_R(0.0)) {
            int nsw = P->res->n_switch;
            st = mvc_switch(P, f0, k0.s);
            if (st != CC_OK) {
                P->res->n_switch = nsw;
                set_fail(P->res, st, CC_PH_MVC, P->res->fail_s, P->res->fail_sd, c);
                return st;
            }
            f0 = P->n - 1;
            tcomp = CC_R(0.0);   /* the curve goes on from the switch point */
            dprev = goal_diff(P, P->traj[P->n - 1].s, P->traj[P->n - 1].sd);
            if (dprev >= CC_R(0.0)) { /* switch point is above the goal curve */
                set_fail(P->res, CC_INFEASIBLE, CC_PH_MVC, P->traj[P->n - 1].s, P->traj[P->n - 1].sd, c);
                return CC_INFEASIBLE;
            }
            continue;
        }
        if (st1 != CC_OK) { set_fail(P->res, st1, CC_PH_FORWARD, k1.s, k1.sd, c); return st1; }
        if (k1.t > P->t_limit) { set_fail(P->res, CC_MAX_STEPS, CC_PH_FORWARD, k1.s, k1.sd, c); return CC_MAX_STEPS; }
        if (cut) P->traj[P->n++] = kx;   /* left limit at the jump */
        P->traj[P->n++] = k1;
        dprev = d1;
    }
}

/* ------------------------------------------------------------------------ */
/* public API                                                               */
/* ------------------------------------------------------------------------ */
int cc_config_default(cc_config *cfg, cc_real s_min, cc_real s_max, cc_real dt)
{
    if (cfg == NULL) return CC_BAD_ARG;
    if (!finite2(s_min, s_max) || !isfinite(dt)) return CC_NONFINITE;
    if (!(s_min < s_max) || !(dt > CC_R(0.0))) return CC_BAD_ARG;
    cfg->s_min = s_min;
    cfg->s_max = s_max;
    cfg->dt = dt;
    cfg->policy = CC_POLICY_MAX;
    cfg->sdd_fixed = CC_R(0.0);
    cfg->allow_retreat = CC_RETREAT_ALWAYS;
    cfg->max_switch_search = 2000;
    cfg->mvc_ds = (s_max - s_min) / CC_R(2000.0);
    cfg->sd_cap = CC_R(1e6);
    cfg->rest_eps = CC_R(1e-9);
    cfg->retreat_stride = 16;
    cfg->retreat_probes = 64;
    cfg->retreat_tol = CC_R(1e-6);
    return CC_OK;
}

static int check_cfg(const cc_config *cfg)
{
    if (!finite2(cfg->s_min, cfg->s_max) || !isfinite(cfg->dt) || !isfinite(cfg->sdd_fixed) ||
        !isfinite(cfg->mvc_ds) || !isfinite(cfg->sd_cap) || !isfinite(cfg->rest_eps) ||
        !isfinite(cfg->retreat_tol))
        return CC_NONFINITE;
    if (!(cfg->s_min < cfg->s_max) || !(cfg->dt > CC_R(0.0)) || !(cfg->mvc_ds > CC_R(0.0)) ||
        !(cfg->sd_cap > CC_R(0.0)) || !(cfg->rest_eps > CC_R(0.0)) || cfg->max_switch_search < 1 ||
        cfg->retreat_stride < 1 || cfg->retreat_probes < 0 || !(cfg->retreat_tol > CC_R(0.0)) ||
        cfg->allow_retreat < CC_RETREAT_NEVER || cfg->allow_retreat > CC_RETREAT_ALWAYS)
        return CC_BAD_ARG;
    if (cfg->policy != CC_POLICY_MAX && cfg->policy != CC_POLICY_FIXED) return CC_BAD_ARG;
    return CC_OK;
}

static void res_init(cc_result *r)
{
    int i;
    r->status = CC_OK; r->phase = CC_PH_NONE; r->cb_status = 0;
    r->fail_s = CC_R(0.0); r->fail_sd = CC_R(0.0); r->duration = CC_R(0.0);
    r->n_knots = 0; r->n_switch = 0; r->direct_status = CC_OK;
    r->retreat_candidates = 0; r->retreat_last = CC_OK;
    r->retreat_t_lo = CC_R(0.0); r->retreat_t_hi = CC_R(0.0); r->opt_gap = CC_R(0.0);
    for (i = 0; i < CC_MAX_SWITCHES; ++i) {
        r->sw[i].t = CC_R(0.0); r->sw[i].s = CC_R(0.0); r->sw[i].sd = CC_R(0.0); r->sw[i].kind = 0;
    }
}

int cc_integrate(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
                 int dir, int policy, cc_real sdd_fixed,
                 cc_real s0, cc_real sd0, cc_real t_end, int stop_at_rest,
                 cc_knot *knots, int cap, int *n, cc_result *res)
{
    ictx c;
    cc_config cfg2;
    int st, why;
    cc_real fs, fsd;
    if (cfg == NULL || bf == NULL || knots == NULL || n == NULL || res == NULL) return CC_BAD_ARG;
    res_init(res);
    *n = 0;
    cfg2 = *cfg;
    cfg2.policy = CC_POLICY_MAX; /* integrate() takes the policy argument */
    st = check_cfg(&cfg2);
    if (st == CC_OK && (dir != 1 && dir != -1)) st = CC_BAD_ARG;
    if (st == CC_OK && policy != CC_POLICY_MAX && policy != CC_POLICY_MIN && policy != CC_POLICY_FIXED) st = CC_BAD_ARG;
    if (st == CC_OK && cap < 1) st = CC_BAD_ARG;
    if (st == CC_OK && (!finite2(s0, sd0) || !finite2(t_end, sdd_fixed))) st = CC_NONFINITE;
    if (st != CC_OK) { res->status = st; return st; }
    c.cfg = &cfg2; c.bf = bf; c.ctx = ctx; c.last_cb = 0; c.junk = 0;
    c.junk_s = s0; c.junk_sd = sd0;
    knots[0].t = CC_R(0.0); knots[0].s = s0; knots[0].sd = sd0; knots[0].sdd = CC_R(0.0);
    st = segment(&c, dir, policy, sdd_fixed, t_end, stop_at_rest, knots, cap, n, &why, &fs, &fsd);
    res->n_knots = *n;
    res->duration = (*n > 0) ? knots[*n - 1].t : CC_R(0.0);
    if (c.junk) return junk_fail(res, &c);
    if (st != CC_OK) set_fail(res, st, CC_PH_FORWARD, fs, fsd, &c);
    return st;
}

/* Is knot k of the backward curve A a braking candidate: moving backward
 * (s_dot < 0), not the left-limit knot of a jump, and braking (the greatest
 * s_ddot > 0) admissible there?  Costs one bounds call. */
static int retreat_candidate(ictx *c, const cc_knot *A, int nA, int k)
{
    cc_real a;
    if (k + 1 < nA && !(A[k + 1].t > A[k].t)) return 0;
    return policy_eval(c, CC_POLICY_MAX, CC_R(0.0), A[k].s, A[k].sd, &a) == CC_OK && a > CC_R(0.0);
}

/* The first candidate in [from, to), or -1. */
static int retreat_next(ictx *c, const cc_knot *A, int nA, int from, int to)
{
    int k;
    for (k = from; k < to; ++k)
        if (retreat_candidate(c, A, nA, k)) return k;
    return -1;
}

/* The start of one retreat plan that brakes at time tb of the backward
 * curve A: A up to its last knot at or before tb (the right limit of a jump
 * pair), one shortened step of the least s_ddot to tb when tb lies past that
 * knot, then braking with the greatest s_ddot to rest.  Writes traj (ending
 * at rest with the forward policy's s_ddot) and the switches; returns CC_OK,
 * after which the caller goes forward to the goal (forward_to_goal is not
 * called from here, so that its deep chain does not stack on this frame),
 * or why it failed (CC_STUCK where braking is not admissible at tb or the
 * curve came to rest before it; CC_MAX_STEPS also when traj is too short). */
static int retreat_try(plan *P, const cc_knot *A, int nA, cc_real tb)
{
    ictx *c = P->c;
    const cc_config *cfg = c->cfg;
    int nb = 0, why, st, i, j = 0, lo = 0, hi = nA - 1;
    cc_real bfs, bfsd, a;
    cc_knot L;
    /* j: the last knot with t <= tb (binary search; times never decrease) */
    while (lo < hi) {
        int m = lo + (hi - lo + 1) / 2;
        if (A[m].t <= tb) lo = m; else hi = m - 1;
    }
    j = lo;
    if (j + 4 > P->cap) return CC_MAX_STEPS;
    P->res->retreat_candidates++;
    for (i = 0; i <= j; ++i) P->traj[i] = A[i];
    P->n = j + 1;
    P->res->n_switch = 0;
    if (tb > A[j].t) {
        st = segment(c, 1, CC_POLICY_MIN, CC_R(0.0), tb, 1, P->traj + j, P->cap - j, &nb, &why, &bfs, &bfsd);
        if (st != CC_OK) return st;
        if (why != 0) return CC_STUCK;      /* at rest before tb */
        P->n = j + nb;
    }
    L = P->traj[P->n - 1];
    if (!(L.sd < CC_R(0.0))) return CC_STUCK;
    st = policy_eval(c, CC_POLICY_MAX, CC_R(0.0), L.s, L.sd, &a);
    if (st != CC_OK) return st;
    if (!(a > CC_R(0.0))) return CC_STUCK;  /* braking is not admissible here */
    if (P->n + 3 > P->cap) return CC_MAX_STEPS;
    P->traj[P->n++] = L;                    /* the brake knot (sdd set below) */
    add_switch(P, L.t, L.s, L.sd, CC_SW_RETREAT_BRAKE);
    st = segment(c, 1, CC_POLICY_MAX, CC_R(0.0), CC_R(0.0), 1, P->traj + (P->n - 1), P->cap - (P->n - 1), &nb, &why, &bfs, &bfsd);
    if (st != CC_OK || why != 1) return (st != CC_OK) ? st : CC_STUCK;
    P->n += nb - 1;
    /* at rest: continue with the forward policy */
    if (P->n >= P->cap) return CC_MAX_STEPS;
    P->traj[P->n] = P->traj[P->n - 1];
    P->traj[P->n].sd = CC_R(0.0);
    st = policy_eval(c, cfg->policy, cfg->sdd_fixed, P->traj[P->n].s, CC_R(0.0), &P->traj[P->n].sdd);
    if (st != CC_OK || !(P->traj[P->n].sdd > CC_R(0.0))) return (st != CC_OK) ? st : CC_STUCK;
    P->n++;
    add_switch(P, P->traj[P->n - 1].t, P->traj[P->n - 1].s, CC_R(0.0), CC_SW_REST);
    return CC_OK;
}

#define CC_BIG CC_R(1e30)   /* the duration of a retreat that fails */

/* The whole retreat plan braking at tb: its status, *T its duration (CC_BIG
 * when it fails). */
static int retreat_plan(plan *P, const cc_knot *A, int nA, cc_real tb, cc_real *T)
{
    int st = retreat_try(P, A, nA, tb);
    if (st == CC_OK) st = forward_to_goal(P);
    *T = (st == CC_OK) ? P->traj[P->n - 1].t : CC_BIG;
    return st;
}

/* The fastest retreat: move backward from traj[0] (at rest) with the least
 * s_ddot, brake to rest at some time tb, then go forward to the goal.
 *
 * Why this family and this search (docs/integrator.md): between the
 * reversals of an optimal plan s'' is extremal (bang-bang in the phase
 * plane), so a plan with one reversal is fixed by its brake time tb, and
 * its duration T(tb) is a function of one variable.  It is sampled at every
 * retreat_stride-th braking state of the backward curve (a probe costs one
 * plan; probes stop where tb alone exceeds the best duration found, since
 * no later brake can beat it), and the best probe, between its neighbouring
 * probes, is refined by golden-section search over tb in continuous time
 * down to retreat_tol.  Where no probe works, the candidates between them
 * are tried in order (the working brake times may form a run shorter than a
 * stride) and the first that works is refined the same way.
 *
 * T_best in: the direct plan's duration (CC_BIG when it failed).  Returns
 * CC_OK with traj holding the best retreat when one beats T_best;
 * CC_NO_RETREAT when none works, or (with T_best < CC_BIG) when none beats
 * the direct plan, which the caller then rebuilds. */
static int plan_retreat(plan *P, cc_knot *A, int acap, cc_real T_best)
{
    ictx *c = P->c;
    int nA = 0, why, st, k, kend, last = CC_NO_RETREAT, end_st;
    int kb = -1, kb_prev = -1, kb_next = -1, prev = -1, after = 0, it, last_is_best = 0;
    int stride = c->cfg->retreat_stride;
    cc_real fs, fsd, T, Ta = CC_BIG, Tb = CC_BIG, Tprev = CC_BIG;
    cc_real a, b, x, fx, fa, fb;
    cc_knot start = P->traj[0];
    A[0] = start;
    st = segment(c, 1, CC_POLICY_MIN, CC_R(0.0), CC_R(0.0), 1, A, acap, &nA, &why, &fs, &fsd);
    end_st = st;                      /* what closed the backward curve */
    if (nA < 2) {
        set_fail(P->res, CC_NO_RETREAT, CC_PH_RETREAT, fs, fsd, c);
        P->res->cb_status = end_st;
        return CC_NO_RETREAT;
    }
    for (kend = 1; kend < nA && A[kend].sd < CC_R(0.0); ++kend) { }
    if (kend > P->cap - 4) kend = P->cap - 4;   /* later brakes do not fit in traj */
    /* at most retreat_probes probes: the cost stays O(1/dt) */
    if (c->cfg->retreat_probes > 0 && kend / stride > c->cfg->retreat_probes)
        stride = (kend + c->cfg->retreat_probes - 1) / c->cfg->retreat_probes;
    /* probes: every stride-th braking state */
    for (k = retreat_next(c, A, nA, 1, kend); k >= 0;
         k = retreat_next(c, A, nA, kend - k > stride ? k + stride : kend, kend)) {
        if (A[k].t >= T_best) break;           /* no later brake is faster */
        P->t_limit = T_best;                   /* nor a plan slower than the best */
        st = retreat_plan(P, A, nA, A[k].t, &T);
        if (st != CC_OK) last = st;
        if (T < T_best) {
            T_best = T; kb = k; kb_prev = prev; Ta = Tprev; after = 1; last_is_best = 1;
        } else {
            if (after) { kb_next = k; Tb = T; }
            after = 0; last_is_best = 0;
        }
        prev = k; Tprev = T;
    }
    if (kb < 0 && stride > 1 && !(T_best < CC_BIG)) {
        /* no probe worked: the candidates not probed, in order; the first
         * that works is bracketed by its neighbouring candidates */
        int p = retreat_next(c, A, nA, 1, kend), kp = -1;
        for (k = p; k >= 0; k = retreat_next(c, A, nA, k + 1, kend)) {
            if (A[k].t >= T_best) break;
            if (k == p) { p = retreat_next(c, A, nA, kend - p > stride ? p + stride : kend, kend); kp = k; continue; }
            P->t_limit = T_best;
            st = retreat_plan(P, A, nA, A[k].t, &T);
            if (st == CC_OK) {
                T_best = T; kb = k; kb_prev = kp; kb_next = retreat_next(c, A, nA, k + 1, kend);
                last_is_best = 1;
                break;
            }
            last = st; kp = k;
        }
    }
    P->res->retreat_last = last;
    if (kb < 0) {
        P->res->n_switch = 0;
        if (T_best < CC_BIG) return CC_NO_RETREAT;   /* the direct plan is faster */
        /* fail state: where the backward curve ended; cb_status: what closed
         * it (CC_INFEASIBLE: max-velocity curve of the backward motion,
         * CC_DOMAIN, CC_MAX_STEPS); retreat_candidates: plans tried. */
        set_fail(P->res, CC_NO_RETREAT, CC_PH_RETREAT, fs, fsd, c);
        P->res->cb_status = end_st;
        return CC_NO_RETREAT;
    }
    /* golden-section search for the least T(tb) on [a, b] around x, the best
     * probe; a failing plan counts as CC_BIG */
    P->t_limit = CC_BIG;                       /* the bracket needs true durations */
    a = (kb_prev >= 0) ? A[kb_prev].t : A[kb > 1 ? kb - 1 : 0].t;
    b = (kb_next >= 0) ? A[kb_next].t : A[kend - 1].t;
    fa = Ta; fb = Tb;
    x = A[kb].t; fx = T_best;
    for (it = 0; it < 200 && b - a > c->cfg->retreat_tol; ++it) {
        cc_real u = (x - a > b - x) ? x - CC_R(0.3819660112501051) * (x - a)
                                    : x + CC_R(0.3819660112501051) * (b - x);
        if (!(u > a && u < b) || u == x) break;   /* the bracket is at rounding level */
        st = retreat_plan(P, A, nA, u, &T);
        if (st != CC_OK) last = st;
        if (T < fx) {
            if (u < x) { b = x; fb = fx; } else { a = x; fa = fx; }
            x = u; fx = T; last_is_best = 1;
        } else {
            if (u < x) { a = u; fa = T; } else { b = u; fb = T; }
            last_is_best = 0;
        }
    }
    P->res->retreat_t_lo = a;
    P->res->retreat_t_hi = b;
    if (fa < CC_BIG && fb < CC_BIG) {
        /* convex T: T >= fx - |secant slope from a| (b - x) on [x, b] and
         * T >= fx - (secant slope to b) (x - a) on [a, x] */
        cc_real g1 = (x > a) ? (fa - fx) / (x - a) * (b - x) : CC_R(0.0);
        cc_real g2 = (b > x) ? (fb - fx) / (b - x) * (x - a) : CC_R(0.0);
        P->res->opt_gap = (g1 > g2) ? g1 : g2;
    } else {
        P->res->opt_gap = -CC_R(1.0);
    }
    P->res->retreat_last = last;
    if (last_is_best) return CC_OK;
    /* traj holds the last plan tried: rebuild the chosen one */
    st = retreat_plan(P, A, nA, x, &T);
    if (st == CC_OK) return CC_OK;
    P->res->n_switch = 0;
    set_fail(P->res, CC_NO_RETREAT, CC_PH_RETREAT, fs, fsd, c);
    P->res->cb_status = end_st;
    P->res->retreat_last = st;
    return CC_NO_RETREAT;
}

int cc_plan(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
            cc_real s_start, cc_real sd_start, cc_real s_goal, cc_real sd_goal,
            cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
            cc_result *res)
{
    ictx c;
    plan P;
    int st, nB = 0, why;
    cc_real fs, fsd, a;
    if (cfg == NULL || bf == NULL || traj == NULL || work == NULL || res == NULL) return CC_BAD_ARG;
    res_init(res);
    st = check_cfg(cfg);
    if (st == CC_OK && (!finite2(s_start, sd_start) || !finite2(s_goal, sd_goal))) st = CC_NONFINITE;
    if (st == CC_OK && (traj_cap < 8 || work_cap < 8)) st = CC_BAD_ARG;
    if (st == CC_OK && (s_start < cfg->s_min || s_start > cfg->s_max ||
                        s_goal < cfg->s_min || s_goal > cfg->s_max)) st = CC_DOMAIN;
    if (st == CC_OK && (!(s_goal > s_start) || sd_start < CC_R(0.0) || sd_goal < CC_R(0.0))) st = CC_BAD_ARG;
    if (st != CC_OK) { res->status = st; res->fail_s = s_start; res->fail_sd = sd_start; return st; }
    c.cfg = cfg; c.bf = bf; c.ctx = ctx; c.last_cb = 0; c.junk = 0;
    c.junk_s = s_start; c.junk_sd = sd_start;

    /* 1. goal curve: backward in time with the least s_ddot */
    work[0].t = CC_R(0.0); work[0].s = s_goal; work[0].sd = sd_goal; work[0].sdd = CC_R(0.0);
    st = segment(&c, -1, CC_POLICY_MIN, CC_R(0.0), CC_R(0.0), 1, work, work_cap / 2, &nB, &why, &fs, &fsd);
    if (c.junk) return junk_fail(res, &c);
    if (nB < 2 || (st != CC_OK && st != CC_INFEASIBLE && st != CC_DOMAIN && st != CC_MAX_STEPS)) {
        if (st == CC_OK) st = CC_STUCK;
        set_fail(res, st, CC_PH_GOAL, fs, fsd, &c);
        return st;
    }
    if (!(work[1].sd > CC_R(0.0))) {
        /* the least s_ddot at the goal is >= 0: it cannot be reached from
         * below (s < s_goal) with s_dot >= 0 */
        set_fail(res, CC_INFEASIBLE, CC_PH_GOAL, s_goal, sd_goal, &c);
        return CC_INFEASIBLE;
    }
    P.c = &c; P.traj = traj; P.cap = traj_cap; P.n = 0;
    P.B = work; P.nB = nB;
    P.scratch = work + nB; P.scap = work_cap - nB;
    P.s_goal = s_goal; P.sd_goal = sd_goal; P.res = res; P.t_limit = CC_BIG;
    P.B_rest = (st == CC_OK && why == 1);

    /* 2. direct forward attempt */
    traj[0].t = CC_R(0.0); traj[0].s = s_start; traj[0].sd = sd_start; traj[0].sdd = CC_R(0.0);
    st = policy_eval(&c, cfg->policy, cfg->sdd_fixed, s_start, sd_start, &a);
    if (st == CC_OK && (sd_start > CC_R(0.0) || a > CC_R(0.0))) {
        traj[0].sdd = a;
        P.n = 1;
        st = forward_to_goal(&P);
    } else if (st == CC_OK) {
        st = CC_STUCK;
        set_fail(res, st, CC_PH_FORWARD, s_start, sd_start, &c);
    } else {
        set_fail(res, st, CC_PH_FORWARD, s_start, sd_start, &c);
    }
    res->direct_status = st;

    /* 3. retreat search: move backward, brake to rest, then go forward;
     * with CC_RETREAT_ALWAYS also when the direct plan works (the faster
     * one is returned) */
    if (cfg->allow_retreat != CC_RETREAT_NEVER && sd_start == CC_R(0.0) &&
        (st == CC_STUCK || st == CC_INFEASIBLE || st == CC_NO_SWITCH ||
         (st == CC_OK && cfg->allow_retreat == CC_RETREAT_ALWAYS))) {
        int half = (work_cap - nB) / 2;
        int st2, direct_ok = (st == CC_OK);
        cc_real T_direct = direct_ok ? traj[P.n - 1].t : CC_BIG;
        P.scratch = work + nB + half; P.scap = work_cap - nB - half;
        P.n = 1;
        res->n_switch = 0;
        st2 = plan_retreat(&P, work + nB, half, T_direct);
        if (st2 == CC_OK) { st = CC_OK; res->status = CC_OK; res->phase = CC_PH_NONE; }
        else if (direct_ok) {
            /* no retreat is faster: rebuild the direct plan (the search
             * overwrote traj and the scratch half of work) */
            P.scratch = work + nB; P.scap = work_cap - nB;
            P.n = 1; res->n_switch = 0; P.t_limit = CC_BIG;
            res->retreat_t_lo = CC_R(0.0); res->retreat_t_hi = CC_R(0.0); res->opt_gap = CC_R(0.0);
            traj[0].t = CC_R(0.0); traj[0].s = s_start; traj[0].sd = sd_start; traj[0].sdd = a;
            st = forward_to_goal(&P);
        }
        else st = st2;
    }
    if (c.junk) {   /* malformed data somewhere: never a result built on it */
        res->n_knots = 0;
        return junk_fail(res, &c);
    }
    if (st != CC_OK) { res->status = st; res->n_knots = 0; return st; }
    res->status = CC_OK;
    res->phase = CC_PH_NONE;
    res->n_knots = P.n;
    res->duration = traj[P.n - 1].t;
    return CC_OK;
}

int cc_eval(const cc_knot *traj, int n, cc_real t, cc_knot *out)
{
    int lo = 0;
    cc_real h, x, s, sd, sdd, tt;
    if (traj == NULL || out == NULL || n < 1) return CC_BAD_ARG;
    if (!isfinite(t)) return CC_NONFINITE;
    if (t < traj[0].t || t > traj[n - 1].t) return CC_DOMAIN;
    if (n == 1) { *out = traj[0]; return CC_OK; }
    /* largest j <= n-2 with traj[j].t <= t */
    {
        int a = 0, b = n - 2;
        while (a < b) {
            int mid = a + (b - a + 1) / 2;
            if (traj[mid].t <= t) a = mid; else b = mid - 1;
        }
        lo = a;
    }
    while (lo > 0 && !(traj[lo + 1].t > traj[lo].t)) lo--;
    h = traj[lo + 1].t - traj[lo].t;
    if (!(h > CC_R(0.0))) { *out = traj[lo]; return CC_OK; }
    x = (t - traj[lo].t) / h;
    if (x < CC_R(0.0)) x = CC_R(0.0);
    if (x > CC_R(1.0)) x = CC_R(1.0);
    interp(&traj[lo], &traj[lo + 1], 1, x, &s, &sd, &sdd, &tt);
    /* where s_dot keeps its sign over the interval, s is monotone on it: keep
     * s between the knots' values (the cubic's rounding can step one unit in
     * the last place past the end, e.g. past s_goal = s_max in float) */
    if ((traj[lo].sd >= CC_R(0.0) && traj[lo + 1].sd >= CC_R(0.0)) ||
        (traj[lo].sd <= CC_R(0.0) && traj[lo + 1].sd <= CC_R(0.0))) {
        cc_real slo = traj[lo].s < traj[lo + 1].s ? traj[lo].s : traj[lo + 1].s;
        cc_real shi = traj[lo].s < traj[lo + 1].s ? traj[lo + 1].s : traj[lo].s;
        if (s < slo) s = slo;
        if (s > shi) s = shi;
    }
    out->t = t; out->s = s; out->sd = sd; out->sdd = sdd;
    return finite2(s, sd) && isfinite(sdd) ? CC_OK : CC_NONFINITE;
}

int cc_resample(const cc_knot *traj, int n, cc_real period,
                cc_controls_fn cf, const void *cctx, int nq_r,
                cc_knot *samples, cc_real *qr, cc_real *dqr, cc_real *ddqr,
                int cap, int *n_samples)
{
    cc_real T;
    int k, st, ns;
    if (traj == NULL || samples == NULL || n_samples == NULL || n < 1 || cap < 1) return CC_BAD_ARG;
    *n_samples = 0;
    if (!isfinite(period)) return CC_NONFINITE;
    if (!(period > CC_R(0.0))) return CC_BAD_ARG;
    if (cf != NULL && (qr == NULL || dqr == NULL || ddqr == NULL || nq_r < 1)) return CC_BAD_ARG;
    T = traj[n - 1].t - traj[0].t;
    if (!isfinite(T) || T < CC_R(0.0)) return CC_NONFINITE;
    if (T / period > CC_R(1e9)) return CC_MAX_STEPS;
    ns = (int)CC_FLOOR(T / period + CC_R(16.0) * CC_EPS * (CC_R(1.0) + T / period)) + 1;
    if ((cc_real)(ns - 1) * period < T - CC_R(4096.0) * CC_EPS * (CC_R(1.0) + T)) ns++;
    if (ns > cap) return CC_MAX_STEPS;
    for (k = 0; k < ns; ++k) {
        cc_real t = traj[0].t + (cc_real)k * period;
        if (k == ns - 1 || t > traj[n - 1].t) t = traj[n - 1].t; /* end point */
        st = cc_eval(traj, n, t, &samples[k]);
        if (st != CC_OK) return st;
        if (cf != NULL) {
            size_t off = (size_t)k * (size_t)nq_r;
            int j;
            st = cf(cctx, samples[k].s, samples[k].sd, samples[k].sdd, qr + off, dqr + off, ddqr + off);
            if (st != 0) return (st >= 1 && st <= 7) ? st : CC_CB_ERROR;
            for (j = 0; j < nq_r; ++j)   /* OK with a non-finite command: malformed */
                if (!finite2(qr[off + (size_t)j], dqr[off + (size_t)j]) || !isfinite(ddqr[off + (size_t)j]))
                    return CC_CB_ERROR;
        }
    }
    *n_samples = ns;
    return CC_OK;
}

const char *cc_status_str(int status)
{
    switch (status) {
    case CC_OK: return "ok";
    case CC_INFEASIBLE: return "infeasible (admissible set empty)";
    case CC_DOMAIN: return "outside the path's domain";
    case CC_NONFINITE: return "non-finite input or intermediate";
    case CC_SINGULAR: return "singular configuration (callback)";
    case CC_BAD_PARAM: return "bad parameter (callback)";
    case CC_BAD_ARG: return "bad argument";
    case CC_CONTACT: return "contact constraint violated (callback)";
    case CC_MAX_STEPS: return "step budget or buffer exhausted";
    case CC_STUCK: return "came to rest short of the goal";
    case CC_NO_SWITCH: return "no switch point on the max-velocity curve";
    case CC_CB_ERROR: return "callback returned malformed data";
    case CC_NO_RETREAT: return "no backward start reaches the goal";
    default: return "unknown status";
    }
}
