/*
 * cc_phase_step.c - stepping and event location of the phase-plane
 * integrator: the admissible set and the policy, RK4 steps, jumps of the
 * bounds, landing at rest, one curve (cc_integrate), Hermite dense output.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_int.h"

/* CC_NO_PLANNER (runtime/cc_profile.h, docs/embedded.md "Firmware profiles"):
 * only the Hermite interpolation cc_eval uses (ccp_interp) is built */
#if !CC_NO_PLANNER
void ccp_ctx_init(ccp_ctx *c, const cc_config *cfg, cc_bounds_fn bf, const void *ctx, cc_real s, cc_real sd, int *calls)
{
    c->cfg = cfg; c->bf = bf; c->ctx = ctx; c->last_cb = 0; c->junk = 0;
    c->junk_s = s; c->junk_sd = sd; c->calls = calls;
}

void ccp_curve_init(ccp_curve *cv, ccp_ctx *c, int dir, int policy, cc_real fx)
{
    cv->c = c; cv->dir = dir; cv->policy = policy; cv->fx = fx;
    cv->stop_at_rest = 1; cv->tcomp = CC_R(0.0);
    cv->kslope = CC_R(0.0); cv->kt = CC_R(0.0); cv->kok = 0;
}

/* The callback returned malformed data at (s, sd): remember the first. */
static int mark_junk(ccp_ctx *c, cc_real s, cc_real sd)
{
    if (!c->junk) { c->junk = 1; c->junk_s = s; c->junk_sd = sd; }
    return CC_CB_ERROR;
}

/* The callback's intervals are well formed: 1..3, finite, sorted, disjoint. */
static int set_ok(cc_real iv[][2], int n)
{
    int i;
    if (n < 1 || n > CC_MAX_INTERVALS) return 0;
    for (i = 0; i < n; ++i) {
        if (!ccp_finite2(iv[i][0], iv[i][1]) || iv[i][0] > iv[i][1] ||
            (i > 0 && iv[i - 1][1] > iv[i][0]))
            return 0;
    }
    return 1;
}

/* The planner's set: every interval [lo, hi] shrunk to [lo + m, hi - m]
 * with m = sdd_margin + sdd_margin_frac (hi - lo) (cc_config); one with
 * lo + m > hi - m (narrower than 2 m) is dropped.  Returns how many are
 * kept (0: empty).  The width is taken as frac hi - frac lo, which cannot
 * overflow for finite ends (frac < 0.5); an m that overflows drops the
 * interval (lo + m = inf > hi - m = -inf).  Shrinking keeps the intervals
 * sorted and disjoint. */
static int shrink_set(const cc_config *cfg, cc_real iv[][2], int n)
{
    int i, k = 0;
    cc_real f = cfg->sdd_margin_frac, m, lo, hi;
    for (i = 0; i < n; ++i) {
        m = cfg->sdd_margin + (f * iv[i][1] - f * iv[i][0]);
        lo = iv[i][0] + m;
        hi = iv[i][1] - m;
        if (!(lo <= hi)) continue;
        iv[k][0] = lo;
        iv[k][1] = hi;
        ++k;
    }
    return k;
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
int ccp_eval_side(ccp_ctx *c, int policy, cc_real sdd_fixed, cc_real s, cc_real sd, int side, cc_real *sdd)
{
    cc_real iv[CC_MAX_INTERVALS][2];
    int n = 0, st, i;
    if (!ccp_finite2(s, sd)) return CC_NONFINITE;
    if (s < c->cfg->s_min || s > c->cfg->s_max) return CC_DOMAIN;
    if (sd == CC_R(0.0) && side != 0) sd = (cc_real)side * c->cfg->rest_eps;
    if (c->cfg->max_calls > 0 && *c->calls >= c->cfg->max_calls) {
        /* the budget: the search ends as on junk (never a result built on
         * a state the bounds were not asked about), reported CC_BUDGET */
        if (!c->junk) { c->junk = 2; c->junk_s = s; c->junk_sd = sd; }
        return CC_CB_ERROR;
    }
    if (*c->calls < INT_MAX) ++*c->calls;
    st = c->bf(c->ctx, s, sd, iv, &n);
    if (st != 0) {
        c->last_cb = st;
        if (st >= CC_INFEASIBLE && st <= CC_CONTACT) return st;
        return mark_junk(c, s, sd);
    }
    if (!set_ok(iv, n)) return mark_junk(c, s, sd);
    /* a safety margin (zero margins: the callback's set as it is, bitwise) */
    if (c->cfg->sdd_margin != CC_R(0.0) || c->cfg->sdd_margin_frac != CC_R(0.0)) {
        n = shrink_set(c->cfg, iv, n);
        if (n == 0) { c->last_cb = CC_INFEASIBLE; return CC_INFEASIBLE; }
    }
    switch (policy) {
    case CC_POLICY_MAX: *sdd = iv[n - 1][1]; return CC_OK;
    case CC_POLICY_MIN: *sdd = iv[0][0]; return CC_OK;
    case CC_POLICY_FIXED: {
        cc_real tol = CCP_FIXED_ULPS * CC_EPS * (CC_R(1.0) + CC_FABS(sdd_fixed));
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
int ccp_eval(ccp_ctx *c, int policy, cc_real sdd_fixed, cc_real s, cc_real sd, cc_real *sdd)
{
    return ccp_eval_side(c, policy, sdd_fixed, s, sd, 1, sdd);
}

/* Side of the motion of a curve at knot (sd, sdd) integrated in time
 * direction dir: the sign of s_dot, or at rest the side it leaves to. */
int ccp_motion_side(int dir, cc_real sd, cc_real sdd)
{
    int sg = ccp_sgn(sd);
    if (sg != 0) return sg;
    sg = dir * ccp_sgn(sdd);
    return sg != 0 ? sg : 1;
}

/* Policy value at a rest point (s, 0) from which curve cv leaves: the
 * preferred side is the one the policy pushes to (MAX forward in time and
 * MIN backward in time leave to s_dot > 0); if the value there does not
 * leave to that side, the other side is tried. */
static int rest_depart(const ccp_curve *cv, cc_real s, cc_real *sdd)
{
    int pref, st, st2, dir = cv->dir;
    cc_real a = CC_R(0.0), b = CC_R(0.0), fx = cv->fx;
    if (cv->policy == CC_POLICY_MAX) pref = dir;
    else if (cv->policy == CC_POLICY_MIN) pref = -dir;
    else pref = (dir * ccp_sgn(fx) != 0) ? dir * ccp_sgn(fx) : 1;
    st = ccp_eval_side(cv->c, cv->policy, fx, s, CC_R(0.0), pref, &a);
    if (st == CC_OK && dir * ccp_sgn(a) == pref) { *sdd = a; return CC_OK; }
    st2 = ccp_eval_side(cv->c, cv->policy, fx, s, CC_R(0.0), -pref, &b);
    if (st2 == CC_OK && dir * ccp_sgn(b) == -pref) { *sdd = b; return CC_OK; }
    if (st == CC_OK) { *sdd = a; return CC_OK; }
    return st;
}

/* a trial end of a step: its length, state and policy value */
typedef struct { cc_real h, s, sd, a; } trial;

/* rk4_step's answer when the step is fine but the value at its end is not
 * (the end outside the set or the domain, or a failed call there) */
#define CCP_NO_END (-3)

/* One classical RK4 step of  s' = dir*sd,  sd' = dir*a(s, sd)  of length
 * h from k0 (k0->sdd: the policy value there), its end in m->s, m->sd.
 * When an inner stage is outside the admissible set or the domain, falls
 * back to an explicit Euler step (first order locally; documented).
 * Returns CC_OK or a hard error.  With end, also the policy value at the
 * end on the side of its motion, m->a (CCP_NO_END where that fails): the
 * fourth stage's value when the end, moving, is that stage's state to the
 * bit (the same call: where s_ddot is constant along the step RK4's end is
 * that stage's state, in float about every other step of a curve braking or
 * sliding with a constant s_ddot), else one bounds call. */
static int rk4_step(const ccp_curve *cv, const cc_knot *k0, cc_real h, trial *m, cc_real *a_mid, int end)
{
    ccp_ctx *c = cv->c;
    int policy = cv->policy;
    cc_real fx = cv->fx, s = k0->s, sd = k0->sd, d = (cc_real)cv->dir;
    cc_real k1s = d * sd, k1v = d * k0->sdd, k2s, k2v, k3s, k3v, k4s, k4v, a;
    int st, same = 0, side = ccp_motion_side(cv->dir, sd, k0->sdd);
    st = ccp_eval_side(c, policy, fx, s + CC_R(0.5) * h * k1s, sd + CC_R(0.5) * h * k1v, side, &a);
    if (st != CC_OK) goto fallback;
    k2s = d * (sd + CC_R(0.5) * h * k1v); k2v = d * a;
    st = ccp_eval_side(c, policy, fx, s + CC_R(0.5) * h * k2s, sd + CC_R(0.5) * h * k2v, side, &a);
    if (st != CC_OK) goto fallback;
    k3s = d * (sd + CC_R(0.5) * h * k2v); k3v = d * a;
    if (a_mid != NULL) *a_mid = a;   /* the policy near the step's middle */
    m->s = s + h * k3s; m->sd = sd + h * k3v;   /* the fourth stage's state */
    st = ccp_eval_side(c, policy, fx, m->s, m->sd, side, &a);
    if (st != CC_OK) goto fallback;
    k4s = d * m->sd; k4v = d * a;
    k1s = s + h / CC_R(6.0) * (k1s + CC_R(2.0) * k2s + CC_R(2.0) * k3s + k4s);
    k1v = sd + h / CC_R(6.0) * (k1v + CC_R(2.0) * k2v + CC_R(2.0) * k3v + k4v);
    same = k1s == m->s && k1v == m->sd && k1v != CC_R(0.0);
    m->s = k1s; m->sd = k1v;
    goto done;
fallback:
    if (st != CC_INFEASIBLE && st != CC_DOMAIN) return st;
    m->s = s + h * k1s;
    m->sd = sd + h * k1v;
done:
    if (!ccp_finite2(m->s, m->sd)) return CC_NONFINITE;
    if (!end) return CC_OK;
    if (same) { m->a = a; return CC_OK; }
    return ccp_eval_side(c, policy, fx, m->s, m->sd, ccp_motion_side(cv->dir, m->sd, k0->sdd), &m->a) == CC_OK
               ? CC_OK : CCP_NO_END;
}

/* Trend of the policy value along a curve (d s_ddot / dt) from the knot
 * before kn[i], or 0 at the start of a curve.  Right after a knot pair (a
 * jump or a switch: knots at kn[i]'s time) it is the trend up to the pair's
 * first knot, the left limit: the slope through the jump itself (jump / cut
 * step) would raise the next step's jump threshold above a second jump
 * within dt of the first, which was then integrated through. */
cc_real ccp_trend(const cc_knot *kn, int i, int first)
{
    int j = i - 1, e = i;
    cc_real h;
    /* skip the knots at kn[i]'s time; e: the earliest of them */
    while (j >= first && !(kn[i].t > kn[j].t)) e = j--;
    if (j < first) return CC_R(0.0);
    h = kn[e].t - kn[j].t;
    return (kn[e].sdd - kn[j].sdd) / h;
}

/* ------------------------------------------------------------------------ */
/* jumps of the bounds inside a step                                        */
/* ------------------------------------------------------------------------ */
/* Discontinuity of the bounds inside a step (e.g. where a constraint row's
 * s_ddot coefficient changes sign, theta_crit in the paper's scene).  RK4
 * across a jump is first order, and the error is amplified along unstable
 * extremals.  A jump is declared when the policy value at the step's end
 * departs from the linear trend by more than CCP_JUMP_GAP times the trend's
 * own change over the step (plus CCP_JUMP_ABS); for a smooth policy that gap
 * is O(h^2).  The step is then cut at the jump (bisection on the step
 * length, each trial a full RK4 step from k0) and crosses it with an Euler
 * step of the bisection's final width, at least jump_wmin.  The step ends
 * there, off the time grid. */


/* what a jump's search knows: the curve, the step's start, the trend, and
 * the departure at the full step's end */
typedef struct { const ccp_curve *cv; const cc_knot *k0; cc_real slope, big; } jump;

/* Least width of the Euler step that crosses a jump: 1e-7 of the step, and
 * enough to move the state off its start by many units in the last place.
 * In double the first term decides; in float (CC_SINGLE) a crossing of
 * 1e-7 h leaves s, s_dot and t unchanged, the next step finds the same jump
 * at the same state, and the curve stalls there. */
static cc_real jump_wmin(const cc_knot *k0, cc_real h)
{
    cc_real u = CCP_JUMP_ULPS * CC_EPS, w = CCP_JUMP_WREL * h, ws, wv, wt;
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

/* the policy value a at step length h departs from the trend: past the jump */
static int past(const jump *J, cc_real h, cc_real a)
{
    return CC_FABS(a - (J->k0->sdd + J->slope * h)) > CCP_JUMP_PAST * J->big;
}

/* the policy value at state (s, sd) of the curve (its side of motion) */
static int value_at(const jump *J, cc_real s, cc_real sd, cc_real *a)
{
    const ccp_curve *cv = J->cv;
    return ccp_eval_side(cv->c, cv->policy, cv->fx, s, sd, ccp_motion_side(cv->dir, sd, J->k0->sdd), a);
}

/* Bisection of the step length between near (before the jump) and far
 * (past it, or failing to evaluate: far_ok = 0).  good: the nearest far end
 * that evaluated past the jump. */
static void jump_bisect(const jump *J, cc_real wmin, trial *near, trial *far, int *far_ok, trial *good)
{
    int it, st;
    for (it = 0; it < CCP_JUMP_ITERS && far->h - near->h > CC_R(0.5) * wmin; ++it) {
        trial m;
        m.h = CC_R(0.5) * (near->h + far->h);
        m.a = CC_R(0.0);
        st = rk4_step(J->cv, J->k0, m.h, &m, NULL, 1);
        if (st != CC_OK) { far->h = m.h; *far_ok = 0; continue; }
        if (past(J, m.h, m.a)) { *far = m; *far_ok = 1; *good = m; }
        else *near = m;
    }
}

/* Cross the jump from near with an Euler step of at least wmin: a bound
 * computed as a ratio whose denominator changes sign can pass through a
 * numerical layer (~1e-12 wide in s in the paper's scene) on the far side of
 * the jump; the knot after the jump must lie beyond it.  The Euler crossing
 * costs at most w * |jump| in s_dot (~2e-9 at dt = 1 ms).  Then the Euler
 * end must be past the jump (the bisection's own test): where |s_ddot| >>
 * |s_dot| the crossing can move s_dot and leave s on the near side of a jump
 * in s.  Then the step ends at the nearest far end that evaluated past the
 * jump (good): its s from the RK4 trial (whose stages before the last are
 * before the jump); its s_dot by Euler from the near end when that far end is
 * within the crossing width (the RK4 trial's s_dot is first order across the
 * jump), unless that s_dot is again before the jump (a jump in s_dot), then
 * the RK4 trial's. */
static void jump_cross(const jump *J, const trial *near, const trial *far, const trial *good,
                       cc_real wmin, trial *end)
{
    cc_real w = far->h - near->h, d = (cc_real)J->cv->dir, ae, sdx;
    int st;
    if (w < wmin) w = wmin;
    if (near->h + w > end->h) w = end->h - near->h;
    end->s = near->s + w * d * near->sd;
    end->sd = near->sd + w * d * near->a;
    end->h = near->h + w;
    st = value_at(J, end->s, end->sd, &ae);
    if (st == CC_OK && !past(J, end->h, ae)) {
        end->s = good->s; end->sd = good->sd; end->h = good->h;
        if (good->h - near->h <= wmin) {
            sdx = near->sd + (good->h - near->h) * d * near->a;
            st = value_at(J, good->s, sdx, &ae);
            if (st == CC_OK && past(J, good->h, ae)) end->sd = sdx;
        }
    }
}

/* The value a at step length h departs from the trend by more than a
 * smooth policy can (CCP_JUMP_GAP, CCP_JUMP_ABS): *dep receives the
 * departure. */
static int departs(const jump *J, cc_real h, cc_real a, cc_real *dep)
{
    const cc_knot *k0 = J->k0;
    *dep = CC_FABS(a - (k0->sdd + J->slope * h));
    return *dep > CCP_JUMP_GAP * CC_FABS(J->slope * h) + CCP_JUMP_ABS * (CC_R(1.0) + CC_FABS(k0->sdd));
}

/* Jumps that cancel within the step (a window of the bounds narrower than
 * a step: up and back down) leave the end on the trend.  The RK4 stage
 * nearest the step's middle (the third, at h / 2) sees such a window when
 * the window holds that stage: if its value departs from the chord between
 * the step's ends by more than CCP_JUMP_GAP times the change along the
 * trend and along the chord (smooth: O(h^2); no trend is needed, so the
 * first step of a curve is not a false alarm), the half step (an RK4 trial
 * of length h / 2) becomes the far end of the search, *far, if it departs
 * from the trend.  Returns 1 then (J->big set).  A window that holds no
 * stage goes unseen. */
static int mid_departs(jump *J, cc_real a_mid, trial *far)
{
    trial m;
    cc_real dep, a0 = J->k0->sdd, lim;
    lim = CCP_JUMP_GAP * (CC_FABS(J->slope * far->h) + CC_FABS(far->a - a0)) +
          CCP_JUMP_ABS * (CC_R(1.0) + CC_FABS(a0));
    if (!(CC_FABS(a_mid - CC_R(0.5) * (a0 + far->a)) > lim)) return 0;
    m.h = CC_R(0.5) * far->h;
    m.a = CC_R(0.0);
    if (rk4_step(J->cv, J->k0, m.h, &m, NULL, 1) != CC_OK || !departs(J, m.h, m.a, &dep))
        return 0;
    J->big = dep;
    *far = m;
    return 1;
}

/* After the first bisection (cut_at_jump): while the state a little before
 * the jump found (CCP_JUMP_SEP crossing widths before its near end: not the
 * numerical layer that can lie right before a jump, which in float is about
 * a crossing wide) departs from the trend, an earlier jump lies there (two
 * jumps in one step, the later one the larger departure): bisect again up
 * to that state (at most CCP_JUMP_MULTI times; one RK4 trial and one value
 * per jump found).  Its own function, so that the first bisection, on the
 * planner's deepest chain, does not run under this frame. */
static void jump_earlier(jump *J, cc_real wmin, trial *near, trial *far, int *far_ok, trial *good)
{
    int k;
    cc_real dep;
    trial m;
    for (k = 0; k < CCP_JUMP_MULTI; ++k) {
        /* only behind a jump: a bracket without a step in the value is a
         * smooth departure (cut_at_jump keeps the full step), whose probes
         * would depart too (by half, each time) */
        if (*far_ok && CC_FABS(far->a - near->a) < CCP_JUMP_SMOOTH * J->big) return;
        m.h = near->h - CCP_JUMP_SEP * wmin;
        m.a = CC_R(0.0);
        if (!(m.h > CC_R(0.0)) || rk4_step(J->cv, J->k0, m.h, &m, NULL, 1) != CC_OK || !departs(J, m.h, m.a, &dep) ||
            !(dep > CCP_JUMP_EARLIER * J->big))
            return;
        *far = m;
        *good = m;
        *far_ok = 1;
        J->big = dep;
        near->h = CC_R(0.0); near->s = J->k0->s; near->sd = J->k0->sd; near->a = J->k0->sdd;
        jump_bisect(J, wmin, near, far, far_ok, good);
    }
}

/* Cut the step k0 -> end (length end->h, state end->s, end->sd) at a jump
 * of the policy value (the first, when there are several); end->a is the
 * value at the full step's end.  Returns 1 if it cut the step (end and
 * *a_pre, the value just before the jump, set). */
static int cut_at_jump(const ccp_curve *cv, const cc_knot *k0, cc_real slope, cc_real a_mid, trial *end,
                       cc_real *a_pre)
{
    jump J;
    trial near, far, good;
    cc_real wmin;
    int far_ok = 1;
    J.cv = cv; J.k0 = k0; J.slope = slope; J.big = CC_R(0.0);
    far = *end;
    if (!departs(&J, end->h, end->a, &J.big) && !mid_departs(&J, a_mid, &far)) return 0;
    near.h = CC_R(0.0); near.s = k0->s; near.sd = k0->sd; near.a = k0->sdd;
    good = far;
    wmin = jump_wmin(k0, end->h);
    {   /* locate the first jump in the step: bisect, then look for an earlier one (jump_earlier) */
        /* a step that crosses rest (its end on the other side of s_dot = 0, where
         * a mode's set may switch) is left to the landing at rest; a departure
         * below CCP_JUMP_MULTI_MIN is not searched for a second jump */
        const int crosses = ccp_sgn(far.sd) != ccp_sgn(k0->sd);
        const int small = !(J.big > CCP_JUMP_MULTI_MIN * (CC_R(1.0) + CC_FABS(k0->sdd)));
        jump_bisect(&J, wmin, &near, &far, &far_ok, &good);
        if (!crosses && !small) jump_earlier(&J, wmin, &near, &far, &far_ok, &good);
    }
    if (!(near.h > CC_R(0.0))) return 0;   /* jump at the start: nothing to cut */
    /* no step in the value across the bracket: the departure was smooth (e.g.
     * no trend yet at the start of a curve), not a jump; keep the full step */
    if (far_ok && CC_FABS(far.a - near.a) < CCP_JUMP_SMOOTH * J.big) return 0;
    jump_cross(&J, &near, &far, &good, wmin, end);
    *a_pre = near.a;
    return 1;
}

#if CC_PHASE_KINKS
/* ------------------------------------------------------------------------ */
/* kinks of the policy inside a step                                        */
/* ------------------------------------------------------------------------ */
/* Where the active row of the greatest / least admissible s_ddot changes,
 * the policy value is continuous but its slope jumps, and RK4 over a step
 * holding the kink is second order.  A kink is declared when the step's
 * chord slope departs from the trend by more than CCP_KINK_GAP times the
 * trend's change over the step before (sprev -> slope: O(h) when smooth).
 * It is placed by bisection (a trial is past the kink when its value departs
 * from the trend line by more than a smooth policy can, again GAP times the
 * trend's change), then by the intersection of two secant lines, one either
 * side of that place at a distance of a few of its uncertainty; the step is
 * cut there (a plain RK4 step from k0, wholly before the kink). */

/* the value at step length h (a full RK4 trial from k0) */
static int kink_trial(const jump *J, cc_real h, trial *m)
{
    m->h = h;
    return rk4_step(J->cv, J->k0, h, m, NULL, 1);
}

static int cut_at_kink(const ccp_curve *cv, const cc_knot *k0, cc_real slope, cc_real sprev, trial *end)
{
    jump J;
    trial m, p[4];
    cc_real a0 = k0->sdd, h = end->h, sm, lo = CC_R(0.0), hi = end->h, a1, lim, dsl, tau, d, sl, sr, de, x1, x2, d1, d2;
    int it, k, r;
    J.cv = cv; J.k0 = k0; J.slope = slope; J.big = CC_R(0.0);
    a1 = end->a;                                 /* the value at the step's end */
    sm = CCP_KINK_GAP * CC_FABS(slope - sprev);          /* smooth: ~ a'' h */
    lim = sm + CCP_KINK_ABS * (CC_R(1.0) + CC_FABS(a0)) / h;
    de = a1 - (a0 + slope * h);
    if (CC_FABS(de / h) > lim) {
        /* bisection: past the kink when the value departs from the trend
         * line by more than lim * t (a smooth departure grows like a'' h t) */
        for (it = 0; it < CCP_KINK_ITERS; ++it) {
            cc_real t = CC_R(0.5) * (lo + hi);
            if (kink_trial(&J, t, &m) != CC_OK) return 0;
            if (CC_FABS(m.a - (a0 + slope * t)) > lim * t) hi = t; else lo = t;
        }
        if (!(h > hi) || kink_trial(&J, hi, &m) != CC_OK) return 0;
        x1 = hi; d1 = m.a - (a0 + slope * hi); x2 = h; d2 = de;
    } else {
        /* a kink near the step's end departs little there: look half a step
         * ahead (Euler from the end; the step's chord as the trend) */
        cc_real dd = (cc_real)cv->dir, sc = (a1 - a0) / h, ae;
        if (value_at(&J, end->s + CC_R(0.5) * h * dd * end->sd, end->sd + CC_R(0.5) * h * dd * a1, &ae) != CC_OK ||
            !(CC_FABS(ae - (a1 + CC_R(0.5) * h * sc)) > CC_R(0.5) * h * lim))
            return 0;
        x1 = h; d1 = de; x2 = CC_R(1.5) * h; d2 = ae - (a0 + slope * x2);
    }
    /* past the kink the departure from the trend grows linearly: its zero
     * through two places past it is the first estimate of the kink */
    if (!(CC_FABS(d2 - d1) > CC_R(0.0))) return 0;
    dsl = CC_FABS((d2 - d1) / (x2 - x1));
    tau = x1 - d1 * (x2 - x1) / (d2 - d1);
    d = CC_R(0.5) * CC_FABS(x1 - tau);
    if (!(tau > CCP_KINK_MIN * h) || !(h - tau > CCP_KINK_MIN * h) || !(dsl > lim)) return 0;
    for (r = 0; r < CCP_KINK_REFINE; ++r) {
        cc_real t2;
        if (d > CC_R(0.5) * tau) d = CC_R(0.5) * tau;
        if (d > CC_R(0.5) * (h - tau)) d = CC_R(0.5) * (h - tau);
        for (k = 0; k < 4; ++k)
            if (kink_trial(&J, tau + d * (cc_real)(k < 2 ? k - 2 : k - 1), &p[k]) != CC_OK) return 0;
        sl = (p[1].a - p[0].a) / (p[1].h - p[0].h);
        sr = (p[3].a - p[2].a) / (p[3].h - p[2].h);
        if (!(CC_FABS(sr - sl) > CC_R(0.5) * dsl)) break;
        t2 = (p[2].a - p[1].a + sl * p[1].h - sr * p[2].h) / (sl - sr);
        if (!(t2 > p[1].h && t2 < p[2].h)) break;
        d = CC_R(4.0) * CC_FABS(t2 - tau) + CCP_KINK_MIN * h;
        tau = t2;
    }
    if (kink_trial(&J, tau, &m) != CC_OK) return 0;
    *end = m;
    return 1;
}

#endif /* CC_PHASE_KINKS */

/* ------------------------------------------------------------------------ */
/* one step and one curve                                                   */
/* ------------------------------------------------------------------------ */
/* The step k0 -> (h, s1, sd1) changed the sign of s_dot: shorten it (Illinois
 * regula falsi on h) to land on s_dot = 0. */
static int land_at_rest(const ccp_curve *cv, const cc_knot *k0, trial *end)
{
    cc_real ha = CC_R(0.0), fa = k0->sd, hb = end->h, fb = end->sd, hm = end->h, sm = end->s, sdm = end->sd;
    cc_real tol = CCP_REST_ULPS * CC_EPS * (CC_R(1.0) + CC_FABS(k0->sd));
    int it, side = 0, st;
    trial tr;
    if (end->sd == CC_R(0.0)) return CC_OK;
    for (it = 0; it < CCP_REST_ITERS; ++it) {
        hm = hb - fb * (hb - ha) / (fb - fa);
        if (!(hm > ha && hm < hb)) hm = CC_R(0.5) * (ha + hb);
        st = rk4_step(cv, k0, hm, &tr, NULL, 0);
        sm = tr.s; sdm = tr.sd;
        if (st != CC_OK) return st;
        if (CC_FABS(sdm) <= tol || hb - ha <= CCP_REST_HULPS * CC_EPS * end->h) break;
        if (ccp_sgn(sdm) == ccp_sgn(fa)) {
            ha = hm; fa = sdm;
            if (side == -1) fb *= CC_R(0.5);
            side = -1;
        } else {
            hb = hm; fb = sdm;
            if (side == 1) fa *= CC_R(0.5);
            side = 1;
        }
    }
    end->h = hm; end->s = sm;
    return CC_OK;
}

/* t0 + h as a compensated sum (Kahan, with Knuth's TwoSum for the error
 * term): in float the plain sum drifts by ~1e-4 s over 1500 steps of 1 ms
 * (each addition rounds by up to half an ulp of t, with the same sign). */
static cc_real time_sum(cc_real t0, cc_real h, cc_real *tcomp)
{
    cc_real y = h - *tcomp, tn = t0 + y, bp = tn - t0, ap = tn - bp;
    *tcomp = -((t0 - ap) + (y - bp));   /* TwoSum: exact for any y */
    return (tn < t0) ? t0 : tn;        /* times never decrease  */
}

/* Advance k0 by h (k0->sdd must hold the policy at k0).  If the curve stops
 * at rest and s_dot changes sign, the step is shortened to land on s_dot =
 * 0, and o->at_rest is set.  o->cut = 1 when the step was cut at a jump of
 * the bounds; o->a_pre is then the policy value just before the jump (the
 * left limit in the curve's time direction).  The caller stores the step end
 * twice, like a switch: first with a_pre, then with the value after the
 * jump, so that nothing (interpolation, resampling, crossing search)
 * interpolates s_ddot across the jump.  o->k1.sdd is k0's. */
int ccp_advance(ccp_curve *cv, const cc_knot *k0, cc_real slope, cc_real h, ccp_step *o)
{
    trial end;
    int st;
    end.h = h; end.s = CC_R(0.0); end.sd = CC_R(0.0); end.a = CC_R(0.0);
    cc_real a_mid = CC_R(0.0);
    int kinked, a1_ok;
    /* with the value at the step's end on the side of its motion: what the
     * jump and kink tests look at, and the end knot's value when the step is
     * kept whole; a failure there is left to the caller's own evaluation */
    st = rk4_step(cv, k0, h, &end, &a_mid, 1);
    o->at_rest = 0;
    o->cut = 0;
    o->a_pre = k0->sdd;
    a1_ok = (st == CC_OK);
    if (st == CCP_NO_END) st = CC_OK;
    if (st != CC_OK) return st;
    {
        CCP_PROF_IN(pv, CCP_PF_JUMP);
        o->cut = a1_ok && cut_at_jump(cv, k0, slope, a_mid, &end, &o->a_pre);
        CCP_PROF_OUT(pv);
    }
    /* a kink: the trend one step before must be this curve's (kok) */
#if CC_PHASE_KINKS
    {
        CCP_PROF_IN(pv, CCP_PF_KINK);
        kinked = a1_ok && !o->cut && cv->kok && cv->kt == k0->t && ccp_sgn(end.sd) == ccp_sgn(k0->sd) &&
                 cut_at_kink(cv, k0, slope, cv->kslope, &end);
        CCP_PROF_OUT(pv);
    }
#else
    kinked = 0;
#endif
    if (cv->stop_at_rest && k0->sd != CC_R(0.0) && ccp_sgn(end.sd) != ccp_sgn(k0->sd)) {
        CCP_PROF_IN(pv, CCP_PF_REST);
        st = land_at_rest(cv, k0, &end);
        CCP_PROF_OUT(pv);
        if (st != CC_OK) return st;
        end.sd = CC_R(0.0);
        o->at_rest = 1;
        o->cut = 0;   /* the rest point ends the step (rare: rest right at a jump) */
    }
    o->k1.t = time_sum(k0->t, end.h, &cv->tcomp);
    /* after a kink the next step's trend is the left slope: no test there */
    cv->kok = !o->cut && !kinked && !o->at_rest;
    cv->kslope = slope;
    cv->kt = o->k1.t;
    o->kink = kinked && !o->at_rest;
    o->k1.s = end.s;
    o->k1.sd = end.sd;
    o->k1.sdd = k0->sdd;
    /* the end value holds for the end knot when the step is whole and the
     * caller's side of motion (k0's) is the end's */
    o->a1_ok = a1_ok && !o->cut && !kinked && !o->at_rest &&
               ccp_motion_side(cv->dir, k0->sd, k0->sdd) == ccp_motion_side(cv->dir, end.sd, k0->sdd);
    o->a1 = end.a;
    return CC_OK;
}

/* Integrate a segment of curve cv from kn[0] (t, s, sd set; sdd is computed
 * here) until t_end (if > 0), rest (o->why = 1), a failure or cap knots.
 * Returns CC_OK or the stop reason; o->n is the number of valid knots,
 * o->fs, o->fsd the state where it stopped. */
int ccp_segment(ccp_curve *cv, cc_real t_end, cc_knot *kn, int cap, ccp_seg *o)
{
    ccp_ctx *c = cv->c;
    int st, *n = &o->n;
    o->n = 0; o->why = -1; o->fs = kn[0].s; o->fsd = kn[0].sd;
    cv->tcomp = CC_R(0.0);
    if (kn[0].sd == CC_R(0.0)) st = rest_depart(cv, kn[0].s, &kn[0].sdd);
    else st = ccp_eval_side(c, cv->policy, cv->fx, kn[0].s, kn[0].sd, ccp_sgn(kn[0].sd), &kn[0].sdd);
    if (st != CC_OK) return st;
    *n = 1;
    for (;;) {
        ccp_step p;
        int clipped = 0;
        cc_real h;
        if (t_end > CC_R(0.0) && kn[*n - 1].t >= t_end) { o->why = 0; return CC_OK; }
        if (*n >= cap) return CC_MAX_STEPS;
        h = c->cfg->dt;
        if (t_end > CC_R(0.0) && kn[*n - 1].t + h > t_end) { h = t_end - kn[*n - 1].t; clipped = 1; }
        st = ccp_advance(cv, &kn[*n - 1], ccp_trend(kn, *n - 1, 0), h, &p);
        if (st != CC_OK) { o->fs = kn[*n - 1].s; o->fsd = kn[*n - 1].sd; return st; }
        /* end exactly at t_end (the compensated sum can land an ulp past it) */
        if (t_end > CC_R(0.0) && ((clipped && !p.at_rest && !p.cut && !p.kink) || p.k1.t > t_end)) p.k1.t = t_end;
        if (p.cut && *n + 1 >= cap) return CC_MAX_STEPS;
        o->fs = p.k1.s; o->fsd = p.k1.sd;
        /* at rest: the limit on the side the curve arrives from */
        if (p.a1_ok) { p.k1.sdd = p.a1; st = CC_OK; }
        else st = ccp_eval_side(c, cv->policy, cv->fx, p.k1.s, p.k1.sd,
                                ccp_motion_side(cv->dir, kn[*n - 1].sd, kn[*n - 1].sdd), &p.k1.sdd);
        if (st != CC_OK) {
            if (p.at_rest) { p.k1.sdd = kn[*n - 1].sdd; kn[(*n)++] = p.k1; o->why = 1; return CC_OK; }
            return st;
        }
        if (p.cut) {   /* the knot before the jump (left limit), then the one after */
            kn[*n] = p.k1;
            kn[*n].sdd = p.a_pre;
            (*n)++;
        }
        kn[(*n)++] = p.k1;
        if (p.at_rest) { o->why = 1; return CC_OK; }
        if (t_end > CC_R(0.0) && p.k1.t >= t_end) { o->why = 0; return CC_OK; }
    }
}

/* ------------------------------------------------------------------------ */
/* results, configuration                                                   */
/* ------------------------------------------------------------------------ */
void ccp_set_fail(cc_result *r, int st, int phase, cc_real s, cc_real sd, const ccp_ctx *c)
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
int ccp_junk_fail(cc_result *r, const ccp_ctx *c)
{
    int st = (c->junk == 2) ? CC_BUDGET : CC_CB_ERROR;
    ccp_set_fail(r, st, CC_PH_NONE, c->junk_s, c->junk_sd, c);
    r->n_switch = 0;
    return st;
}

void ccp_res_init(cc_result *r)
{
    int i;
    r->status = CC_OK; r->phase = CC_PH_NONE; r->cb_status = 0;
    r->fail_s = CC_R(0.0); r->fail_sd = CC_R(0.0); r->duration = CC_R(0.0);
    r->n_knots = 0; r->n_switch = 0; r->direct_status = CC_OK;
    r->retreat_candidates = 0; r->retreat_last = CC_OK;
    r->retreat_t_lo = CC_R(0.0); r->retreat_t_hi = CC_R(0.0); r->opt_gap = CC_R(0.0);
    r->n_calls = 0;
    for (i = 0; i < CC_MAX_SWITCHES; ++i) {
        r->sw[i].t = CC_R(0.0); r->sw[i].s = CC_R(0.0); r->sw[i].sd = CC_R(0.0); r->sw[i].kind = 0;
    }
}

/* The least step in s that moves s: CCP_LEAST_ULPS units in the last place
 * of the domain's largest |s| (or of 1).  dt and mvc_ds below it cannot
 * make progress: a step at unit speed, or the MVC scan's step and its
 * central difference (mvc_ds / 4), would be lost in the rounding of s. */
cc_real ccp_least_step(cc_real s_min, cc_real s_max)
{
    cc_real m = CC_FABS(s_min) > CC_FABS(s_max) ? CC_FABS(s_min) : CC_FABS(s_max);
    return CCP_LEAST_ULPS * CC_EPS * (m > CC_R(1.0) ? m : CC_R(1.0));
}

/* A configuration is refused up front: CC_NONFINITE for any non-finite
 * real field (the domain, dt, sdd_fixed and every setting); CC_BAD_ARG for
 * a setting out of its range: s_min >= s_max; dt or
 * mvc_ds / 4 not above the least step (no progress); sd_cap not above
 * rest_eps (no MVC bracket); rest_eps not in (0, 1e-3] (a one-sided limit,
 * not a speed); max_switch_search or retreat_stride < 1; allow_retreat not
 * 0 or 1; an unknown policy; sdd_margin not finite and >= 0,
 * sdd_margin_frac not in [0, 0.5) (a margin of half the width or more would
 * drop every interval). */
int ccp_check_cfg(const cc_config *cfg)
{
    cc_real ls;
    if (!ccp_finite2(cfg->s_min, cfg->s_max) || !ccp_finite2(cfg->dt, cfg->sdd_fixed) ||
        !ccp_finite2(cfg->mvc_ds, cfg->sd_cap) || !ccp_finite2(cfg->rest_eps, cfg->retreat_tol) ||
        !ccp_finite2(cfg->sdd_margin, cfg->sdd_margin_frac))
        return CC_NONFINITE;   /* every real field: NONFINITE wherever it is */
    /* (every real field is finite from here on) */
    if (!(cfg->s_min < cfg->s_max)) return CC_BAD_ARG;
    ls = ccp_least_step(cfg->s_min, cfg->s_max);
    if (!(cfg->dt > ls) || !(cfg->mvc_ds * CCP_MVC_DEL > ls) ||
        !(cfg->rest_eps > CC_R(0.0)) || !(cfg->rest_eps <= CCP_REST_EPS_MAX) ||
        !(cfg->sd_cap > cfg->rest_eps) ||
        cfg->max_switch_search < 1 || cfg->retreat_stride < 1 || cfg->retreat_probes < 0 || cfg->max_calls < 0 ||
        !(cfg->retreat_tol > CC_R(0.0)) ||
        cfg->allow_retreat < CC_RETREAT_NEVER || cfg->allow_retreat > CC_RETREAT_ALWAYS ||
        !(cfg->sdd_margin >= CC_R(0.0)) ||
        !(cfg->sdd_margin_frac >= CC_R(0.0)) || !(cfg->sdd_margin_frac < CCP_MARGIN_FRAC_MAX))
        return CC_BAD_ARG;
    if (cfg->policy != CC_POLICY_MAX && cfg->policy != CC_POLICY_FIXED) return CC_BAD_ARG;
    return CC_OK;
}

int cc_integrate(const cc_config *cfg, cc_bounds_fn bf, const void *ctx,
                 int dir, int policy, cc_real sdd_fixed,
                 cc_real s0, cc_real sd0, cc_real t_end, int stop_at_rest,
                 cc_knot *knots, int cap, int *n, cc_result *res)
{
    ccp_ctx c;
    ccp_curve cv;
    ccp_seg o;
    cc_config cfg2;
    int st;
    if (cfg == NULL || bf == NULL || knots == NULL || n == NULL || res == NULL) return CC_BAD_ARG;
    ccp_res_init(res);
    *n = 0;
    cfg2 = *cfg;
    cfg2.policy = CC_POLICY_MAX; /* integrate() takes the policy argument */
    cfg2.max_calls = 0;          /* the budget is cc_plan's and cc_replan's */
    st = ccp_check_cfg(&cfg2);
    if (st == CC_OK && (dir != 1 && dir != -1)) st = CC_BAD_ARG;
    if (st == CC_OK && policy != CC_POLICY_MAX && policy != CC_POLICY_MIN && policy != CC_POLICY_FIXED) st = CC_BAD_ARG;
    if (st == CC_OK && cap < 1) st = CC_BAD_ARG;
    if (st == CC_OK && (!ccp_finite2(s0, sd0) || !ccp_finite2(t_end, sdd_fixed))) st = CC_NONFINITE;
    if (st != CC_OK) { res->status = st; return st; }
    ccp_ctx_init(&c, &cfg2, bf, ctx, s0, sd0, &res->n_calls);
    ccp_curve_init(&cv, &c, dir, policy, sdd_fixed);
    cv.stop_at_rest = stop_at_rest;
    knots[0].t = CC_R(0.0); knots[0].s = s0; knots[0].sd = sd0; knots[0].sdd = CC_R(0.0);
    st = ccp_segment(&cv, t_end, knots, cap, &o);
    *n = o.n;
    res->n_knots = *n;
    res->duration = (*n > 0) ? knots[*n - 1].t : CC_R(0.0);
    if (c.junk) return ccp_junk_fail(res, &c);
    if (st != CC_OK) ccp_set_fail(res, st, CC_PH_FORWARD, o.fs, o.fsd, &c);
    return st;
}

#endif /* !CC_NO_PLANNER */

/* ------------------------------------------------------------------------ */
/* Hermite dense output and curve lookup                                    */
/* ------------------------------------------------------------------------ */
static cc_real herm(cc_real p0, cc_real m0, cc_real p1, cc_real m1, cc_real h, cc_real x)
{
    cc_real x2 = x * x, x3 = x2 * x;
    return (CC_R(2.0) * x3 - CC_R(3.0) * x2 + CC_R(1.0)) * p0 + (x3 - CC_R(2.0) * x2 + x) * h * m0 +
           (-CC_R(2.0) * x3 + CC_R(3.0) * x2) * p1 + (x3 - x2) * h * m1;
}

/* s at fraction x of the interval k0 -> k1 (as ccp_interp: a lookup's
 * bisection needs s alone) */
static cc_real interp_s(const cc_knot *k0, const cc_knot *k1, int dir, cc_real x)
{
    cc_real d = (cc_real)dir;
    return herm(k0->s, d * k0->sd, k1->s, d * k1->sd, k1->t - k0->t, x);
}

/* State at fraction x of the interval k0 -> k1 of a curve whose time runs in
 * direction dir (ds/dt = dir*sd, dsd/dt = dir*sdd). */
void ccp_interp(const cc_knot *k0, const cc_knot *k1, int dir, cc_real x,
                cc_real *s, cc_real *sd, cc_real *sdd, cc_real *t)
{
    cc_real h = k1->t - k0->t, d = (cc_real)dir;
    *s = interp_s(k0, k1, dir, x);
    *sd = herm(k0->sd, d * k0->sdd, k1->sd, d * k1->sdd, h, x);
    {   /* guard against Hermite overshoot in stiff intervals */
        cc_real lo = (k0->sd < k1->sd) ? k0->sd : k1->sd;
        cc_real hi = (k0->sd < k1->sd) ? k1->sd : k0->sd;
        cc_real m = CCP_HERM_OVERSHOOT * (hi - lo) + CCP_FIXED_ULPS * CC_EPS * (CC_R(1.0) + CC_FABS(hi));
        if (*sd < lo - m || *sd > hi + m) *sd = k0->sd + x * (k1->sd - k0->sd);
    }
    *sdd = k0->sdd + x * (k1->sdd - k0->sdd);
    *t = k0->t + x * h;
}

#if !CC_NO_PLANNER
/* Curve kn[0..n-1] with s monotone (increasing if inc) and sd >= 0.  If s is
 * within the curve's s range, sets sd, t (interpolated) and *seg (interval
 * index) and returns 1; else 0. */
/* The interval of kn[0..n-1] (s monotone, increasing if inc) that holds s:
 * its index, or -1 when s is outside the curve's s range. */
static int curve_seg(const cc_knot *kn, int n, int inc, cc_real s)
{
    int lo = 0, hi = n - 1;
    if (n < 2) return -1;
    if (inc) { if (s < kn[0].s || s > kn[n - 1].s) return -1; }
    else { if (s > kn[0].s || s < kn[n - 1].s) return -1; }
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        if ((inc && kn[mid].s <= s) || (!inc && kn[mid].s >= s)) lo = mid; else hi = mid;
    }
    return lo;
}

/* sd lies below every s_dot that ccp_curve_at can return at s (s in the
 * curve's range): below the least s_dot of the interval that holds s by
 * more than ccp_interp's overshoot guard allows.  A lookup's shortcut: the
 * bisection is not needed to know the sign of sd - sd_curve(s). */
int ccp_curve_below(const cc_knot *kn, int n, int inc, cc_real s, cc_real sd)
{
    int i = curve_seg(kn, n, inc, s);
    cc_real lo, hi;
    if (i < 0) return 0;
    lo = (kn[i].sd < kn[i + 1].sd) ? kn[i].sd : kn[i + 1].sd;
    hi = (kn[i].sd < kn[i + 1].sd) ? kn[i + 1].sd : kn[i].sd;
    return sd < lo - (CCP_HERM_OVERSHOOT * (hi - lo) + CCP_FIXED_ULPS * CC_EPS * (CC_R(1.0) + CC_FABS(hi)));
}

int ccp_curve_at(const cc_knot *kn, int n, int dir, int inc, cc_real s,
                 cc_real *sd, cc_real *t, int *seg)
{
    int lo, it, ta = 0, tb = 0;
    cc_real a = CC_R(0.0), b = CC_R(1.0), x = CC_R(0.0), ss, sdd;
    lo = curve_seg(kn, n, inc, s);
    if (lo < 0) return 0;
    for (it = 0; it < CCP_BISECT_ITERS; ++it) {
        x = CC_R(0.5) * (a + b);
        /* at the rounding of x: a tested end again, which changes nothing */
        if ((x == a && ta) || (x == b && tb)) break;
        ss = interp_s(&kn[lo], &kn[lo + 1], dir, x);
        if ((inc && ss < s) || (!inc && ss > s)) { a = x; ta = 1; } else { b = x; tb = 1; }
    }
    x = CC_R(0.5) * (a + b);
    ccp_interp(&kn[lo], &kn[lo + 1], dir, x, &ss, sd, &sdd, t);
    *seg = lo;
    return 1;
}

/* Do knots k0 -> k1 (time step dt) integrate each other?  The increment
 * of s against the integral of the cubic Hermite of s_dot (CC_KNOT_RTOL),
 * the increment of s_dot against the trapezoid of s_ddot (CC_KNOT_VTOL;
 * cc_phase.h); a pair (h = 0) must then share s and s_dot. */
int ccp_interval_ok(const cc_knot *k0, const cc_knot *k1, cc_real dt)
{
    cc_real h = k1->t - k0->t;
    cc_real q = CC_R(0.5) * h * (k0->sd + k1->sd) + h * h / CC_R(12.0) * (k0->sdd - k1->sdd);
    cc_real scale = CC_R(0.5) * dt * (CC_FABS(k0->sd) + CC_FABS(k1->sd)) +
                    dt * dt / CC_R(12.0) * (CC_FABS(k0->sdd) + CC_FABS(k1->sdd));
    cc_real e = CC_FABS((k1->s - k0->s) - q);
    cc_real ev = CC_FABS((k1->sd - k0->sd) - CC_R(0.5) * h * (k0->sdd + k1->sdd));
    cc_real scale_v = CC_R(0.5) * dt * (CC_FABS(k0->sdd) + CC_FABS(k1->sdd));
    return e <= CC_KNOT_RTOL * scale + CCP_KNOT_ULPS * CC_EPS * (CC_FABS(k0->s) + CC_FABS(k1->s)) &&
           ev <= CC_KNOT_VTOL * scale_v + CCP_KNOT_ULPS * CC_EPS * (CC_FABS(k0->sd) + CC_FABS(k1->sd));
}
#endif /* !CC_NO_PLANNER */
