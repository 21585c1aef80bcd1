/*
 * cc_robust.h - robust s'' bounds: the admissible set for every parameter
 * set of a list (e.g. the corners of an uncertainty box), as one cc_bounds_fn.
 *
 * cc_robust_bounds calls a scene's bounds function once per parameter set
 * and returns the INTERSECTION of their admissible sets (sorted disjoint
 * closed intervals, at most CC_MAX_INTERVALS).  Being a cc_bounds_fn itself,
 * it plugs into cc_plan, cc_resample's knot checks and any caller of bounds:
 *
 *   NAME_prepared pp[K];  NAME_cc_pctx c[K];  const void *cs[K];
 *   for (k = 0; k < K; ++k) { NAME_prepare(&corner[k], &pp[k]);
 *       c[k].pp = &pp[k]; c[k].mode = NAME_MODE_CONSISTENT; cs[k] = &c[k]; }
 *   cc_robust_ctx r = { NAME_cc_bounds_prepared, cs, K };
 *   st = cc_plan(&cfg, cc_robust_bounds, &r, s0, sd0, s1, sd1, ...);
 *
 * What it guarantees (docs/robust.md): an s'' it admits is admissible for
 * every one of the K sets.  It is robust over a parameter BOX only where the
 * sets are chosen so that the box's admissible set is the sets' intersection
 * (docs/robust.md: which corners suffice, and where they do not).
 *
 * Statuses: the first set's status other than OK, in the sets' order, passes
 * through as is (the later sets are not evaluated: a set that is INFEASIBLE
 * makes the robust set empty, and an error is returned before any later set's);
 * CC_INFEASIBLE (*n = 0) when every set is OK and the intersection is empty;
 * CC_BAD_ARG for a NULL pointer, a NULL bounds function or context, or n_sets
 * outside [1, CC_ROBUST_MAX_SETS]; CC_CB_ERROR when a set's callback returns
 * OK with a malformed set (n outside [1, CC_MAX_INTERVALS], an interval with
 * lo > hi or NaN ends, or intervals not sorted and disjoint).
 * Where the intersection has more pieces than CC_MAX_INTERVALS (possible: two
 * sets of 3 intervals meet in up to 5), the lowest and the highest pieces and
 * the widest of the others are kept: a subset, so still robust.
 *
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 */
#ifndef CC_ROBUST_H
#define CC_ROBUST_H

#include "cc_phase.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CC_ROBUST_MAX_SETS 65536 /* parameter sets of one robust context, at most */

typedef struct {
    cc_bounds_fn fn;         /* each set's bounds (e.g. NAME_cc_bounds_prepared) */
    const void *const *ctx;  /* n_sets contexts of fn, one per parameter set    */
    int n_sets;              /* 1 .. CC_ROBUST_MAX_SETS                         */
} cc_robust_ctx;

/* A cc_bounds_fn: ctx is a const cc_robust_ctx *. */
int cc_robust_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n);

/* out = a intersected with b (each na, nb sorted disjoint closed intervals,
 * 0..CC_MAX_INTERVALS); *n pieces, at most CC_MAX_INTERVALS (see above for
 * more).  out may not alias a or b.  Returns CC_OK (also for an empty result,
 * *n = 0) or CC_BAD_ARG. */
int cc_robust_intersect(const cc_real a[][2], int na, const cc_real b[][2], int nb,
                        cc_real out[][2], int *n);

/* Vectorized cc_robust_bounds over m points (s[i], sd[i]): status[i],
 * n_out[i], and lohi[i * CC_MAX_INTERVALS + j][0..1] for j < n_out[i].
 * Returns CC_BAD_ARG for NULL arrays or m < 0, else CC_OK. */
int cc_robust_bounds_vec(const cc_robust_ctx *r, long m, const cc_real *s, const cc_real *sd,
                         int *status, int *n_out, cc_real (*lohi)[2]);

#ifdef __cplusplus
}
#endif

#endif /* CC_ROBUST_H */
