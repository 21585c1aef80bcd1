/*
 * cc_limits.c - the robot's own limits on top of a scene's contact bounds: see cc_limits.h.
 * The coupled torque rows are an LP over the cone edges' multipliers and s'' (a small dense
 * two-phase simplex, Bland's rule, as cc_lp.c's but with general inequalities).
 */
#include "cc_limits.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
/* the float build's file-scope names (whole-program analysers tell the two apart) */
#define lim_lp lim_lp_f32
#define lp_pivot lp_pivot_f32
#define lp_simplex lp_simplex_f32
#define lp_objective lp_objective_f32
#define lp_value lp_value_f32
#define lp_add lp_add_f32
#define lp_solve lp_solve_f32
#define lp_edges lp_edges_f32
#define lp_piece lp_piece_f32
#define lp_torque_h lp_torque_h_f32
#define coupled_bounds coupled_bounds_f32
#define clip clip_f32
#define has_h has_h_f32
#define limit_bounds limit_bounds_f32
#define positions positions_f32
#define path_limits path_limits_f32
#define L_(x) (x##f)
#define TOL_PIV 1e-6f
#define TOL_COST 1e-6f
#define TOL_FEAS 1e-5f
#else
#define L_(x) (x)
#define TOL_PIV 1e-11
#define TOL_COST 1e-12
#define TOL_FEAS 1e-10
#endif

#define OK CC_CONE_OK
#define INFEASIBLE CC_CONE_INFEASIBLE
#define DOMAIN CC_SCENE_DOMAIN
#define SINGULAR CC_CONE_SINGULAR
#define BAD_ARG CC_CONE_BAD_ARG
#define BAD_PARAM CC_CONE_BAD_PARAM
#define LIMIT 8       /* NAME_LP_LIMIT (cc_lp.h's CC_LP_LIMIT) */
#define MAX_ITER 500

#define NV (CC_CONE_MAX_GEN + 1)                                      /* multipliers, then t */
#define NROW (3 + 1 + CC_CONE_MAX_GEN / 2 + 2 * CC_LIMITS_MAX_JOINTS) /* dynamics, t, caps, torques */
#define NCOL (NV + 2 * NROW)                                          /* variables, slacks, artificials */

/* The tableau: rows r over columns [0, nv) variables, [nv, art) slacks, [art, ncol) artificials
 * and the right-hand side in column ncol; d the reduced costs.  rows are added with lp_add (the
 * slacks and artificials are placed by lp_solve) */
typedef struct {
    cc_real t[NROW][NCOL + 1];
    cc_real d[NCOL + 1];
    int basis[NROW], eq[NROW];
    int m, nv, art, ncol, iter;
} lim_lp;

static void lp_pivot(lim_lp *T, int r, int j)
{
    const cc_real p = T->t[r][j];
    cc_real f;
    int i, k;
    for (k = 0; k <= T->ncol; ++k) {
        T->t[r][k] /= p;
    }
    T->t[r][j] = L_(1.0);
    for (i = 0; i < T->m; ++i) {
        f = T->t[i][j];
        if (i != r && f != L_(0.0)) {
            for (k = 0; k <= T->ncol; ++k) {
                T->t[i][k] -= f * T->t[r][k];
            }
            T->t[i][j] = L_(0.0);
        }
    }
    f = T->d[j];
    if (f != L_(0.0)) {
        for (k = 0; k <= T->ncol; ++k) {
            T->d[k] -= f * T->t[r][k];
        }
        T->d[j] = L_(0.0);
    }
    T->basis[r] = j;
}

/* Minimise over the columns below nallow: Bland's rule (cannot cycle; MAX_ITER bounds a numerical failure) */
static int lp_simplex(lim_lp *T, int nallow)
{
    for (;;) {
        cc_real best = L_(0.0);
        int i, j, r = -1;
        for (j = 0; j < nallow && !(T->d[j] < -TOL_COST); ++j) {
        }
        if (j == nallow) {
            return OK;
        }
        if (T->iter >= MAX_ITER) {
            return LIMIT;
        }
        for (i = 0; i < T->m; ++i) {
            const cc_real a = T->t[i][j];
            if (a > TOL_PIV) {
                const cc_real rhs = T->t[i][T->ncol];
                const cc_real ratio = rhs > L_(0.0) ? rhs / a : L_(0.0);
                if (r < 0 || ratio < best || (ratio == best && T->basis[i] < T->basis[r])) {
                    r = i;
                    best = ratio;
                }
            }
        }
        if (r < 0) {
            return LIMIT; /* unbounded: t is bounded, so only rounding gives it */
        }
        lp_pivot(T, r, j);
        ++T->iter;
    }
}

static void lp_objective(lim_lp *T, int j, cc_real sign)
{
    int i, k;
    for (k = 0; k <= T->ncol; ++k) {
        T->d[k] = L_(0.0);
    }
    T->d[j] = sign;
    for (i = 0; i < T->m; ++i) {
        for (k = 0; T->basis[i] == j && k <= T->ncol; ++k) {
            T->d[k] -= sign * T->t[i][k];
        }
    }
}

static cc_real lp_value(const lim_lp *T, int j)
{
    int i;
    for (i = 0; i < T->m; ++i) {
        if (T->basis[i] == j) {
            return T->t[i][T->ncol] > L_(0.0) ? T->t[i][T->ncol] : L_(0.0);
        }
    }
    return L_(0.0);
}

/* A row a x <= rhs (eq 0) or a x = rhs (eq 1) over the nv variables, any sign of rhs, kept in
 * t[m][0..nv) and t[m][NCOL] until lp_solve places it; a zero row is checked, not kept */
static int lp_add(lim_lp *T, const cc_real *a, cc_real rhs, int eq)
{
    int k, any = 0;
    if (!isfinite(rhs)) {
        return rhs > L_(0.0) && !eq ? OK : INFEASIBLE; /* a bound at +inf holds; NaN or -inf cannot */
    }
    for (k = 0; k < T->nv; ++k) {
        any |= a[k] != L_(0.0);
        T->t[T->m][k] = a[k];
    }
    if (!any) {
        return (eq ? CC_FABS(rhs) <= TOL_FEAS : rhs >= -TOL_FEAS) ? OK : INFEASIBLE;
    }
    T->t[T->m][NCOL] = rhs;
    T->eq[T->m] = eq;
    ++T->m;
    return OK;
}

/* min and max of variable j: slacks and artificials placed, rows scaled to unit max-norm and
 * signed to rhs >= 0, phase 1 (INFEASIBLE above TOL_FEAS of the rhs' scale), phase 2 twice */
static int lp_solve(lim_lp *T, int j, cc_real *lo, cc_real *hi)
{
    cc_real scale_rhs = L_(1.0), infeas = L_(0.0);
    int r, k, ns = 0, st;
    for (r = 0; r < T->m; ++r) {
        ns += !T->eq[r];
    }
    T->art = T->nv + ns;
    T->ncol = T->art + T->m;
    T->iter = 0;
    for (r = 0, ns = 0; r < T->m; ++r) {
        cc_real scale = L_(0.0), sign, rhs = T->t[r][NCOL];
        for (k = 0; k < T->nv; ++k) {
            scale = CC_FABS(T->t[r][k]) > scale ? CC_FABS(T->t[r][k]) : scale;
        }
        for (k = T->nv; k <= NCOL; ++k) {
            T->t[r][k] = L_(0.0);
        }
        if (!T->eq[r]) {
            T->t[r][T->nv + ns++] = scale; /* the slack (scaled with its row below) */
        }
        sign = rhs < L_(0.0) ? L_(-1.0) : L_(1.0);
        for (k = 0; k < T->art; ++k) {
            T->t[r][k] *= sign / scale;
        }
        T->t[r][T->ncol] = sign * rhs / scale;
        scale_rhs = T->t[r][T->ncol] > scale_rhs ? T->t[r][T->ncol] : scale_rhs;
        if (!T->eq[r] && sign > L_(0.0)) {
            T->basis[r] = T->nv + ns - 1; /* its slack is basic: no artificial */
        } else {
            T->t[r][T->art + r] = L_(1.0);
            T->basis[r] = T->art + r;
        }
    }
    for (k = 0; k <= T->ncol; ++k) { /* phase 1: the sum of the basic artificials */
        T->d[k] = L_(0.0);
    }
    for (r = 0; r < T->m; ++r) {
        for (k = 0; T->basis[r] >= T->art && k <= T->ncol; ++k) {
            T->d[k] -= k < T->art || k == T->ncol ? T->t[r][k] : L_(0.0);
        }
    }
    st = lp_simplex(T, T->ncol);
    for (r = 0; st == OK && r < T->m; ++r) {
        infeas += T->basis[r] >= T->art ? CC_FABS(T->t[r][T->ncol]) : L_(0.0);
    }
    if (st != OK || infeas > TOL_FEAS * scale_rhs) {
        return st != OK ? st : INFEASIBLE;
    }
    for (r = 0; r < T->m; ++r) { /* an artificial still basic (at ~0): pivot it out, or drop its row */
        int best = -1;
        cc_real amax = TOL_PIV;
        for (k = 0; T->basis[r] >= T->art && k < T->art; ++k) {
            if (CC_FABS(T->t[r][k]) > amax) {
                amax = CC_FABS(T->t[r][k]);
                best = k;
            }
        }
        if (T->basis[r] >= T->art) {
            T->t[r][T->ncol] = L_(0.0);
            if (best >= 0) {
                lp_pivot(T, r, best);
            } else {
                for (k = 0; k < T->art; ++k) {
                    T->t[r][k] = L_(0.0);
                }
            }
        }
    }
    lp_objective(T, j, L_(1.0));
    st = lp_simplex(T, T->art);
    *lo = lp_value(T, j);
    lp_objective(T, j, L_(-1.0));
    st = st == OK ? lp_simplex(T, T->art) : st;
    *hi = lp_value(T, j);
    *hi = *hi < *lo ? *lo : *hi;
    return st;
}

/* A row of the joint's torque over the selected edges and t, or 0 when it does not couple */
static int has_h(const cc_real *h, int ngen)
{
    int k;
    for (k = 0; k < ngen; ++k) {
        if (h[k] != L_(0.0)) {
            return 1;
        }
    }
    return 0;
}

/* The LP of a direction's edges: the multipliers, then t = s'' - A in [0, B - A]; rows for the
 * object's dynamics, t's range, the caps (cap NULL: none) and the coupled joints' torques */
/* The torque row's h over the selected edges (row[0..n)) and the torque of the least normal
 * forces (returned, added to the row's constant).  mg NULL (no margins): h itself, 0.  Else the
 * edges of angle a - t at contact c are e'+ = m0 e+ + m1 e-, e'- = m1 e+ + m0 e- (cc_cone_margins),
 * so h' likewise, and the least normal force fmin_c is a fixed multiplier on the selected edges:
 * fmin_c / cos(a - t) on a sliding contact's one edge, half of it on each of both (sticking or
 * fixed: fmin_c n_c), i.e. m2 (2 or 1) / (m0 + m1) (cc_cone_slide_fmin's shift) */
static cc_real lp_torque_h(const cc_real *h, const cc_real (*mg)[3], const int *idx, int n, cc_real *row)
{
    cc_real shift = L_(0.0);
    int e, j;
    for (e = 0; e < n; ++e) {
        const int c = idx[e] / 2, plus = idx[e] % 2 == 0;
        int both = 0;
        if (!mg) {
            row[e] = h[idx[e]];
            continue;
        }
        row[e] = plus ? mg[c][0] * h[2 * c] + mg[c][1] * h[2 * c + 1]
                      : mg[c][1] * h[2 * c] + mg[c][0] * h[2 * c + 1];
        for (j = 0; j < n; ++j) {
            both |= j != e && idx[j] / 2 == c;
        }
        if (mg[c][2] != L_(0.0)) {
            shift += (both ? mg[c][2] : L_(2.0) * mg[c][2]) / (mg[c][0] + mg[c][1]) * row[e];
        }
    }
    return shift;
}

static int lp_edges(lim_lp *T, const cc_limits_desc *L, const cc_cone_kin *k, const cc_real (*v)[3],
                    int direction, cc_real sd, const cc_real ab[2], const cc_real *lim, const cc_real *cap,
                    const cc_real (*mg)[3])
{
    const cc_scene_desc *d = L->scene;
    const int stride = CC_LIMITS_STRIDE(d->ngen);
    const cc_real sd2 = sd * sd, A = ab[0];
    cc_real row[NV], w[3];
    int idx[CC_CONE_MAX_GEN], n, i, c, r, st = OK;
    n = cc_cone_select(k, direction, idx);
    T->m = 0;
    T->nv = n + 1;
    for (r = 0; r < 3; ++r) {
        w[r] = v[1][r] * sd2 + v[2][r];
    }
    if (k->mg) {
        (void)cc_cone_slide_fmin(k, idx, n, w); /* a least normal force at a sliding contact */
    }
    for (r = 0; st == OK && r < 3; ++r) { /* sum_k b_k lambda_k - v1 t = v2 sd^2 + v3 + v1 A */
        for (i = 0; i < n; ++i) {
            row[i] = k->b[idx[i]][r];
        }
        row[n] = -v[0][r];
        st = lp_add(T, row, w[r] + v[0][r] * A, 1);
    }
    for (i = 0; i < n; ++i) {
        row[i] = L_(0.0);
    }
    row[n] = L_(1.0);
    st = st == OK ? lp_add(T, row, ab[1] - A, 0) : st;
    for (c = 0; st == OK && cap && c < k->ncontact; ++c) { /* sum of contact c's multipliers <= cap_c */
        for (i = 0; i < n; ++i) {
            row[i] = idx[i] / 2 == c ? L_(1.0) : L_(0.0);
        }
        row[n] = L_(0.0);
        st = lp_add(T, row, cap[c], 0);
    }
    for (i = 0; st == OK && i < L->nr; ++i) { /* tau_lo <= a (t + A) + b sd^2 + c + h lambda <= tau_hi */
        const cc_real *q = lim + i * stride;
        cc_real base = q[6] * A + q[7] * sd2 + q[8], shift;
        int e;
        if (!has_h(q + 9, d->ngen)) {
            continue;
        }
        shift = lp_torque_h(q + 9, mg, idx, n, row);
        base = mg ? base + shift : base; /* margin-free: the constant untouched (to the bit) */
        row[n] = q[6];
        st = lp_add(T, row, q[5] - base, 0);
        for (e = 0; e <= n; ++e) {
            row[e] = -row[e];
        }
        st = st == OK ? lp_add(T, row, base - q[4], 0) : st;
    }
    return st;
}

/* [lo, hi] of s'' in [A, B] for a direction's edges with the coupled torque rows */
static int lp_piece(const cc_limits_desc *L, const cc_cone_kin *k, const cc_real (*v)[3], int direction,
                    cc_real sd, const cc_real ab[2], const cc_real *lim, const cc_real *cap,
                    const cc_real (*mg)[3], cc_real *lo, cc_real *hi)
{
    lim_lp T;
    cc_real tlo = L_(0.0), thi = L_(0.0);
    int st = lp_edges(&T, L, k, v, direction, sd, ab, lim, cap, mg);
    st = st == OK ? lp_solve(&T, T.nv - 1, &tlo, &thi) : st;
    *lo = ab[0] + tlo;
    *hi = ab[0] + thi;
    *lo = *lo > ab[1] ? ab[1] : *lo;
    *hi = *hi > ab[1] ? ab[1] : *hi;
    return st;
}

/* The coupled bounds: cc_lp_bounds's modes over lp_piece */
static int coupled_bounds(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd,
                          const cc_real ab[2], const cc_real *lim, cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2],
                          int *n)
{
    const cc_scene_desc *d = L->scene;
    const char *base = (const char *)pp;
    const cc_real *cap = *(const int *)(const void *)(base + d->off_capped)
        ? (const cc_real *)(const void *)(base + d->off_cap) : 0;
    /* the margins' coefficients (cc_cone_margins, prepared with pp) when a margin is set */
    const cc_real (*mg)[3] = *(const int *)(const void *)(base + d->off_margins)
        ? (const cc_real (*)[3])(const void *)(base + d->off_mg) : 0;
    cc_cone_kin view;
    cc_real lo, hi;
    int dir, st;
    *n = 0;
    st = cc_scene_kin_view(d, pp, s, w, &view);
    if (st != OK) {
        return st;
    }
    if (mode == CC_CONE_MODE_PAPER || sd != L_(0.0)) {
        dir = (mode == CC_CONE_MODE_PAPER || sd > L_(0.0)) ? 1 : -1;
        st = lp_piece(L, &view, (const cc_real (*)[3])&w[3 * d->nc], dir, sd, ab, lim, cap, mg, &lo, &hi);
        if (st == OK) {
            lohi[0][0] = lo;
            lohi[0][1] = hi;
            *n = 1;
        }
        return st;
    }
    for (dir = -1; dir <= 1; ++dir) { /* at rest: s'' <= 0 sliding back, 0 sticking, >= 0 sliding forward */
        st = lp_piece(L, &view, (const cc_real (*)[3])&w[3 * d->nc], dir, L_(0.0), ab, lim, cap, mg,
                      &lo, &hi);
        if (st == INFEASIBLE) {
            continue;
        }
        if (st != OK) {
            *n = 0;
            return st;
        }
        if (dir < 0 ? lo > L_(0.0) : (dir > 0 ? hi < L_(0.0) : lo > L_(0.0) || hi < L_(0.0))) {
            continue;
        }
        lo = dir < 0 ? lo : (lo > L_(0.0) ? lo : L_(0.0));
        hi = dir > 0 ? hi : (hi < L_(0.0) ? hi : L_(0.0));
        if (*n > 0 && lo <= lohi[*n - 1][1]) {
            lohi[*n - 1][1] = hi > lohi[*n - 1][1] ? hi : lohi[*n - 1][1];
        } else {
            lohi[*n][0] = lo;
            lohi[*n][1] = hi;
            ++*n;
        }
    }
    return *n > 0 ? OK : INFEASIBLE;
}

/* lo <= a x + r <= hi narrows [ab[0], ab[1]] (a = 0: r in [lo, hi] or nothing) */
static void clip(cc_real a, cc_real r, cc_real lo, cc_real hi, cc_real ab[2])
{
    if (a == L_(0.0)) {
        if (!(r >= lo && r <= hi)) {
            ab[0] = L_(1.0);
            ab[1] = L_(-1.0);
        }
        return;
    }
    {
        const cc_real x0 = (a > L_(0.0) ? lo - r : hi - r) / a, x1 = (a > L_(0.0) ? hi - r : lo - r) / a;
        ab[0] = x0 > ab[0] ? x0 : ab[0];
        ab[1] = x1 < ab[1] ? x1 : ab[1];
    }
}

/* The path and the kernel's rows at s in w's limits part; SINGULAR for a NaN, DOMAIN for a joint
 * outside its position limits */
static int path_limits(const cc_limits_desc *L, const void *pp, cc_real s, cc_real *w)
{
    const cc_scene_desc *d = L->scene;
    cc_real *q = w + L->nw_scene, *dq = q + d->nq, *ddq = dq + d->nq, *scratch = ddq + d->nq;
    cc_real *lim = scratch + CC_SCENE_SCRATCH_(d->ntau);
    const int stride = CC_LIMITS_STRIDE(d->ngen);
    int i, k;
    d->path(pp, s, q, dq, ddq, scratch);
    L->lim(pp, q, dq, ddq, lim);
    for (i = 0; i < L->nr * stride; ++i) {
        if (isnan(lim[i])) {
            return SINGULAR;
        }
    }
    for (i = 0; i < L->nr; ++i) {
        for (k = 0; k < 3; ++k) {
            if (!isfinite(q[3 + i + k * d->nq])) {
                return SINGULAR;
            }
        }
        if (!(q[3 + i] >= lim[i * stride] && q[3 + i] <= lim[i * stride + 1])) {
            return DOMAIN;
        }
    }
    return OK;
}

/* The limits on the contact bounds st, lohi, n at (s, sd) of a prepared set */
static int limit_bounds(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd, cc_real *w,
                        cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n, int st)
{
    const cc_scene_desc *d = L->scene;
    const int stride = CC_LIMITS_STRIDE(d->ngen);
    const cc_real *dq = w + L->nw_scene + d->nq, *ddq = dq + d->nq, sd2 = sd * sd;
    const cc_real *lim = ddq + d->nq + CC_SCENE_SCRATCH_(d->ntau);
    const cc_real theta = *(const cc_real *)(const void *)((const char *)pp + d->off_theta);
    cc_real ab[2];
    int i, m = 0, coupled = 0;
    if (st != OK && st != INFEASIBLE) {
        return st;
    }
    st = st == OK ? path_limits(L, pp, s, w) : path_limits(L, pp, s, w) == DOMAIN ? DOMAIN : st;
    if (st != OK) {
        *n = 0;
        return st;
    }
    ab[0] = -theta;
    ab[1] = theta;
    for (i = 0; i < L->nr; ++i) {
        const cc_real *r = lim + i * stride;
        if (CC_FABS(dq[3 + i]) * CC_FABS(sd) > r[2]) { /* above the velocity limit's curve */
            ab[0] = L_(1.0);
            ab[1] = L_(-1.0);
        }
        clip(dq[3 + i], ddq[3 + i] * sd2, -r[3], r[3], ab);
        if (has_h(r + 9, d->ngen)) {
            coupled = 1;
        } else if (!isinf(r[4]) || !isinf(r[5])) {
            clip(r[6], r[7] * sd2 + r[8], r[4], r[5], ab);
        }
    }
    if (!(ab[0] <= ab[1])) {
        *n = 0;
        return INFEASIBLE;
    }
    if (coupled) {
        return coupled_bounds(L, pp, mode, s, sd, ab, lim, w, lohi, n);
    }
    for (i = 0; i < *n; ++i) { /* the contact bounds' intervals within [A, B] */
        const cc_real lo = lohi[i][0] > ab[0] ? lohi[i][0] : ab[0], hi = lohi[i][1] < ab[1] ? lohi[i][1] : ab[1];
        if (lo <= hi) {
            lohi[m][0] = lo;
            lohi[m][1] = hi;
            ++m;
        }
    }
    *n = m;
    return m > 0 ? OK : INFEASIBLE;
}

int cc_limits_bounds_prepared(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd,
                              cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    const int st = L ? cc_scene_bounds_prepared(L->scene, pp, mode, s, sd, w, lohi, n) : BAD_ARG;
    return L ? limit_bounds(L, pp, mode, s, sd, w, lohi, n, st) : st;
}

int cc_limits_bounds_cached(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd,
                            cc_bounds_cache *cache, cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    const int st = L ? cc_scene_bounds_cached(L->scene, pp, mode, s, sd, cache, w, lohi, n) : BAD_ARG;
    return L ? limit_bounds(L, pp, mode, s, sd, w, lohi, n, st) : st;
}

int cc_limits_bounds(const cc_limits_desc *L, const void *p, void *pp, int mode, cc_real s, cc_real sd,
                     cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    const int st = L ? cc_scene_bounds(L->scene, p, pp, mode, s, sd, w, lohi, n) : BAD_ARG;
    return L ? limit_bounds(L, pp, mode, s, sd, w, lohi, n, st) : st;
}

int cc_limits_path(const cc_limits_desc *L, const void *p, void *pp, cc_real s, cc_real *q, cc_real *dq,
                   cc_real *ddq, cc_real *w)
{
    const int st = L ? cc_scene_path(L->scene, p, pp, s, q, dq, ddq, w) : BAD_ARG;
    return st == OK ? path_limits(L, pp, s, w) : st;
}

int cc_limits_controls(const cc_limits_desc *L, const void *p, void *pp, cc_real s, cc_real sd, cc_real sdd,
                       cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w)
{
    const int st = L ? cc_scene_controls(L->scene, p, pp, s, sd, sdd, qr, dqr, ddqr, w) : BAD_ARG;
    return st == OK ? path_limits(L, pp, s, w) : st;
}

int cc_limits_controls_prepared(const cc_limits_desc *L, const void *pp, cc_real s, cc_real sd, cc_real sdd,
                                cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w)
{
    const int st = L ? cc_scene_controls_prepared(L->scene, pp, s, sd, sdd, qr, dqr, ddqr, w) : BAD_ARG;
    return st == OK ? path_limits(L, pp, s, w) : st;
}
