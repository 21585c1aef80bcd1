/*
 * cc_cone.c - the s'' interval of the acceleration cone (Eqn 16):
 * the sink of the face normals, the facets read from the signs of the
 * triple products, the generators a sliding direction selects, the
 * consistent mode at rest, and the bounds a scene calls (cc_cone_bounds).
 * The facet enumeration is in cc_cone_facets.c, G_c and F_A in
 * cc_cone_rows.c, the checks and margins in cc_cone_margins.c.
 * Scene-independent: see cc_cone.h (the API) and cc_cone_int.h.
 */
#include "cc_cone_int.h"

/* the scale of b: |v2| s_dot^2 + |v3| + |v1| Theta (out of line: only where a is zero) */
CC_CONE_NOINLINE static cc_real s23(const sink *c)
{
    return norm3(c->v[1]) * c->sd2 + norm3(c->v[2]) + c->s1 * c->theta;
}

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

/* (one out-of-line copy, bound_row inlined in it, whatever the callers: flash) */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
void ccc_emit(sink *c, const cc_real nv[3], int eq)
{
    if (c->other) {
        c->other(c, nv, eq);
    } else {
        bound_row(c, nv, eq);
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
    ccc_facets(k->b, idx, n, c);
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
        ccc_facets(k->b, idx, n, c);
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
