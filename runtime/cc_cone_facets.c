/*
 * cc_cone_facets.c - the face normals of a cone from its generators,
 * enumerated (every pair, the in-plane sides, the low-rank cases), and
 * cc_cone_facets, which lists them.
 * Scene-independent: see cc_cone.h (the API) and cc_cone_int.h.
 */
#include "cc_cone_int.h"

static void list(sink *s, const cc_real nv[3], int eq)
{
    rowbuf *c = (rowbuf *)s->aux;
    if (c->n < c->cap) {
        c->rows[c->n][0] = nv[0];
        c->rows[c->n][1] = nv[1];
        c->rows[c->n][2] = nv[2];
        c->eq[c->n] = eq;
        ++c->n;
    } else {
        c->overflow = 1;
    }
}

/* ---- facet enumeration ----------------------------------------------------- */

/* Which side of the plane with normal c (length cn) the generators g other
 * than i and j lie on, each against a tolerance of its length len[k] (the
 * test of the unit generator, without dividing): bit 1 some above, bit 2 some
 * below (both: not a facet, and the scan stops). */
static inline int sides(const cc_real *const *g, const cc_real *len, int n, const cc_real c[3], cc_real cn, int i, int j)
{
    const cc_real t = TOL_CLASSIFY * cn;
    int k, s = 0;
    for (k = 0; k < n && s != 3; ++k) {
        cc_real d, tol;
        if (k == i || k == j) {
            continue;
        }
        d = c[0] * g[k][0] + c[1] * g[k][1] + c[2] * g[k][2];
        tol = t * len[k];
        s |= (d > tol) | ((d < -tol) << 1);
    }
    return s;
}

/* c / cn, negated when the generators lie above (the row points away from the cone) */
static void unit_row(cc_real *c, cc_real cn, int flip)
{
    c[0] /= cn;
    c[1] /= cn;
    c[2] /= cn;
    if (flip) {
        scale3(c, L(-1.0));
    }
}

/* rank 0 or 1: a point, a ray or a line (g: the m generators that count, len their lengths) */
static void low_rank(const cc_real *const *g, const cc_real *len, int n, sink *out)
{
    cc_real d[3] = { L(0.0), L(0.0), L(0.0) }, e[3] = { L(0.0), L(0.0), L(0.0) }, w[3] = { L(0.0), L(0.0), L(0.0) };
    cc_real x[3], wn;
    int i, axis, opposite = 0;
    if (n == 0) {
        for (axis = 0; axis < 3; ++axis) {
            e[0] = e[1] = e[2] = L(0.0);
            e[axis] = L(1.0);
            ccc_emit(out, e, 1);
        }
        return;
    }
    for (i = 0; i < 3; ++i) {
        d[i] = g[0][i] / len[0];
    }
    for (i = 1; i < n; ++i) {
        if (dot3(d, g[i]) < L(0.0)) {
            opposite = 1;
        }
    }
    /* two unit vectors orthogonal to d: d x (the axis least along d), and d x that */
    axis = FABS(d[0]) <= FABS(d[1]) ? (FABS(d[0]) <= FABS(d[2]) ? 0 : 2) : (FABS(d[1]) <= FABS(d[2]) ? 1 : 2);
    w[0] = axis == 0 ? L(0.0) : (axis == 1 ? -d[2] : d[1]); /* w = d x e_axis */
    w[1] = axis == 1 ? L(0.0) : (axis == 0 ? d[2] : -d[0]);
    w[2] = axis == 2 ? L(0.0) : (axis == 0 ? -d[1] : d[0]);
    wn = norm3(w);
    unit_row(w, wn, 0);
    x[0] = d[1] * w[2] - d[2] * w[1]; /* x = d x w */
    x[1] = d[2] * w[0] - d[0] * w[2];
    x[2] = d[0] * w[1] - d[1] * w[0];
    ccc_emit(out, w, 1);
    ccc_emit(out, x, 1);
    if (!opposite) {
        scale3(d, L(-1.0));
        ccc_emit(out, d, 0);
    }
}

/* The face normals of cone(b[idx[0..n-1]]), streamed to out.  The facet
 * structure is found at every call: no structure is assumed along the path.
 * Generators shorter than TOL_PARALLEL of the longest add nothing; the others
 * are classified as unit vectors would be (tolerances scaled by their lengths),
 * and the rows are computed from them as given. */
void ccc_facets(const cc_real (*b)[3], const int *idx, int n, sink *out)
{
    cc_real len[CC_CONE_MAX_GEN], c[3], plane[3], big = L(0.0), cn;
    const cc_real *g[CC_CONE_MAX_GEN];
    int i, j, s, m = 0, pairs = 0, coplanar = 0;
    for (i = 0; i < n; ++i) {
        len[i] = norm3(b[idx[i]]);
        if (len[i] > big) {
            big = len[i];
        }
    }
    for (i = 0; i < n; ++i) { /* the generators that count */
        if (len[i] > TOL_PARALLEL * big) {
            g[m] = b[idx[i]];
            len[m++] = len[i];
        }
    }
    for (i = 0; i < m; ++i) {
        for (j = i + 1; j < m; ++j) {
            cross3(g[i], g[j], c);
            cn = norm3(c);
            if (cn <= TOL_PARALLEL * len[i] * len[j]) {
                continue;
            }
            ++pairs;
            s = sides(g, len, m, c, cn, i, j);
            if (s == 3) {
                continue;
            }
            unit_row(c, cn, s == 1);
            if (s != 0) {
                ccc_emit(out, c, 0);
            } else if (!coplanar) {
                plane[0] = c[0];
                plane[1] = c[1];
                plane[2] = c[2];
                coplanar = 1;
            }
        }
    }
    if (coplanar) {
        /* rank 2: the plane is an equality; the sector's sides are in-plane facets */
        ccc_emit(out, plane, 1);
        for (i = 0; i < m; ++i) {
            cross3(plane, g[i], c);
            cn = norm3(c);
            s = sides(g, len, m, c, cn, i, i);
            if (s == 3) {
                continue; /* the generators span the whole plane on both sides */
            }
            unit_row(c, cn, s == 1);
            ccc_emit(out, c, 0);
        }
    } else if (pairs == 0) {
        low_rank(g, len, m, out);
    }
}

int cc_cone_facets(const cc_real (*b)[3], const int *idx, int n, cc_real (*rows)[3], int *eq, int cap,
                   int *n_rows)
{
    sink c = { 0 };
    rowbuf r = { 0 };
    if (!b || !idx || !rows || !eq || !n_rows || n < 0 || n > CC_CONE_MAX_GEN) {
        return CC_CONE_BAD_ARG;
    }
    *n_rows = 0;
    c.other = list;
    c.aux = &r;
    r.rows = rows;
    r.eq = eq;
    r.cap = cap;
    ccc_facets(b, idx, n, &c);
    *n_rows = r.n;
    return r.overflow ? CC_CONE_BAD_ARG : CC_CONE_OK;
}
