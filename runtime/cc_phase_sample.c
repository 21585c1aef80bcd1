/*
 * cc_phase_sample.c - sampling and evaluation of a planned trajectory:
 * cc_eval (the state at a time, cubic Hermite between knots), cc_resample
 * (a fixed control period, with the robot's commands), cc_status_str.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 */
#include "cc_phase_int.h"

/* A knot whose four fields are finite */
static int knot_finite(const cc_knot *k)
{
    return ccp_finite2(k->t, k->s) && ccp_finite2(k->sd, k->sdd);
}

/* The knots cc_eval reads, checked (O(1): cc_eval is called per control tick,
 * so it does not walk the array; cc_resample checks every knot once):
 * CC_NONFINITE where an end knot or the bracketing pair is not finite,
 * CC_BAD_ARG where they are out of order (the pair not bracketing t between
 * the ends; a safety net: the search keeps t_lo <= t < t_lo+1 wherever the
 * times it read are finite), CC_OK.  An interior knot it does not read (a
 * NaN, or out of order) is not seen: the answer is that of the knots read. */
static int knots_used_ok(const cc_knot *traj, int n, int lo, cc_real t)
{
    if (!knot_finite(&traj[0]) || !knot_finite(&traj[n - 1]) ||
        !knot_finite(&traj[lo]) || !knot_finite(&traj[lo + 1]))
        return CC_NONFINITE;
    if (!(traj[0].t <= traj[lo].t && traj[lo].t <= t && t <= traj[lo + 1].t && traj[lo + 1].t <= traj[n - 1].t))
        return CC_BAD_ARG;
    return CC_OK;
}

int cc_eval(const cc_knot *traj, int n, cc_real t, cc_knot *out)
{
    int lo = 0, st;
    cc_real h, x, s, sd, sdd, tt;
    if (traj == NULL || out == NULL || n < 1) return CC_BAD_ARG;
    if (!isfinite(t) || !knot_finite(&traj[0]) || !knot_finite(&traj[n - 1])) return CC_NONFINITE;
    if (!(traj[0].t <= traj[n - 1].t)) return CC_BAD_ARG;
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
    /* a pair (two knots at one time): the interval before it (equal times
     * only: a non-finite or decreasing time stops here and is refused below) */
    while (lo > 0 && traj[lo + 1].t == traj[lo].t) lo--;
    st = knots_used_ok(traj, n, lo, t);
    if (st != CC_OK) return st;
    h = traj[lo + 1].t - traj[lo].t;
    if (!(h > CC_R(0.0))) { *out = traj[lo]; return CC_OK; }
    x = (t - traj[lo].t) / h;
    if (x < CC_R(0.0)) x = CC_R(0.0);
    if (x > CC_R(1.0)) x = CC_R(1.0);
    ccp_interp(&traj[lo], &traj[lo + 1], 1, x, &s, &sd, &sdd, &tt);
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
    return ccp_finite2(s, sd) && isfinite(sdd) ? CC_OK : CC_NONFINITE;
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
    /* every knot once (O(n), against ns evaluations and controls calls):
     * finite (else CC_NONFINITE) and in time order (else CC_BAD_ARG) */
    for (k = 0; k < n; ++k)
        if (!knot_finite(&traj[k])) return CC_NONFINITE;
    for (k = 1; k < n; ++k)
        if (!(traj[k].t >= traj[k - 1].t)) return CC_BAD_ARG;
    T = traj[n - 1].t - traj[0].t;
    if (!isfinite(T)) return CC_NONFINITE;
    if (T / period > CCP_MAX_SAMPLES) return CC_MAX_STEPS;
    ns = (int)CC_FLOOR(T / period + CCP_GRID_ULPS * CC_EPS * (CC_R(1.0) + T / period)) + 1;
    if ((cc_real)(ns - 1) * period < T - CCP_END_ULPS * CC_EPS * (CC_R(1.0) + T)) ns++;
    if (ns > cap) return CC_MAX_STEPS;
    for (k = 0; k < ns; ++k) {
        cc_real t = traj[0].t + (cc_real)k * period;
        if (k == ns - 1 || t > traj[n - 1].t) t = traj[n - 1].t; /* end point */
        st = cc_eval(traj, n, t, &samples[k]);
        if (st != CC_OK) return st;
        if (cf != NULL) {
            size_t off = (size_t)k * (size_t)nq_r;
            int j;
            st = cf(cctx, samples[k].s, samples[k].sd, samples[k].sdd, nq_r, qr + off, dqr + off, ddqr + off);
            if (st != 0) return (st >= CC_INFEASIBLE && st <= CC_CONTACT) ? st : CC_CB_ERROR;
            for (j = 0; j < nq_r; ++j)   /* OK with a non-finite command: malformed */
                if (!ccp_finite2(qr[off + (size_t)j], dqr[off + (size_t)j]) || !isfinite(ddqr[off + (size_t)j]))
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
    case CC_COARSE_DT: return "knots inconsistent with each other: lower dt";
    case CC_TWO_REVERSALS: return "only a plan with two reversals reaches the goal (not planned)";
    case CC_START_INFEASIBLE: return "the admissible set at the start is empty (start infeasible)";
    case CC_GOAL_INFEASIBLE: return "the admissible set at the goal is empty (goal infeasible)";
    default: return "unknown status";
    }
}
