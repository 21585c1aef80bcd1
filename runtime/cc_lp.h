/*
 * cc_lp.h - the s'' bounds with a force cap per contact
 * (docs/c-interface.md, "Margins", margin_fmax), and the small dense simplex
 * that computes them.
 *
 * With every contact's normal force bounded, f_n,c <= f_max, the object's
 * admissible accelerations are no longer a cone but a polytope (a Minkowski
 * sum of truncated friction cones, shifted by gravity and f_min), so the s''
 * interval is a linear program instead of the facets of cc_cone.c:
 *
 *     min and max s''  over  v1 s'' + v2 sd^2 + v3 = sum_k b_k lambda_k,
 *                            lambda_k >= 0,  -theta <= s'' <= theta,
 *                            sum_{k of contact c} lambda_k <= cap_c,
 *
 * b_k the object accelerations of the unit cone edges (cc_cone_kin; their
 * friction angle alpha_c - delta_c once the margins are applied, delta_c =
 * margin_delta + margin_delta_<c>), so that the normal force at c is
 * f_min,c + cos(alpha_c - delta_c) sum_k lambda_k and
 * cap_c = (f_max - f_min,c) / cos(alpha_c - delta_c) (cc_lp_caps).  The edges a
 * direction uses, the modes and the union at rest are those of cc_cone_bounds
 * (cc_cone_select; at rest in consistent mode backward sliding for s'' <= 0,
 * sticking at 0, forward sliding for s'' >= 0, merged where they touch).
 *
 * C99, <math.h> only, no heap, no recursion, no VLAs, no mutable globals;
 * every function returns a status.  Precision as cc_cone.h (float functions
 * cc_lp_*_f32 where CC_SINGLE / CC_CONE_SINGLE is defined; runtime/cc_lp_f32.c
 * builds them whatever the flags).
 */
#ifndef CC_LP_H
#define CC_LP_H

#include "cc_cone.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef CC_CONE_SINGLE
#define cc_lp_range cc_lp_range_f32
#define cc_lp_caps cc_lp_caps_f32
#define cc_lp_bounds cc_lp_bounds_f32
#endif

/* Fixed maximum sizes of cc_lp_range (the tableau lives on the stack:
 * (CC_LP_MAX_EQ + CC_LP_MAX_UB) x (CC_LP_MAX_VARS + CC_LP_MAX_UB + CC_LP_MAX_EQ + 1)
 * reals, 8 x 18 with the defaults: 576 bytes in float, 1152 in double).  The bounds use CC_CONE_MAX_GEN edge
 * multipliers and s'', 3 equalities, one cap per contact and s'''s range. */
#define CC_LP_MAX_VARS (CC_CONE_MAX_GEN + 1)
#define CC_LP_MAX_EQ 3
#define CC_LP_MAX_UB (CC_CONE_MAX_GEN / 2 + 1)
/* Pivots per call of cc_lp_range (both optimisations and phase 1): Bland's
 * rule cannot cycle, so this bounds only a numerical failure */
#define CC_LP_MAX_ITER 500

/* Statuses: OK, INFEASIBLE, BAD_ARG are cc_cone.h's (the scene's NAME_*);
 * the others are the LP's own */
#define CC_LP_OK CC_CONE_OK
#define CC_LP_INFEASIBLE CC_CONE_INFEASIBLE
#define CC_LP_BAD_ARG CC_CONE_BAD_ARG
#define CC_LP_LIMIT 8       /* CC_LP_MAX_ITER pivots without an optimum (NAME_LP_LIMIT) */
#define CC_LP_UNBOUNDED 9   /* the variable is unbounded (never for the bounds: s'' is) */

/* min and max of x[j] over { x >= 0 : Aeq x = beq, Aub x <= bub }, bub >= 0,
 * Aeq meq x n and Aub mub x n row-major (n <= CC_LP_MAX_VARS, meq <=
 * CC_LP_MAX_EQ, mub <= CC_LP_MAX_UB): two-phase dense simplex, Bland's rule,
 * rows scaled to unit max-norm, redundant equalities dropped.  *lo, *hi on
 * OK; INFEASIBLE; UNBOUNDED; LIMIT; BAD_ARG (sizes, bub < 0, non-finite data). */
int cc_lp_range(int n, int meq, const cc_real *Aeq, const cc_real *beq, int mub, const cc_real *Aub,
                const cc_real *bub, int j, cc_real *lo, cc_real *hi);

/* The caps of the multipliers from the margins: fmax (N, the bound on each
 * contact's normal force; 0 or +inf: no cap), fmin[c] (N) and the friction
 * angle alpha[c] - (delta + dc[c]) (rad; dc NULL: 0) per contact.  NONFINITE
 * for a NaN fmax, BAD_PARAM for fmax < 0 or below a contact's fmin; with cap
 * non-NULL writes cap[c] = (fmax - fmin[c]) / cos(alpha[c] - (delta + dc[c]))
 * and *capped = 1 when there is a cap (0 otherwise). */
int cc_lp_caps(const cc_real *alpha, const cc_real *fmin, cc_real delta, const cc_real *dc, cc_real fmax,
               int ncontact, cc_real *cap, int *capped);

/* cc_cone_bounds with the caps (cap[c] per contact; +inf: none at c): the
 * admissible s'' at (s, sd) for a mode, 1 to 3 sorted disjoint intervals.
 * OK, INFEASIBLE (*n = 0: no force within the caps moves the object so),
 * LIMIT (no optimum reached: the pivot cap, or an unbounded ray that only the
 * rounding of absurd magnitudes can give, s'' being bounded), NONFINITE, BAD_ARG. */
int cc_lp_bounds(const cc_cone_kin *k, const cc_real (*v)[3], int mode, cc_real sd, cc_real theta,
                 const cc_real *cap, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);

#ifdef __cplusplus
}
#endif

#endif /* CC_LP_H */
