/*
 * cc_scene.h - the scene-independent part of a generated scene behind one
 * fixed interface (as CasADi's generated functions sit behind a fixed ABI):
 * the parameter checks, the path's range and domain, the kinematics at s and
 * the calls of the cone library (cc_cone.h) that give the bounds, F_A and the
 * controls.  A generated NAME.c holds only what its derivation produced: the
 * symbolic kernels below, a const cc_scene_desc that points at them, and one
 * line CC_SCENE_DEFINE(...) that defines the public NAME_* functions
 * (cc_scene_api.h) as calls of this library.
 *
 * C99, <math.h> and <stddef.h> only, no heap, no recursion, no VLAs, no
 * mutable globals; every function returns a status (the NAME_* values).
 * Precision as cc_cone.h: cc_real is float where CC_SINGLE or CC_CONE_SINGLE
 * is defined, and the float functions are named cc_scene_*_f32
 * (runtime/cc_scene_f32.c builds them whatever the flags).
 *
 * The work array w: every call gets one of CC_SCENE_NW(...) reals from its
 * caller (the generated wrappers size it at compile time), so that the
 * library needs no capacity of its own for the scene's sizes.
 */
#ifndef CC_SCENE_H
#define CC_SCENE_H

#include <stddef.h>
#include <string.h>

#include "cc_cone.h"
#include "cc_scene_api.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef CC_CONE_SINGLE
#define cc_scene_check_params cc_scene_check_params_f32
#define cc_scene_check_params_field cc_scene_check_params_field_f32
#define cc_scene_range cc_scene_range_f32
#define cc_scene_prepare cc_scene_prepare_f32
#define cc_scene_bounds_prepared cc_scene_bounds_prepared_f32
#define cc_scene_bounds_cached cc_scene_bounds_cached_f32
#define cc_scene_bounds cc_scene_bounds_f32
#define cc_scene_path cc_scene_path_f32
#define cc_scene_phase cc_scene_phase_f32
#define cc_scene_phase_alt cc_scene_phase_alt_f32
#define cc_scene_contacts cc_scene_contacts_f32
#define cc_scene_slip cc_scene_slip_f32
#define cc_scene_cone cc_scene_cone_f32
#define cc_scene_controls cc_scene_controls_f32
#define cc_scene_controls_prepared cc_scene_controls_prepared_f32
#define cc_scene_kin_view cc_scene_kin_view_f32
#endif

#define CC_SCENE_DOMAIN 2   /* NAME_DOMAIN (the other codes: CC_CONE_*) */

/* Where the kinematics kernel writes what Eqn 16 needs at s (pointers into w) */
typedef struct {
    cc_real (*GcT)[3];  /* nc x 3: G_c^T (Eqn 3) */
    cc_real (*v)[3];    /* q_o', q_o'', -M^-1 n_o: Eqn 15 in the object-side form u_i = G_c^T v_i */
    cc_real (*b)[3];    /* ngen: M^-1 w_k, the object accelerations of the cone edges */
    cc_real *slip;      /* nslide: slip velocity per unit s_dot */
    cc_real *gram;      /* 2: det(G_c G_c^T) and the product of its diagonal (cc_cone_kin's gram) */
    cc_real *ubar;      /* a user-given path only (check_path; else NULL), 2 nc + 1: the magnitudes of the
                           robot-side rows of u1, u2 and rho, the relative error bound of the path's
                           derivatives (cc_cone_kin's ubar; codegen/scene/rounding.py) */
} cc_scene_kin;

/* A scene: its sizes, where NAME_prepared keeps what the library reads, and
 * its kernels.  p is the scene's NAME_params, pp its NAME_prepared. */
typedef struct {
    int nq, nc, ncontact, nslide, ngen, ntau, nreach;
    /* checks: all parameters, margin_delta's index in them (margin_delta_<contact c> at idelta + 1 + c),
     * positive, all */
    int nall, idelta, npos, nchecks;
    int check_path;                   /* 1: user-given path coordinates (Theorem 2 checked) */
    const int *slide_index;           /* per contact: its index in slip, or -1 (fixed) */
    size_t size_p;                    /* sizeof(NAME_params) */
    size_t off_s_min, off_s_max, off_theta, off_margins, off_mg, off_p, off_c;  /* offsetof in NAME_prepared */
    /* all[nall] (every parameter: finite), v[nchecks] (positive, then friction angles), fmin[ncontact],
     * range[2] (the path's s_min, s_max: read once the checks pass) */
    void (*checks)(const void *p, cc_real *all, cc_real *v, cc_real *fmin, cc_real *range);
    cc_real (*prep)(const void *p, cc_real *c);  /* the parameter-only terms c; returns Theta */
    /* the closed forms' reach: OK or DOMAIN (NULL: nreach 0); with rho not NULL, also the first-order
     * bound on the relative error of the path's derivatives from the reach margins (codegen/scene/rounding.py) */
    int (*reach)(const void *pp, cc_real s, cc_real *rho);
    void (*path)(const void *pp, cc_real s, cc_real *q, cc_real *dq, cc_real *ddq, cc_real *tau);
    /* the path substituted; OK, DOMAIN (a closed form out of its reach, a contact off its edge)
     * or SINGULAR (an output not finite) */
    int (*kin)(const void *pp, cc_real s, const cc_scene_kin *k);
    void (*phase)(const void *pp, const cc_real *q, const cc_real *dq, const cc_real *ddq, cc_real *u1,
                  cc_real *u2, cc_real *u3);  /* Eqn 15, robot side */
    void (*contacts)(const void *pp, const cc_real *q, cc_real (*pos)[2], cc_real (*normal)[2]);
    /* the force cap (cc_lp.h): margin_fmax's offsetof in NAME_params; capped (int) and cap[ncontact] in
     * NAME_prepared */
    size_t off_fmax, off_capped, off_cap;
    /* per check of v (nchecks): the NAME_params field it is of (an expression of several: the first
     * in the struct's order), or -1; what cc_scene_check_params_field reports */
    const int *check_field;
} cc_scene_desc;

/* The reals of w a call needs: the checks; or the path (3 nq) and its tau
 * (ntau, at least 1); or the kinematics, the Gram numbers and, with
 * check_path, the rounding scales (2 nc + 1), the robot-side u (3 nc) and a path */
#define CC_SCENE_MAX_(a, b) ((a) > (b) ? (a) : (b))
#define CC_SCENE_SCRATCH_(ntau) CC_SCENE_MAX_((ntau), 1)
#define CC_SCENE_NGRAM 2 /* cc_scene_kin's gram */
#define CC_SCENE_NW(nq, nc, ngen, nslide, ntau, nall, nchecks, ncontact, check_path) \
    CC_SCENE_MAX_(CC_SCENE_MAX_((nall) + (nchecks) + (ncontact) + 2, 3 * (nq) + CC_SCENE_SCRATCH_(ntau)), \
                  3 * (nc) + 9 + 3 * (ngen) + (nslide) + CC_SCENE_NGRAM \
                  + (check_path) * (5 * (nc) + 1 + 3 * (nq) + CC_SCENE_SCRATCH_(ntau)))

/* The library behind NAME_* (same arguments and statuses; pp is caller storage
 * for a NAME_prepared where the public function takes only p) */
int cc_scene_check_params(const cc_scene_desc *d, const void *p, cc_real *w);
/* cc_scene_check_params, and in *field the index of the NAME_params field at fault (NONFINITE,
 * BAD_PARAM) or -1 (OK, DOMAIN); BAD_ARG for a NULL p or field */
int cc_scene_check_params_field(const cc_scene_desc *d, const void *p, cc_real *w, int *field);
int cc_scene_range(const cc_scene_desc *d, const void *p, cc_real *s_min, cc_real *s_max, cc_real *w);
int cc_scene_prepare(const cc_scene_desc *d, const void *p, void *pp, cc_real *w);
int cc_scene_bounds_prepared(const cc_scene_desc *d, const void *pp, int mode, cc_real s, cc_real sd,
                             cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_scene_bounds_cached(const cc_scene_desc *d, const void *pp, int mode, cc_real s, cc_real sd,
                           cc_bounds_cache *cache, cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_scene_bounds(const cc_scene_desc *d, const void *p, void *pp, int mode, cc_real s, cc_real sd,
                    cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n);
int cc_scene_path(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *q, cc_real *dq,
                  cc_real *ddq, cc_real *w);
int cc_scene_phase(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *u1, cc_real *u2,
                   cc_real *u3, cc_real *w);
int cc_scene_phase_alt(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *u1, cc_real *u2,
                       cc_real *w);
int cc_scene_contacts(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real (*pos)[2],
                      cc_real (*normal)[2], cc_real *w);
int cc_scene_slip(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *slip, cc_real *w);
int cc_scene_cone(const cc_scene_desc *d, const void *p, void *pp, cc_real s, int direction, cc_real *F_A,
                  int cap, int *n_rows, int *n_eq_rows, cc_real *w);
int cc_scene_controls(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real sd, cc_real sdd,
                      cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w);
/* cc_scene_controls on a prepared set (cc_scene_prepare): the same values and
 * statuses, without re-deriving the parameters' terms */
int cc_scene_controls_prepared(const cc_scene_desc *d, const void *pp, cc_real s, cc_real sd, cc_real sdd,
                               cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w);

/* The cone library's view of the kinematics at s of a prepared set (the bounds' kinematics in w:
 * G_c^T, then v at w + 3 nc, ...): OK, NONFINITE, DOMAIN, SINGULAR, BAD_ARG (cc_limits.c's LP) */
int cc_scene_kin_view(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *w, cc_cone_kin *view);

/* The public functions of a scene (cc_scene_api.h) as calls of the library.
 * P, U: the prefix in lower and upper case; D: the scene's cc_scene_desc;
 * DEF: its const P##_params of defaults; CASES: void CASES(int i, P##_params *p,
 * cc_real *start, cc_real *goal), the scene file's cases over the defaults;
 * U##_NW: the reals of the work array (CC_SCENE_NW). */
#define CC_SCENE_DEFINE(P, U, D, DEF, CASES) CC_SCENE_DEFINE_WITH(P, U, D, DEF, CASES, cc_scene, D)
/* A scene with the robot's limits (cc_limits.h): LIM its cc_limits_desc; the bounds, the path
 * and the controls are cc_limits_*'s */
#define CC_SCENE_DEFINE_LIMITED(P, U, D, LIM, DEF, CASES) CC_SCENE_DEFINE_WITH(P, U, D, DEF, CASES, cc_limits, LIM)
/* LIB: cc_scene or cc_limits, LD: D or the limits' descriptor (the bounds', the path's, the controls' first argument) */
#define CC_SCENE_DEFINE_WITH(P, U, D, DEF, CASES, LIB, LD) \
    int P##_default_params(P##_params *p) { if (!p) { return U##_BAD_ARG; } *p = DEF; return U##_OK; } \
    int P##_case(int i, P##_params *p, cc_real start[2], cc_real goal[2]) { \
        if (!p || !start || !goal || i < 0 || i >= U##_NCASES) { return U##_BAD_ARG; } \
        *p = DEF; CASES(i, p, start, goal); return U##_OK; } \
    int P##_case_name(int i, const char **name) { \
        static const char *const names[U##_NCASES + 1] = U##_CASE_NAMES; \
        if (!name || i < 0 || i >= U##_NCASES) { return U##_BAD_ARG; } *name = names[i]; return U##_OK; } \
    int P##_check_params(const P##_params *p) { cc_real w[U##_NW]; return cc_scene_check_params(&D, p, w); } \
    int P##_check_params_field(const P##_params *p, int *field) { \
        cc_real w[U##_NW]; return cc_scene_check_params_field(&D, p, w, field); } \
    int P##_param_name(int i, const char **name) { \
        static const char *const names[U##_NFIELDS] = U##_PARAM_NAMES; \
        if (!name || i < 0 || i >= U##_NFIELDS) { return U##_BAD_ARG; } *name = names[i]; return U##_OK; } \
    int P##_range(const P##_params *p, cc_real *s_min, cc_real *s_max) { \
        cc_real w[U##_NW]; return cc_scene_range(&D, p, s_min, s_max, w); } \
    int P##_prepare(const P##_params *p, P##_prepared *pp) { \
        cc_real w[U##_NW]; return cc_scene_prepare(&D, p, pp, w); } \
    static int P##_out_(int st, cc_real lohi[][2], P##_interval *out, const int *n) { \
        int i; for (i = 0; st == U##_OK && i < *n; ++i) { out[i].lo = lohi[i][0]; out[i].hi = lohi[i][1]; } \
        return st; } \
    int P##_bounds_prepared(const P##_prepared *pp, int mode, cc_real s, cc_real sd, \
                            P##_interval out[U##_MAX_INTERVALS], int *n_out) { \
        cc_real w[U##_NW], lohi[CC_CONE_MAX_INTERVALS][2]; \
        return !out ? U##_BAD_ARG : P##_out_(LIB##_bounds_prepared(&LD, pp, mode, s, sd, w, lohi, n_out), \
                                             lohi, out, n_out); } \
    int P##_bounds_cached(const P##_prepared *pp, cc_bounds_cache *cache, int mode, cc_real s, cc_real sd, \
                          P##_interval out[U##_MAX_INTERVALS], int *n_out) { \
        cc_real w[U##_NW], lohi[CC_CONE_MAX_INTERVALS][2]; \
        return !out ? U##_BAD_ARG : P##_out_(LIB##_bounds_cached(&LD, pp, mode, s, sd, cache, w, lohi, n_out), \
                                             lohi, out, n_out); } \
    int P##_bounds(const P##_params *p, int mode, cc_real s, cc_real sd, P##_interval out[U##_MAX_INTERVALS], \
                   int *n_out) { \
        P##_prepared pp; cc_real w[U##_NW], lohi[CC_CONE_MAX_INTERVALS][2]; \
        return !out ? U##_BAD_ARG : P##_out_(LIB##_bounds(&LD, p, &pp, mode, s, sd, w, lohi, n_out), \
                                             lohi, out, n_out); } \
    int P##_path(const P##_params *p, cc_real s, cc_real q[U##_NQ], cc_real dq[U##_NQ], cc_real ddq[U##_NQ]) { \
        P##_prepared pp; cc_real w[U##_NW]; return LIB##_path(&LD, p, &pp, s, q, dq, ddq, w); } \
    int P##_phase(const P##_params *p, cc_real s, cc_real u1[U##_NC], cc_real u2[U##_NC], cc_real u3[U##_NC]) { \
        P##_prepared pp; cc_real w[U##_NW]; return cc_scene_phase(&D, p, &pp, s, u1, u2, u3, w); } \
    int P##_phase_alt(const P##_params *p, cc_real s, cc_real u1[U##_NC], cc_real u2[U##_NC]) { \
        P##_prepared pp; cc_real w[U##_NW]; return cc_scene_phase_alt(&D, p, &pp, s, u1, u2, w); } \
    int P##_contacts(const P##_params *p, cc_real s, cc_real pos[U##_NCONTACT][2], \
                     cc_real normal[U##_NCONTACT][2]) { \
        P##_prepared pp; cc_real w[U##_NW]; return cc_scene_contacts(&D, p, &pp, s, pos, normal, w); } \
    int P##_slip(const P##_params *p, cc_real s, cc_real *slip) { \
        P##_prepared pp; cc_real w[U##_NW]; return cc_scene_slip(&D, p, &pp, s, slip, w); } \
    int P##_cone(const P##_params *p, cc_real s, int direction, cc_real F_A[U##_FA_MAX_ROWS][U##_NC], \
                 int *n_rows, int *n_eq_rows) { \
        P##_prepared pp; cc_real w[U##_NW]; \
        return cc_scene_cone(&D, p, &pp, s, direction, F_A ? &F_A[0][0] : 0, U##_FA_MAX_ROWS, n_rows, \
                             n_eq_rows, w); } \
    int P##_controls(const P##_params *p, cc_real s, cc_real sd, cc_real sdd, cc_real qr[U##_NQ_R], \
                     cc_real dqr[U##_NQ_R], cc_real ddqr[U##_NQ_R]) { \
        P##_prepared pp; cc_real w[U##_NW]; return LIB##_controls(&LD, p, &pp, s, sd, sdd, qr, dqr, ddqr, w); } \
    int P##_controls_prepared(const P##_prepared *pp, cc_real s, cc_real sd, cc_real sdd, cc_real qr[U##_NQ_R], \
                              cc_real dqr[U##_NQ_R], cc_real ddqr[U##_NQ_R]) { \
        cc_real w[U##_NW]; return LIB##_controls_prepared(&LD, pp, s, sd, sdd, qr, dqr, ddqr, w); } \
    int P##_cc_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n) { \
        const P##_cc_ctx *c = (const P##_cc_ctx *)ctx; P##_prepared pp; cc_real w[U##_NW]; \
        return !c || !lohi ? U##_BAD_ARG : LIB##_bounds(&LD, c->p, &pp, c->mode, s, sd, w, lohi, n); } \
    int P##_cc_bounds_prepared(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n) { \
        const P##_cc_pctx *c = (const P##_cc_pctx *)ctx; cc_real w[U##_NW]; \
        return !c || !lohi ? U##_BAD_ARG : LIB##_bounds_prepared(&LD, c->pp, c->mode, s, sd, w, lohi, n); } \
    int P##_cc_bounds_cached(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n) { \
        const P##_cc_cctx *c = (const P##_cc_cctx *)ctx; cc_real w[U##_NW]; \
        return !c || !lohi ? U##_BAD_ARG : LIB##_bounds_cached(&LD, c->pp, c->mode, s, sd, c->cache, w, lohi, n); } \
    int P##_cc_controls(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r, cc_real *qr, \
                        cc_real *dqr, cc_real *ddqr) { \
        const P##_cc_ctx *c = (const P##_cc_ctx *)ctx; \
        return !c || nq_r != U##_NQ_R ? U##_BAD_ARG : P##_controls(c->p, s, sd, sdd, qr, dqr, ddqr); } \
    int P##_cc_controls_prepared(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r, cc_real *qr, \
                                 cc_real *dqr, cc_real *ddqr) { \
        const P##_cc_pctx *c = (const P##_cc_pctx *)ctx; \
        return !c || nq_r != U##_NQ_R ? U##_BAD_ARG : P##_controls_prepared(c->pp, s, sd, sdd, qr, dqr, ddqr); } \
    typedef int P##_defined_ /* (the invocation's ';') */

#ifdef __cplusplus
}
#endif

#endif /* CC_SCENE_H */
