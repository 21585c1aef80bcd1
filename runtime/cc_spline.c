/*
 * cc_spline.c - natural cubic splines through waypoints: see cc_spline.h.
 */
#include "cc_spline.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
#define solve_moments solve_moments_f32
#endif

int cc_spline_check(int n, int nmax, const cc_real *knots)
{
    int i;
    if (!knots) {
        return CC_SPLINE_BAD_ARG;
    }
    if (nmax < 2 || nmax > CC_SPLINE_MAX || n < 2 || n > nmax) {
        return CC_SPLINE_BAD_PARAM;
    }
    for (i = 0; i < n; ++i) {
        if (!isfinite(knots[i])) {
            return CC_SPLINE_NONFINITE;
        }
    }
    for (i = 0; i + 1 < n; ++i) {
        if (!(knots[i + 1] > knots[i]) || !isfinite(knots[i + 1] - knots[i])) {
            return CC_SPLINE_BAD_PARAM;
        }
    }
    return CC_SPLINE_OK;
}

/* The moments m[0 .. n-1] (m[0] = m[n-1] = 0) of the natural spline through (k_i, y_i):
 * the tridiagonal system h_{i-1} m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_i m_{i+1} = 6 (d_i - d_{i-1}),
 * diagonally dominant, by elimination without pivoting (Thomas) */
static void solve_moments(int n, const cc_real *k, const cc_real *y, cc_real *m)
{
    cc_real cp[CC_SPLINE_MAX];
    int i;
    m[0] = m[n - 1] = CC_R(0.0);
    cp[0] = CC_R(0.0);
    for (i = 1; i + 1 < n; ++i) {
        const cc_real h0 = k[i] - k[i - 1], h1 = k[i + 1] - k[i];
        const cc_real rhs = CC_R(6.0) * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
        const cc_real den = CC_R(2.0) * (h0 + h1) - h0 * cp[i - 1];
        cp[i] = h1 / den;
        m[i] = (rhs - h0 * m[i - 1]) / den;
    }
    for (i = n - 3; i >= 1; --i) {
        m[i] -= cp[i] * m[i + 1];
    }
}

int cc_spline_prepare(int n, int nmax, int ncoord, const cc_real *knots, const cc_real *vals, cc_real *c)
{
    int i, j, st;
    if (!knots || !vals || !c || ncoord < 1) {
        return CC_SPLINE_BAD_ARG;
    }
    st = cc_spline_check(n, nmax, knots);
    if (st != CC_SPLINE_OK) {
        return st;
    }
    for (i = 0; i < ncoord * nmax; ++i) {
        if ((i % nmax) < n && !isfinite(vals[i])) {
            return CC_SPLINE_NONFINITE;
        }
    }
    c[0] = (cc_real)n;
    for (i = 0; i < nmax; ++i) {
        c[1 + i] = knots[i];
    }
    for (j = 0; j < ncoord; ++j) {
        cc_real *y = c + 1 + nmax + 2 * j * nmax, *m = y + nmax;
        for (i = 0; i < nmax; ++i) {
            y[i] = vals[j * nmax + i];
            m[i] = CC_R(0.0);
        }
        solve_moments(n, c + 1, y, m);
    }
    return CC_SPLINE_OK;
}

int cc_spline_eval(const cc_real *c, int nmax, int ncoord, cc_real s, cc_real *out)
{
    const cc_real *k = c ? c + 1 : 0;
    int n, lo, hi, j;
    cc_real h, a, b;
    if (!c || !out || nmax < 2 || nmax > CC_SPLINE_MAX || ncoord < 1) {
        return CC_SPLINE_BAD_ARG;
    }
    if (!(c[0] >= CC_R(2.0) && c[0] <= (cc_real)nmax)) {
        return CC_SPLINE_BAD_ARG; /* not prepared */
    }
    if (!isfinite(s)) {
        return CC_SPLINE_NONFINITE;
    }
    n = (int)c[0];
    lo = 0; /* the piece [k_lo, k_lo+1] with k_lo <= s (the first or last piece outside) */
    hi = n - 1;
    while (hi - lo > 1) {
        const int mid = lo + (hi - lo) / 2;
        if (s < k[mid]) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    h = k[lo + 1] - k[lo];
    a = (k[lo + 1] - s) / h;
    b = (s - k[lo]) / h;
    for (j = 0; j < ncoord; ++j) {
        const cc_real *y = c + 1 + nmax + 2 * j * nmax, *m = y + nmax;
        const cc_real m0 = m[lo], m1 = m[lo + 1];
        out[4 * j] = a * y[lo] + b * y[lo + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h) / CC_R(6.0);
        out[4 * j + 1] = (y[lo + 1] - y[lo]) / h - (CC_R(3.0) * a * a - CC_R(1.0)) * h * m0 / CC_R(6.0)
                         + (CC_R(3.0) * b * b - CC_R(1.0)) * h * m1 / CC_R(6.0);
        out[4 * j + 2] = a * m0 + b * m1;
        out[4 * j + 3] = (m1 - m0) / h;
    }
    return CC_SPLINE_OK;
}
