/*
 * cc_robust.c - the intersection of the admissible s'' sets of several
 * parameter sets (cc_robust.h; docs/robust.md).
 */
#include "cc_robust.h"

#define RB_CAP (2 * CC_MAX_INTERVALS) /* a intersect b has at most na + nb - 1 pieces */

/* Keep the lowest and highest pieces of p[0..np) and the widest between them,
 * CC_MAX_INTERVALS in all, in order. */
static void rb_keep(const cc_real (*p)[2], int np, cc_real out[][2], int *n)
{
    int keep[RB_CAP] = { 0 }, i, j, k = 0;
    if (np <= CC_MAX_INTERVALS) {
        for (i = 0; i < np; ++i) { out[i][0] = p[i][0]; out[i][1] = p[i][1]; }
        *n = np;
        return;
    }
    keep[0] = keep[np - 1] = 1;
    for (j = 2; j < CC_MAX_INTERVALS; ++j) { /* the widest interior pieces not yet kept */
        int best = -1;
        for (i = 1; i < np - 1; ++i)
            if (!keep[i] && (best < 0 || p[i][1] - p[i][0] > p[best][1] - p[best][0])) best = i;
        if (best >= 0) keep[best] = 1;
    }
    for (i = 0; i < np; ++i)
        if (keep[i]) { out[k][0] = p[i][0]; out[k][1] = p[i][1]; ++k; }
    *n = k;
}

int cc_robust_intersect(const cc_real a[][2], int na, const cc_real b[][2], int nb,
                        cc_real out[][2], int *n)
{
    cc_real p[RB_CAP][2];
    int i = 0, j = 0, np = 0;
    if (!a || !b || !out || !n || na < 0 || nb < 0 || na > CC_MAX_INTERVALS || nb > CC_MAX_INTERVALS)
        return CC_BAD_ARG;
    while (i < na && j < nb) {
        cc_real lo = a[i][0] > b[j][0] ? a[i][0] : b[j][0];
        cc_real hi = a[i][1] < b[j][1] ? a[i][1] : b[j][1];
        if (lo <= hi && np < RB_CAP) { p[np][0] = lo; p[np][1] = hi; ++np; }
        if (a[i][1] < b[j][1]) ++i; else ++j;
    }
    rb_keep((const cc_real (*)[2])p, np, out, n);
    return CC_OK;
}

/* A callback's OK answer: 1..CC_MAX_INTERVALS sorted disjoint intervals, lo <= hi, no NaN. */
static int rb_wellformed(const cc_real (*v)[2], int n)
{
    int i;
    if (n < 1 || n > CC_MAX_INTERVALS) return 0;
    for (i = 0; i < n; ++i) {
        if (!(v[i][0] <= v[i][1])) return 0; /* also NaN */
        if (i > 0 && !(v[i - 1][1] < v[i][0])) return 0;
    }
    return 1;
}

int cc_robust_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const cc_robust_ctx *r = (const cc_robust_ctx *)ctx;
    cc_real acc[CC_MAX_INTERVALS][2], one[CC_MAX_INTERVALS][2], tmp[CC_MAX_INTERVALS][2];
    int nacc = 0, k, i, st;
    if (n) *n = 0;
    if (!r || !lohi || !n || !r->fn || !r->ctx || r->n_sets < 1 || r->n_sets > CC_ROBUST_MAX_SETS)
        return CC_BAD_ARG;
    for (k = 0; k < r->n_sets; ++k) {
        int none = 0;
        if (!r->ctx[k]) return CC_BAD_ARG;
        st = r->fn(r->ctx[k], s, sd, one, &none);
        if (st != CC_OK) return st;
        if (!rb_wellformed((const cc_real (*)[2])one, none)) return CC_CB_ERROR;
        if (k == 0) {
            for (i = 0; i < none; ++i) { acc[i][0] = one[i][0]; acc[i][1] = one[i][1]; }
            nacc = none;
            continue;
        }
        st = cc_robust_intersect((const cc_real (*)[2])acc, nacc, (const cc_real (*)[2])one, none, tmp, &nacc);
        if (st != CC_OK) return st;
        if (nacc == 0) return CC_INFEASIBLE;
        for (i = 0; i < nacc; ++i) { acc[i][0] = tmp[i][0]; acc[i][1] = tmp[i][1]; }
    }
    for (i = 0; i < nacc; ++i) { lohi[i][0] = acc[i][0]; lohi[i][1] = acc[i][1]; }
    *n = nacc;
    return CC_OK;
}

int cc_robust_bounds_vec(const cc_robust_ctx *r, long m, const cc_real *s, const cc_real *sd,
                         int *status, int *n_out, cc_real (*lohi)[2])
{
    long i;
    if (!r || m < 0 || (m > 0 && (!s || !sd || !status || !n_out || !lohi))) return CC_BAD_ARG;
    for (i = 0; i < m; ++i)
        status[i] = cc_robust_bounds(r, s[i], sd[i], lohi + i * CC_MAX_INTERVALS, &n_out[i]);
    return CC_OK;
}
