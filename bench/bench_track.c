/*
 * bench_track.c - cost of one cc_track_tick (runtime/cc_track.h) on the
 * paper's fig3 plan: built for the host (double, callgrind counts
 * cc_track_tick) and for the Cortex-M4F (float scene + float runtime,
 * SysTick under qemu -icount), by bench/bench_track.py.
 *
 * Plans fig3 (consistent mode, dt = 1 ms), then runs the 1 kHz controller
 * over the plan against a measurement that lags the command by 2 ms, with
 * a deterministic +-1 mrad noise.  Prints one line per figure:
 *   "T ticks N", "T plan_status S", "T done_tick K",
 *   and on the target "T tick_mean X", "T tick_max X", "T bounds_mean X",
 *   "T controls_mean X", "T eval_mean X", "T calib X" (SysTick ticks;
 *   the script scales them by the calibration).
 */
#include <stdint.h>
#include <stdio.h>

#include "cc_track.h"
#ifdef BT_F32
#include "paper_pr_f32.h"
#define SC(x) paper_pr_f32_##x
#define SCM(x) PAPER_PR_F32_##x
#else
#include "paper_pr.h"
#define SC(x) paper_pr_##x
#define SCM(x) PAPER_PR_##x
#endif

#define BT_KNOTS 4096
#define BT_WORK  8192
#define BT_MAXT  4000
#define BT_GRID  201   /* table grid points (N = 200) */

#ifdef BT_TARGET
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
    SYST_RVR = 0xFFFFFFu; SYST_CVR = 0u; SYST_CSR = 7u;
    while (SYST_CVR == 0u) { }
}
__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}
#else
static uint64_t ticks(void) { return 0u; }
static void ticks_start(void) { }
#endif

static cc_knot traj[BT_KNOTS], work[BT_WORK];
static cc_real grid[BT_GRID], kx_lo[BT_GRID], kx_hi[BT_GRID];

/* one name per loop, for callgrind's --toggle-collect */
__attribute__((noinline)) int bt_tick_scene(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o);
__attribute__((noinline)) int bt_tick_scene(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o)
{
    return cc_track_tick(ts, m, now, o);
}
__attribute__((noinline)) int bt_tick_table(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o);
__attribute__((noinline)) int bt_tick_table(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o)
{
    return cc_track_tick(ts, m, now, o);
}
__attribute__((noinline)) int bt_tick_table_prep(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o);
__attribute__((noinline)) int bt_tick_table_prep(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o)
{
    return cc_track_tick(ts, m, now, o);
}
__attribute__((noinline)) int bt_table_build(cc_track_table *tab, const cc_track_table_config *tc, cc_bounds_fn bf,
                                             const void *bctx, int n, cc_real x_goal);
__attribute__((noinline)) int bt_table_build(cc_track_table *tab, const cc_track_table_config *tc, cc_bounds_fn bf,
                                             const void *bctx, int n, cc_real x_goal)
{
    return cc_track_table_build(tab, tc, bf, bctx, grid, n, x_goal, x_goal, kx_lo, kx_hi, BT_GRID);
}
__attribute__((noinline)) int bt_tick_toy(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o);
__attribute__((noinline)) int bt_tick_toy(cc_track_state *ts, const cc_track_meas *m, cc_real now, cc_track_out *o)
{
    return cc_track_tick(ts, m, now, o);
}

/* trivial callbacks: the controller's own cost */
static int toy_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    (void)ctx; (void)s; (void)sd;
    lohi[0][0] = (cc_real)-100.0; lohi[0][1] = (cc_real)100.0; *n = 1;
    return 0;
}
static int toy_controls(const void *ctx, cc_real s, cc_real sd, cc_real sdd, int nq_r,
                        cc_real *qr, cc_real *dqr, cc_real *ddqr)
{
    (void)ctx;
    if (nq_r != 2) return CC_BAD_ARG;
    qr[0] = s; dqr[0] = sd; ddqr[0] = sdd; qr[1] = s; dqr[1] = sd; ddqr[1] = sdd;
    return 0;
}

/* deterministic noise in [-1, 1] */
static cc_real noise(uint32_t *x)
{
    *x = *x * 1664525u + 1013904223u;
    return (cc_real)(int32_t)(*x >> 8) / (cc_real)8388608 - (cc_real)1.0;
}

int main(void)
{
    SC(params) p;
    SC(prepared) pp;
    SC(cc_pctx) bctx;
    SC(cc_ctx) cctx;
    cc_real start[2], goal[2], smin, smax, lohi[CC_MAX_INTERVALS][2];
    cc_real hist[BT_MAXT];
    cc_config cfg;
    cc_result res;
    cc_track_config tc;
    cc_track_state ts;
    cc_track_meas m;
    cc_track_out o;
    cc_knot k;
    uint64_t sum = 0, mx = 0, t0, t1, tb = 0, tcn = 0, te = 0, tpc = 0;
    uint32_t seed = 12345u;
    int st, i, n = 0, done_tick = -1, bad = 0, nt = 0, imx = -1, nover = 0;

    st = SC(case)(0, &p, start, goal);
    if (st == 0) st = SC(range)(&p, &smin, &smax);
    if (st == 0) st = SC(prepare)(&p, &pp);
    if (st == 0) st = cc_config_default(&cfg, smin, smax, (cc_real)1e-3);
    bctx.pp = &pp; bctx.mode = SCM(MODE_CONSISTENT);
    cctx.p = &p; cctx.mode = SCM(MODE_CONSISTENT);
    if (st == 0)
        st = cc_plan(&cfg, SC(cc_bounds_prepared), &bctx, start[0], start[1], goal[0], goal[1],
                     traj, BT_KNOTS, work, BT_WORK, &res);
    printf("T plan_status %d\n", st);
    if (st != 0) return 1;
    (void)cc_track_config_default(&tc, (cc_real)1e-3);
    st = cc_track_init(&ts, &tc, traj, res.n_knots, SC(cc_bounds_prepared), &bctx,
                       SC(cc_controls), &cctx, SCM(NQ_R));
    if (st != 0) { printf("T init_status %d\n", st); return 1; }
    ticks_start();
    for (i = 0; i < BT_MAXT; ++i) {
        cc_real now = (cc_real)(i + 2) * (cc_real)1e-3;
        /* the object lags the command by 2 ms: the command two ticks back */
        m.s = (i >= 2 ? hist[i - 2] : traj[0].s) + (cc_real)1e-3 * noise(&seed);
        m.sd = (cc_real)0.0; m.has_sd = 0;
        m.t = (cc_real)i * (cc_real)1e-3;
        t0 = ticks();
        st = bt_tick_scene(&ts, &m, now, &o);
        t1 = ticks();
        if (st != 0) ++bad;
        hist[i] = o.s;
        sum += t1 - t0;
        if (t1 - t0 > mx) { mx = t1 - t0; imx = i; }
        if ((t1 - t0) * 5u > 5000u * 4u) ++nover;   /* more than 5000 instructions (1.25 per tick) */
        ++nt;
        if (o.flags & CC_TRACK_DONE) { done_tick = i; break; }
    }
    printf("T ticks %d\n", nt);
    {   /* the same run with trivial callbacks */
        uint64_t so = 0;
        int j;
        st = cc_track_init(&ts, &tc, traj, res.n_knots, toy_bounds, NULL, toy_controls, NULL, 2);
        for (j = 0; st == 0 && j < nt; ++j) {
            cc_real now = (cc_real)(j + 2) * (cc_real)1e-3;
            m.s = hist[j] + (cc_real)1e-3 * noise(&seed);
            m.t = (cc_real)j * (cc_real)1e-3;
            t0 = ticks();
            if (bt_tick_toy(&ts, &m, now, &o) != 0) ++bad;
            t1 = ticks();
            so += t1 - t0;
        }
        printf("T own_sum %lu %d\n", (unsigned long)so, nt);
    }
    {   /* the table: its build, then the scene run again with it attached */
        cc_track_table_config ttc;
        cc_track_table tab;
        cc_real t_begin = (cc_real)0.0;
        uint64_t s2 = 0, m2 = 0, tbuild;
        int j, v, ntt = 0, nover2 = 0, nclip = 0;
        (void)cc_track_table_config_default(&ttc);
        st = cc_track_table_grid(traj, res.n_knots, BT_GRID, grid, BT_GRID, &t_begin);
        t0 = ticks();
        if (st == 0) st = bt_table_build(&tab, &ttc, SC(cc_bounds_prepared), &bctx, BT_GRID,
                                         traj[res.n_knots - 1].sd * traj[res.n_knots - 1].sd);
        t1 = ticks();
        tbuild = t1 - t0;
        printf("T table_status %d %ld %d\n", st, tab.bounds_calls, BT_GRID);
        for (v = 0; v < 2; ++v) {   /* v = 1: the prepared controls (NAME_cc_controls_prepared) */
            s2 = 0; m2 = 0; ntt = 0; nover2 = 0; nclip = 0;
            if (st == 0) st = cc_track_init(&ts, &tc, traj, res.n_knots, SC(cc_bounds_prepared), &bctx,
                                            v ? SC(cc_controls_prepared) : SC(cc_controls),
                                            v ? (const void *)&bctx : (const void *)&cctx, SCM(NQ_R));
            if (st == 0) st = cc_track_set_table(&ts, &tab, t_begin);
            if (st != 0) ++bad;
            for (j = 0; st == 0 && j < BT_MAXT; ++j) {
                cc_real now = (cc_real)(j + 2) * (cc_real)1e-3;
                m.s = (j >= 2 ? hist[j - 2] : traj[0].s) + (cc_real)1e-3 * noise(&seed);
                m.t = (cc_real)j * (cc_real)1e-3;
                t0 = ticks();
                if ((v ? bt_tick_table_prep(&ts, &m, now, &o) : bt_tick_table(&ts, &m, now, &o)) != 0) ++bad;
                t1 = ticks();
                hist[j] = o.s;
                s2 += t1 - t0;
                if (t1 - t0 > m2) m2 = t1 - t0;
                if ((t1 - t0) * 5u > 5000u * 4u) ++nover2;
                if (o.flags & (CC_TRACK_TABLE_CLIP | CC_TRACK_CLIPPED)) ++nclip;
                ++ntt;
                if (o.flags & CC_TRACK_DONE) break;
            }
            printf("T ttick%d_sum %lu %d\n", v, (unsigned long)s2, ntt);
            printf("T ttick%d_max %lu %d %d\n", v, (unsigned long)m2, nover2, nclip);
        }
        printf("T table_build %lu\n", (unsigned long)tbuild);
    }
    printf("T done_tick %d\n", done_tick);
    printf("T bad %d\n", bad);
    /* the parts: a bounds call, a controls call, a cc_eval at the same points */
    for (i = 0; i < nt; ++i) {
        cc_real qr[SCM(NQ_R)], dqr[SCM(NQ_R)], ddqr[SCM(NQ_R)];
        cc_real tt = traj[0].t + (traj[res.n_knots - 1].t - traj[0].t) * (cc_real)i / (cc_real)nt;
        (void)cc_eval(traj, res.n_knots, tt, &k);
        t0 = ticks(); (void)cc_eval(traj, res.n_knots, tt, &k); t1 = ticks(); te += t1 - t0;
        t0 = ticks(); (void)SC(cc_bounds_prepared)(&bctx, k.s, k.sd, lohi, &n); t1 = ticks(); tb += t1 - t0;
        t0 = ticks(); (void)SC(cc_controls)(&cctx, k.s, k.sd, k.sdd, SCM(NQ_R), qr, dqr, ddqr); t1 = ticks();
        tcn += t1 - t0;
        t0 = ticks(); (void)SC(cc_controls_prepared)(&bctx, k.s, k.sd, k.sdd, SCM(NQ_R), qr, dqr, ddqr);
        t1 = ticks();
        tpc += t1 - t0;
    }
#ifdef BT_TARGET
    t0 = ticks(); known_loop(1000u); t1 = ticks(); known_loop(101000u);
    {
        uint64_t t2 = ticks();
        printf("T calib %lu 200000\n", (unsigned long)((t2 - t1) - (t1 - t0)));
    }
    t0 = ticks(); t1 = ticks();
    printf("T overhead %lu\n", (unsigned long)(t1 - t0));
    printf("T tick_sum %lu %d\n", (unsigned long)sum, nt);
    printf("T tick_max %lu %d %d\n", (unsigned long)mx, imx, nover);
    printf("T eval_sum %lu %d\n", (unsigned long)te, nt);
    printf("T bounds_sum %lu %d\n", (unsigned long)tb, nt);
    printf("T controls_sum %lu %d\n", (unsigned long)tcn, nt);
    printf("T pcontrols_sum %lu %d\n", (unsigned long)tpc, nt);
    printf("T stack_state %d %d\n", (int)sizeof(cc_track_state), (int)sizeof(cc_track_out));
#else
    (void)sum; (void)mx; (void)imx; (void)nover; (void)te; (void)tb; (void)tcn; (void)tpc;
#endif
    return (bad == 0 && done_tick > 0) ? 0 : 2;
}
