/*
 * cc_ik.h - numeric inverse kinematics for the generated scenes whose arms
 * (or object pose) have no closed form, or `[path] ik = "numeric"`
 * (docs/scene-format.md, codegen/derive/numik.py): the unknowns x solve F(x, s) = 0
 * by damped Newton (Levenberg-Marquardt), by continuation from the start of
 * the range; x' and x'' by the implicit function theorem, J x' = -F_s and
 * J x'' = -R2 (R2 = d/ds (J x' + F_s) at fixed x').  A generated scene holds
 * only its system's kernels (F and J, -F_s, -R2, symbolic) in a const
 * cc_ik_system; the solver is here.
 *
 * Statuses (the scenes' values): OK; SINGULAR where J's condition estimate
 * (min |pivot| / max |pivot| of its elimination with partial pivoting) is
 * below CC_IK_RCOND; DOMAIN where the solve does not converge in CC_IK_MAXIT
 * iterations, lands farther than CC_IK_JUMP (per unknown) from its prediction
 * or seed, or det J has another sign than at the system's seed (a lost
 * branch); BAD_ARG for NULL pointers or n outside [1, CC_IK_MAX].
 *
 * C99, no heap, no recursion, no VLAs, no mutable globals; float where
 * CC_SINGLE or CC_CONE_SINGLE is defined (functions cc_ik_*_f32, built by
 * runtime/cc_ik_f32.c whatever the flags).
 */
#ifndef CC_IK_H
#define CC_IK_H

#if defined(CC_SINGLE) && !defined(CC_CONE_SINGLE)
#define CC_CONE_SINGLE /* the build's float switch (as cc_cone.h) */
#endif

#include "cc_real.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef CC_CONE_SINGLE
#define cc_ik_solve cc_ik_solve_f32
#define cc_ik_system cc_ik_system_f32
#define cc_ik_fj_fn cc_ik_fj_fn_f32
#define cc_ik_fs_fn cc_ik_fs_fn_f32
#define cc_ik_r2_fn cc_ik_r2_fn_f32
#endif

#define CC_IK_MAX 8          /* the most unknowns of a system (codegen/derive/numik.py IK_MAX) */
#define CC_IK_MAXIT 40       /* Newton iterations per solve (IK_MAXIT) */
#define CC_IK_STEPS 16       /* the continuation's most steps over the range (IK_STEPS) */
#define CC_IK_JUMP CC_R(0.5) /* the farthest a solution may land from its prediction (IK_JUMP) */
#define CC_IK_RCOND CC_R(1e-9) /* the least condition estimate of J (IK_RCOND) */
#define CC_IK_TOL_EPS CC_R(64.0) /* converged: max |F| <= CC_IK_TOL_EPS eps (1 + max |x|) (IK_TOL_EPS) */

#define CC_IK_OK 0
#define CC_IK_DOMAIN 2
#define CC_IK_SINGULAR 4
#define CC_IK_BAD_ARG 6

/* The kernels of a system, at s (ctx: the generated scene's prepared set): F and J = dF/dx at x;
 * b = -F_s at x; b = -R2 at x and dx = x' (rows and columns 0 .. n - 1 written) */
typedef void (*cc_ik_fj_fn)(const void *ctx, cc_real s, const cc_real *x, cc_real *F, cc_real (*J)[CC_IK_MAX]);
typedef void (*cc_ik_fs_fn)(const void *ctx, cc_real s, const cc_real *x, cc_real *b);
typedef void (*cc_ik_r2_fn)(const void *ctx, cc_real s, const cc_real *x, const cc_real *dx, cc_real *b);

typedef struct {
    int n; /* unknowns, 1 .. CC_IK_MAX */
    cc_ik_fj_fn fj;
    cc_ik_fs_fn fs;
    cc_ik_r2_fn r2;
    const cc_real *seed; /* the solution at the start of the range with the default parameters (n reals) */
    cc_real sign;        /* the sign of det J there: the branch */
} cc_ik_system;

/* x, x', x'' (n reals each) of system a at s: with seed (n reals), one Newton solve from it
 * (DOMAIN farther than CC_IK_JUMP from it); without (NULL), the continuation from the start
 * of the range s0 (span: the range's length) in at most CC_IK_STEPS steps of x' ds from a->seed */
int cc_ik_solve(const cc_ik_system *a, const void *ctx, cc_real s, cc_real s0, cc_real span, const cc_real *seed,
    cc_real *x, cc_real *d1, cc_real *d2);

#ifdef __cplusplus
}
#endif

#endif /* CC_IK_H */
