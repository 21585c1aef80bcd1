/*
 * cc_scene.c - the glue between a generated scene's symbolic kernels and the
 * cone library, written once for every scene: see cc_scene.h.
 */
#include "cc_scene.h"

#include <math.h>

#include "cc_lp.h"

#ifdef CC_CONE_SINGLE
/* file-scope names of the float build (whole-program analysers tell the two apart) */
#define field field_f32
#define field_c field_c_f32
#define domain domain_f32
#define on_path on_path_f32
#define eval_path eval_path_f32
#define robot_side robot_side_f32
#define kin_at kin_at_f32
#define begin begin_f32
#define prep_set prep_set_f32
#define bounds_checked bounds_checked_f32
#define bounds_args bounds_args_f32
#define kin_core kin_core_f32
#define fault fault_f32
#define L(x) (x##f)
#else
#define L(x) (x)
#endif

/* inlined in every caller (the bounds calls: one copy each, no layer between them and the kernels) */
#if defined(__GNUC__)
#define CC_SCENE_INLINE inline __attribute__((always_inline))
#else
#define CC_SCENE_INLINE inline
#endif

#define OK CC_CONE_OK
#define SINGULAR CC_CONE_SINGULAR
#define NONFINITE CC_CONE_NONFINITE
#define BAD_ARG CC_CONE_BAD_ARG
#define DOMAIN CC_SCENE_DOMAIN

/* A field of the scene's NAME_prepared, at its offset (cc_scene_desc) */
static cc_real *field(void *pp, size_t off)
{
    return (cc_real *)(void *)((char *)pp + off);
}

static const cc_real *field_c(const void *pp, size_t off)
{
    return (const cc_real *)(const void *)((const char *)pp + off);
}


/* The checks of a parameter set (the statuses of cc_scene_range, in its
 * order) and, when they pass, the set prepared in pp.  The margins' mixing
 * coefficients mg (a cos, and a sin per contact with a friction margin) are
 * computed only when a margin is set or with all_mg: nothing reads them
 * otherwise (kin_core applies them only when pp's margins flag is set), so a
 * call on an unprepared set does not pay for them. */
static int prep_set(const cc_scene_desc *d, const void *p, void *pp, cc_real *w, int all_mg)
{
    cc_real *all = w, *v = w + d->nall, *fmin = v + d->nchecks, *range = fmin + d->ncontact;
    int st, any = 0;
    d->checks(p, all, v, fmin, range);
    /* every parameter finite (NONFINITE before any other check), margin_fmax outside `all`: +inf is a
     * value (no cap), NaN and -inf are not */
    if (!cc_cone_finite(all, d->nall) || isnan(*field_c(p, d->off_fmax)) ||
        (isinf(*field_c(p, d->off_fmax)) && *field_c(p, d->off_fmax) < L(0.0))) {
        return NONFINITE;
    }
    st = cc_cone_check_params(v, d->npos, d->nchecks); /* positive, then friction angles in [0, pi/2) */
    /* margin_delta (all[idelta]), then margin_delta_<contact> per contact (all[idelta + 1 + c]) */
    st = st != OK ? st : cc_cone_margins(&v[d->npos], fmin, all[d->idelta], &all[d->idelta + 1], d->ncontact, 0,
                                         &any);
    /* margin_fmax: the caps per contact (and whether any is set: then the bounds are an LP) */
    st = st != OK ? st : cc_lp_caps(&v[d->npos], fmin, all[d->idelta], &all[d->idelta + 1],
                                    *field_c(p, d->off_fmax), d->ncontact, pp ? field(pp, d->off_cap) : 0,
                                    pp ? (int *)(void *)((char *)pp + d->off_capped) : 0);
    if (st != OK || !pp) {
        return st;
    }
    /* undefined range expressions (NaN) or an empty range: no path */
    if (!(isfinite(range[0]) && isfinite(range[1]) && range[0] < range[1])) {
        return DOMAIN;
    }
    *field(pp, d->off_s_min) = range[0];
    *field(pp, d->off_s_max) = range[1];
    memcpy((char *)pp + d->off_p, p, d->size_p);
    *field(pp, d->off_theta) = d->prep(p, field(pp, d->off_c));
    *(int *)(void *)((char *)pp + d->off_margins) = any;
    if (any || all_mg) {
        (void)cc_cone_margins(&v[d->npos], fmin, all[d->idelta], &all[d->idelta + 1], d->ncontact,
                              (cc_real (*)[3])field(pp, d->off_mg), 0);
    }
    return OK;
}

int cc_scene_check_params(const cc_scene_desc *d, const void *p, cc_real *w)
{
    return p ? prep_set(d, p, 0, w, 0) : BAD_ARG;
}

/* The field at fault in a set prep_set refused with st (NONFINITE or BAD_PARAM), found in
 * prep_set's order of checks from the values its checks left in w (all, v, fmin): the
 * index of a NAME_params field (NAME_PARAM_NAMES), or -1.  Only a refused set comes here:
 * the checks of every call stay as they are. */
static int fault(const cc_scene_desc *d, const void *p, const cc_real *w, int st)
{
    const cc_real *all = w, *v = w + d->nall, *fmin = v + d->nchecks, *alpha = v + d->npos;
    const int ifmin = d->idelta + 1 + d->ncontact, ifmax = d->nall; /* margin_fmin_<c>, margin_fmax */
    const cc_real delta = all[d->idelta], fmax = *field_c(p, d->off_fmax);
    int i;
    for (i = 0; i < d->nall; ++i) { /* every field but margin_fmax: finite */
        if (!isfinite(all[i])) {
            return i;
        }
    }
    if (st == NONFINITE) { /* else finite fields whose sum overflows (cc_cone_finite): the largest */
        int big = 0;
        for (i = 1; i < d->nall; ++i) {
            big = CC_FABS(all[i]) > CC_FABS(all[big]) ? i : big;
        }
        return isnan(fmax) ? ifmax : big;
    }
    for (i = 0; i < d->nchecks; ++i) { /* cc_cone_check_params: finite, then positive or an angle */
        if (!isfinite(v[i])) {
            return d->check_field[i];
        }
    }
    for (i = 0; i < d->nchecks; ++i) {
        if (i < d->npos ? !(v[i] > L(0.0)) : !(v[i] >= L(0.0) && v[i] < L(1.5707963267948966))) {
            return d->check_field[i];
        }
    }
    if (!(delta >= L(0.0))) { /* cc_cone_margins */
        return d->idelta;
    }
    for (i = 0; i < d->ncontact; ++i) {
        const cc_real e = all[d->idelta + 1 + i];
        if (!(fmin[i] >= L(0.0))) {
            return ifmin + i;
        }
        if (!(e >= L(0.0)) || !(alpha[i] - (delta + e) >= L(0.0))) {
            return e != L(0.0) ? d->idelta + 1 + i : d->idelta; /* a margin larger than the angle */
        }
    }
    return !(fmax >= L(0.0)) || (fmax > L(0.0) && isfinite(fmax)) ? ifmax : -1; /* cc_lp_caps */
}

int cc_scene_check_params_field(const cc_scene_desc *d, const void *p, cc_real *w, int *field)
{
    int st;
    if (!p || !field) {
        return BAD_ARG;
    }
    st = prep_set(d, p, 0, w, 0);
    *field = st == NONFINITE || st == CC_CONE_BAD_PARAM ? fault(d, p, w, st) : -1;
    return st;
}

int cc_scene_range(const cc_scene_desc *d, const void *p, cc_real *s_min, cc_real *s_max, cc_real *w)
{
    const cc_real *range = w + d->nall + d->nchecks + d->ncontact;
    int st = (!p || !s_min || !s_max) ? BAD_ARG : prep_set(d, p, 0, w, 0);
    if (st != OK) {
        return st;
    }
    *s_min = range[0];
    *s_max = range[1];
    /* undefined range expressions (NaN) or an empty range: no path */
    return isfinite(*s_min) && isfinite(*s_max) && *s_min < *s_max ? OK : DOMAIN;
}

int cc_scene_prepare(const cc_scene_desc *d, const void *p, void *pp, cc_real *w)
{
    return (!p || !pp) ? BAD_ARG : prep_set(d, p, pp, w, 1);
}

/* s finite and inside the range */
static int on_path(const cc_scene_desc *d, const void *pp, cc_real s)
{
    if (!isfinite(s)) {
        return NONFINITE;
    }
    return s < *field_c(pp, d->off_s_min) || s > *field_c(pp, d->off_s_max) ? DOMAIN : OK;
}

/* s inside the range and the reach of the closed forms (the scene's reach kernel; with rho not NULL
 * also its bound on the relative error of the path's derivatives, 0 without closed forms that have a
 * reach) */
static int domain(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *rho)
{
    const int st = on_path(d, pp, s);
    if (rho) {
        *rho = 0;
    }
    return st == OK && d->nreach > 0 ? d->reach(pp, s, rho) : st;
}

/* q(s), q'(s), q''(s) with every domain check (contacts on their edges: tau in [0, 1]); rho as domain's */
static int eval_path(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *q, cc_real *dq, cc_real *ddq,
                     cc_real *scratch, cc_real *rho)
{
    int st = domain(d, pp, s, rho);
    if (st != OK) {
        return st;
    }
    d->path(pp, s, q, dq, ddq, scratch);
    if (!cc_cone_finite(q, d->nq) || !cc_cone_finite(dq, d->nq) || !cc_cone_finite(ddq, d->nq)) {
        return SINGULAR;
    }
    return cc_cone_unit_interval(scratch, d->ntau) ? OK : DOMAIN;
}

/* The path and the controls, after eval_path: SINGULAR where rho, the reach kernel's first-order bound
 * on the relative error of the path's derivatives q', q'' from the closed forms' reach margins
 * (codegen/scene/rounding.py), reaches CC_CONE_TOL_PATH (cc_cone_check's test; NaN: not below it), else OK.
 * Not for the bounds, which read the object-side terms (and, for a user-given path, rho from the
 * kinematics kernel) */
static int derivatives_trusted(cc_real rho)
{
    return rho < CC_CONE_TOL_PATH ? OK : SINGULAR;
}

/* u1, u2, u3 of Eqn 15 in the robot-side form, from q, q', q'' (w: 3 nq + the scratch) */
static int robot_side(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *u1, cc_real *u2, cc_real *u3,
                      cc_real *w)
{
    cc_real *q = w, *dq = w + d->nq, *ddq = w + 2 * d->nq;
    int st = eval_path(d, pp, s, q, dq, ddq, w + 3 * d->nq, 0);
    if (st != OK) {
        return st;
    }
    d->phase(pp, q, dq, ddq, u1, u2, u3);
    return cc_cone_finite(u1, d->nc) && cc_cone_finite(u2, d->nc) && cc_cone_finite(u3, d->nc) ? OK : SINGULAR;
}

/* Everything Eqn 16 needs at a finite s, in w (cc_scene_kin's order), and the cone library's view of it
 * (shared by the bounds calls and kin_at) */
static int kin_core(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *w,
                                    cc_cone_kin *view)
{
    const int nk = 3 * d->nc + 9 + 3 * d->ngen + d->nslide; /* G_c^T, v, b, slip */
    /* with check_path: the rounding scales (2 nc + 1), then the robot-side u (3 nc) and robot_side's work */
    cc_real *u = w + nk + CC_SCENE_NGRAM + (d->check_path ? 2 * d->nc + 1 : 0);
    cc_scene_kin k;
    int st, i;
    if (s < *field_c(pp, d->off_s_min) || s > *field_c(pp, d->off_s_max)) {
        return DOMAIN;
    }
    k.GcT = (cc_real (*)[3])w;
    k.v = k.GcT + d->nc;
    k.b = k.v + 3;
    k.slip = &k.b[d->ngen][0];
    k.gram = w + nk;
    k.ubar = d->check_path ? w + nk + CC_SCENE_NGRAM : 0;
    /* the reach of the closed forms, the contacts on their edges, the outputs finite: the kernel's tests */
    st = d->kin(pp, s, &k);
    if (st != OK) {
        return st;
    }
    view->mg = 0;
    if (*(const int *)(const void *)((const char *)pp + d->off_margins)) {
        /* the friction angles alpha - delta and the shift by f_min (cc_cone_margins) */
        const cc_real (*mg)[3] = (const cc_real (*)[3])field_c(pp, d->off_mg);
        (void)cc_cone_apply_margins(d->ncontact, d->slide_index, mg, k.b, k.v[2]);
        for (i = 0; i < d->ncontact; ++i) { /* a least normal force at a contact that can slide: per direction */
            if (d->slide_index[i] >= 0 && mg[i][2] != L(0.0)) {
                view->mg = mg;
            }
        }
    }
    view->nc = d->nc;
    view->ncontact = d->ncontact;
    view->slide_index = d->slide_index;
    view->GcT = w;
    view->u1 = view->u2 = view->u3 = 0;
    view->b = (const cc_real (*)[3])k.b;
    view->slip = k.slip;
    view->check_path = d->check_path;
    view->gram = k.gram;
    view->ubar = k.ubar;
    if (d->check_path) { /* user-given path coordinates: Theorem 2 is checked with these parameters */
        view->u1 = u;
        view->u2 = u + d->nc;
        view->u3 = u + 2 * d->nc;
        st = robot_side(d, pp, s, u, u + d->nc, u + 2 * d->nc, u + 3 * d->nc);
        return st != OK ? st : cc_cone_check(view, (const cc_real (*)[3])k.v);
    }
    /* cc_cone_check's test without Theorem 2 (the scene's nc fits the library: its compile-time check) */
    return k.gram[0] > CC_CONE_TOL_SING * k.gram[1] ? OK : SINGULAR;
}

/* kin_at for the calls other than the bounds: s finite (NONFINITE) and on the path */
static int kin_at(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *w, cc_cone_kin *view)
{
    return isfinite(s) ? kin_core(d, pp, s, w, view) : NONFINITE;
}

/* A parameter set checked and prepared (cc_scene_prepare), or the status that refuses it */
static int begin(const cc_scene_desc *d, const void *p, cc_real s, void *pp, cc_real *w)
{
    return isfinite(s) ? prep_set(d, p, pp, w, 0) : NONFINITE;
}

/* The arguments of a bounds call checked (pp: p for cc_scene_bounds), *n = 0 */
static CC_SCENE_INLINE int bounds_args(const void *pp, int mode, cc_real s, cc_real sd,
                                       cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    if (!pp || !lohi || !n || (mode != CC_CONE_MODE_PAPER && mode != CC_CONE_MODE_CONSISTENT)) {
        return BAD_ARG;
    }
    *n = 0;
    if (!isfinite(s) || !isfinite(sd * sd)) {
        return NONFINITE; /* NaN, infinite, or so large that s_dot^2 overflows */
    }
    return OK;
}

/* The bounds at (s, sd) once the arguments are checked and pp is prepared: the
 * kinematics, then the cone (its intervals counted in cache, when given) or
 * margin_fmax's LP */
static CC_SCENE_INLINE int bounds_checked(const cc_scene_desc *d, const void *pp, int mode, cc_real s, cc_real sd,
                                          cc_bounds_cache *cache, cc_real *w,
                                          cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    cc_cone_kin view;
    const cc_real (*v)[3] = (const cc_real (*)[3])&w[3 * d->nc];
    int st = kin_core(d, pp, s, w, &view);
    if (st != OK) {
        return st;
    }
    if (*(const int *)(const void *)((const char *)pp + d->off_capped)) { /* margin_fmax: an LP */
        return cc_lp_bounds(&view, v, mode, sd, *field_c(pp, d->off_theta), field_c(pp, d->off_cap), lohi, n);
    }
    return cc_cone_bounds_cached(&view, v, mode, sd, *field_c(pp, d->off_theta), cache, lohi, n);
}

int cc_scene_bounds_prepared(const cc_scene_desc *d, const void *pp, int mode, cc_real s, cc_real sd,
                             cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    const int st = bounds_args(pp, mode, s, sd, lohi, n);
    return st != OK ? st : bounds_checked(d, pp, mode, s, sd, 0, w, lohi, n);
}

int cc_scene_bounds_cached(const cc_scene_desc *d, const void *pp, int mode, cc_real s, cc_real sd,
                           cc_bounds_cache *cache, cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    const int st = bounds_args(pp, mode, s, sd, lohi, n);
    return st != OK ? st : bounds_checked(d, pp, mode, s, sd, cache, w, lohi, n);
}

int cc_scene_bounds(const cc_scene_desc *d, const void *p, void *pp, int mode, cc_real s, cc_real sd,
                    cc_real *w, cc_real lohi[CC_CONE_MAX_INTERVALS][2], int *n)
{
    int st = bounds_args(p, mode, s, sd, lohi, n);
    st = st != OK ? st : prep_set(d, p, pp, w, 0);
    return st != OK ? st : bounds_checked(d, pp, mode, s, sd, 0, w, lohi, n);
}

int cc_scene_path(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *q, cc_real *dq,
                  cc_real *ddq, cc_real *w)
{
    cc_real rho = 0;
    int st = (!p || !q || !dq || !ddq) ? BAD_ARG : begin(d, p, s, pp, w);
    st = st != OK ? st : eval_path(d, pp, s, q, dq, ddq, w, &rho);
    return st != OK ? st : derivatives_trusted(rho);
}

int cc_scene_phase(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *u1, cc_real *u2,
                   cc_real *u3, cc_real *w)
{
    int st = (!p || !u1 || !u2 || !u3) ? BAD_ARG : begin(d, p, s, pp, w);
    return st != OK ? st : robot_side(d, pp, s, u1, u2, u3, w);
}

int cc_scene_phase_alt(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *u1, cc_real *u2,
                       cc_real *w)
{
    cc_cone_kin view;
    const cc_real *v = &w[3 * d->nc];
    int i, st = (!p || !u1 || !u2) ? BAD_ARG : begin(d, p, s, pp, w);
    if (st == OK) {
        st = kin_at(d, pp, s, w, &view);
    }
    for (i = 0; st == OK && i < d->nc; ++i) { /* object-side forms: G_c^T q_o', G_c^T q_o'' */
        const cc_real *g = &w[3 * i];
        u1[i] = g[0] * v[0] + g[1] * v[1] + g[2] * v[2];
        u2[i] = g[0] * v[3] + g[1] * v[4] + g[2] * v[5];
    }
    return st;
}

int cc_scene_contacts(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real (*pos)[2],
                      cc_real (*normal)[2], cc_real *w)
{
    int st = (!p || !pos || !normal) ? BAD_ARG : begin(d, p, s, pp, w);
    st = st != OK ? st : eval_path(d, pp, s, w, w + d->nq, w + 2 * d->nq, w + 3 * d->nq, 0);
    if (st != OK) {
        return st;
    }
    d->contacts(pp, w, pos, normal);
    return cc_cone_finite(&pos[0][0], 2 * d->ncontact) && cc_cone_finite(&normal[0][0], 2 * d->ncontact)
        ? OK : SINGULAR;
}

int cc_scene_slip(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real *slip, cc_real *w)
{
    cc_cone_kin view;
    int i, st = (!p || (!slip && d->nslide > 0)) ? BAD_ARG : begin(d, p, s, pp, w);
    if (st == OK) {
        st = kin_at(d, pp, s, w, &view);
    }
    for (i = 0; st == OK && i < d->nslide; ++i) {
        slip[i] = view.slip[i];
    }
    return st;
}

int cc_scene_cone(const cc_scene_desc *d, const void *p, void *pp, cc_real s, int direction, cc_real *F_A,
                  int cap, int *n_rows, int *n_eq_rows, cc_real *w)
{
    cc_cone_kin view;
    int st;
    if (!p || !F_A || !n_rows || !n_eq_rows || direction < -1 || direction > 1) {
        return BAD_ARG;
    }
    *n_rows = 0;
    *n_eq_rows = 0;
    st = begin(d, p, s, pp, w);
    if (st == OK) {
        st = kin_at(d, pp, s, w, &view);
    }
    return st != OK ? st : cc_cone_rows(&view, direction, F_A, cap, n_rows, n_eq_rows);
}

/* The robot's commands at a finite s, sd, sdd of a prepared set (q_r_ddot = q_r' s_ddot + q_r'' s_dot^2),
 * SINGULAR where the path's derivatives cannot be trusted (derivatives_trusted) */
static int controls_at(const cc_scene_desc *d, const void *pp, cc_real s, cc_real sd, cc_real sdd, cc_real *qr,
                       cc_real *dqr, cc_real *ddqr, cc_real *w)
{
    const cc_real *q = w, *dq = w + d->nq, *ddq = w + 2 * d->nq;
    cc_real rho = 0;
    int i, st = eval_path(d, pp, s, w, w + d->nq, w + 2 * d->nq, w + 3 * d->nq, &rho);
    for (i = 0; st == OK && i < d->nq - 3; ++i) {
        qr[i] = q[3 + i];
        dqr[i] = dq[3 + i] * sd;
        ddqr[i] = dq[3 + i] * sdd + ddq[3 + i] * sd * sd;
        st = isfinite(dqr[i]) && isfinite(ddqr[i]) ? OK : NONFINITE;
    }
    return st != OK ? st : derivatives_trusted(rho);
}

int cc_scene_controls(const cc_scene_desc *d, const void *p, void *pp, cc_real s, cc_real sd, cc_real sdd,
                      cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w)
{
    int st = (!p || !qr || !dqr || !ddqr) ? BAD_ARG : OK;
    if (st == OK && (!isfinite(sd) || !isfinite(sdd))) {
        st = NONFINITE;
    }
    st = st != OK ? st : begin(d, p, s, pp, w);
    return st != OK ? st : controls_at(d, pp, s, sd, sdd, qr, dqr, ddqr, w);
}

int cc_scene_controls_prepared(const cc_scene_desc *d, const void *pp, cc_real s, cc_real sd, cc_real sdd,
                               cc_real *qr, cc_real *dqr, cc_real *ddqr, cc_real *w)
{
    int st = (!pp || !qr || !dqr || !ddqr) ? BAD_ARG : OK;
    if (st == OK && (!isfinite(sd) || !isfinite(sdd) || !isfinite(s))) {
        st = NONFINITE;
    }
    return st != OK ? st : controls_at(d, pp, s, sd, sdd, qr, dqr, ddqr, w);
}

/* The cone library's view of the kinematics at a finite s of a prepared set, in w (kin_core):
 * for the robot's limits (cc_limits.c), whose coupled torque rows solve their own LP */
int cc_scene_kin_view(const cc_scene_desc *d, const void *pp, cc_real s, cc_real *w, cc_cone_kin *view)
{
    return !d || !pp || !w || !view ? BAD_ARG : kin_at(d, pp, s, w, view);
}
