/*
 * profile_test.c - the test program of the firmware profiles
 * (docs/embedded.md, "Firmware profiles"), float scene + float runtime.
 *
 * One source, three builds (embedded/embedded.mk, target `profiles`):
 *   (no profile)         the full runtime
 *   -DCC_PROFILE_TRACK   a tracking firmware: bounds, cc_track, cc_eval,
 *                        cc_resample; no planner (cc_plan does not link)
 *   -DCC_PROFILE_PLAN    a planning firmware: the above and cc_plan
 * Each prints the same records (every real as the 16 hex digits of its IEEE
 * double, a float widened exactly), so tests/test_embedded.py compares the
 * profiles with the full build line by line:
 *
 *   P mode k st n s sd lo0 hi0 ..   fig3's bounds (prepared) at fixed points
 *   E k st t s sd sdd               cc_eval on the test plan
 *   M st n k t s sd sdd qr.. dqr.. ddqr..   cc_resample (every 40th sample)
 *   T k st flags tau rate s sd sdd bounds_status qr..   cc_track_tick (every 25th)
 *   R case st n_knots n_switch duration last_s last_sd   cc_plan (plan and full)
 *   S name bytes                    painted stack of one call (targets only)
 *   END nbad
 *
 * The test plan is not planned (a tracking firmware has no planner): a
 * half-cosine rise of s from case 0's start to its goal in TEST_T seconds,
 * its knots written from the closed form every millisecond.  The tracker
 * follows a measured s that lags the plan and carries a fixed ripple.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "cc_phase.h"
#include "cc_track.h"
#include "cc_trig.h"
#include "paper_pr_f32.h"

#define SC(x) paper_pr_f32_##x
#define SCM(x) PAPER_PR_F32_##x

#define TEST_T 2.0f        /* the test plan's duration (s)       */
#define TEST_N 2001        /* its knots: every millisecond        */
#define RS_PERIOD 2e-3f    /* cc_resample's period                */
#define RS_CAP 1100
#define NTICK 2000         /* cc_track ticks (1 kHz)              */
#define PL_KNOTS 4096
#define PL_WORK 8192

/* static: the buffers are not part of any function's stack */
static cc_knot plan[TEST_N], samples[RS_CAP];
static float rqr[RS_CAP * SCM(NQ_R)], rdqr[RS_CAP * SCM(NQ_R)], rddqr[RS_CAP * SCM(NQ_R)];
#if !CC_NO_PLANNER
static cc_knot traj[PL_KNOTS], work[PL_WORK];
#endif

static void px(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx%08lx", (unsigned long)(u >> 32), (unsigned long)(u & 0xffffffffu));
}

#ifndef EMB_HOST
/* ---- stack (painting, as in qemu_test.c; no SysTick runs, so no exception frame lands on it) */
#define PAINT_BYTES 8192u
#define PAINT_WORD 0xC5C5C5C5u
static uint32_t *paint_low;

__attribute__((noinline)) static void paint(uint32_t sp)
{
    uint32_t *p = (uint32_t *)(uintptr_t)((sp - PAINT_BYTES) & ~3u);
    uint32_t *here;
    __asm__ volatile("mov %0, sp" : "=r"(here));
    paint_low = p;
    while (p < here - 8) *p++ = PAINT_WORD;
}

static uint32_t stack_used(uint32_t sp)
{
    uint32_t *p = paint_low;
    while (*p == PAINT_WORD) ++p;
    return sp - (uint32_t)(uintptr_t)p;
}

static uint32_t get_sp(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}
#define PAINT_BEGIN { uint32_t sp_ = get_sp(); paint(sp_);
#define PAINT_END(name) printf("S %s %lu\n", name, (unsigned long)stack_used(sp_)); }
#else
#define PAINT_BEGIN {
#define PAINT_END(name) }
#endif

/* the test plan: s = s0 + (s1 - s0) (1 - cos(pi t / T)) / 2 (cc_sinf, cc_cosf in every
 * profile, so that every profile is given the same plan and measurements) */
static void test_plan(float s0, float s1)
{
    const float w = 3.14159265f / TEST_T, a = 0.5f * (s1 - s0);
    int k;
    for (k = 0; k < TEST_N; ++k) {
        const float t = (float)k * 1e-3f;
        plan[k].t = t;
        plan[k].s = s0 + a * (1.0f - cc_cosf(w * t));
        plan[k].sd = a * w * cc_sinf(w * t);
        plan[k].sdd = a * w * w * cc_cosf(w * t);
    }
    plan[TEST_N - 1].s = s1;
    plan[TEST_N - 1].sd = 0.0f;
}

static int run_points(const SC(prepared) *pp, float smin, float smax)
{
    static const float SD[] = {0.0f, 0.25f, 1.0f, 2.5f, -0.5f};
    SC(interval) iv[SCM(MAX_INTERVALS)];
    int k, j, i, n, st, m, bad = 0;
    for (m = 0; m < 2; ++m)
        for (k = 0; k < 8; ++k)
            for (j = 0; j < 5; ++j) {
                const float s = smin + (smax - smin) * ((float)k + 0.5f) / 8.0f;
                n = 0;
                st = SC(bounds_prepared)(pp, m, s, SD[j], iv, &n);
                if (st < 0 || st > 12 || n < 0 || n > SCM(MAX_INTERVALS)) ++bad;
                printf("P %d %d %d %d", m, k * 5 + j, st, n);
                px((double)s); px((double)SD[j]);
                for (i = 0; i < n; ++i) { px((double)iv[i].lo); px((double)iv[i].hi); }
                printf("\n");
            }
    return bad;
}

static int run_eval(void)
{
    int k, st, bad = 0;
    cc_knot o;
    for (k = 0; k <= 16; ++k) {
        const float t = TEST_T * (float)k / 16.0f + (k % 2 ? 3.3e-4f : 0.0f);
        memset(&o, 0, sizeof o);
        st = cc_eval(plan, TEST_N, t, &o);
        bad += st != CC_OK && st != CC_DOMAIN;
        printf("E %d %d", k, st);
        px((double)o.t); px((double)o.s); px((double)o.sd); px((double)o.sdd);
        printf("\n");
    }
    return bad;
}

static int run_resample(const SC(cc_ctx) *cctx)
{
    int st, n = 0, k, j;
    PAINT_BEGIN
    st = cc_resample(plan, TEST_N, RS_PERIOD, SC(cc_controls), cctx, SCM(NQ_R), samples, rqr, rdqr, rddqr,
                     RS_CAP, &n);
    PAINT_END("resample")
    for (k = 0; st == CC_OK && k < n; k += (k + 40 < n || k == n - 1) ? 40 : n - 1 - k) {
        printf("M %d %d %d", st, n, k);
        px((double)samples[k].t); px((double)samples[k].s); px((double)samples[k].sd); px((double)samples[k].sdd);
        for (j = 0; j < SCM(NQ_R); ++j) {
            px((double)rqr[k * SCM(NQ_R) + j]); px((double)rdqr[k * SCM(NQ_R) + j]);
            px((double)rddqr[k * SCM(NQ_R) + j]);
        }
        printf("\n");
        if (k == n - 1) break;
    }
    if (st != CC_OK) printf("M %d %d\n", st, n);
    return st != CC_OK;
}

/* one tick printed */
static void print_tick(int k, int st, const cc_track_out *o)
{
    int j;
    printf("T %d %d %d", k, st, o->flags);
    px((double)o->tau); px((double)o->rate); px((double)o->s); px((double)o->sd); px((double)o->sdd);
    printf(" %d", o->bounds_status);
    for (j = 0; j < SCM(NQ_R); ++j) { px((double)o->qr[j]); px((double)o->dqr[j]); px((double)o->ddqr[j]); }
    printf("\n");
}

static int run_track(const SC(cc_pctx) *bctx, const SC(cc_ctx) *cctx)
{
    cc_track_config cfg;
    cc_track_state ts;
    cc_track_meas m;
    cc_track_out o;
    cc_knot at;
    int k, st, bad = 0;
    st = cc_track_config_default(&cfg, 1e-3f);
    if (st == CC_OK)
        st = cc_track_init(&ts, &cfg, plan, TEST_N, SC(cc_bounds_prepared), bctx, SC(cc_controls), cctx,
                           SCM(NQ_R));
    printf("T init %d\n", st);
    if (st != CC_OK) return 1;
    for (k = 1; k <= NTICK; ++k) {
        const float now = (float)k * 1e-3f, tm = now - 2e-3f;
        /* measured: the plan 2 ms late (and a fixed ripple), stamped 2 ms ago */
        (void)cc_eval(plan, TEST_N, tm > 0.0f ? tm : 0.0f, &at);
        m.s = at.s + 2e-4f * cc_sinf(0.37f * (float)k);
        m.sd = 0.0f;
        m.t = tm > 0.0f ? tm : 0.0f;
        m.has_sd = 0;
        if (k == 1000) {
            PAINT_BEGIN
            st = cc_track_tick(&ts, &m, now, &o);
            PAINT_END("track_tick")
        } else {
            st = cc_track_tick(&ts, &m, now, &o);
        }
        bad += st != CC_OK;
        if (k % 25 == 0 || st != CC_OK) print_tick(k, st, &o);
    }
    return bad;
}

#if !CC_NO_PLANNER && !defined(PT_NO_REPLAN)
/* cc_replan from a measured state off the plan in traj (res): a third of the way along it, s_dot
 * 3 % slower; the new plan replaces the old one in traj (replanning in place) */
static int run_replan(const cc_config *cfg, const SC(cc_pctx) *bctx, const cc_result *res, const float *goal)
{
    const int k = res->n_knots / 3;
    const float s0 = traj[k].s, sd0 = 0.97f * traj[k].sd;
    cc_result wres;
    int st;
    memset(&wres, 0, sizeof wres);
    PAINT_BEGIN
    st = cc_replan(cfg, SC(cc_bounds_prepared), bctx, traj, res->n_knots, res, s0, sd0, goal[0], goal[1], traj,
                   PL_KNOTS, work, PL_WORK, &wres);
    PAINT_END("replan_1")
    printf("W 1 %d %d %d", st, st == CC_OK ? wres.n_knots : 0, wres.n_switch);
    px((double)wres.duration); px((double)s0); px((double)sd0);
    printf("\n");
    return st != CC_OK || wres.duration <= 0.0f;
}
#endif

#if !CC_NO_PLANNER
static int run_plan(const SC(cc_pctx) *bctx, int icase, float smin, float smax)
{
    SC(params) p;
    float start[2], goal[2];
    cc_config cfg;
    cc_result res;
    int st;
    double ls = 0.0, lsd = 0.0;
    (void)SC(case)(icase, &p, start, goal);
    memset(&res, 0, sizeof res);
    st = cc_config_default(&cfg, smin, smax, 1e-3f);
    PAINT_BEGIN
    if (st == CC_OK)
        st = cc_plan(&cfg, SC(cc_bounds_prepared), bctx, start[0], start[1], goal[0], goal[1], traj, PL_KNOTS,
                     work, PL_WORK, &res);
    PAINT_END(icase ? "plan_1" : "plan_0")
    if (st == CC_OK) {
        ls = (double)traj[res.n_knots - 1].s;
        lsd = (double)traj[res.n_knots - 1].sd;
    }
    printf("R %d %d %d %d", icase, st, st == CC_OK ? res.n_knots : 0, res.n_switch);
    px((double)res.duration); px(ls); px(lsd);
    printf("\n");
    if (st != CC_OK || ls != (double)goal[0] || lsd != (double)goal[1]) return 1;
#ifdef PT_NO_REPLAN
    return 0;
#else
    return icase ? run_replan(&cfg, bctx, &res, goal) : 0;
#endif
}
#endif

int main(void)
{
    SC(params) p, p1;
    SC(prepared) pp, pp1;
    SC(cc_pctx) bctx, bctx1;
    SC(cc_ctx) cctx;
    float start[2], goal[2], smin, smax;
    int bad = 0;
    if (SC(case)(0, &p, start, goal) != 0 || SC(range)(&p, &smin, &smax) != 0 || SC(prepare)(&p, &pp) != 0) {
        printf("END 1\n");
        return 1;
    }
#if defined(CC_PROFILE_TRACK)
    printf("I profile track\n");
#elif defined(CC_PROFILE_PLAN)
    printf("I profile plan\n");
#else
    printf("I profile full\n");
#endif
    bctx.pp = &pp; bctx.mode = SCM(MODE_PAPER);
    cctx.p = &p; cctx.mode = SCM(MODE_PAPER);
    bad += run_points(&pp, smin, smax);
    {
        SC(interval) iv[SCM(MAX_INTERVALS)];
        int n;
        PAINT_BEGIN
        (void)SC(bounds_prepared)(&pp, 0, start[0], 0.0f, iv, &n);
        (void)SC(bounds_prepared)(&pp, 1, 1.2f, 1.0f, iv, &n);
        PAINT_END("bounds")
    }
    test_plan(start[0], goal[0]);
    bad += run_eval();
    bad += run_resample(&cctx);
    bad += run_track(&bctx, &cctx);
    (void)p1; (void)pp1; (void)bctx1;
#if !CC_NO_PLANNER
    bad += run_plan(&bctx, 0, smin, smax);
    if (SC(case)(1, &p1, start, goal) == 0 && SC(range)(&p1, &smin, &smax) == 0 && SC(prepare)(&p1, &pp1) == 0) {
        bctx1.pp = &pp1; bctx1.mode = SCM(MODE_PAPER);
        bad += run_plan(&bctx1, 1, smin, smax);
    } else {
        ++bad;
    }
#endif
    printf("END %d\n", bad);
    return bad;
}
