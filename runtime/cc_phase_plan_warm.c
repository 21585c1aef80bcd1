/*
 * cc_phase_plan_warm.c - warm-started replanning (cc_replan): the
 * previous plan's goal curve and braking family reused, the brake time
 * searched near the previous one.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 * See cc_phase.h for the API and docs/integrator.md for the method.
 */
#include "cc_phase_plan_int.h"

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

/* A switch's time and the time of its knots agree within this many ulps of
 * the plan's duration: in a plan of cc_replan the knots taken from the
 * previous plan are moved in time as shift + (t - tb0), its switches as
 * t + (shift - tb0), which can round apart (a replan of a replan) */
#define CCP_SW_ULPS CC_R(64.0)
static cc_real sw_tol(const prev_plan *pv)
{
    return CCP_SW_ULPS * CC_EPS * pv->K[pv->n - 1].t;
}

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
    cc_real T = K[pv->n - 1].t, tc, sc, sdc, tol = sw_tol(pv);
    for (k = pv->nsw - 1; k >= 0 && (int)pv->sw[k].sdd != CC_SW_ACC_TO_DEC; --k) { }
    if (k < 0) return 0;
    tc = pv->sw[k].t; sc = pv->sw[k].s * pv->sg; sdc = pv->sw[k].sd * pv->sg;
    /* the crossing: a knot pair at its time and state (the forward policy's
     * s_ddot, then the goal curve's); the goal curve's knots follow */
    for (i = pv->n - 1; i >= 1 && ic < 0; --i)
        if (CC_FABS(K[i].t - tc) <= tol && K[i].s == sc && K[i].sd == sdc &&
            K[i - 1].t == K[i].t && K[i - 1].s == K[i].s && K[i - 1].sd == K[i].sd) ic = i;
    nB = pv->n - 1 - ic;
    if (ic < 0 || nB < 2 || nB > work_cap / 4) return 0;
    for (j = 0; j < nB; ++j) {
        work[j] = K[pv->n - 1 - j];
        work[j].t = T - K[pv->n - 1 - j].t;
    }
    work[0].t = CC_R(0.0);
    if (!(work[1].sd > CC_R(0.0))) return 0;
    P->B = P->Bw = work; P->nB = nB; P->nB_ok = nB; P->B_cut = 1; P->B_rest = 0;
    P->extend = ccp_extend_goal;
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
    F->tb0 = pv->sw[*kb].t; tr0 = pv->sw[*kb + 1].t - sw_tol(pv);
    for (*ib = -1, i = 0; i + 1 < pv->n && *ib < 0; ++i)
        if (CC_FABS(K[i].t - F->tb0) <= sw_tol(pv) && K[i + 1].t == K[i].t) *ib = i + 1;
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
    st = ccp_try_at(P, R, tb, T);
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
        u = ccp_brent_next(B, CC_R(0.25) * tol);
        if (u <= B->a || u >= B->b) u = CC_R(0.5) * (B->a + B->b);
        if (!(u > B->a && u < B->b) || u == B->x) break;
        st = warm_T(P, R, u, &T, CCP_BIG);
        if (st == CC_OK) ccp_brent_update(B, u, T);
    }
    P->c->cfg = cfg;
    if (st != CC_OK) return st;
    st = ccp_try_at(P, R, B->x, &T);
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
    (void)ccp_add_switch(P, X.t, X.s, X.sd, CC_SW_RETREAT_BRAKE);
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
        if (ccp_add_switch(P, pv->sw[i].t + (shift - F->tb0), pv->sw[i].s * pv->sg, pv->sw[i].sd * pv->sg,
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

/* cc_replan's fallback, cc_plan, within what is left of the budget (its own
 * function: the config's copy is on the stack only then) */
static int replan_cold(const cc_config *cfg, cc_bounds_fn bf, const void *ctx, const ccp_ends *e,
                       cc_knot *traj, int traj_cap, cc_knot *work, int work_cap, cc_result *res)
{
    cc_config c2 = *cfg;
    int used = res->n_calls, st;
    if (cfg->max_calls > 0 && used >= cfg->max_calls) {
        ccp_res_init(res);
        res->status = CC_BUDGET; res->fail_s = e->s0; res->fail_sd = e->sd0; res->n_calls = used;
        return CC_BUDGET;
    }
    if (cfg->max_calls > 0) c2.max_calls = cfg->max_calls - used;
    st = cc_plan(&c2, bf, ctx, e->s0, e->sd0, e->s1, e->sd1, traj, traj_cap, work, work_cap, res);
    res->n_calls = (res->n_calls > INT_MAX - used) ? INT_MAX : res->n_calls + used;
    return st;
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
    if (ccp_plan_args(cfg, &ends, traj_cap, work_cap) != CC_OK || !prev_usable(prev, n_prev, prev_res, &ends, work_cap))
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
    st = ccp_plan_any(cfg, bf, ctx, &ends, &b, &pv, res);
    /* the warm start's parts of work are smaller than cc_plan's */
    if (st == CC_MAX_STEPS) st = replan_cold(cfg, bf, ctx, &ends, traj, traj_cap, work, work_cap, res);
    return st;
}
