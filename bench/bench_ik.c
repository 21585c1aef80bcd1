/*
 * bench_ik.c - the cost of numeric inverse kinematics on the Cortex-M4F in
 * float under QEMU (bench/bench_ik.py builds and runs it): the same calls as
 * bench_ik.py's host driver, each loop over NPTS points s evenly spaced on
 * the range, SysTick read around each loop under qemu -icount (scale
 * calibrated on a loop of known length, as embedded/qemu_test.c and
 * bench/bench_plan.c do).
 *
 * Build: -DSCENE=NAME_f32 -DSCENE_UPPER=NAME_F32 -DBASE=NAME
 * -DSCENE_C='"NAME_f32.c"' -DNPTS=n [-DIK -DNTAU=k -DNTAU_BUF=m] with the
 * float runtime (-DCC_SINGLE); NTAU and NTAU_BUF are NAME_ik_path's (the
 * count of tau it checks, the size of its tau array: bench_ik.py reads
 * them from the generated C). The twin's .c is included
 * here: the float twin has no NAME_ik_path (its header declares the
 * scene API only), so the seeded loop does what NAME_ik_path does, on the
 * twin's own static NAME_path_ik: prepare, the seeded solve, the checks
 * (the contacts on their edges: tau in [0, 1]; q, q', q'' finite); its
 * argument checks (null pointers, s finite and on the range) are left out.
 *
 * Output, one record a line, reals as the hex of their IEEE double:
 *   C calib ticks 200000
 *   L loop ticks n_ok            loop: 0 bounds_prepared, 1 path, 2 ik seeded
 *   END 0
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include SCENE_C

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(x) CAT(CAT(SCENE, _), x)
#define G(x) CAT(CAT(BASE, _), x)
#define NQ CAT(SCENE_UPPER, _NQ)
#define NQR CAT(SCENE_UPPER, _NQ_R)
#define NMAXI CAT(SCENE_UPPER, _MAX_INTERVALS)

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
static volatile uint32_t systick_wraps;
void arm_systick_isr(void);
void arm_systick_isr(void) { ++systick_wraps; }

static uint64_t ticks(void)
{
    uint32_t w1, v, w2;
    do {
        w1 = systick_wraps;
        v = SYST_CVR;
        w2 = systick_wraps;
    } while (w1 != w2);
    return (uint64_t)w1 * 0x1000000u + (0xFFFFFFu - v);
}

__attribute__((noinline)) static void known_loop(uint32_t n)
{
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
}

static void px(double x)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    printf(" %08lx%08lx", (unsigned long)(u >> 32), (unsigned long)(u & 0xffffffffu));
}

__attribute__((noinline)) static int run_bounds(const F(prepared) *pp, const float *s, int n)
{
    F(interval) iv[NMAXI];
    int i, k, ok = 0;
    for (i = 0; i < n; ++i) {
        ok += F(bounds_prepared)(pp, 0, s[i], 0.5f, iv, &k) == 0;
    }
    return ok;
}

__attribute__((noinline)) static int run_path(const F(params) *p, const float *s, int n)
{
    float q[NQ], dq[NQ], ddq[NQ];
    int i, ok = 0;
    for (i = 0; i < n; ++i) {
        ok += F(path)(p, s[i], q, dq, ddq) == 0;
    }
    return ok;
}

#ifdef IK
/* NAME_ik_path's work in float, seeded with the previous point's solution */
__attribute__((noinline)) static int run_seeded(const F(params) *p, const float *s, int n, float *seed)
{
    F(prepared) pp;
    float q[NQ], dq[NQ], ddq[NQ], tau[NTAU_BUF];
    int i, j, st, ok = 0;
    for (i = 0; i < n; ++i) {
        st = F(prepare)(p, &pp);
        st = st != 0 ? st : G(path_ik)(&pp, s[i], seed, q, dq, ddq, tau);
        for (j = 0; st == 0 && j < NTAU; ++j) {
            st = tau[j] >= 0.0f && tau[j] <= 1.0f ? 0 : 1;
        }
        for (j = 0; st == 0 && j < NQ; ++j) {
            st = isfinite(q[j]) && isfinite(dq[j]) && isfinite(ddq[j]) ? 0 : 1;
        }
        if (st == 0) {
            ++ok;
            for (j = 0; j < NQR; ++j) {
                seed[j] = q[NQ - NQR + j];
            }
        }
    }
    return ok;
}
#endif

static void report(int loop, uint64_t t0, uint64_t t1, int ok)
{
    printf("L %d", loop);
    px((double)(t1 - t0));
    printf(" %d\n", ok);
}

int main(void)
{
    static float s[NPTS];
    F(params) p;
    F(prepared) pp;
    float lo, hi;
    uint64_t t0, t1, t2;
    int i, ok;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 7u;
    while (SYST_CVR == 0u) {
    }
    t0 = ticks(); known_loop(1000u); t1 = ticks(); known_loop(101000u); t2 = ticks();
    printf("C calib"); px((double)((t2 - t1) - (t1 - t0))); printf(" 200000\n");
    if (F(default_params)(&p) != 0 || F(prepare)(&p, &pp) != 0 || F(range)(&p, &lo, &hi) != 0) {
        printf("X setup\n");
        return 1;
    }
    for (i = 0; i < NPTS; ++i) {
        s[i] = lo + (hi - lo) * ((float)i + 0.5f) / (float)NPTS;
    }
    t0 = ticks(); ok = run_bounds(&pp, s, NPTS); t1 = ticks(); report(0, t0, t1, ok);
    t0 = ticks(); ok = run_path(&p, s, NPTS); t1 = ticks(); report(1, t0, t1, ok);
#ifdef IK
    {
        float seed[NQR], q[NQ], dq[NQ], ddq[NQ];
        (void)F(path)(&p, s[0], q, dq, ddq);
        for (i = 0; i < NQR; ++i) {
            seed[i] = q[NQ - NQR + i];
        }
        t0 = ticks(); ok = run_seeded(&p, s, NPTS, seed); t1 = ticks(); report(2, t0, t1, ok);
    }
#endif
    printf("END 0\n");
    return 0;
}
