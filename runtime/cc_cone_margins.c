/*
 * cc_cone_margins.c - the checks of a scene's numbers (finite, unit
 * interval, parameters), the friction margins applied to the generators,
 * and the least normal force of a sliding contact (cc_cone_slide_fmin).
 * Scene-independent: see cc_cone.h (the API) and cc_cone_int.h.
 */
#include "cc_cone_int.h"

/* ---- checks of a scene's numbers ------------------------------------------- */

int cc_cone_finite(const cc_real *v, int n)
{
    /* four partial sums (independent additions: a quarter of the loop's steps),
     * eight values a step */
    cc_real a0 = L(0.0), a1 = L(0.0), a2 = L(0.0), a3 = L(0.0);
    int i;
    for (i = 0; i + 7 < n; i += 8) {
        a0 += v[i];
        a1 += v[i + 1];
        a2 += v[i + 2];
        a3 += v[i + 3];
        a0 += v[i + 4];
        a1 += v[i + 5];
        a2 += v[i + 6];
        a3 += v[i + 7];
    }
    if (i + 3 < n) {
        a0 += v[i];
        a1 += v[i + 1];
        a2 += v[i + 2];
        a3 += v[i + 3];
        i += 4;
    }
    for (; i < n; ++i) {
        a0 += v[i];
    }
    return ISFINITE((a0 + a1) + (a2 + a3));
}

int cc_cone_unit_interval(const cc_real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!(v[i] >= L(0.0) && v[i] <= L(1.0))) {
            return 0;
        }
    }
    return 1;
}

int cc_cone_check_params(const cc_real *v, int npos, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!ISFINITE(v[i])) {
            return CC_CONE_NONFINITE;
        }
    }
    for (i = 0; i < n; ++i) {
        if (i < npos ? !(v[i] > L(0.0)) : !(v[i] >= L(0.0) && v[i] < L(1.5707963267948966))) {
            return CC_CONE_BAD_PARAM;
        }
    }
    return CC_CONE_OK;
}

/* ---- margins ---------------------------------------------------------------- */

int cc_cone_margins(const cc_real *alpha, const cc_real *fmin, cc_real delta, const cc_real *dc, int ncontact,
                    cc_real (*mg)[3], int *any)
{
    int c, nz = 0;
    if (!alpha || !fmin || ncontact < 0) {
        return CC_CONE_BAD_ARG;
    }
    if (!ISFINITE(delta)) {
        return CC_CONE_NONFINITE;
    }
    if (!(delta >= L(0.0))) {
        return CC_CONE_BAD_PARAM;
    }
    for (c = 0; c < ncontact; ++c) {
        if (!ISFINITE(alpha[c]) || !ISFINITE(fmin[c]) || (dc && !ISFINITE(dc[c]))) {
            return CC_CONE_NONFINITE;
        }
    }
    nz = delta != L(0.0);
    for (c = 0; c < ncontact; ++c) {
        const cc_real a = alpha[c], e = dc ? dc[c] : L(0.0);
        /* the friction angle of contact c: a - (delta + dc[c]), exactly a - delta when dc[c] is 0 */
        if (!ISFINITE(a) || !ISFINITE(fmin[c]) || !(fmin[c] >= L(0.0)) || !ISFINITE(e) || !(e >= L(0.0))
            || !(a - (delta + e) >= L(0.0)) || !(a < L(1.5707963267948966))) {
            return CC_CONE_BAD_PARAM;
        }
        nz |= fmin[c] != L(0.0) || e != L(0.0);
    }
    for (c = 0; mg && c < ncontact; ++c) {
        const cc_real a = alpha[c], t = delta + (dc ? dc[c] : L(0.0));
        if (t != L(0.0)) { /* then a >= t > 0 and a < pi/2: sin(2a) > 0 */
            const cc_real s2 = SIN(L(2.0) * a);
            mg[c][0] = SIN(L(2.0) * a - t) / s2;
            mg[c][1] = SIN(t) / s2;
        } else {
            mg[c][0] = L(1.0);
            mg[c][1] = L(0.0);
        }
        mg[c][2] = fmin[c] / (L(2.0) * COS(a));
    }
    if (any) {
        *any = nz;
    }
    return CC_CONE_OK;
}

int cc_cone_apply_margins(int ncontact, const int *slide_index, const cc_real (*mg)[3], cc_real (*b)[3],
                          cc_real v3[3])
{
    int c, i;
    if (!mg || !b || !v3 || ncontact < 0 || 2 * ncontact > CC_CONE_MAX_GEN) {
        return CC_CONE_BAD_ARG;
    }
    for (c = 0; c < ncontact; ++c) {
        cc_real *bp = b[2 * c], *bm = b[2 * c + 1];
        /* (b+ + b-) / (2 cos a) = M^-1 (n, r x n); a contact that can slide is
         * shifted per direction instead (cc_cone_slide_fmin) */
        if (mg[c][2] != L(0.0) && !(slide_index && slide_index[c] >= 0)) {
            for (i = 0; i < 3; ++i) {
                v3[i] -= mg[c][2] * (bp[i] + bm[i]);
            }
        }
        if (mg[c][1] != L(0.0)) {
            for (i = 0; i < 3; ++i) {
                const cc_real p = bp[i], m = bm[i];
                bp[i] = mg[c][0] * p + mg[c][1] * m;
                bm[i] = mg[c][1] * p + mg[c][0] * m;
            }
        }
    }
    return CC_CONE_OK;
}

int cc_cone_slide_fmin(const cc_cone_kin *k, const int *idx, int n, cc_real w[3])
{
    int i, j, r, any = 0;
    if (!k || !k->mg || !k->slide_index || !idx || !w) {
        return 0;
    }
    for (i = 0; i < n; ++i) {
        const int c = idx[i] / 2;
        const cc_real *m = k->mg[c];
        cc_real e;
        int both = 0;
        if (c < 0 || c >= k->ncontact || k->slide_index[c] < 0 || m[2] == L(0.0)) {
            continue;
        }
        for (j = 0; j < n; ++j) {
            both |= j != i && idx[j] / 2 == c;
        }
        /* m[0] + m[1] = cos(a - t) / cos a, m[2] = fmin / (2 cos a): the normal
         * force fmin on the one edge is fmin / cos(a - t) times it, on both
         * (sticking) half of that on each, which is fmin n */
        e = (both ? m[2] : L(2.0) * m[2]) / (m[0] + m[1]);
        for (r = 0; r < 3; ++r) {
            w[r] -= e * k->b[idx[i]][r];
        }
        any = 1;
    }
    return any;
}
