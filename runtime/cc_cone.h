/*
 * cc_cone.h - the scene-independent part of the s'' bounds (Eqn 16): the face
 * normals of the object-space cone cone(b_k) from its generators, the s''
 * interval they leave, the union at rest in consistent mode, and F_A in
 * contact space.  A generated scene computes the symbolic quantities at s
 * (a cc_cone_kin) and calls these functions.
 *
 * C99, <math.h> only, no heap, no recursion, no VLAs, no mutable globals;
 * every function returns a status.  Status codes and modes have the values
 * of the generated NAME_* codes, so a status passes through as is.
 *
 * Precision: cc_real is double, or float where CC_SINGLE (or CC_CONE_SINGLE)
 * is defined.  The float functions have their own names (suffix _f32), so a
 * float scene linked with the double library fails to link instead of
 * running with the wrong types.  runtime/cc_cone.c builds the precision of
 * its compile flags, runtime/cc_cone_f32.c the float one when the flags do
 * not already: link every runtime/cc_*.c and each scene finds its library.
 */
#ifndef CC_CONE_H
#define CC_CONE_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(CC_SINGLE) && !defined(CC_CONE_SINGLE)
#define CC_CONE_SINGLE /* the build's float switch */
#endif

/* cc_real: double, or float (runtime/cc_real.h, shared with runtime/cc_phase.h;
 * the two must agree on the precision in one translation unit). */
#include "cc_real.h"
#include "cc_bounds_cache.h" /* cc_bounds_cache (and CC_CONE_MAX_GEN) */
#if defined(CC_CONE_SINGLE) ? !CC_REAL_IS_FLOAT : CC_REAL_IS_FLOAT
#error "cc_cone.h and cc_phase.h are included with different precisions (CC_SINGLE)"
#endif

#ifdef CC_CONE_SINGLE
#define cc_cone_select cc_cone_select_f32
#define cc_cone_facets cc_cone_facets_f32
#define cc_cone_interval cc_cone_interval_f32
#define cc_cone_bounds cc_cone_bounds_f32
#define cc_cone_bounds_cached cc_cone_bounds_cached_f32
#define cc_cone_gram cc_cone_gram_f32
#define cc_cone_object_terms cc_cone_object_terms_f32
#define cc_cone_check cc_cone_check_f32
#define cc_cone_finite cc_cone_finite_f32
#define cc_cone_unit_interval cc_cone_unit_interval_f32
#define cc_cone_check_params cc_cone_check_params_f32
#define cc_cone_rows cc_cone_rows_f32
#define cc_cone_margins cc_cone_margins_f32
#define cc_cone_apply_margins cc_cone_apply_margins_f32
#define cc_cone_slide_fmin cc_cone_slide_fmin_f32
#endif

/* Capacities of the library's local arrays (a scene checks its sizes
 * against them at compile time). */
#ifndef CC_CONE_MAX_GEN
#define CC_CONE_MAX_GEN 8   /* generators: 2 per contact (raise with -D for more contacts: stack grows) */
#endif
#ifndef CC_CONE_MAX_NC
#define CC_CONE_MAX_NC 8    /* contact-space dimension (rows of G_c^T) */
#endif
/* face normals of a cone of n generators: pairs, in-plane sides, 3 for a point */
#define CC_CONE_MAX_FACETS(n) ((n) * ((n) - 1) / 2 + (n) + 3)

/* Status codes (the generated NAME_* values) */
#define CC_CONE_OK 0
#define CC_CONE_INFEASIBLE 1
#define CC_CONE_NONFINITE 3
#define CC_CONE_BAD_PARAM 5
#define CC_CONE_SINGULAR 4
#define CC_CONE_BAD_ARG 6
#define CC_CONE_CONTACT 7

/* Sliding-direction modes (NAME_MODE_*) */
#define CC_CONE_MODE_PAPER 0
#define CC_CONE_MODE_CONSISTENT 1

#define CC_CONE_MAX_INTERVALS 3

/* G_c is (nearly) rank-deficient, SINGULAR, where det(G_c G_c^T) is at most
 * this times the product of its diagonal (Hadamard: the ratio is in [0, 1]) */
#ifdef CC_CONE_SINGLE
#define CC_CONE_TOL_SING 1e-6f
#else
#define CC_CONE_TOL_SING 1e-12
#endif

/* With a user-given path (check_path): rho (cc_cone_kin's ubar[2 nc], the bound on the relative
 * error of the path's derivatives q_r', q_r'') at least this is SINGULAR, in cc_cone_check and in
 * the path and the controls (cc_scene_path, cc_scene_controls): the derivatives cannot be trusted */
#ifdef CC_CONE_SINGLE
#define CC_CONE_TOL_PATH 1e-3f
#else
#define CC_CONE_TOL_PATH 1e-7
#endif

/* What Eqn 15 and 16 need at one s, as a scene computes it. */
typedef struct {
    int nc;                   /* rows of G_c^T: 3..CC_CONE_MAX_NC */
    int ncontact;             /* contacts; generators 2c (e+) and 2c+1 (e-) belong to contact c */
    const int *slide_index;   /* per contact: its index in slip, or -1 (fixed contact) */
    const cc_real *GcT;       /* nc x 3, row-major: G_c^T (Eqn 3) */
    const cc_real *u1;        /* nc: Eqn 15 */
    const cc_real *u2;
    const cc_real *u3;
    const cc_real (*b)[3];    /* 2 ncontact object-space generators M^-1 w_k */
    const cc_real *slip;      /* per sliding contact: slip velocity per unit s_dot */
    int check_path;           /* 1: check Theorem 2 (u_i in the range of G_c^T): a user-given path */
    const cc_real (*mg)[3];   /* the margins' coefficients (cc_cone_margins) when a least normal force is
                                 set at a contact that can slide (cc_cone_slide_fmin), else NULL */
    const cc_real *gram;      /* 2 or NULL: det(G_c G_c^T) and the product of its diagonal for the
                                 singularity test (e.g. from the derivation); NULL: from GcT */
    const cc_real *ubar;      /* 2 nc + 1 or NULL, read with check_path: the magnitudes of u1's and u2's
                                 rows (each row with its terms by absolute value: the scale of its
                                 rounding error) and rho, a bound on the relative error of u1, u2 from
                                 their inputs (a closed form near its reach limit); cc_cone_check */
} cc_cone_kin;

/* The generators used for a direction: +1 (s_dot > 0), -1 (s_dot < 0), 0 (all
 * contacts sticking: full cones).  Fixed contacts use both edges, a sliding
 * contact the one opposing its slip.  Writes idx, returns how many. */
int cc_cone_select(const cc_cone_kin *k, int direction, int idx[CC_CONE_MAX_GEN]);

/* Face normals of cone(b[idx[0..n-1]]) in R^3, found from the generators (a
 * pair spans a facet when all others lie on one side of its plane): rows
 * nv . a <= 0 (eq[i] = 0) or nv . a = 0 (eq[i] = 1, a cone that spans a
 * subspace).  Unit rows; at most CC_CONE_MAX_FACETS(n).  BAD_ARG when cap is
 * too small for them or n is out of range. */
int cc_cone_facets(const cc_real (*b)[3], const int *idx, int n, cc_real (*rows)[3], int *eq, int cap,
                   int *n_rows);

/* The s'' interval of nv . (v[0] s'' + v[1] sd^2 + v[2]) <= 0 over the faces
 * of the cone of the direction's generators, inside [-theta, theta]: 1 and
 * [*lo, *hi] when non-empty, else 0. */
int cc_cone_interval(const cc_cone_kin *k, const cc_real (*v)[3], cc_real sd, cc_real theta, int direction,
                     cc_real *lo, cc_real *hi);

/* The admissible s'' at (s, sd) for a mode: 1 to 3 sorted disjoint intervals
 * lohi[0..*n-1] (consistent mode at rest: backward sliding, sticking at 0,
 * forward sliding).  OK, INFEASIBLE (*n = 0), NONFINITE (an overflow inside),
 * BAD_ARG. */
int cc_cone_bounds(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                   cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);

/* cc_cone_bounds, its cone intervals counted in *cache (cc_bounds_cache.h:
 * those whose facets the triple products' signs decided, and those
 * enumerated); the same results, bitwise, and statuses (NULL: no count). */
int cc_cone_bounds_cached(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                          cc_bounds_cache *cache, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);

/* Adjugate a and determinant of the Gram matrix G_c G_c^T; SINGULAR when
 * det is below CC_CONE tolerance of its Hadamard bound (G_c rank-deficient). */
int cc_cone_gram(const cc_cone_kin *k, cc_real a[3][3], cc_real *det);

/* v_i = (G_c G_c^T)^-1 G_c u_i for u1, u2, u3: the object-space terms of
 * Eqn 15.  SINGULAR, or CONTACT when check_path is set and a u_i is not in
 * the range of G_c^T. */
int cc_cone_object_terms(const cc_cone_kin *k, cc_real v[3][3]);

/* The checks of object-side terms v (v1 = q_o', v2 = q_o'', v3 = -M^-1 n_o,
 * so that u_i = G_c^T v_i): SINGULAR where G_c is rank-deficient (as
 * cc_cone_gram), and with check_path CONTACT where the robot-side u1, u2
 * differ from G_c^T v1, G_c^T v2 (the path violates a contact).  With ubar,
 * the residual e = G_c^T v_i - u_i is judged against its rounding error:
 * SINGULAR where rho >= the tolerance TOL (1e-7, float 1e-3: the residual
 * cannot be told from rounding), else CONTACT where a row has |e_r| > TOL |e_r|~,
 * |e_r|~ the magnitude of the terms it sums (ubar_i,r + |G_c^T|_r |v_i|), which
 * its rounding error (at most about (rho + n eps) |e_r|~) cannot reach.  Without ubar: CONTACT
 * where |e| > TOL |u_i| and |e| > 1e-12 (float 1e-6). */
int cc_cone_check(const cc_cone_kin *k, const cc_real (*v)[3]);

/* F_A in contact space (Eqn 16) for a direction: unit rows F_A g <= 0 of the
 * cone A = G_c^T cone(b), inequality rows first, then equality rows as +/-
 * pairs (the plane of a rank-2 cone, the null space of G_c).  F_A is
 * cap x nc, row-major. */
int cc_cone_rows(const cc_cone_kin *k, int direction, cc_real *F_A, int cap, int *n_rows, int *n_eq_rows);

/* Checks a generated scene makes on its numbers: */
/* 1 when v[0..n-1] are finite (their sum is: an overflow is as bad) */
int cc_cone_finite(const cc_real *v, int n);
/* 1 when every v[i] is in [0, 1] (a contact on its edge) */
int cc_cone_unit_interval(const cc_real *v, int n);
/* OK when v[0..npos-1] > 0 (mass, inertia, Theta) and v[npos..n-1] are
 * friction angles in [0, pi/2); NONFINITE where a v[i] is not finite,
 * BAD_PARAM otherwise */
int cc_cone_check_params(const cc_real *v, int npos, int n);

/* Margins (docs/c-interface.md, "Margins"): a friction margin delta for every
 * contact and dc[c] at contact c (the friction angle alpha_c becomes alpha_c -
 * (delta + dc[c]); dc NULL: 0 at every contact) and a minimum normal force
 * fmin[c] at contact c (the force there is fmin[c] n_c plus its cone).
 * cc_cone_margins checks them (finite, else NONFINITE; delta >= 0, dc[c] >= 0,
 * fmin >= 0, alpha_c - (delta + dc[c]) >= 0 at every contact: BAD_PARAM
 * otherwise) and,
 * with mg non-NULL, writes per contact the mixing and shift coefficients
 * mg[c] = { sin(2a - t) / sin(2a), sin(t) / sin(2a), fmin / (2 cos a) } (a =
 * alpha_c, t = delta + dc[c]; { 1, 0, .. } when t is 0) and *any = 1 when a
 * margin is non-zero.
 * cc_cone_apply_margins applies them to the generators b (2 ncontact) and to
 * v3 = -M^-1 n_o of one s: first, at each contact that cannot slide
 * (slide_index[c] < 0; slide_index NULL: every contact), v3 -= mg[c][2]
 * (b[2c] + b[2c+1]), the shift by fmin[c] M^-1 (n_c, r_c x n_c), then at every
 * contact the edges of angle a - t, b[2c] <- mg[c][0] b[2c] + mg[c][1] b[2c+1]
 * (and the other way round).
 * At a contact that can slide the force of a sliding direction lies on one
 * edge, so its least normal force depends on the direction's edges:
 * cc_cone_slide_fmin (with k->mg set) subtracts from w (= v2 sd^2 + v3) the
 * shift of the direction's selection idx[0..n-1] (cc_cone_select): fmin[c] /
 * cos(a - t) times the one edge of a sliding contact (its normal force is then
 * fmin[c] plus the edge's), fmin[c] n_c where both edges are used (sticking).
 * Returns 1 when it shifted w. */
int cc_cone_margins(const cc_real *alpha, const cc_real *fmin, cc_real delta, const cc_real *dc, int ncontact,
                    cc_real (*mg)[3], int *any);
int cc_cone_apply_margins(int ncontact, const int *slide_index, const cc_real (*mg)[3], cc_real (*b)[3],
                          cc_real v3[3]);
int cc_cone_slide_fmin(const cc_cone_kin *k, const int *idx, int n, cc_real w[3]);

#ifdef __cplusplus
}
#endif

#endif /* CC_CONE_H */
