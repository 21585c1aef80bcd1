/*
 * cc_cone_rows.c - G_c (Eqn 16's contact map): its Gram matrix, the
 * object-space terms, the check of a scene's kinematics (Theorem 2), and
 * F_A in contact space (cc_cone_rows).
 * Scene-independent: see cc_cone.h (the API) and cc_cone_int.h.
 */
#include "cc_cone_int.h"

/* row = nv P (normalised, P the left inverse of G_c^T), skipping duplicates;
 * an equality row as a +/- pair */
static void store(sink *s, const cc_real nv[3], int eq)
{
    rowbuf *c = (rowbuf *)s->aux;
    cc_real row[CC_CONE_MAX_NC], len = L(0.0), *F = c->F;
    const int nc = c->nc;
    int r, i, sgn;
    if (eq != c->eq_pass) {
        return;
    }
    for (r = 0; r < nc; ++r) {
        row[r] = nv[0] * c->Pm[0][r] + nv[1] * c->Pm[1][r] + nv[2] * c->Pm[2][r];
        len += row[r] * row[r];
    }
    len = SQRT(len);
    if (!(len > L(0.0))) {
        return;
    }
    for (r = 0; r < nc; ++r) {
        row[r] /= len;
    }
    for (i = 0; i < c->n; ++i) {
        cc_real diff = L(0.0);
        for (r = 0; r < nc; ++r) {
            diff += FABS(F[i * nc + r] - row[r]);
        }
        if (diff < TOL_CLASSIFY * L(100.0)) {
            return;
        }
    }
    for (sgn = 0; sgn < (eq ? 2 : 1) && c->n < c->cap; ++sgn) {
        for (r = 0; r < nc; ++r) {
            F[c->n * nc + r] = sgn ? -row[r] : row[r];
        }
        ++c->n;
        if (eq) {
            ++c->neq;
        }
    }
}

/* ---- G_c: Gram matrix, object-space terms ---------------------------------- */

int cc_cone_gram(const cc_cone_kin *k, cc_real a[3][3], cc_real *det)
{
    cc_real g[3][3];
    int i, j, r;
    for (i = 0; i < 3; ++i) {
        for (j = i; j < 3; ++j) {
            g[i][j] = L(0.0);
            for (r = 0; r < k->nc; ++r) {
                g[i][j] += k->GcT[3 * r + i] * k->GcT[3 * r + j];
            }
            g[j][i] = g[i][j];
        }
    }
    a[0][0] = g[1][1] * g[2][2] - g[1][2] * g[2][1];
    a[0][1] = g[0][2] * g[2][1] - g[0][1] * g[2][2];
    a[0][2] = g[0][1] * g[1][2] - g[0][2] * g[1][1];
    a[1][0] = a[0][1];
    a[1][1] = g[0][0] * g[2][2] - g[0][2] * g[2][0];
    a[1][2] = g[0][2] * g[1][0] - g[0][0] * g[1][2];
    a[2][0] = a[0][2];
    a[2][1] = a[1][2];
    a[2][2] = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    *det = g[0][0] * a[0][0] + g[0][1] * a[1][0] + g[0][2] * a[2][0];
    /* Hadamard: 0 <= det <= prod(diag); a small ratio means G_c is (nearly) rank-deficient */
    if (!(*det > TOL_SING * g[0][0] * g[1][1] * g[2][2])) {
        return CC_CONE_SINGULAR;
    }
    return CC_CONE_OK;
}

/* cc_cone_gram's test alone (the same determinant, without the adjugate's
 * other entries), on k->gram's determinant and diagonal when they are given */
static int singular(const cc_cone_kin *k)
{
    cc_real g00 = L(0.0), g01 = L(0.0), g02 = L(0.0), g11 = L(0.0), g12 = L(0.0), g22 = L(0.0);
    const cc_real *x = k->GcT, *const end = k->GcT + 3 * k->nc;
    if (k->gram) {
        return !(k->gram[0] > TOL_SING * k->gram[1]);
    }
    for (; x < end; x += 3) {
        g00 += x[0] * x[0];
        g01 += x[0] * x[1];
        g02 += x[0] * x[2];
        g11 += x[1] * x[1];
        g12 += x[1] * x[2];
        g22 += x[2] * x[2];
    }
    return !(g00 * (g11 * g22 - g12 * g12) + g01 * (g02 * g12 - g01 * g22) + g02 * (g01 * g12 - g02 * g11)
             > TOL_SING * g00 * g11 * g22);
}

/* Theorem 2 for a user-given path: u in the range of G_c^T, i.e. G_c^T v = u */
static int in_range(const cc_cone_kin *k, const cc_real v[3], const cc_real *u)
{
    cc_real res = L(0.0), un = L(0.0);
    int r;
    for (r = 0; r < k->nc; ++r) {
        const cc_real *g = &k->GcT[3 * r];
        const cc_real e = g[0] * v[0] + g[1] * v[1] + g[2] * v[2] - u[r];
        res += e * e;
        un += u[r] * u[r];
    }
    return !(res > TOL_PATH * TOL_PATH * un && res > TOL_PATH_ABS);
}

/* Theorem 2 judged against the rounding error (cc_cone.h, cc_cone_check), row by row: u_r = (G_c^T v)_r
 * up to TOL_PATH times the magnitude of the terms of the residual, the robot side's (ubar_r, from the
 * derivation) and the object side's (|G_c^T|_r |v|) */
static int in_range_scaled(const cc_cone_kin *k, const cc_real v[3], const cc_real *u, const cc_real *ubar)
{
    int r;
    for (r = 0; r < k->nc; ++r) {
        const cc_real *g = &k->GcT[3 * r];
        const cc_real e = g[0] * v[0] + g[1] * v[1] + g[2] * v[2] - u[r];
        const cc_real m = ubar[r] + FABS(g[0] * v[0]) + FABS(g[1] * v[1]) + FABS(g[2] * v[2]);
        if (!ISFINITE(e) || !ISFINITE(m)) {
            return CC_CONE_SINGULAR; /* a scale that overflowed: nothing to compare with */
        }
        if (FABS(e) > TOL_PATH * m) {
            return CC_CONE_CONTACT;
        }
    }
    return CC_CONE_OK;
}

int cc_cone_check(const cc_cone_kin *k, const cc_real (*v)[3])
{
    int st;
    if (!k || !v || k->nc < 3 || k->nc > CC_CONE_MAX_NC) {
        return CC_CONE_BAD_ARG;
    }
    st = singular(k) ? CC_CONE_SINGULAR : CC_CONE_OK;
    if (st != CC_CONE_OK || !k->check_path) {
        return st;
    }
    if (k->ubar) {
        /* rho: the relative error of u1, u2 from their inputs (the path's derivatives); at the
         * tolerance or above (or NaN) the residual cannot be told from rounding */
        if (!(k->ubar[2 * k->nc] < TOL_PATH)) {
            return CC_CONE_SINGULAR;
        }
        st = in_range_scaled(k, v[0], k->u1, k->ubar);
        return st != CC_CONE_OK ? st : in_range_scaled(k, v[1], k->u2, k->ubar + k->nc);
    }
    return in_range(k, v[0], k->u1) && in_range(k, v[1], k->u2) ? CC_CONE_OK : CC_CONE_CONTACT;
}

int cc_cone_object_terms(const cc_cone_kin *k, cc_real v[3][3])
{
    const cc_real *u[3];
    cc_real a[3][3], det, y[3];
    int i, j, r, st;
    if (!k || !v || k->nc < 3 || k->nc > CC_CONE_MAX_NC) {
        return CC_CONE_BAD_ARG;
    }
    st = cc_cone_gram(k, a, &det);
    if (st != CC_CONE_OK) {
        return st;
    }
    u[0] = k->u1;
    u[1] = k->u2;
    u[2] = k->u3;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            y[j] = L(0.0);
            for (r = 0; r < k->nc; ++r) {
                y[j] += k->GcT[3 * r + j] * u[i][r];
            }
        }
        for (j = 0; j < 3; ++j) {
            v[i][j] = (a[j][0] * y[0] + a[j][1] * y[1] + a[j][2] * y[2]) / det;
        }
        if (k->check_path && !in_range(k, v[i], u[i])) {
            return CC_CONE_CONTACT;
        }
    }
    return CC_CONE_OK;
}

/* ---- F_A in contact space -------------------------------------------------- */

/* A lies in range(G_c^T): the null space of G_c gives equality rows
 * (Gram-Schmidt on the columns of I - G_c^T P). */
static void null_rows(const cc_cone_kin *k, rowbuf *c)
{
    const int nc = k->nc;
    cc_real *F = c->F;
    int it, i, j, r;
    for (it = 0; it < nc - 3; ++it) {
        cc_real best[CC_CONE_MAX_NC], bestn = L(0.0);
        for (i = 0; i < nc; ++i) {
            cc_real col[CC_CONE_MAX_NC], cn = L(0.0);
            for (r = 0; r < nc; ++r) {
                const cc_real *g = &k->GcT[3 * r];
                col[r] = (r == i ? L(1.0) : L(0.0)) - (g[0] * c->Pm[0][i] + g[1] * c->Pm[1][i] + g[2] * c->Pm[2][i]);
            }
            for (j = c->n - c->neq; j < c->n; j += 2) {
                cc_real dd = L(0.0);
                for (r = 0; r < nc; ++r) {
                    dd += F[j * nc + r] * col[r];
                }
                for (r = 0; r < nc; ++r) {
                    col[r] -= dd * F[j * nc + r];
                }
            }
            for (r = 0; r < nc; ++r) {
                cn += col[r] * col[r];
            }
            if (cn > bestn) {
                bestn = cn;
                for (r = 0; r < nc; ++r) {
                    best[r] = col[r];
                }
            }
        }
        if (!(bestn > TOL_NULL) || c->n + 2 > c->cap) {
            break;
        }
        bestn = SQRT(bestn);
        for (r = 0; r < nc; ++r) {
            F[c->n * nc + r] = best[r] / bestn;
            F[(c->n + 1) * nc + r] = -best[r] / bestn;
        }
        c->n += 2;
        c->neq += 2;
    }
}

int cc_cone_rows(const cc_cone_kin *k, int direction, cc_real *F_A, int cap, int *n_rows, int *n_eq_rows)
{
    cc_real Pm[3][CC_CONE_MAX_NC], a[3][3], det;
    sink c = { 0 };
    rowbuf rb = { 0 };
    int idx[CC_CONE_MAX_GEN], n, i, r, st;
    if (!k || !F_A || !n_rows || !n_eq_rows || direction < -1 || direction > 1 || k->nc < 3
        || k->nc > CC_CONE_MAX_NC) {
        return CC_CONE_BAD_ARG;
    }
    *n_rows = 0;
    *n_eq_rows = 0;
    st = cc_cone_gram(k, a, &det);
    if (st != CC_CONE_OK) {
        return st;
    }
    /* P = (G_c G_c^T)^-1 G_c, the left inverse of G_c^T */
    for (i = 0; i < 3; ++i) {
        for (r = 0; r < k->nc; ++r) {
            const cc_real *g = &k->GcT[3 * r];
            Pm[i][r] = (a[i][0] * g[0] + a[i][1] * g[1] + a[i][2] * g[2]) / det;
        }
    }
    c.other = store;
    c.aux = &rb;
    rb.F = F_A;
    rb.Pm = (const cc_real (*)[CC_CONE_MAX_NC])Pm;
    rb.nc = k->nc;
    rb.cap = cap;
    n = cc_cone_select(k, direction, idx);
    for (rb.eq_pass = 0; rb.eq_pass < 2; ++rb.eq_pass) { /* inequality rows first */
        ccc_facets(k->b, idx, n, &c);
    }
    null_rows(k, &rb);
    *n_rows = rb.n;
    *n_eq_rows = rb.neq;
    return CC_CONE_OK;
}
