/*
 * cc_spline.h - natural cubic splines through waypoints, for a scene whose
 * object pose is given as [path.waypoints] (docs/scene-format.md): the knots
 * and values are runtime parameters of the scene (NAME_params), and the
 * generated kernels evaluate the pose and its first three s-derivatives here.
 *
 * The interpolant: on [k_0, k_{n-1}] the C2 piecewise cubic through (k_i, y_i)
 * with zero second derivative at both ends (natural); outside it, the end
 * pieces continued (the scene's range is [k_0, k_{n-1}], so the kernels are not
 * called there).  The derivatives are the interpolant's own, exactly.
 *
 * Storage (caller-provided, cc_spline_size reals): c[0] = n, c[1 .. nmax] the
 * knots, then per coordinate its nmax values and its nmax second derivatives
 * (the moments, solved by cc_spline_prepare).
 *
 * C99, no heap, no recursion, no VLAs, no mutable globals; float where
 * CC_SINGLE or CC_CONE_SINGLE is defined (functions cc_spline_*_f32, built by
 * runtime/cc_spline_f32.c whatever the flags).  The statuses are the scenes'
 * (NAME_OK, NAME_NONFINITE, NAME_BAD_PARAM, NAME_BAD_ARG).
 */
#ifndef CC_SPLINE_H
#define CC_SPLINE_H

#if defined(CC_SINGLE) && !defined(CC_CONE_SINGLE)
#define CC_CONE_SINGLE /* the build's float switch (as cc_cone.h) */
#endif

#include "cc_real.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef CC_CONE_SINGLE
#define cc_spline_check cc_spline_check_f32
#define cc_spline_prepare cc_spline_prepare_f32
#define cc_spline_eval cc_spline_eval_f32
#endif

#define CC_SPLINE_MAX 32        /* the most waypoints of a scene (max_waypoints) */
#define CC_SPLINE_OK 0
#define CC_SPLINE_NONFINITE 3
#define CC_SPLINE_BAD_PARAM 5
#define CC_SPLINE_BAD_ARG 6

/* The reals of a prepared spline of nmax waypoints and ncoord coordinates */
#define CC_SPLINE_SIZE(nmax, ncoord) (1 + (nmax) + 2 * (ncoord) * (nmax))

/* n waypoints of the nmax: OK where 2 <= n <= nmax <= CC_SPLINE_MAX and the first n
 * knots are finite and strictly increasing, NONFINITE for a non-finite knot, else
 * BAD_PARAM; BAD_ARG for a NULL knots */
int cc_spline_check(int n, int nmax, const cc_real *knots);

/* The spline through the first n of knots[nmax] and, per coordinate j, vals[j * nmax + i]
 * (cc_spline_check's conditions, values finite, else its status), prepared in
 * c[CC_SPLINE_SIZE(nmax, ncoord)] */
int cc_spline_prepare(int n, int nmax, int ncoord, const cc_real *knots, const cc_real *vals, cc_real *c);

/* At s (finite, else NONFINITE), per coordinate j: out[4 j .. 4 j + 3] = y, y', y'', y'''
 * of the spline prepared in c (for the same nmax and ncoord); BAD_ARG for NULL pointers, nmax out of
 * [2, CC_SPLINE_MAX] or a count c[0] outside [2, nmax] (not a prepared spline) */
int cc_spline_eval(const cc_real *c, int nmax, int ncoord, cc_real s, cc_real *out);

#ifdef __cplusplus
}
#endif

#endif /* CC_SPLINE_H */
