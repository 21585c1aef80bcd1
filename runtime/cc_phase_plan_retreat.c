/*
 * cc_phase_plan_retreat.c - the retreat search (a backward start, Fig 4):
 * the braking candidates along the backward curve, the probes, the
 * golden-section and Brent passes over the brake time, the polish, and
 * the retreat's curve (plan_retreat).
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_plan_int.h"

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
    ccp_add_switch(P, L.t, L.s, L.sd, CC_SW_RETREAT_BRAKE);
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
    ccp_add_switch(P, P->traj[P->n - 1].t, P->traj[P->n - 1].s, CC_R(0.0), CC_SW_REST);
    return CC_OK;
}

/* One whole retreat plan braking at tb; *T its duration (CCP_BIG when it
 * fails or is abandoned as slower than P->t_limit).  A buffer too short for
 * it (CC_MAX_STEPS) fails the search at once: with a longer one this plan
 * might work, and the plan must not depend on the buffers' sizes (the same
 * plan, or CC_MAX_STEPS).  Other failures are remembered in R->last. */
int ccp_try_at(plan *P, rsearch *R, cc_real tb, cc_real *T)
{
    int st;
    P->res->retreat_candidates++;
    P->res->n_switch = 0;
    {
        CCP_PROF_IN(pv, CCP_PF_BRAKE);
        st = retreat_to(P, R, tb);
        if (st == CC_OK && R->krev > 0)
            st = ccp_add_switch(P, R->A[R->krev].t, R->A[R->krev].s, CC_R(0.0), CC_SW_REVERSE);
        if (st == CC_OK) st = retreat_brake(P);
        CCP_PROF_OUT(pv);
    }
    if (st == CC_OK) {
        CCP_PROF_IN(pv, CCP_PF_FORWARD);
        P->n_head = P->n;      /* A's knots, the brake's, the rest point */
        st = ccp_forward_to_goal(P);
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
        tau = ccp_goal_time(P, R->A[k].s);
        if (tau < R->tau0) tau = R->tau0;
        if (!after && R->A[k].t + tau * (CC_R(1.0) - CCP_FLOOR_SLACK) >= R->T_best) break;
        P->t_limit = R->T_best;
        st = ccp_try_at(P, R, R->A[k].t, &T);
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
        st = ccp_try_at(P, R, R->A[k].t, &T);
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

/* The next trial of Brent's method (parabolic through x, w, v when that
 * step is inside the bracket and shorter than half the step before last,
 * else golden section into the larger part), at least tol1 from x. */
cc_real ccp_brent_next(brent *B, cc_real tol1)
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
void ccp_brent_update(brent *B, cc_real u, cc_real T)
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
        u = ccp_brent_next(&B, tol1);
        if (u <= B.a || u >= B.b) u = CC_R(0.5) * (B.a + B.b);   /* tol1 wider than the rest */
        if (!(u > B.a && u < B.b) || u == B.x) break;   /* the bracket is at rounding level */
        st = ccp_try_at(P, R, u, &T);
        if (st == CC_MAX_STEPS) return st;
        R->built = (T < B.fx);
        ccp_brent_update(&B, u, T);
    }
    f[0] = B.fa; f[1] = B.fx; f[2] = B.fb;
    P->res->retreat_t_lo = B.a;
    P->res->retreat_t_hi = B.b;
    P->res->opt_gap = gap_bound(B.a, B.x, B.b, f);
    R->T_best = B.fx;
    R->tbx = B.x;
    if (R->built || R->coarse) return CC_OK;
    st = ccp_try_at(P, R, B.x, &T);               /* rebuild the chosen plan */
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
    st = ccp_try_at(P, R, tb, T);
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
    st = ccp_try_at(P, R, xs, &T);               /* rebuild the chosen plan */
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
         * neither pass sampled before): else the search at dt; passed, it
         * is not checked again (cc_plan's final check: n_ok_tail) */
        if (st == CC_OK && (ccp_check_knots(P->c, P->traj, P->n, P->n_head, P->n - P->n_ok_tail, &bad) != CC_OK ||
                            P->c->junk))
            st = CCP_SLOWER;
        if (st == CC_OK) P->n_ok_tail = P->n;
        CCP_PROF_OUT(pv);
        if (st != CCP_SLOWER) return st;
    }
    /* the search's state as it began (R->last kept) */
    R->T_best = T_direct; R->kb = R->kb_prev = R->kb_next = -1; R->Ta = R->Tb = CCP_BIG; R->built = 0;
    R->tbx = R->curv = CC_R(0.0);
    return retreat_pass(P, R);
}

/* How far in time the backward curve of the retreats needs to go: a brake
 * time tb of a retreat turning below s* needs tb + ccp_goal_time(s*) < T_direct
 * to win (0: no limit, when the direct plan failed; a tiny positive time
 * when nothing can win, which leaves no candidate). */
static cc_real retreat_horizon(const plan *P, cc_real s_star, cc_real T_direct)
{
    cc_real h;
    if (!(T_direct < CCP_BIG)) return CC_R(0.0);
    h = T_direct - ccp_goal_time(P, s_star) * (CC_R(1.0) - CCP_FLOOR_SLACK);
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
int ccp_plan_retreat(plan *P, cc_knot *A, int acap, cc_real T_direct, int only_now)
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
        return ccp_fail(P, st, CC_PH_RETREAT, o.fs, o.fsd);
    }
    R.A = A; R.nA = o.n; R.kbeg = kbeg; R.krev = krev; R.kend = 1; R.stride = c->cfg->retreat_stride;
    R.last = CC_NO_RETREAT;
    R.T_best = T_direct; R.kb = R.kb_prev = R.kb_next = -1; R.Ta = R.Tb = CCP_BIG; R.built = 0;
    R.coarse = 0; R.tbx = CC_R(0.0); R.curv = CC_R(0.0);
    R.tau0 = ccp_goal_time(P, A[krev].s);
    if (only_now) {
        st = (o.n < 1) ? CC_NO_RETREAT : ccp_try_at(P, &R, A[0].t, &T);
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
