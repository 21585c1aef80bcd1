/*
 * cc_cone.c - face normals of the acceleration cone and the s'' bounds
 * (Eqn 16), scene-independent: see cc_cone.h.
 */
#include "cc_cone.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
/* The float build's file-scope names differ from the double build's, so that
 * whole-program analysers (cppcheck) tell the two apart. */
#define dot3 dot3_f32
#define cross3 cross3_f32
#define norm3 norm3_f32
#define scale3 scale3_f32
#define bound_row bound_row_f32
#define store store_f32
#define emit emit_f32
#define list list_f32
#define sides sides_f32
#define unit_row unit_row_f32
#define low_rank low_rank_f32
#define facets facets_f32
#define slid_interval slid_interval_f32
#define interval_end interval_end_f32
#define bounds_with bounds_with_f32
#define cone_interval cone_interval_f32
#define at_rest at_rest_f32
#define in_range in_range_f32
#define in_range_scaled in_range_scaled_f32
#define singular singular_f32
#define null_rows null_rows_f32
#define sink sink_f32
#define rowbuf rowbuf_f32
#define chirotope chirotope_f32
#define gens_lengths gens_lengths_f32
#define select_out select_out_f32
#define pair_row pair_row_f32
#define signed_facets signed_facets_f32
#define signed_pair signed_pair_f32
#define pair_bits pair_bits_f32
#define gens gens_f32
#define sink_init sink_init_f32
#define L(x) (x##f)
#define SQRT sqrtf
#define SIN sinf
#define COS cosf
#define FABS fabsf
#define ISFINITE(x) (isfinite(x) != 0)
/* Tolerances, relative to the scale of the quantities compared. */
#define TOL_CLASSIFY 1e-6f   /* a generator on a facet plane */
#define TOL_PARALLEL 1e-5f   /* two generators parallel */
#define TOL_ZERO 1e-6f       /* the coefficient of s_ddot is zero */
#define TOL_FEAS 1e-5f       /* constraint slack */
#define TOL_SING CC_CONE_TOL_SING /* det(G_c G_c^T) / prod(diag) (1e-6f) */
#define TOL_PATH CC_CONE_TOL_PATH /* Theorem 2 residual, and rho (1e-3f) */
#define TOL_PATH_ABS 1e-12f  /* Theorem 2 residual^2 that counts as zero */
#define TOL_NULL 1e-10f      /* squared norm of a null-space column that counts as zero */
#define TOL_SIGNS 1e-4f      /* a triple product's margin for the signs (100 TOL_CLASSIFY, 10 TOL_PARALLEL) */
#define SIGNS_LEN_MIN 1e-5f  /* generator lengths for the signs: TOL_SIGNS l^2 >> sqrt(FLT_MIN / FLT_EPSILON) */
#define SIGNS_LEN_MAX 1e9f   /* ... and l^4 < FLT_MAX (no |g_i x g_j|^2 underflows or overflows) */
#else
#define L(x) (x)
#define SQRT sqrt
#define SIN sin
#define COS cos
#define FABS fabs
#define ISFINITE(x) (isfinite(x) != 0)
#define TOL_CLASSIFY 1e-12
#define TOL_PARALLEL 1e-10
#define TOL_ZERO 1e-13
#define TOL_FEAS 1e-10
#define TOL_SING CC_CONE_TOL_SING /* 1e-12 */
#define TOL_PATH CC_CONE_TOL_PATH /* 1e-7 */
#define TOL_PATH_ABS 1e-24
#define TOL_NULL 1e-20
#define TOL_SIGNS 1e-9       /* a triple product's margin for the signs (1000 TOL_CLASSIFY, 10 TOL_PARALLEL) */
#define SIGNS_LEN_MIN 1e-60  /* as the float's: TOL_SIGNS l^2 >> sqrt(DBL_MIN / DBL_EPSILON) = 1e-146 */
#define SIGNS_LEN_MAX 1e70   /* l^4 < DBL_MAX */
#endif

/* inlined where called (each caller of the bounds gets its own copy, with direct calls) */
#if defined(__GNUC__)
#define CC_CONE_INLINE inline __attribute__((always_inline))
#define CC_CONE_NOINLINE __attribute__((noinline))
#else
#define CC_CONE_INLINE inline
#define CC_CONE_NOINLINE
#endif

/* ---- small vector helpers ------------------------------------------------ */

static cc_real dot3(const cc_real *a, const cc_real *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const cc_real *a, const cc_real *b, cc_real *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static cc_real norm3(const cc_real *a)
{
    return SQRT(dot3(a, a));
}

static void scale3(cc_real *a, cc_real f)
{
    a[0] *= f;
    a[1] *= f;
    a[2] *= f;
}

/* ---- where the face normals go: an s'' interval, or a list of rows ------- */

typedef struct sink sink;
struct sink {
    /* rows nv . (v1 s_ddot + w) <= 0, w = v2 s_dot^2 + v3, update an s''
     * interval, unless other is set: then each row goes to other (a list, or
     * F_A in contact space, in *aux; a pointer, so that a program that only
     * asks for bounds links neither) */
    void (*other)(sink *c, const cc_real nv[3], int eq);
    void *aux;
    cc_real v1[3], w[3];
    cc_real lo, hi;
    cc_real s1;                    /* |v1|: the scale of a */
    const cc_real (*v)[3];         /* v1, v2, v3: the scale of b, s23 (below), only where a is zero */
    cc_real sd2, theta;
    int empty;
};

/* the scale of b: |v2| s_dot^2 + |v3| + |v1| Theta (out of line: only where a is zero) */
CC_CONE_NOINLINE static cc_real s23(const sink *c)
{
    return norm3(c->v[1]) * c->sd2 + norm3(c->v[2]) + c->s1 * c->theta;
}

/* where other puts the rows: a list of object-space rows, or contact-space rows nv P of one pass */
typedef struct {
    cc_real (*rows)[3];
    int *eq;
    cc_real *F;
    const cc_real (*Pm)[CC_CONE_MAX_NC];
    int nc, eq_pass, neq;
    int n, cap, overflow;
} rowbuf;

/* bound_row of an inequality row, for the facets from the signs */
static inline void ineq_row(sink *c, const cc_real nv[3])
{
    const cc_real a = dot3(nv, c->v1);
    const cc_real b = dot3(nv, c->w);
    cc_real x;
    if (FABS(a) <= TOL_ZERO * c->s1) {
        if (b > TOL_FEAS * s23(c)) {
            c->empty = 1;
        }
        return;
    }
    x = -b / a;
    if (a > L(0.0)) {
        if (x < c->hi) {
            c->hi = x;
        }
    } else if (a < L(0.0) && x > c->lo) {
        c->lo = x;
    }
}

static void bound_row(sink *c, const cc_real nv[3], int eq)
{
    cc_real a = dot3(nv, c->v1);
    cc_real b = dot3(nv, c->w);
    cc_real x;
    if (FABS(a) <= TOL_ZERO * c->s1) {
        const cc_real tol = TOL_FEAS * s23(c);
        if (eq ? FABS(b) > tol : b > tol) {
            c->empty = 1;
        }
        return;
    }
    x = -b / a;
    if (eq || a > L(0.0)) {
        if (x < c->hi) {
            c->hi = x;
        }
    }
    if (eq || a < L(0.0)) {
        if (x > c->lo) {
            c->lo = x;
        }
    }
}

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

/* (one out-of-line copy, bound_row inlined in it, whatever the callers: flash) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void emit(sink *c, const cc_real nv[3], int eq)
{
    if (c->other) {
        c->other(c, nv, eq);
    } else {
        bound_row(c, nv, eq);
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
            emit(out, e, 1);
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
    emit(out, w, 1);
    emit(out, x, 1);
    if (!opposite) {
        scale3(d, L(-1.0));
        emit(out, d, 0);
    }
}

/* The face normals of cone(b[idx[0..n-1]]), streamed to out.  The facet
 * structure is found at every call: no structure is assumed along the path.
 * Generators shorter than TOL_PARALLEL of the longest add nothing; the others
 * are classified as unit vectors would be (tolerances scaled by their lengths),
 * and the rows are computed from them as given. */
static void facets(const cc_real (*b)[3], const int *idx, int n, sink *out)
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
                emit(out, c, 0);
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
        emit(out, plane, 1);
        for (i = 0; i < m; ++i) {
            cross3(plane, g[i], c);
            cn = norm3(c);
            s = sides(g, len, m, c, cn, i, i);
            if (s == 3) {
                continue; /* the generators span the whole plane on both sides */
            }
            unit_row(c, cn, s == 1);
            emit(out, c, 0);
        }
    } else if (pairs == 0) {
        low_rank(g, len, m, out);
    }
}

/* ---- facets from the signs -------------------------------------------------
 *
 * For 3 to SIGNS_GEN generators (the paper's scenes: 4 while moving, one edge
 * per sliding contact and two per fixed one, 6 at rest with every contact
 * sticking) every decision of the enumeration is the sign of a triple
 * product: pair (i, j) against generator k tests d = (g_i x g_j) . g_k, which
 * is +/- det(g_i, g_j, g_k) up to rounding.  When every det(g_i, g_j, g_k)
 * exceeds TOL_SIGNS |g_i| |g_j| |g_k| in magnitude (TOL_SIGNS at least 100
 * TOL_CLASSIFY and 10 TOL_PARALLEL, far above the rounding), each d is clear
 * of its tolerance TOL_CLASSIFY |g_i x g_j| |g_k| (|g_i x g_j| <= |g_i| |g_j|),
 * no pair is parallel to TOL_PARALLEL (|g_i x g_j| >= |det| / |g_k|), no
 * generator is dropped as short, and so the signs of the C(n, 3)
 * determinants decide every test: which pairs are facets, which rows are
 * flipped, that no pair is coplanar (the cone is pointed or the whole
 * space).  The argument is rounding relative to the values, so it holds
 * where every length is in [SIGNS_LEN_MIN, SIGNS_LEN_MAX]: no squared norm of
 * a cross product, |g_i x g_j|^2 > (TOL_SIGNS |g_i| |g_j|)^2, underflows to
 * where the enumeration would see a parallel pair, and none overflows.
 * The facets are then read off the signs (signed_facets), their
 * rows computed from the generators as the enumeration computes them, in its
 * order: the interval is the same to the bit.  Anything else (more
 * generators, a margin not met) enumerates.  Built with
 * -DCC_CONE_USE_SIGNS=0 every cone enumerates (the tests compare the two). */

#ifndef CC_CONE_USE_SIGNS
#define CC_CONE_USE_SIGNS 1
#endif

/* generators up to which a cone's facets are read from the signs (its C(n, 3)
 * signs fit in 20 bits) */
#define SIGNS_GEN 6

/* The generators of a selection as the signs are computed from them: g = b[idx[i]],
 * their lengths, and the cross products g_i x g_j of the pairs i < j < n - 1
 * (those the triple products are computed from), by rank j (j - 1) / 2 + i */
#define SIGN_PAIRS ((SIGNS_GEN - 1) * (SIGNS_GEN - 2) / 2)
typedef struct {
    const cc_real *g[SIGNS_GEN];
    cc_real len[SIGNS_GEN];
    cc_real cr[SIGN_PAIRS][3];
} gens;

/* The bit of triple i < j < k among the signs: its rank in colex order (by k,
 * then j, then i), so that the triples of the first n generators are the
 * bits below C(n, 3) whatever n */
#define TRI_POS(i, j, k) ((i) + (j) * ((j) - 1) / 2 + (k) * ((k) - 1) * ((k) - 2) / 6)

/* chirotope's generators and their lengths in w, 0 when one would be dropped
 * as short (or is outside [SIGNS_LEN_MIN, SIGNS_LEN_MAX]) */
static CC_CONE_INLINE int gens_lengths(const cc_real (*b)[3], const int *idx, int n, gens *w)
{
    cc_real big = L(0.0);
    int i;
    for (i = 0; i < n; ++i) {
        w->g[i] = b[idx[i]];
        w->len[i] = norm3(w->g[i]);
        if (w->len[i] > big) {
            big = w->len[i];
        }
    }
    if (!(big < SIGNS_LEN_MAX)) {
        return 0; /* a cross product's squared norm could overflow (or a length is NaN) */
    }
    big *= TOL_PARALLEL;
    if (big < SIGNS_LEN_MIN) {
        big = SIGNS_LEN_MIN;
    }
    for (i = 0; i < n; ++i) {
        if (!(w->len[i] > big)) {
            return 0; /* the enumeration would drop it, or a squared norm could underflow */
        }
    }
    return 1;
}

/* The signs of the triple products det(g_i, g_j, g_k), i < j < k, of
 * g = b[idx[0..n-1]] as bits TRI_POS(i, j, k) (n from 3 to SIGNS_GEN), or -1 when
 * one is within the margin or a generator would be dropped as short; w gets
 * the generators, their lengths and the pairs' cross products */
static CC_CONE_INLINE long chirotope(const cc_real (*b)[3], const int *idx, int n, gens *w)
{
    long bits = 0;
    int i, j, k, p = 0;
    if (n < 3 || n > SIGNS_GEN || !gens_lengths(b, idx, n, w)) {
        return -1;
    }
    if (n == 4) { /* the loops below unrolled (one edge per sliding contact, two per fixed one) */
        const cc_real *const *g = w->g, *len = w->len;
        const cc_real l01 = TOL_SIGNS * len[0] * len[1], l02 = TOL_SIGNS * len[0] * len[2];
        const cc_real l12 = TOL_SIGNS * len[1] * len[2];
        cc_real d0, d1, d2, d3;
        cross3(g[0], g[1], w->cr[0]);
        cross3(g[0], g[2], w->cr[1]);
        cross3(g[1], g[2], w->cr[2]);
        d0 = dot3(w->cr[0], g[2]);
        d1 = dot3(w->cr[0], g[3]);
        d2 = dot3(w->cr[1], g[3]);
        d3 = dot3(w->cr[2], g[3]);
        if (!(FABS(d0) > l01 * len[2]) || !(FABS(d1) > l01 * len[3]) || !(FABS(d2) > l02 * len[3])
            || !(FABS(d3) > l12 * len[3])) {
            return -1;
        }
        return (long)(d0 > L(0.0)) | (long)(d1 > L(0.0)) << 1 | (long)(d2 > L(0.0)) << 2
             | (long)(d3 > L(0.0)) << 3;
    }
    for (j = 1; j + 1 < n; ++j) {
        for (i = 0; i < j; ++i, ++p) {
            const cc_real lij = TOL_SIGNS * w->len[i] * w->len[j];
            cc_real *c = w->cr[p];
            cross3(w->g[i], w->g[j], c);
            for (k = j + 1; k < n; ++k) {
                const cc_real d = dot3(c, w->g[k]);
                if (!(FABS(d) > lij * w->len[k])) {
                    return -1;
                }
                bits |= (long)(d > L(0.0)) << TRI_POS(i, j, k); /* p = i + j (j - 1) / 2 */
            }
        }
    }
    return bits;
}

/* A facet row from its pair, as the enumeration computes it: the
 * unit cross product of the pair, negated with flip (x: the pair's cross
 * product) */
static CC_CONE_INLINE void pair_row(const cc_real *x, int flip, cc_real c[3])
{
    const cc_real cn = norm3(x);
    c[0] = x[0] / cn;
    c[1] = x[1] / cn;
    c[2] = x[2] / cn;
    if (flip) {
        scale3(c, L(-1.0));
    }
}

/* For pair (i, j), i < j < SIGNS_GEN, and every other generator k:
 * [0] the bits of the triples {i, j, k} among chirotope's signs, [1] those
 * where (g_i x g_j) . g_k is minus the sorted triple's determinant (i < k < j,
 * one transposition).  Constant expressions: no table typed by hand. */
#define TRI_BIT(i, j, k) ((k) == (i) || (k) == (j) ? 0UL \
    : 1UL << ((k) < (i) ? TRI_POS(k, i, j) : (k) < (j) ? TRI_POS(i, k, j) : TRI_POS(i, j, k)))
#define TRI_ODD(i, j, k) ((k) > (i) && (k) < (j) ? TRI_BIT(i, j, k) : 0UL)
#define PAIR_BITS(i, j, T) ((i) < (j) ? T(i, j, 0) | T(i, j, 1) | T(i, j, 2) | T(i, j, 3) | T(i, j, 4) | T(i, j, 5) : 0UL)
#define PAIR(i, j) { PAIR_BITS(i, j, TRI_BIT), PAIR_BITS(i, j, TRI_ODD) }
#define PAIRS_OF(i) { PAIR(i, 0), PAIR(i, 1), PAIR(i, 2), PAIR(i, 3), PAIR(i, 4), PAIR(i, 5) }
typedef char cc_cone_pair_table_is_for_6[(SIGNS_GEN == 6) ? 1 : -1];
static const unsigned long pair_bits[6][6][2] = {
    PAIRS_OF(0), PAIRS_OF(1), PAIRS_OF(2), PAIRS_OF(3), PAIRS_OF(4), PAIRS_OF(5)
};

/* Pair (i, j) of signed_facets: a facet when (g_i x g_j) . g_k has one sign
 * for every other k (x: the bits where it is positive, in_n the bits of the
 * first n generators' triples), its row negated when that sign is +,
 * computed from the pair's cross product as the enumeration computes it */
static CC_CONE_INLINE void signed_pair(sink *c, const gens *w, int n, unsigned long bits, unsigned long in_n,
                                       int i, int j)
{
    const unsigned long m = pair_bits[i][j][0] & in_n;
    const unsigned long x = (bits ^ pair_bits[i][j][1]) & m;
    cc_real xr[3], row[3];
    const cc_real *xp = xr;
    if (x != 0UL && x != m) {
        return;
    }
    if (j + 1 < n) {
        xp = w->cr[j * (j - 1) / 2 + i];
    } else {
        cross3(w->g[i], w->g[j], xr);
    }
    pair_row(xp, x != 0UL, row);
    ineq_row(c, row);
}

/* The facets of cone(w->g[0..n-1]) from chirotope's signs (bits >= 0: every
 * margin met), streamed to c in the enumeration's order (pairs i < j,
 * lexicographic; the 4 generators of the cones while moving unrolled).  The
 * argument above makes these the enumeration's decisions, so the interval is
 * the same to the bit. */
static CC_CONE_INLINE void signed_facets(sink *c, const gens *w, int n, long bits)
{
    static const unsigned char triples[SIGNS_GEN + 1] = { 0, 0, 0, 1, 4, 10, 20 }; /* C(n, 3) */
    const unsigned long in_n = (1UL << triples[n]) - 1UL, ub = (unsigned long)bits;
    int i, j;
    if (n == 4) {
        signed_pair(c, w, 4, ub, 15UL, 0, 1);
        signed_pair(c, w, 4, ub, 15UL, 0, 2);
        signed_pair(c, w, 4, ub, 15UL, 0, 3);
        signed_pair(c, w, 4, ub, 15UL, 1, 2);
        signed_pair(c, w, 4, ub, 15UL, 1, 3);
        signed_pair(c, w, 4, ub, 15UL, 2, 3);
    } else {
        for (i = 0; i < n; ++i) {
            for (j = i + 1; j < n; ++j) {
                signed_pair(c, w, n, ub, in_n, i, j);
            }
        }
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
    facets(b, idx, n, &c);
    *n_rows = r.n;
    return r.overflow ? CC_CONE_BAD_ARG : CC_CONE_OK;
}

/* ---- edges and intervals --------------------------------------------------- */

/* cc_cone_select (inlined in cone_interval, out of line as select_out for the others) */
static CC_CONE_INLINE int select_gens(const cc_cone_kin *k, int direction, int idx[CC_CONE_MAX_GEN])
{
    const int nct = k->ncontact < CC_CONE_MAX_GEN / 2 ? k->ncontact : CC_CONE_MAX_GEN / 2;
    const cc_real dir = (cc_real)direction;
    const int *const slide = k->slide_index;
    const cc_real *const slip = k->slip;
    int c, e, n = 0;
    for (c = 0, e = 0; c < nct; ++c, e += 2) { /* e: the contact's first edge */
        const int j = direction != 0 ? slide[c] : -1;
        if (j >= 0) {
            const cc_real sl = slip[j] * dir;
            if (sl != L(0.0)) { /* slip along +t: friction along -t (the second edge) */
                const int g = sl > L(0.0) ? e + 1 : e;
                idx[n++] = g;
                continue;
            }
        }
        idx[n] = e; /* fixed, sticking (direction 0) or not slipping: both edges */
        idx[n + 1] = e + 1;
        n += 2;
    }
    return n;
}

CC_CONE_NOINLINE static int select_out(const cc_cone_kin *k, int direction, int idx[CC_CONE_MAX_GEN])
{
    return select_gens(k, direction, idx);
}

int cc_cone_select(const cc_cone_kin *k, int direction, int idx[CC_CONE_MAX_GEN])
{
    return select_out(k, direction, idx);
}

/* The sink of an s'' interval at s_dot = sd (its rows to be streamed) */
static CC_CONE_INLINE void sink_init(sink *c, const cc_real (*v)[3], cc_real sd, cc_real theta)
{
    const cc_real sd2 = sd * sd;
    int i;
    for (i = 0; i < 3; ++i) {
        c->v1[i] = v[0][i];
        c->w[i] = v[1][i] * sd2 + v[2][i];
    }
    c->s1 = norm3(c->v1);
    c->v = v;
    c->sd2 = sd2;
    c->theta = theta;
    c->other = 0;
    c->aux = 0;
}

/* The end of an interval: 1 and [*lo, *hi] when the rows leave one, else 0 */
static CC_CONE_INLINE int interval_end(sink *c, cc_real *lo, cc_real *hi)
{
    cc_real slack;
    if (c->empty) {
        return 0;
    }
    slack = TOL_FEAS * ((FABS(c->lo) > L(1.0) ? FABS(c->lo) : L(1.0)));
    if (c->lo > c->hi) {
        if (c->lo - c->hi > slack) {
            return 0;
        }
        c->lo = c->hi = L(0.5) * (c->lo + c->hi);
    }
    *lo = c->lo;
    *hi = c->hi;
    return 1;
}

/* The interval with a least normal force at a contact that can slide (k->mg):
 * w shifted for the direction's edges (cc_cone_slide_fmin), the facets
 * enumerated, w restored (at rest the sink serves three directions).  Never
 * from the signs: cone_interval serves the cones without it. */
CC_CONE_NOINLINE static int slid_interval(sink *c, const cc_cone_kin *k, const int *idx, int n, cc_real *lo,
                                          cc_real *hi)
{
    const cc_real w0[3] = { c->w[0], c->w[1], c->w[2] };
    int r;
    (void)cc_cone_slide_fmin(k, idx, n, c->w);
    facets(k->b, idx, n, c);
    r = interval_end(c, lo, hi);
    c->w[0] = w0[0];
    c->w[1] = w0[1];
    c->w[2] = w0[2];
    return r;
}

/* The s'' interval of the cone of the direction's generators, inside
 * [-theta, theta] (c from sink_init): 1 and [*lo, *hi] when non-empty, else 0.
 * The facets from the signs of the triple products where every margin is
 * met, else enumerated; tally (when given) counts the two. */
static int cone_interval(sink *c, const cc_cone_kin *k, int direction, cc_bounds_cache *tally, cc_real *lo,
                         cc_real *hi)
{
    int idx[CC_CONE_MAX_GEN], n;
    long bits;
    gens w;
    c->lo = -c->theta;
    c->hi = c->theta;
    c->empty = 0;
    n = select_gens(k, direction, idx);
    if (k->mg) {
        return slid_interval(c, k, idx, n, lo, hi);
    }
    bits = CC_CONE_USE_SIGNS ? chirotope(k->b, idx, n, &w) : -1; /* -1: a margin not met, or n outside 3..6 */
    if (bits >= 0) {
        signed_facets(c, &w, n, bits);
    } else {
        facets(k->b, idx, n, c);
    }
    if (tally) {
        ++*(bits >= 0 ? &tally->hits : &tally->misses);
    }
    return interval_end(c, lo, hi);
}

int cc_cone_interval(const cc_cone_kin *k, const cc_real (*v)[3], cc_real sd, cc_real theta, int direction,
                     cc_real *lo, cc_real *hi)
{
    sink c;
    sink_init(&c, v, sd, theta);
    return cone_interval(&c, k, direction, 0, lo, hi);
}

#if !CC_NO_CONSISTENT
/* consistent mode at rest: backward sliding for s_ddot < 0, sticking for
 * s_ddot = 0, forward sliding for s_ddot > 0, merged where they touch.  The
 * sticking cone gives at most the point 0, so it is computed only where
 * neither sliding piece already holds 0 (the union is the same) */
CC_CONE_NOINLINE static int at_rest(const cc_cone_kin *k, const cc_real (*v)[3], cc_real theta,
                                    cc_bounds_cache *tally, cc_real out[CC_CONE_MAX_INTERVALS][2], int *n_out)
{
    cc_real piece[3][2], lo, hi, ends[3][2] = { { L(0.0), L(0.0) }, { L(0.0), L(0.0) }, { L(0.0), L(0.0) } };
    sink c;
    int n = 0, i, dir, ok[3];
    sink_init(&c, v, L(0.0), theta); /* the same for the three directions */
    ok[0] = cone_interval(&c, k, -1, tally, &ends[0][0], &ends[0][1]);
    ok[2] = cone_interval(&c, k, 1, tally, &ends[2][0], &ends[2][1]);
    ok[1] = (ok[0] && ends[0][0] <= L(0.0) && ends[0][1] >= L(0.0))
         || (ok[2] && ends[2][0] <= L(0.0) && ends[2][1] >= L(0.0))
         ? 0 : cone_interval(&c, k, 0, tally, &ends[1][0], &ends[1][1]);
    for (dir = -1; dir <= 1; ++dir) {
        if (!ok[dir + 1]) {
            continue;
        }
        lo = ends[dir + 1][0];
        hi = ends[dir + 1][1];
        if (dir < 0 && lo <= L(0.0)) {
            piece[n][0] = lo;
            piece[n][1] = hi < L(0.0) ? hi : L(0.0);
            ++n;
        } else if (dir == 0 && lo <= L(0.0) && hi >= L(0.0)) {
            piece[n][0] = L(0.0);
            piece[n][1] = L(0.0);
            ++n;
        } else if (dir > 0 && hi >= L(0.0)) {
            piece[n][0] = lo > L(0.0) ? lo : L(0.0);
            piece[n][1] = hi;
            ++n;
        }
    }
    for (i = 0; i < n; ++i) {
        if (*n_out > 0 && piece[i][0] <= out[*n_out - 1][1]) {
            if (piece[i][1] > out[*n_out - 1][1]) {
                out[*n_out - 1][1] = piece[i][1];
            }
        } else {
            out[*n_out][0] = piece[i][0];
            out[*n_out][1] = piece[i][1];
            ++*n_out;
        }
    }
    for (i = 0; i < *n_out; ++i) {
        if (!ISFINITE(out[i][0]) || !ISFINITE(out[i][1])) {
            *n_out = 0;
            return CC_CONE_NONFINITE;
        }
    }
    return *n_out > 0 ? CC_CONE_OK : CC_CONE_INFEASIBLE;
}

/* cc_cone_bounds, the intervals counted in tally (when given) */
static int bounds_with(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                       cc_bounds_cache *tally, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    cc_real lo, hi;
    if (!k || !v || !lohi || !n || (mode != CC_CONE_MODE_PAPER && mode != CC_CONE_MODE_CONSISTENT)) {
        return CC_CONE_BAD_ARG;
    }
    *n = 0;
    if (mode == CC_CONE_MODE_PAPER || sd != L(0.0)) {
        const int direction = (mode == CC_CONE_MODE_PAPER || sd > L(0.0)) ? 1 : -1;
        sink c;
        sink_init(&c, v, sd, theta);
        if (!cone_interval(&c, k, direction, tally, &lo, &hi)) {
            return CC_CONE_INFEASIBLE;
        }
        if (!ISFINITE(lo) || !ISFINITE(hi)) {
            return CC_CONE_NONFINITE; /* overflow inside: never a non-finite bound with OK */
        }
        lohi[0][0] = lo;
        lohi[0][1] = hi;
        *n = 1;
        return CC_CONE_OK;
    }
    return at_rest(k, v, theta, tally, lohi, n);
}

#else /* CC_NO_CONSISTENT */
/* cc_cone_bounds in paper mode only (CC_NO_CONSISTENT, runtime/cc_profile.h,
 * docs/embedded.md "Firmware profiles"): mode CONSISTENT is BAD_ARG, *n = 0;
 * paper mode as above, to the bit */
static int bounds_with(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                       cc_bounds_cache *tally, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    cc_real lo, hi;
    sink c;
    if (!k || !v || !lohi || !n || (mode != CC_CONE_MODE_PAPER && mode != CC_CONE_MODE_CONSISTENT)) {
        return CC_CONE_BAD_ARG;
    }
    *n = 0;
    if (mode != CC_CONE_MODE_PAPER) {
        return CC_CONE_BAD_ARG; /* left out */
    }
    sink_init(&c, v, sd, theta);
    if (!cone_interval(&c, k, 1, tally, &lo, &hi)) {
        return CC_CONE_INFEASIBLE;
    }
    if (!ISFINITE(lo) || !ISFINITE(hi)) {
        return CC_CONE_NONFINITE; /* overflow inside: never a non-finite bound with OK */
    }
    lohi[0][0] = lo;
    lohi[0][1] = hi;
    *n = 1;
    return CC_CONE_OK;
}
#endif /* CC_NO_CONSISTENT */

int cc_cone_bounds(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                   cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    return bounds_with(k, v, mode, sd, theta, 0, lohi, n);
}

int cc_cone_bounds_cached(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                          cc_bounds_cache *cache, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    return bounds_with(k, v, mode, sd, theta, cache, lohi, n);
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
        facets(k->b, idx, n, &c);
    }
    null_rows(k, &rb);
    *n_rows = rb.n;
    *n_eq_rows = rb.neq;
    return CC_CONE_OK;
}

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
