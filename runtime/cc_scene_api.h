/*
 * cc_scene_api.h - the public interface every generated scene has: its types
 * and prototypes, declared by CC_SCENE_DECLARE(name, NAME, real) in the
 * scene's header (docs/c-interface.md lists them one by one).
 *
 * Precision-neutral (macros only, no cc_real): a float scene's header and a
 * double runtime's headers can be included in one file.  The definitions are
 * CC_SCENE_DEFINE of cc_scene.h, calls of the scene library.
 */
#ifndef CC_SCENE_API_H
#define CC_SCENE_API_H

#include "cc_bounds_cache.h" /* cc_bounds_cache: what NAME_bounds_cached counts */

/* P: the scene's prefix, U: the same in upper case (its macros), R: its real type.
 * P##_params is the scene's own (its parameters); U##_NPREP, U##_NCONTACT,
 * U##_NQ, U##_NQ_R, U##_NC, U##_FA_MAX_ROWS, U##_MAX_INTERVALS its sizes. */
#define CC_SCENE_DECLARE(P, U, R) \
    typedef struct { R lo; R hi; } P##_interval; \
    /* a parameter set checked once (P##_prepare): the path's range, Theta, whether a margin \
     * is set, a copy of the set, the kinematics' parameter-only terms, the margins' coefficients */ \
    typedef struct { R s_min, s_max, theta; int margins; P##_params p; R c[U##_NPREP]; \
                     R mg[U##_NCONTACT][3]; int capped; R cap[U##_NCONTACT]; } P##_prepared; \
    int P##_default_params(P##_params *p); \
    int P##_case(int i, P##_params *p, R start[2], R goal[2]); \
    int P##_case_name(int i, const char **name); /* case i's name (i in [0, U##_NCASES)) */ \
    int P##_check_params(const P##_params *p); \
    /* check_params, and the field at fault: its index in P##_params (U##_PARAM_NAMES), or -1 */ \
    int P##_check_params_field(const P##_params *p, int *field); \
    int P##_param_name(int i, const char **name); /* field i's name (i in [0, U##_NFIELDS)) */ \
    int P##_range(const P##_params *p, R *s_min, R *s_max); \
    int P##_path(const P##_params *p, R s, R q[U##_NQ], R dq[U##_NQ], R ddq[U##_NQ]); \
    int P##_phase(const P##_params *p, R s, R u1[U##_NC], R u2[U##_NC], R u3[U##_NC]); \
    int P##_phase_alt(const P##_params *p, R s, R u1[U##_NC], R u2[U##_NC]); \
    int P##_contacts(const P##_params *p, R s, R pos[U##_NCONTACT][2], R normal[U##_NCONTACT][2]); \
    int P##_slip(const P##_params *p, R s, R *slip); \
    int P##_cone(const P##_params *p, R s, int direction, R F_A[U##_FA_MAX_ROWS][U##_NC], int *n_rows, \
                 int *n_eq_rows); \
    int P##_bounds(const P##_params *p, int mode, R s, R sd, P##_interval out[U##_MAX_INTERVALS], int *n_out); \
    int P##_prepare(const P##_params *p, P##_prepared *pp); \
    int P##_bounds_prepared(const P##_prepared *pp, int mode, R s, R sd, P##_interval out[U##_MAX_INTERVALS], \
                            int *n_out); \
    /* bounds_prepared with its cone intervals counted in *cache (cc_bounds_cache.h; zeroed: \
     * a new count): the same results and statuses as bounds_prepared, bitwise */ \
    int P##_bounds_cached(const P##_prepared *pp, cc_bounds_cache *cache, int mode, R s, R sd, \
                          P##_interval out[U##_MAX_INTERVALS], int *n_out); \
    int P##_controls(const P##_params *p, R s, R sd, R sdd, R qr[U##_NQ_R], R dqr[U##_NQ_R], R ddqr[U##_NQ_R]); \
    /* controls on a prepared set: the same values and statuses, without re-deriving its terms */ \
    int P##_controls_prepared(const P##_prepared *pp, R s, R sd, R sdd, R qr[U##_NQ_R], R dqr[U##_NQ_R], \
                              R ddqr[U##_NQ_R]); \
    /* adaptors for the phase-plane integrator (cc_bounds_fn, cc_controls_fn of cc_phase.h) */ \
    typedef struct { const P##_params *p; int mode; } P##_cc_ctx; \
    typedef struct { const P##_prepared *pp; int mode; } P##_cc_pctx; \
    int P##_cc_bounds(const void *ctx, R s, R sd, R lohi[][2], int *n); \
    int P##_cc_bounds_prepared(const void *ctx, R s, R sd, R lohi[][2], int *n); \
    typedef struct { const P##_prepared *pp; int mode; cc_bounds_cache *cache; } P##_cc_cctx; \
    int P##_cc_bounds_cached(const void *ctx, R s, R sd, R lohi[][2], int *n); \
    int P##_cc_controls(const void *ctx, R s, R sd, R sdd, int nq_r, R *qr, R *dqr, R *ddqr); \
    /* cc_controls on a prepared set: its ctx a P##_cc_pctx (the mode is not read) */ \
    int P##_cc_controls_prepared(const void *ctx, R s, R sd, R sdd, int nq_r, R *qr, R *dqr, R *ddqr)

#endif /* CC_SCENE_API_H */
