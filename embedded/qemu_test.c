/*
 * qemu_test.c - the embedded test program for the paper's scene (paper_pr),
 * for the Cortex-M (SysTick, Thumb-2) and RISC-V (minstret) targets.
 *
 * One source, several builds (embedded/embedded.mk):
 *   -DEMB_F32            float build: generated/paper_pr_f32 (+ runtime with
 *                        -DCC_SINGLE when the runtime has it)
 *   (default)            double build: generated/paper_pr + double runtime
 *   -DEMB_HOST           host build (gcc, glibc); otherwise a target build
 *                        (picolibc + semihosting, run under qemu-system-arm
 *                        or qemu-system-riscv32)
 *
 * It prints, one record per line, with every real number as the 16 hex
 * digits of its IEEE double bit pattern (a float is widened exactly), so that
 * tests/test_embedded.py can compare with the host's double run bit for bit
 * or with a tolerance:
 *
 *   I key value                        information (precision, target, ...)
 *   P case mode k st n s sd lo0 hi0 .. bounds at a fixed phase point
 *   R case mode st phase cb n_knots n_switch ncalls over duration fail_s fail_sd
 *     last_s last_sd {kind t s sd}*    cc_plan of one of the paper's cases
 *   C name ticks [n ...]               cost figures (targets only: SysTick
 *                                      or minstret under qemu -icount)
 *   S name bytes                       measured stack (painted) per call
 *   END nbad                           nbad = failed self-checks (exit status)
 *
 * Host only: `host_test EPS [PLANS]` multiplies every bound by (1 + EPS) (a
 * relative perturbation, for the tolerance derivation) and runs the plans of
 * the bit mask PLANS (default EMB_PLANS), `host_test bench N` calls the
 * bounds N times (for callgrind).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cc_phase.h"

#ifdef EMB_F32
#include "paper_pr_f32.h"
typedef float real;
#define SC(x) paper_pr_f32_##x
#define SCM(x) PAPER_PR_F32_##x
#define EMB_PREC "f32"
#else
#include "paper_pr.h"
typedef double real;
#define SC(x) paper_pr_##x
#define SCM(x) PAPER_PR_##x
#define EMB_PREC "f64"
#endif

/* runtime without the cc_real typedef (before CC_SINGLE): double callbacks */
#ifndef CC_R
typedef double cc_real;
#endif

#ifndef EMB_TARGET
#define EMB_TARGET "host"
#endif

#define EMB_KNOTS 4096   /* trajectory knots (dt = 1 ms)   */
#define EMB_WORK  8192   /* scratch knots                  */
#define EMB_DT    1e-3

/* which plans run: bit 2 case + mode (case 0 fig3, 1 fig4; mode 0 paper,
 * 1 consistent).  fig4 "consistent" tries 39 backward starts (about 1.5e5
 * bounds calls, 6.6e8 instructions in float on a Cortex-M4F). */
#ifndef EMB_PLANS
#define EMB_PLANS 15
#endif

/* static: the buffers are not part of any function's stack */
static cc_knot traj[EMB_KNOTS], work[EMB_WORK];

/* ---- the 5-line adaptor (plus a call counter and, on the host, a bound
 * perturbation) ---------------------------------------------------------- */
typedef struct { const SC(params) *p; int mode; long *calls; double eps; } emb_ctx;

/* a plan that needs more bounds calls than this is cut short (the adaptor
 * returns BAD_ARG) and reported as over budget: keeps a QEMU run bounded
 * whatever the integrator does */
#ifndef EMB_CALL_BUDGET
#define EMB_CALL_BUDGET 0   /* 0: no budget */
#endif

static int emb_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const emb_ctx *c = (const emb_ctx *)ctx;
    SC(interval) iv[SCM(MAX_INTERVALS)]; int i, st;
    if (EMB_CALL_BUDGET > 0 && c->calls && *c->calls >= (long)EMB_CALL_BUDGET) { *n = 0; return CC_BAD_ARG; }
    st = SC(bounds)(c->p, c->mode, (real)s, (real)sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = (cc_real)iv[i].lo; lohi[i][1] = (cc_real)iv[i].hi; }
    if (c->calls) ++*c->calls;
#ifdef EMB_HOST
    if (c->eps != 0.0)
        for (i = 0; st == 0 && i < *n; ++i) {
            lohi[i][0] = (cc_real)((double)lohi[i][0] * (1.0 + c->eps));
            lohi[i][1] = (cc_real)((double)lohi[i][1] * (1.0 + c->eps));
        }
#endif
    return st;
}

/* ---- output ------------------------------------------------------------ */
static void px(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx%08lx", (unsigned long)(u >> 32), (unsigned long)(u & 0xffffffffu));
}

/* ---- cost: SysTick (Cortex-M) or minstret (RISC-V) under qemu -icount
 * (virtual time follows the executed instructions; scale calibrated below
 * on a loop of known length) --------------------------------------------- */
#if !defined(EMB_HOST) && defined(__riscv)
/* RISC-V: minstret counts retired instructions (exact under qemu -icount);
 * one tick = one instruction */
static uint64_t ticks(void)
{
    uint32_t hi, lo, hi2;
    do {
        __asm__ volatile("csrr %0, minstreth" : "=r"(hi));
        __asm__ volatile("csrr %0, minstret" : "=r"(lo));
        __asm__ volatile("csrr %0, minstreth" : "=r"(hi2));
    } while (hi != hi2);
    return ((uint64_t)hi << 32) | lo;
}

static void ticks_start(void) { }

/* exactly 2 n instructions in the loop body */
__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: addi %0, %0, -1\n\tbnez %0, 1b" : "+r"(n));
}
#define EMB_SP_ASM "mv %0, sp"
#elif !defined(EMB_HOST)
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static volatile uint32_t systick_wraps;
void arm_systick_isr(void);
void arm_systick_isr(void) { ++systick_wraps; }   /* picolibc's vector name */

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
    SYST_CSR = 7u;               /* processor clock, interrupt, enable */
    while (SYST_CVR == 0u) { }   /* first reload done */
}

/* exactly 2 n instructions in the loop body */
__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}

#define EMB_SP_ASM "mov %0, sp"
#endif

#ifndef EMB_HOST
/* ---- stack: paint below the current sp, call, find the lowest touched word */
#define PAINT_BYTES 8192u
#define PAINT_WORD 0xC5C5C5C5u
static uint32_t *paint_low;

__attribute__((noinline)) static void paint(uint32_t sp)
{
    uint32_t *p = (uint32_t *)(uintptr_t)((sp - PAINT_BYTES) & ~3u);
    uint32_t *here;
    __asm__ volatile(EMB_SP_ASM : "=r"(here));
    paint_low = p;
    while (p < here - 8) *p++ = PAINT_WORD;   /* stop below paint's own frame */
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
    __asm__ volatile(EMB_SP_ASM : "=r"(sp));
    return sp;
}
#endif

/* ---- the fixed phase points -------------------------------------------- */
#define NS 8
static const real SD_PTS[] = {(real)0.0, (real)0.25, (real)1.0, (real)2.5, (real)-0.5};
#define NSD ((int)(sizeof SD_PTS / sizeof SD_PTS[0]))

static int valid_status(int st) { return st >= 0 && st <= 12; }

static int run_points(int icase, int mode, long *ncalls)
{
    SC(params) p;
    real start[2], goal[2], smin, smax;
    SC(interval) iv[SCM(MAX_INTERVALS)];
    int k, j, i, n, st, bad = 0;
    if (SC(case)(icase, &p, start, goal) != 0 || SC(range)(&p, &smin, &smax) != 0) return 1;
    for (k = 0; k < NS; ++k) {
        real s = smin + (smax - smin) * ((real)k + (real)0.5) / (real)NS;
        for (j = 0; j < NSD; ++j) {
            real sd = SD_PTS[j];
            n = 0;
            st = SC(bounds)(&p, mode, s, sd, iv, &n);
            ++*ncalls;
            if (!valid_status(st) || n < 0 || n > SCM(MAX_INTERVALS)) ++bad;
            printf("P %d %d %d %d %d", icase, mode, k * NSD + j, st, n);
            px((double)s); px((double)sd);
            for (i = 0; i < n; ++i) { px((double)iv[i].lo); px((double)iv[i].hi); }
            printf("\n");
        }
    }
    return bad;
}

static int run_plan(int icase, int mode, double eps, long *calls)
{
    SC(params) p;
    real start[2], goal[2], smin, smax;
    emb_ctx ctx;
    cc_config cfg;
    cc_result res;
    int st, i, bad = 0;
    double ls = 0.0, lsd = 0.0;
    if (SC(case)(icase, &p, start, goal) != 0 || SC(range)(&p, &smin, &smax) != 0) {
        printf("X %d %d scene error\n", icase, mode);
        return 1;
    }
    ctx.p = &p; ctx.mode = mode; ctx.calls = calls; ctx.eps = eps;
    memset(&res, 0, sizeof res);
    st = cc_config_default(&cfg, (cc_real)smin, (cc_real)smax, (cc_real)EMB_DT);
    if (st != CC_OK) {
        printf("X %d %d cc_config_default: %d\n", icase, mode, st);
        return 1;
    }
#ifndef EMB_HOST
    {
        uint32_t sp = get_sp();
        uint64_t t0, t1;
        paint(sp);
        t0 = ticks();
#endif
        st = cc_plan(&cfg, emb_bounds, &ctx, (cc_real)start[0], (cc_real)start[1],
                     (cc_real)goal[0], (cc_real)goal[1], traj, EMB_KNOTS, work, EMB_WORK, &res);
#ifndef EMB_HOST
        t1 = ticks();
        printf("C plan_%d_%d", icase, mode); px((double)(t1 - t0)); printf(" %ld\n", *calls);
        printf("S plan_%d_%d %lu\n", icase, mode, (unsigned long)stack_used(sp));
    }
#endif
    if (!valid_status(st)) ++bad;
    if (EMB_CALL_BUDGET > 0 && *calls >= (long)EMB_CALL_BUDGET) st = -1;   /* not a result */
    if (st == CC_OK) {
        ls = (double)traj[res.n_knots - 1].s;
        lsd = (double)traj[res.n_knots - 1].sd;
        /* self-check: a plan that succeeds ends at the goal, at the goal's speed */
        if (ls != (double)(cc_real)goal[0] || lsd != (double)(cc_real)goal[1]) ++bad;
    }
    printf("R %d %d %d %d %d %d %d %ld %d", icase, mode, st, res.phase, res.cb_status,
           st == CC_OK ? res.n_knots : 0, res.n_switch, *calls,
           EMB_CALL_BUDGET > 0 && *calls >= (long)EMB_CALL_BUDGET);
    px((double)res.duration); px((double)res.fail_s); px((double)res.fail_sd);
    px(ls); px(lsd);
    for (i = 0; i < res.n_switch && i < CC_MAX_SWITCHES; ++i) {
        printf(" %d", res.sw[i].kind);
        px((double)res.sw[i].t); px((double)res.sw[i].s); px((double)res.sw[i].sd);
    }
    printf("\n");
    return bad;
}

#ifdef EMB_HOST
static int bench(long n)
{
    SC(params) p;
    real start[2], goal[2], smin, smax, acc = 0;
    SC(interval) iv[SCM(MAX_INTERVALS)];
    long k;
    int m;
    if (SC(case)(0, &p, start, goal) != 0 || SC(range)(&p, &smin, &smax) != 0) return 1;
    for (k = 0; k < n; ++k) {
        real s = smin + (smax - smin) * (real)(k % 97 + 1) / (real)98;
        if (SC(bounds)(&p, 0, s, (real)(k % 5) * (real)0.5, iv, &m) == 0) acc += iv[0].lo;
    }
    printf("bench %ld %g\n", n, (double)acc);
    return 0;
}

static int bench_step(long n)
{
    SC(params) p;
    real start[2], goal[2], smin, smax;
    emb_ctx ctx;
    cc_config cfg;
    cc_result res;
    int st, nk = 0;
    long calls = 0;
    if (SC(case)(0, &p, start, goal) != 0 || SC(range)(&p, &smin, &smax) != 0) return 1;
    ctx.p = &p; ctx.mode = 0; ctx.calls = &calls; ctx.eps = 0.0;
    cc_config_default(&cfg, (cc_real)smin, (cc_real)smax, (cc_real)EMB_DT);
    st = cc_integrate(&cfg, emb_bounds, &ctx, 1, CC_POLICY_MAX, (cc_real)0, (cc_real)start[0],
                      (cc_real)start[1], (cc_real)((double)n * EMB_DT), 0, traj, EMB_KNOTS, &nk, &res);
    printf("bench_step %d %d %ld\n", st, nk, calls);
    return 0;
}
#endif

/* eval: read "case mode s_bits sd_bits" lines (hex IEEE double), print the
 * bounds there and their sensitivity to relative perturbations of every
 * parameter and of s, sd (random signs): for each eps in EPS_LIST,
 *   E eps max_n_changed max|d lo| max|d hi| (per interval, over the draws)
 * lines follow the "V" line of the point. */
#ifdef EMB_HOST
static double hexd(const char *h)
{
    uint64_t u = (uint64_t)strtoull(h, NULL, 16);
    double x;
    memcpy(&x, &u, sizeof x);
    return x;
}

static int eval_points(void)
{
    char a[64], b[64];
    int icase, mode, n0, n, i, j, r, st0, st;
    static const double EPS_LIST[] = {1e-7, 1e-5};
    uint32_t seed = 12345u;
    while (scanf("%d %d %63s %63s", &icase, &mode, a, b) == 4) {
        SC(params) p, q;
        real start[2], goal[2], s = (real)hexd(a), sd = (real)hexd(b);
        SC(interval) iv[SCM(MAX_INTERVALS)], jv[SCM(MAX_INTERVALS)];
        real *qa = (real *)(void *)&q;
        const real *pa = (const real *)(const void *)&p;
        const int np = (int)(sizeof p / sizeof(real));
        (void)SC(case)(icase, &p, start, goal);
        n0 = 0;
        st0 = SC(bounds)(&p, mode, s, sd, iv, &n0);
        printf("V %d %d %d %d", icase, mode, st0, n0);
        px((double)s); px((double)sd);
        for (i = 0; i < n0; ++i) { px((double)iv[i].lo); px((double)iv[i].hi); }
        printf("\n");
        for (j = 0; j < 2; ++j) {
            double e = EPS_LIST[j], dlo[SCM(MAX_INTERVALS)] = {0}, dhi[SCM(MAX_INTERVALS)] = {0};
            int changed = 0;
            for (r = 0; r < 16; ++r) {
                real s1, sd1;
                q = p;
                for (i = 0; i < np; ++i) {
                    seed = seed * 1664525u + 1013904223u;
                    qa[i] = (real)((double)pa[i] * (1.0 + ((seed >> 31) ? e : -e)));
                }
                seed = seed * 1664525u + 1013904223u;
                s1 = (real)((double)s * (1.0 + ((seed >> 31) ? e : -e)));
                seed = seed * 1664525u + 1013904223u;
                sd1 = (real)((double)sd * (1.0 + ((seed >> 31) ? e : -e)));
                n = 0;
                st = SC(bounds)(&q, mode, s1, sd1, jv, &n);
                if (st != st0 || n != n0) { changed = 1; continue; }
                for (i = 0; i < n; ++i) {
                    double d1 = fabs((double)jv[i].lo - (double)iv[i].lo);
                    double d2 = fabs((double)jv[i].hi - (double)iv[i].hi);
                    if (d1 > dlo[i]) dlo[i] = d1;
                    if (d2 > dhi[i]) dhi[i] = d2;
                }
            }
            printf("E"); px(e); printf(" %d", changed);
            for (i = 0; i < n0; ++i) { px(dlo[i]); px(dhi[i]); }
            printf("\n");
        }
    }
    return 0;
}
#endif

int main(int argc, char **argv)
{
    int bad = 0, c, m, plans = EMB_PLANS;
    long ncalls = 0;
    double eps = 0.0;
#ifdef EMB_HOST
    if (argc > 1 && strcmp(argv[1], "eval") == 0) return eval_points();
    if (argc > 2 && strcmp(argv[1], "bench") == 0) return bench(atol(argv[2]));
    if (argc > 2 && strcmp(argv[1], "bench_step") == 0) return bench_step(atol(argv[2]));
    if (argc > 1) eps = atof(argv[1]);
    if (argc > 2) plans = atoi(argv[2]);
#else
    (void)argc; (void)argv;
#endif
    printf("I prec %s\n", EMB_PREC);
    printf("I target %s\n", EMB_TARGET);
    printf("I cc_real %d\n", (int)(sizeof(cc_real) * 8));
    printf("I eps"); px(eps); printf("\n");

    for (c = 0; c < 2; ++c)
        for (m = 0; m < 2; ++m) bad += run_points(c, m, &ncalls);
#ifndef EMB_HOST
    ticks_start();
#endif
    for (c = 0; c < 2; ++c)
        for (m = 0; m < 2; ++m) {
            long calls = 0;
            if (plans & (1 << (2 * c + m))) bad += run_plan(c, m, eps, &calls);
        }

#ifndef EMB_HOST
    {
        /* calibration: ticks for 2 n instructions, as a difference of two
         * loops so that the call overhead cancels */
        uint64_t t0, t1, t2;
        SC(params) p;
        real start[2], goal[2], smin, smax, s;
        SC(interval) iv[SCM(MAX_INTERVALS)];
        int n, k, nk = 0;
        uint32_t sp;
        emb_ctx ctx;
        cc_config cfg;
        cc_result res;
        long calls = 0;
        const int NB = 200;
        t0 = ticks(); known_loop(1000u); t1 = ticks(); known_loop(101000u); t2 = ticks();
        printf("C calib"); px((double)((t2 - t1) - (t1 - t0))); printf(" 200000\n");

        /* bounds: mean over NB calls at different points of case 0 (both
         * modes), loop overhead included (a few instructions per call) */
        (void)SC(case)(0, &p, start, goal);
        (void)SC(range)(&p, &smin, &smax);
        for (m = 0; m < 2; ++m) {
            t0 = ticks();
            for (k = 0; k < NB; ++k) {
                s = smin + (smax - smin) * (real)(k % 97 + 1) / (real)98;
                (void)SC(bounds)(&p, m, s, (real)(k % 5) * (real)0.5, iv, &n);
            }
            t1 = ticks();
            printf("C bounds_%d", m); px((double)(t1 - t0)); printf(" %d\n", NB);
        }
        /* the same points on a prepared set, without and with the count of
         * bounds_cached (one count for the walk: s moves by 1/98 of the range per call) */
        {
            SC(prepared) pp;
            cc_bounds_cache cache;
            memset(&cache, 0, sizeof cache);
            (void)SC(prepare)(&p, &pp);
            for (m = 0; m < 4; ++m) {
                t0 = ticks();
                for (k = 0; k < NB; ++k) {
                    s = smin + (smax - smin) * (real)(k % 97 + 1) / (real)98;
                    if (m < 2) {
                        (void)SC(bounds_prepared)(&pp, m, s, (real)(k % 5) * (real)0.5, iv, &n);
                    } else {
                        (void)SC(bounds_cached)(&pp, &cache, m - 2, s, (real)(k % 5) * (real)0.5, iv, &n);
                    }
                }
                t1 = ticks();
                printf("C bounds_%s_%d", m < 2 ? "prepared" : "cached", m % 2); px((double)(t1 - t0));
                printf(" %d\n", NB);
            }
        }
        /* integrator: cc_integrate forward (policy max) for 200 steps of fig3;
         * the calls count gives the bounds' share */
        ctx.p = &p; ctx.mode = 0; ctx.calls = &calls; ctx.eps = 0.0;
        (void)cc_config_default(&cfg, (cc_real)smin, (cc_real)smax, (cc_real)EMB_DT);
        t0 = ticks();
        k = cc_integrate(&cfg, emb_bounds, &ctx, 1, CC_POLICY_MAX, (cc_real)0, (cc_real)start[0],
                         (cc_real)start[1], (cc_real)(200 * EMB_DT), 0, traj, EMB_KNOTS, &nk, &res);
        t1 = ticks();
        printf("C integrate"); px((double)(t1 - t0)); printf(" %d %ld %d\n", nk - 1, calls, k);

        /* measured stack of the bounds (public entry point) */
        sp = get_sp(); paint(sp);
        (void)SC(bounds)(&p, 0, start[0], (real)0.0, iv, &n);
        (void)SC(bounds)(&p, 1, (real)1.2, (real)1.0, iv, &n);
        printf("S bounds %lu\n", (unsigned long)stack_used(sp));
    }
#endif
    printf("END %d\n", bad);
    return bad;
}
