/*
 * cc_limits.h - the robot's own limits (docs/scene-format.md, "The robot's limits"):
 * per joint position, velocity, acceleration and torque (force) limits on top of a scene's
 * contact bounds.  A scene with limits (its [[arm]] joints give limits, vmax, amax or tmax)
 * has a kernel that writes, per joint i of q_r at s, CC_LIMITS_STRIDE(ngen) reals:
 *
 *     q_lo, q_hi, vmax, amax, tau_lo, tau_hi, a, b, c, h[0..ngen-1]
 *
 * (a missing limit is +-HUGE_VAL), where the joint's torque along the path is
 *
 *     tau_i = a s'' + b s_dot^2 + c + sum_k h[k] lambda_k
 *
 * (the arm's inverse dynamics M_r (q' s'' + q'' s_dot^2) + C q' s_dot^2 + g_r, and -J^T f of the
 * force f the object exerts on the arm: lambda_k the multiplier of cone edge k, h[k] = J_p^T e_k
 * for the edges of the contacts on the arm, 0 for the others).  Then, at (s, s_dot):
 *
 *   - q_i outside [q_lo, q_hi]: DOMAIN (the bounds, the path and the controls);
 *   - |q_i'| |s_dot| > vmax_i: the empty set (INFEASIBLE; the maximum-velocity curve);
 *   - |q_i' s'' + q_i'' s_dot^2| <= amax_i and the torque rows without h: an interval of s'',
 *     intersected with the contact bounds;
 *   - torque rows with h (a contact on the arm): the s'' range of the LP over the cone edges'
 *     multipliers and s'' (the contact bounds' LP, cc_lp.h, with these rows; its modes the same).
 *
 * The coupled LP has the contact bounds' margins: its multipliers are those of the shrunk cones'
 * edges (margin_delta*: h mixed as the edges are, cc_cone_margins), a least normal force
 * (margin_fmin_*) is a fixed part of the multipliers (its torque added to the rows' constant, its
 * wrench shifted as the contact bounds shift it) and the force cap margin_fmax bounds the rest.
 *
 * The functions are cc_scene.h's with the scene's cc_limits_desc first; w has CC_SCENE_NW +
 * CC_LIMITS_NW reals.  C99, no heap, no recursion, no VLAs, no mutable globals; float functions
 * cc_limits_*_f32 where CC_SINGLE / CC_CONE_SINGLE is defined (runtime/cc_limits_f32.c).
 */
#ifndef CC_LIMITS_H
#define CC_LIMITS_H

#include "cc_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef CC_CONE_SINGLE
#define cc_limits_bounds_prepared cc_limits_bounds_prepared_f32
#define cc_limits_bounds_cached cc_limits_bounds_cached_f32
#define cc_limits_bounds cc_limits_bounds_f32
#define cc_limits_path cc_limits_path_f32
#define cc_limits_controls cc_limits_controls_f32
#define cc_limits_controls_prepared cc_limits_controls_prepared_f32
#endif

#define CC_LIMITS_MAX_JOINTS 6 /* the coupled LP's torque rows: two per joint */
#define CC_LIMITS_STRIDE(ngen) (9 + (ngen))
/* the reals of w after the scene's own (CC_SCENE_NW): the path (3 nq and its scratch) and the kernel's rows */
#define CC_LIMITS_NW(nq, nr, ngen, ntau) (3 * (nq) + CC_SCENE_SCRATCH_(ntau) + (nr) * CC_LIMITS_STRIDE(ngen))

typedef struct {
    const cc_scene_desc *scene;
    int nr;            /* joints of q_r (q[3 .. 3 + nr)) */
    int coupled;       /* 1: a torque row has h (a contact on the arm): the bounds are an LP */
    size_t nw_scene;   /* the reals of w the scene's own calls use (CC_SCENE_NW); the limits' follow */
    void (*lim)(const void *pp, const cc_real *q, const cc_real *dq, const cc_real *ddq, cc_real *out);
} cc_limits_desc;

int cc_limits_bounds_prepared(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd,
                              cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_limits_bounds_cached(const cc_limits_desc *L, const void *pp, int mode, cc_real s, cc_real sd,
                            cc_bounds_cache *cache, cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_limits_bounds(const cc_limits_desc *L, const void *p, void *pp, int mode, cc_real s, cc_real sd,
                     cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_limits_path(const cc_limits_desc *L, const void *p, void *pp, cc_real s, cc_real *q, cc_real *dq,
                   cc_real *ddq, cc_real *w);
int cc_limits_controls(const cc_limits_desc *L, const void *p, void *pp, cc_real s, cc_real sd, cc_real sdd,
                       cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w);
int cc_limits_controls_prepared(const cc_limits_desc *L, const void *pp, cc_real s, cc_real sd, cc_real sdd,
                                cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w);

#ifdef __cplusplus
}
#endif

#endif /* CC_LIMITS_H */
