/*
 * bench_plan.c - the planner's cost: cold plans of the paper's fig3 and fig4
 * (both modes) and warm-started replans (cc_replan) from states perturbed
 * along fig4's plans, on the host and on the Cortex-M4F under QEMU
 * (bench/bench_plan.py builds and runs it).
 *
 * Builds:
 *   -DBP_F32 (+ -DCC_SINGLE)  float scene and runtime, else double
 *   -DBP_PREPARED             the bounds of a prepared set (NAME_bounds_prepared)
 *                             instead of NAME_bounds
 *   -DBP_HOST                 host (glibc): prints the bounds calls; with
 *                             -DCC_PHASE_PROF also where they go (the
 *                             planner's profile hook, cc_phase_int.h)
 *   (target)                  picolibc + semihosting under qemu -icount:
 *                             SysTick around each call (scale calibrated on
 *                             a loop of known length, as embedded/qemu_test.c)
 *
 * Output, one record a line, reals as the hex of their IEEE double:
 *   C calib ticks 200000                       (targets)
 *   P case mode st calls ticks duration        a cold plan
 *   W case mode k ds dsd stc stw callsc callsw ticksc ticksw durc durw
 *                                              a perturbed state k: the cold
 *                                              plan (c) and the replan (w)
 *   F where top calls                          (profile) bounds calls
 *   END nbad
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cc_phase.h"

#ifdef BP_F32
#include "paper_pr_f32.h"
typedef float real;
#define SC(x) paper_pr_f32_##x
#define SCM(x) PAPER_PR_F32_##x
#else
#include "paper_pr.h"
typedef double real;
#define SC(x) paper_pr_##x
#define SCM(x) PAPER_PR_##x
#endif

#define BP_KNOTS 4096
#define BP_WORK 8192
#define BP_DT 1e-3
/* perturbed states per plan (the issue: 20 places along each plan) */
#ifndef BP_NPERT
#define BP_NPERT 20
#endif

static cc_knot traj0[BP_KNOTS], work0[BP_WORK];
#ifdef BP_REPLAN
static cc_knot traj[BP_KNOTS], work[BP_WORK];
#endif

typedef struct { const SC(params) *p; const SC(prepared) *pp; int mode; long *calls; } bp_ctx;

#ifdef CC_PHASE_PROF
/* the profile: bounds calls per (search, part) of the planner */
static int prof_in = 0, prof_top = 1;
static long prof[8][32];
int cc_phase_prof(int where)
{
    int old;
    if (where >= 16) { old = prof_top * 16; prof_top = where / 16; return old; }
    old = prof_in; prof_in = where; return old;
}
#endif

static int bp_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const bp_ctx *c = (const bp_ctx *)ctx;
    SC(interval) iv[SCM(MAX_INTERVALS)];
#ifdef BP_PREPARED
    /* the prepared set (what a controller calls: no parameter checks) */
    int i, st = SC(bounds_prepared)(c->pp, c->mode, (real)s, (real)sd, iv, n);
#else
    int i, st = SC(bounds)(c->p, c->mode, (real)s, (real)sd, iv, n);
#endif
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = (cc_real)iv[i].lo; lohi[i][1] = (cc_real)iv[i].hi; }
    ++*c->calls;
#ifdef CC_PHASE_PROF
    prof[prof_top & 7][prof_in & 31]++;
#endif
    return st;
}

static void px(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx%08lx", (unsigned long)(u >> 32), (unsigned long)(u & 0xffffffffu));
}

#ifndef BP_HOST
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static volatile uint32_t systick_wraps;
void arm_systick_isr(void);
void arm_systick_isr(void) { ++systick_wraps; }

static uint64_t ticks(void)
{
    uint32_t w1, v, w2;
    do { w1 = systick_wraps; v = SYST_CVR; w2 = systick_wraps; } while (w1 != w2);
    return (uint64_t)w1 * 0x1000000u + (0xFFFFFFu - v);
}

static void ticks_start(void)
{
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 7u;
    while (SYST_CVR == 0u) { }
}

__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}
#else
static uint64_t ticks(void) { return 0; }
#endif

typedef struct {
    SC(params) p;
    SC(prepared) pp;
    real start[2], goal[2], smin, smax;
    cc_config cfg;
} bp_case;

static int case_init(int icase, bp_case *k)
{
    if (SC(case)(icase, &k->p, k->start, k->goal) != 0 || SC(range)(&k->p, &k->smin, &k->smax) != 0 ||
        SC(prepare)(&k->p, &k->pp) != 0)
        return 1;
    return cc_config_default(&k->cfg, (cc_real)k->smin, (cc_real)k->smax, (cc_real)BP_DT) != CC_OK;
}

/* one cold plan from (s, sd): status, bounds calls, ticks */
static int cold(const bp_case *k, int mode, cc_real s, cc_real sd, cc_knot *tr, cc_knot *wk, cc_result *res,
                long *calls, uint64_t *tk)
{
    bp_ctx ctx;
    uint64_t t0;
    int st;
    ctx.p = &k->p; ctx.pp = &k->pp; ctx.mode = mode; ctx.calls = calls; *calls = 0;
    t0 = ticks();
    st = cc_plan(&k->cfg, bp_bounds, &ctx, s, sd, (cc_real)k->goal[0], (cc_real)k->goal[1], tr, BP_KNOTS, wk,
                 BP_WORK, res);
    *tk = ticks() - t0;
    return st;
}

#ifdef BP_REPLAN
/* the perturbed states along the plan traj0 (n knots): BP_NPERT places at
 * equal times, s by +-2 % of the range and s_dot by +-5 % (the signs
 * alternate in the four combinations) */
static void perturbed(const bp_case *k, const cc_knot *tr, int n, int j, cc_real *s, cc_real *sd)
{
    cc_knot q;
    cc_real T = tr[n - 1].t, range = (cc_real)(k->smax - k->smin);
    static const signed char sg[4][2] = { { 1, 1 }, { -1, -1 }, { 1, -1 }, { -1, 1 } };
    (void)cc_eval(tr, n, T * ((cc_real)j + CC_R(0.5)) / (cc_real)BP_NPERT, &q);
    *s = q.s + CC_R(0.02) * range * (cc_real)sg[j % 4][0];
    *sd = q.sd * (CC_R(1.0) + CC_R(0.05) * (cc_real)sg[j % 4][1]);
}

static int replans(const bp_case *k, int icase, int mode, const cc_result *r0, int n0)
{
    int j, bad = 0;
    for (j = 0; j < BP_NPERT; ++j) {
        cc_real s, sd;
        cc_result rc, rw;
        long cc = 0, cw = 0;
        uint64_t tc, tw, t0;
        bp_ctx ctx;
        int stc, stw;
        perturbed(k, traj0, n0, j, &s, &sd);
        stc = cold(k, mode, s, sd, traj, work, &rc, &cc, &tc);
        ctx.p = &k->p; ctx.pp = &k->pp; ctx.mode = mode; ctx.calls = &cw;
        t0 = ticks();
        stw = cc_replan(&k->cfg, bp_bounds, &ctx, traj0, n0, r0, s, sd, (cc_real)k->goal[0], (cc_real)k->goal[1],
                        traj, BP_KNOTS, work, BP_WORK, &rw);
        tw = ticks() - t0;
        printf("W %d %d %d", icase, mode, j); px((double)s); px((double)sd);
        printf(" %d %d %ld %ld", stc, stw, cc, cw); px((double)tc); px((double)tw);
        px((double)rc.duration); px((double)rw.duration); printf("\n");
        if (stc != stw) ++bad;
    }
    return bad;
}
#endif

int main(void)
{
    int bad = 0, c, m;
#ifndef BP_HOST
    uint64_t t0, t1, t2;
    ticks_start();
    t0 = ticks(); known_loop(1000u); t1 = ticks(); known_loop(101000u); t2 = ticks();
    printf("C calib"); px((double)((t2 - t1) - (t1 - t0))); printf(" 200000\n");
#endif
    for (c = 0; c < 2; ++c)
        for (m = 0; m < 2; ++m) {
            bp_case k;
            cc_result r;
            long calls = 0;
            uint64_t tk = 0;
            int st;
            if (case_init(c, &k)) { printf("X case %d\n", c); return 1; }
#ifdef CC_PHASE_PROF
            memset(prof, 0, sizeof prof);   /* this cold plan's calls only (not the replans before) */
#endif
            st = cold(&k, m, (cc_real)k.start[0], (cc_real)k.start[1], traj0, work0, &r, &calls, &tk);
            printf("P %d %d %d %ld", c, m, st, calls); px((double)tk); px((double)r.duration);
            printf(" %d %d\n", r.n_knots, r.n_switch);
#ifdef CC_PHASE_PROF
            {
                int a, b;
                for (a = 0; a < 8; ++a)
                    for (b = 0; b < 32; ++b)
                        if (prof[a][b]) { printf("F %d %d %ld\n", b, a, prof[a][b]); prof[a][b] = 0; }
            }
#endif
#ifdef BP_REPLAN
            if (c == 1 && st == CC_OK) bad += replans(&k, c, m, &r, r.n_knots);
#endif
        }
    printf("END %d\n", bad);
    return bad;
}
