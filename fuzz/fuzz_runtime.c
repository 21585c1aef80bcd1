/*
 * libFuzzer harness for the phase-plane integrator (runtime/cc_phase.c).
 *
 * Two callbacks: the paper scene's generated bounds (with fuzzed parameters), and
 * an adversarial callback that returns malformed data (too many intervals, lo > hi,
 * NaN bounds, unknown status codes) chosen by the input. Properties (abort on
 * violation; ASan and UBSan catch the rest):
 * - every call returns a known status (0..CC_BUDGET, the last code);
 * - cc_plan with OK: knots finite, times non-decreasing, the last knot at the goal,
 *   a finite duration; cc_resample / cc_eval with OK: finite outputs;
 * - the adversarial callback's malformed data is refused (never OK built on it);
 * - a non-finite value anywhere in the inputs gives CC_NONFINITE (or CC_BAD_ARG
 *   where a size or another argument is also wrong), never OK (issue 21): a
 *   config field, a start or goal, dt, the period, and a knot of the arrays
 *   given to cc_resample (every knot is checked) and cc_eval (which checks the
 *   knots it reads: its OK is then bitwise the answer of the clean array, and
 *   a bad first or last knot is always NONFINITE); a knot array whose times
 *   decrease somewhere gives cc_resample CC_BAD_ARG.
 *
 * Two builds (Makefile): double (the paper scene and the double runtime) and,
 * with -DFUZZ_F32, float (generated/paper_pr_f32 and the runtime with
 * -DCC_SINGLE).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cc_phase.h"
#ifdef FUZZ_F32
#include "paper_pr_f32.h"
#define paper_pr_params paper_pr_f32_params
#define paper_pr_interval paper_pr_f32_interval
#define paper_pr_bounds paper_pr_f32_bounds
#define paper_pr_controls paper_pr_f32_controls
#define paper_pr_case paper_pr_f32_case
#define paper_pr_range paper_pr_f32_range
/* the sizes (PAPER_PR_MAX_INTERVALS, PAPER_PR_NQ_R) come with paper_pr_f32.h: it includes paper_pr.h */
typedef float real;
#else
#include "paper_pr.h"
typedef double real;
#endif

#define CAP 3000
#define CHECK(c) do { if (!(c)) { fprintf(stderr, "property failed at %s:%d: %s\n", __FILE__, __LINE__, #c); \
    abort(); } } while (0)

typedef struct {
    const uint8_t *d;
    size_t n, i;
} stream;

static int byte(stream *st)
{
    return st->i < st->n ? st->d[st->i++] : 0;
}

static double value(stream *st, double lo, double hi)
{
    int sel = byte(st), k;
    uint8_t raw[8];
    double v;
    for (k = 0; k < 8; ++k) {
        raw[k] = (uint8_t)byte(st);
    }
    memcpy(&v, raw, sizeof v);
    switch (sel % 12) {
    case 0: return NAN;
    case 1: return INFINITY;
    case 2: return -INFINITY;
    case 3: return 0.0;
    case 4: return 1e-300;
    case 5: return -1e300;
    case 6: return lo;
    case 7: return hi;
    case 8: return v;
    default: return lo + (hi - lo) * (double)raw[0] / 255.0;
    }
}

/* value() in the scene's precision */
static real rv(stream *st, double lo, double hi)
{
    return (real)value(st, lo, hi);
}

typedef struct {
    const paper_pr_params *p;
    int mode;
} paper_ctx;

static int paper_cb(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const paper_ctx *c = (const paper_ctx *)ctx;
    paper_pr_interval iv[PAPER_PR_MAX_INTERVALS];
    int i, st = paper_pr_bounds(c->p, c->mode, s, sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) {
        lohi[i][0] = iv[i].lo;
        lohi[i][1] = iv[i].hi;
    }
    return st;
}

static int paper_controls(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r, cc_real *qr, cc_real *dqr,
                          cc_real *ddqr)
{
    const paper_ctx *c = (const paper_ctx *)ctx;
    if (nq_r != PAPER_PR_NQ_R) {
        return CC_BAD_ARG;
    }
    return paper_pr_controls(c->p, s, sd, sdd, qr, dqr, ddqr);
}

/* adversarial: behaves like [-1, 1] except on one "bad call" where it returns junk */
typedef struct {
    int bad_call, kind;
    int *calls;
} evil_ctx;

static int evil_cb(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const evil_ctx *c = (const evil_ctx *)ctx;
    int call = (*c->calls)++;
    (void)s;
    (void)sd;
    lohi[0][0] = -1.0;
    lohi[0][1] = 1.0;
    *n = 1;
    if (call != c->bad_call) {
        return 0;
    }
    switch (c->kind % 6) {
    case 0: *n = 7; return 0;               /* too many intervals */
    case 1: lohi[0][0] = 2.0; return 0;     /* lo > hi */
    case 2: lohi[0][1] = NAN; return 0;     /* NaN bound */
    case 3: return 42;                      /* unknown status */
    case 4: *n = -1; return 0;              /* negative count */
    default: *n = 0; return 0;              /* OK with an empty set */
    }
}

static int known(int st)
{
    return st >= 0 && st <= CC_BUDGET;
}

static cc_knot traj[CAP], work[2 * CAP], samples[CAP];
static cc_real qr[CAP * PAPER_PR_NQ_R], dqr[CAP * PAPER_PR_NQ_R], ddqr[CAP * PAPER_PR_NQ_R];

static cc_knot bad[CAP];

/* The knot arrays as inputs: traj[0..n-1] (a plan) with one field of one knot
 * made non-finite, or two knots' times exchanged */
static void knot_arrays(stream *st, int n, cc_real duration, const paper_ctx *pc)
{
    cc_knot k0, k1;
    int j = byte(st) % n, f = byte(st) % 4, ns = 0, s0, s1, status = 0;
    cc_real t = (cc_real)value(st, 0.0, (double)duration), period = (cc_real)value(st, 1e-3, 0.1);
    cc_real v = byte(st) % 2 ? (cc_real)NAN : (byte(st) % 2 ? (cc_real)INFINITY : -(cc_real)INFINITY);
    memcpy(bad, traj, sizeof(cc_knot) * (size_t)n);
    ((cc_real *)(void *)&bad[j])[f] = v;   /* cc_knot: four cc_real, t, s, sd, sdd */
    s0 = cc_eval(traj, n, t, &k0);
    s1 = cc_eval(bad, n, t, &k1);
    CHECK(known(s1));
    CHECK(s1 != CC_OK || (s0 == CC_OK && memcmp(&k0, &k1, sizeof k0) == 0));
    if (j == 0 || j == n - 1) {
        CHECK(s1 == CC_NONFINITE || (s1 == CC_DOMAIN && s0 == CC_DOMAIN) || !isfinite(t));
    }
    status = cc_resample(bad, n, period, paper_controls, pc, PAPER_PR_NQ_R, samples, qr, dqr, ddqr, CAP, &ns);
    CHECK(status == CC_NONFINITE || status == CC_BAD_ARG);
    if (n >= 2) { /* two distinct times exchanged: the times decrease somewhere */
        int a = byte(st) % n, b = byte(st) % n;
        memcpy(bad, traj, sizeof(cc_knot) * (size_t)n);
        bad[a].t = traj[b].t;
        bad[b].t = traj[a].t;
        status = cc_resample(bad, n, period, paper_controls, pc, PAPER_PR_NQ_R, samples, qr, dqr, ddqr, CAP, &ns);
        CHECK(traj[a].t == traj[b].t || status == CC_BAD_ARG || (!isfinite(period) && status == CC_NONFINITE) ||
              (!(period > 0) && status == CC_BAD_ARG));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    stream st = { data, size, 0 };
    paper_pr_params p;
    paper_ctx pc;
    cc_config cfg;
    cc_result res;
    real start[2], goal[2], s0 = 0, s1 = 1, dt;
    int status, i, n = 0, which = byte(&st) % 3, bad_cfg = 0;

    (void)paper_pr_case(byte(&st) % 2, &p, start, goal);
    if (byte(&st) % 4 == 0) { /* perturb one parameter */
        real *f = (real *)(void *)&p;
        f[byte(&st) % (int)(sizeof p / sizeof(real))] *= rv(&st, -2.0, 3.0);
    }
    (void)paper_pr_range(&p, &s0, &s1);
    dt = rv(&st, 2e-3, 0.05);
    status = cc_config_default(&cfg, s0, s1, dt);
    CHECK(known(status));
    CHECK(isfinite(dt) || status == CC_NONFINITE);
    if (status != CC_OK) {
        return 0;
    }
    cfg.max_switch_search = 200;
    if (byte(&st) % 8 == 0) { /* one real field of the configuration non-finite */
        cc_real *cf[10];
        cf[0] = &cfg.s_min; cf[1] = &cfg.s_max; cf[2] = &cfg.dt; cf[3] = &cfg.sdd_fixed; cf[4] = &cfg.mvc_ds;
        cf[5] = &cfg.sd_cap; cf[6] = &cfg.rest_eps; cf[7] = &cfg.retreat_tol; cf[8] = &cfg.sdd_margin;
        cf[9] = &cfg.sdd_margin_frac;
        *cf[byte(&st) % 10] = byte(&st) % 2 ? (cc_real)NAN : (byte(&st) % 2 ? (cc_real)INFINITY : -(cc_real)INFINITY);
        bad_cfg = 1;
    }
    pc.p = &p;
    pc.mode = byte(&st) % 2;

    if (which == 2) { /* adversarial callback on a single curve */
        int calls = 0;
        evil_ctx ec;
        ec.bad_call = byte(&st) % 20;
        ec.kind = byte(&st);
        ec.calls = &calls;
        status = cc_integrate(&cfg, evil_cb, &ec, byte(&st) % 2 ? 1 : -1, CC_POLICY_MAX, (cc_real)0.0,
                              (cc_real)(0.5 * (s0 + s1)), (cc_real)0.1, (cc_real)(100.0 * dt), 1, traj, CAP, &n, &res);
        CHECK(known(status));
        CHECK(!bad_cfg || status == CC_NONFINITE);
        if (calls > ec.bad_call && ec.kind % 6 != 5) {
            CHECK(status != CC_OK); /* the junk must have been refused */
        }
        return 0;
    }
    if (which == 1) {
        /* either direction, starts moving either way, goals moving (towards
         * the goal: accepted; away from it: BAD_ARG) */
        start[0] = rv(&st, s0, s1);
        start[1] = rv(&st, -3.0, 3.0);
        goal[0] = rv(&st, s0, s1);
        goal[1] = rv(&st, -3.0, 3.0);
    }
    status = cc_plan(&cfg, paper_cb, &pc, start[0], start[1], goal[0], goal[1], traj, CAP, work, 2 * CAP, &res);
    CHECK(known(status));
    CHECK(res.status == status);
    CHECK(!bad_cfg || status == CC_NONFINITE);
    CHECK((isfinite(start[0]) && isfinite(start[1]) && isfinite(goal[0]) && isfinite(goal[1])) ||
          status == CC_NONFINITE || status == CC_BAD_ARG);
    if (status != CC_OK) {
        return 0;
    }
    CHECK(res.n_knots >= 1 && res.n_knots <= CAP);
    CHECK(isfinite(res.duration) && res.duration >= 0.0);
    for (i = 0; i < res.n_knots; ++i) {
        CHECK(isfinite(traj[i].t) && isfinite(traj[i].s) && isfinite(traj[i].sd) && isfinite(traj[i].sdd));
        if (i > 0) {
            CHECK(traj[i].t >= traj[i - 1].t);
        }
    }
    CHECK(fabs(traj[res.n_knots - 1].s - goal[0]) <= 1e-6 * (1.0 + fabs(goal[0])));
    {
        cc_knot k;
        cc_real t = (cc_real)value(&st, 0.0, (double)res.duration);
        status = cc_eval(traj, res.n_knots, t, &k);
        CHECK(known(status));
        if (status == CC_OK) {
            CHECK(isfinite(k.s) && isfinite(k.sd) && isfinite(k.sdd));
        }
    }
    {
        int ns = 0;
        cc_real period = (cc_real)value(&st, 1e-3, 0.1);
        status = cc_resample(traj, res.n_knots, period, paper_controls, &pc, PAPER_PR_NQ_R,
                             samples, qr, dqr, ddqr, CAP, &ns);
        CHECK(known(status));
        if (status == CC_OK) {
            CHECK(ns >= 1 && ns <= CAP);
            for (i = 0; i < ns * PAPER_PR_NQ_R; ++i) {
                CHECK(isfinite(qr[i]) && isfinite(dqr[i]) && isfinite(ddqr[i]));
            }
        }
        CHECK(isfinite(period) || status == CC_NONFINITE);
    }
    knot_arrays(&st, res.n_knots, res.duration, &pc);
    return 0;
}
