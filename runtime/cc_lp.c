/*
 * cc_lp.c - the s'' bounds with a force cap per contact: a small dense
 * two-phase simplex (Bland's rule) and the modes of cc_cone_bounds around it.
 * See cc_lp.h.
 */
#include "cc_lp.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
/* the float build's file-scope names (whole-program analysers tell the two apart) */
#define tableau tableau_f32
#define pivot pivot_f32
#define simplex simplex_f32
#define objective objective_f32
#define value_of value_of_f32
#define lp_interval lp_interval_f32
#define add_row add_row_f32
#define solve solve_f32
#define basis_columns basis_columns_f32
#define phase1 phase1_f32
#define drop_artificials drop_artificials_f32
#define lp_rows lp_rows_f32
#define lp_rest_pieces lp_rest_pieces_f32
#define L(x) (x##f)
#define FABS fabsf
#define COS CC_COSF
#define TOL_PIV 1e-6f    /* a pivot element (rows scaled to unit max-norm) */
#define TOL_COST 1e-6f   /* a reduced cost that counts as negative */
#define TOL_FEAS 1e-5f   /* phase 1's residual, relative to the right-hand side's scale */
#else
#define L(x) (x)
#define FABS fabs
#define COS cos
#define TOL_PIV 1e-11
#define TOL_COST 1e-12
#define TOL_FEAS 1e-10
#endif

#define MAXR (CC_LP_MAX_EQ + CC_LP_MAX_UB)
#define MAXC (CC_LP_MAX_VARS + CC_LP_MAX_UB + CC_LP_MAX_EQ)

/* The dense tableau: m rows over ncol columns (the variables, the slacks of
 * the inequalities, the artificials of the equalities from art on) and the
 * right-hand side in column ncol; d the reduced costs, d[ncol] = -objective. */
typedef struct {
    cc_real t[MAXR][MAXC + 1];
    cc_real d[MAXC + 1];
    int basis[MAXR], eq[MAXR];
    int m, ncol, art, iter;
} tableau;

/* CC_NO_LP (runtime/cc_profile.h; set by the firmware profiles CC_PROFILE_TRACK
 * and CC_PROFILE_PLAN, docs/embedded.md "Firmware profiles"): no simplex.  cc_lp_caps is kept (the
 * parameter checks are the full build's), cc_lp_range and cc_lp_bounds
 * return BAD_PARAM: with a force cap set (a finite margin_fmax > 0) every
 * bounds call returns NAME_BAD_PARAM (cc_plan: CC_BAD_PARAM, cc_track: the
 * tick's bounds_status and CC_TRACK_BOUNDS_ERR).  Without a cap (margin_fmax
 * 0 or +inf, the default) every result is the full build's. */
#if !CC_NO_LP
static void pivot(tableau *T, int r, int j)
{
    const int nc = T->ncol;
    const cc_real p = T->t[r][j];
    cc_real f;
    int i, k;
    for (k = 0; k <= nc; ++k) {
        T->t[r][k] /= p;
    }
    T->t[r][j] = L(1.0);
    for (i = 0; i < T->m; ++i) {
        f = T->t[i][j];
        if (i != r && f != L(0.0)) {
            for (k = 0; k <= nc; ++k) {
                T->t[i][k] -= f * T->t[r][k];
            }
            T->t[i][j] = L(0.0);
        }
    }
    f = T->d[j];
    if (f != L(0.0)) {
        for (k = 0; k <= nc; ++k) {
            T->d[k] -= f * T->t[r][k];
        }
        T->d[j] = L(0.0);
    }
    T->basis[r] = j;
}

/* Minimise over the columns below nallow (the artificials are barred after
 * phase 1): Bland's rule, the entering column the first with a negative
 * reduced cost, the leaving row the least ratio, ties to the least basic index. */
static int simplex(tableau *T, int nallow)
{
    for (;;) {
        cc_real best = L(0.0);
        int i, j, r = -1;
        for (j = 0; j < nallow && !(T->d[j] < -TOL_COST); ++j) {
        }
        if (j == nallow) {
            return CC_LP_OK;
        }
        if (T->iter >= CC_LP_MAX_ITER) {
            return CC_LP_LIMIT;
        }
        for (i = 0; i < T->m; ++i) {
            const cc_real a = T->t[i][j];
            if (a > TOL_PIV) {
                const cc_real rhs = T->t[i][T->ncol];
                const cc_real ratio = rhs > L(0.0) ? rhs / a : L(0.0); /* round-off below 0: degenerate */
                if (r < 0 || ratio < best || (ratio == best && T->basis[i] < T->basis[r])) {
                    r = i;
                    best = ratio;
                }
            }
        }
        if (r < 0) {
            return CC_LP_UNBOUNDED;
        }
        pivot(T, r, j);
        ++T->iter;
    }
}

/* The reduced costs of minimising sign * x[j] at the current basis */
static void objective(tableau *T, int j, cc_real sign)
{
    int i, k;
    for (k = 0; k <= T->ncol; ++k) {
        T->d[k] = L(0.0);
    }
    T->d[j] = sign;
    for (i = 0; i < T->m; ++i) {
        if (T->basis[i] == j) {
            for (k = 0; k <= T->ncol; ++k) {
                T->d[k] -= sign * T->t[i][k];
            }
        }
    }
}

static cc_real value_of(const tableau *T, int j)
{
    int i;
    for (i = 0; i < T->m; ++i) {
        if (T->basis[i] == j) {
            return T->t[i][T->ncol] > L(0.0) ? T->t[i][T->ncol] : L(0.0);
        }
    }
    return L(0.0);
}

/* One row of the problem into the tableau, scaled to unit max-norm: an
 * inequality a x <= rhs (rhs >= 0) or an equality a x = rhs (its sign made
 * rhs >= 0).  An all-zero row is left out (INFEASIBLE for an equality with
 * rhs != 0). */
static int add_row(tableau *T, const cc_real *a, int n, cc_real rhs, int eq)
{
    cc_real scale = L(0.0), sign;
    int k;
    for (k = 0; k < n; ++k) {
        scale = FABS(a[k]) > scale ? FABS(a[k]) : scale;
    }
    if (!(scale > L(0.0))) {
        return eq && FABS(rhs) > TOL_FEAS ? CC_LP_INFEASIBLE : CC_LP_OK;
    }
    sign = rhs < L(0.0) ? L(-1.0) : L(1.0); /* (an inequality's rhs is >= 0) */
    for (k = 0; k < n; ++k) {
        T->t[T->m][k] = sign * a[k] / scale;
    }
    T->t[T->m][MAXC] = sign * rhs / scale; /* (moved to column ncol by solve) */
    T->eq[T->m] = eq;
    ++T->m;
    return CC_LP_OK;
}

/* The slack of each inequality and the artificial of each equality basic in
 * its row, the right-hand side moved from column MAXC to column ncol; returns
 * the scale of the equalities' right-hand sides (phase 1's tolerance) */
static cc_real basis_columns(tableau *T, int n)
{
    cc_real rhs_scale = L(1.0);
    int k, r, nub = 0, neq = 0;
    for (r = 0; r < T->m; ++r) {
        nub += !T->eq[r];
    }
    T->art = n + nub;
    T->ncol = n + nub;
    T->iter = 0;
    for (r = 0; r < T->m; ++r) {
        const cc_real rhs = T->t[r][MAXC];
        const int col = T->eq[r] ? T->art + neq++ : n + (r - neq);
        for (k = n; k <= MAXC; ++k) {
            T->t[r][k] = L(0.0);
        }
        T->t[r][col] = L(1.0);
        T->basis[r] = col;
        T->t[r][MAXC] = rhs;
        if (T->eq[r]) {
            rhs_scale = rhs > rhs_scale ? rhs : rhs_scale;
        }
    }
    T->ncol = n + nub + neq;
    for (r = 0; r < T->m; ++r) {
        T->t[r][T->ncol] = T->t[r][MAXC];
    }
    return rhs_scale;
}

/* Phase 1: minimise the sum of the artificials; INFEASIBLE when it stays
 * above TOL_FEAS of the right-hand sides' scale */
static int phase1(tableau *T, cc_real rhs_scale)
{
    cc_real infeas = L(0.0);
    int k, r, st;
    for (k = 0; k <= T->ncol; ++k) {
        T->d[k] = L(0.0);
    }
    for (r = 0; r < T->m; ++r) {
        for (k = 0; T->eq[r] && k < T->art; ++k) {
            T->d[k] -= T->t[r][k];
        }
        T->d[T->ncol] -= T->eq[r] ? T->t[r][T->ncol] : L(0.0);
    }
    st = simplex(T, T->ncol);
    if (st != CC_LP_OK) {
        return st == CC_LP_UNBOUNDED ? CC_LP_LIMIT : st; /* (phase 1 is bounded below by 0) */
    }
    for (r = 0; r < T->m; ++r) {
        if (T->basis[r] >= T->art) {
            infeas += FABS(T->t[r][T->ncol]);
        }
    }
    return infeas > TOL_FEAS * rhs_scale ? CC_LP_INFEASIBLE : CC_LP_OK;
}

/* Artificials still basic after phase 1 (at ~0): pivot each out on its row's
 * largest entry among the real columns, or drop the row (redundant) */
static void drop_artificials(tableau *T)
{
    int k, r;
    for (r = 0; r < T->m; ++r) {
        if (T->basis[r] >= T->art) {
            int best = -1;
            cc_real amax = TOL_PIV;
            for (k = 0; k < T->art; ++k) {
                if (FABS(T->t[r][k]) > amax) {
                    amax = FABS(T->t[r][k]);
                    best = k;
                }
            }
            if (best >= 0) {
                T->t[r][T->ncol] = L(0.0);
                pivot(T, r, best);
            } else {
                for (k = 0; k <= T->ncol; ++k) {
                    T->t[r][k] = L(0.0);
                }
            }
        }
    }
}

/* min and max of x[j] over the rows of T (add_row) and x >= 0 */
static int solve(tableau *T, int n, int j, cc_real *lo, cc_real *hi)
{
    int st = phase1(T, basis_columns(T, n));
    if (st != CC_LP_OK) {
        return st;
    }
    drop_artificials(T);
    /* phase 2: min x[j], then max x[j] from the optimum of the first */
    objective(T, j, L(1.0));
    st = simplex(T, T->art);
    if (st != CC_LP_OK) {
        return st;
    }
    *lo = value_of(T, j);
    objective(T, j, L(-1.0));
    st = simplex(T, T->art);
    if (st != CC_LP_OK) {
        return st;
    }
    *hi = value_of(T, j);
    if (*hi < *lo) {
        *hi = *lo;
    }
    return CC_LP_OK;
}

int cc_lp_range(int n, int meq, const cc_real *Aeq, const cc_real *beq, int mub, const cc_real *Aub,
                const cc_real *bub, int j, cc_real *lo, cc_real *hi)
{
    tableau T;
    int i, st = CC_LP_OK;
    if (!lo || !hi || n < 1 || n > CC_LP_MAX_VARS || meq < 0 || meq > CC_LP_MAX_EQ || mub < 0
        || mub > CC_LP_MAX_UB || j < 0 || j >= n || (meq > 0 && (!Aeq || !beq)) || (mub > 0 && (!Aub || !bub))) {
        return CC_LP_BAD_ARG;
    }
    if ((meq > 0 && (!cc_cone_finite(Aeq, meq * n) || !cc_cone_finite(beq, meq)))
        || (mub > 0 && (!cc_cone_finite(Aub, mub * n) || !cc_cone_finite(bub, mub)))) {
        return CC_LP_BAD_ARG;
    }
    for (i = 0; i < mub; ++i) {
        if (!(bub[i] >= L(0.0))) {
            return CC_LP_BAD_ARG;
        }
    }
    T.m = 0;
    for (i = 0; st == CC_LP_OK && i < mub; ++i) {
        st = add_row(&T, &Aub[i * n], n, bub[i], 0);
    }
    for (i = 0; st == CC_LP_OK && i < meq; ++i) {
        st = add_row(&T, &Aeq[i * n], n, beq[i], 1);
    }
    return st != CC_LP_OK ? st : solve(&T, n, j, lo, hi);
}

#endif /* CC_NO_LP */

int cc_lp_caps(const cc_real *alpha, const cc_real *fmin, cc_real delta, const cc_real *dc, cc_real fmax,
               int ncontact, cc_real *cap, int *capped)
{
    int c, on;
    if (!alpha || !fmin || ncontact < 0) {
        return CC_LP_BAD_ARG;
    }
    if (isnan(fmax) || (isinf(fmax) && fmax < L(0.0))) {
        return CC_CONE_NONFINITE; /* NaN or -inf (+inf is a value: no cap) */
    }
    if (!(fmax >= L(0.0))) {
        return CC_CONE_BAD_PARAM;
    }
    on = fmax > L(0.0) && isfinite(fmax);
    for (c = 0; on && c < ncontact; ++c) {
        if (!(fmax >= fmin[c])) {
            return CC_CONE_BAD_PARAM;
        }
    }
    for (c = 0; cap && c < ncontact; ++c) {
        /* alpha - (delta + dc[c]) in [0, pi/2) (cc_cone_margins has checked it): the cosine is positive */
        cap[c] = on ? (fmax - fmin[c]) / COS(alpha[c] - (delta + (dc ? dc[c] : L(0.0)))) : fmax;
    }
    if (capped) {
        *capped = on;
    }
    return CC_LP_OK;
}

#if !CC_NO_LP
/* The LP of the direction's edges within the caps, straight into the
 * tableau (no copy of the problem on the stack): the edges' multipliers, then
 * t = s'' + theta in [0, 2 theta]; returns the number of edges (the column
 * of t) in *n, or INFEASIBLE for a row that cannot hold */
static int lp_rows(tableau *T, const cc_cone_kin *k, const cc_real (*v)[3], cc_real sd, cc_real theta,
                   int direction, const cc_real *cap, int *n_edges)
{
    cc_real row[CC_LP_MAX_VARS], w[3];
    const cc_real sd2 = sd * sd;
    int idx[CC_CONE_MAX_GEN], n, c, i, r, st = CC_LP_OK;
    n = cc_cone_select(k, direction, idx);
    *n_edges = n;
    for (r = 0; r < 3; ++r) {
        w[r] = v[1][r] * sd2 + v[2][r];
    }
    if (k->mg) {
        (void)cc_cone_slide_fmin(k, idx, n, w); /* a least normal force at a sliding contact */
    }
    T->m = 0;
    for (c = 0; st == CC_LP_OK && c < k->ncontact; ++c) { /* sum of contact c's multipliers <= cap_c */
        int any = 0;
        if (!isfinite(cap[c])) {
            continue;
        }
        for (i = 0; i < n; ++i) {
            row[i] = idx[i] / 2 == c ? L(1.0) : L(0.0);
            any |= idx[i] / 2 == c;
        }
        row[n] = L(0.0);
        st = any ? add_row(T, row, n + 1, cap[c], 0) : CC_LP_OK;
    }
    for (i = 0; i < n; ++i) { /* t <= 2 theta */
        row[i] = L(0.0);
    }
    row[n] = L(1.0);
    st = st == CC_LP_OK ? add_row(T, row, n + 1, L(2.0) * theta, 0) : st;
    for (r = 0; st == CC_LP_OK && r < 3; ++r) { /* sum_k b_k lambda_k - v1 t = v2 sd^2 + v3 - v1 theta */
        for (i = 0; i < n; ++i) {
            row[i] = k->b[idx[i]][r];
        }
        row[n] = -v[0][r];
        st = add_row(T, row, n + 1, w[r] - v[0][r] * theta, 1);
    }
    return st;
}

/* [lo, hi] of s'' in [-theta, theta] for the direction's edges within the caps */
static int lp_interval(const cc_cone_kin *k, const cc_real (*v)[3], cc_real sd, cc_real theta, int direction,
                       const cc_real *cap, cc_real *lo, cc_real *hi)
{
    tableau T;
    cc_real tlo, thi;
    int n, st = lp_rows(&T, k, v, sd, theta, direction, cap, &n);
    st = st == CC_LP_OK ? solve(&T, n + 1, n, &tlo, &thi) : st;
    if (st == CC_LP_UNBOUNDED) {
        /* t <= 2 theta bounds the variable: an unbounded ray is the simplex's rounding
         * with absurd magnitudes (the fuzzer: a 2e5 m block, a cap of 1.7e308), so no
         * optimum was reached, which is LIMIT's meaning */
        st = CC_LP_LIMIT;
    }
    if (st != CC_LP_OK) {
        return st;
    }
    *lo = tlo - theta;
    *hi = thi - theta;
    /* both ends into [-theta, theta]: an optimum an ulp past its bound (t
     * just above 2 theta, found by the fuzzer with a subnormal theta and
     * caps) is the bound; and a min an ulp above the max (a one-point set)
     * is that point */
    *lo = *lo < -theta ? -theta : (*lo > theta ? theta : *lo);
    *hi = *hi > theta ? theta : (*hi < -theta ? -theta : *hi);
    if (*lo > *hi) {
        *lo = *hi = L(0.5) * *lo + L(0.5) * *hi;
    }
    return CC_LP_OK;
}

/* Consistent mode at rest (as cc_cone.c): the pieces of backward sliding for
 * s'' < 0, sticking at s'' = 0 and forward sliding for s'' > 0, in order
 * (an infeasible piece is left out) */
static int lp_rest_pieces(const cc_cone_kin *k, const cc_real (*v)[3], cc_real theta, const cc_real *cap,
                          cc_real piece[3][2], int *np)
{
    cc_real lo, hi;
    int dir, st = CC_LP_OK;
    *np = 0;
    for (dir = -1; st == CC_LP_OK && dir <= 1; ++dir) {
        st = lp_interval(k, v, L(0.0), theta, dir, cap, &lo, &hi);
        /* the part of [lo, hi] with s'' <= 0, = 0 or >= 0 */
        if (st == CC_LP_OK && (dir < 0 ? lo <= L(0.0) : (dir > 0 ? hi >= L(0.0) : lo <= L(0.0) && hi >= L(0.0)))) {
            piece[*np][0] = dir < 0 ? lo : (lo > L(0.0) ? lo : L(0.0));
            piece[*np][1] = dir > 0 ? hi : (hi < L(0.0) ? hi : L(0.0));
            ++*np;
        }
        st = st == CC_LP_INFEASIBLE ? CC_LP_OK : st;
    }
    return st;
}

int cc_lp_bounds(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                 const cc_real *cap, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    cc_real piece[3][2], lo, hi;
    int np = 0, i, st;
    if (!k || !v || !cap || !lohi || !n || (mode != CC_CONE_MODE_PAPER && mode != CC_CONE_MODE_CONSISTENT)
        || k->ncontact < 0 || 2 * k->ncontact > CC_CONE_MAX_GEN) {
        return CC_CONE_BAD_ARG;
    }
    *n = 0;
    if (mode == CC_CONE_MODE_PAPER || sd != L(0.0)) {
        const int direction = (mode == CC_CONE_MODE_PAPER || sd > L(0.0)) ? 1 : -1;
        st = lp_interval(k, v, sd, theta, direction, cap, &lo, &hi);
        if (st != CC_LP_OK) {
            return st;
        }
        if (!isfinite(lo) || !isfinite(hi)) {
            return CC_CONE_NONFINITE;
        }
        lohi[0][0] = lo;
        lohi[0][1] = hi;
        *n = 1;
        return CC_CONE_OK;
    }
    st = lp_rest_pieces(k, v, theta, cap, piece, &np);
    if (st != CC_LP_OK) {
        return st;
    }
    for (i = 0; i < np; ++i) {
        if (*n > 0 && piece[i][0] <= lohi[*n - 1][1]) {
            if (piece[i][1] > lohi[*n - 1][1]) {
                lohi[*n - 1][1] = piece[i][1];
            }
        } else {
            lohi[*n][0] = piece[i][0];
            lohi[*n][1] = piece[i][1];
            ++*n;
        }
    }
    for (i = 0; i < *n; ++i) {
        if (!isfinite(lohi[i][0]) || !isfinite(lohi[i][1])) {
            *n = 0;
            return CC_CONE_NONFINITE;
        }
    }
    return *n > 0 ? CC_CONE_OK : CC_CONE_INFEASIBLE;
}

#else /* CC_NO_LP */

int cc_lp_range(int n, int meq, const cc_real *Aeq, const cc_real *beq, int mub, const cc_real *Aub,
                const cc_real *bub, int j, cc_real *lo, cc_real *hi)
{
    (void)n; (void)meq; (void)Aeq; (void)beq; (void)mub; (void)Aub; (void)bub; (void)j; (void)lo; (void)hi;
    return CC_CONE_BAD_PARAM;
}

int cc_lp_bounds(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                 const cc_real *cap, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    (void)k; (void)v; (void)mode; (void)sd; (void)theta; (void)cap; (void)lohi;
    if (n) {
        *n = 0;
    }
    return CC_CONE_BAD_PARAM;
}

#endif /* CC_NO_LP */
