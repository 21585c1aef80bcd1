/*
 * fw_example.c - a minimal firmware control loop around the generated scene
 * and the phase-plane integrator, in float (no stdio, no heap).
 *
 * At start-up: fill the scene's parameter struct, plan the time-scaling of
 * case 0 (fig3) once; then, at every tick of a 1 kHz control loop, evaluate
 * the plan at the tick's time and turn (s, s_dot, s_ddot) into the arm's
 * commands (q_r, q_r_dot, q_r_ddot) with the scene's controls function.
 *
 * Built by embedded/embedded.mk (target fw) for the Cortex-M4F, -Os and -O2,
 * to give the flash figure of "bounds + integrator" as a firmware links them;
 * it also runs under QEMU (exit status = the plan's status, 0 on success).
 * On a real board replace wait_for_tick() and send_command() and drop the
 * semihosting exit.
 */
#include "cc_phase.h"
#include "paper_pr_f32.h"

#ifndef CC_R                /* a runtime without the cc_real typedef: double */
typedef double cc_real;
#endif

/* Static buffers sized from a dry run on the host in the same precision
 * (cc_plan_size, float runtime, this plan: case 0, paper mode, dt = 1 ms):
 * it needs 1856 trajectory and 3094 work knots (the plan it returns has
 * 1517 knots, but the retreats that cc_plan compares with it under the
 * default CC_RETREAT_ALWAYS run longer before they are abandoned); with a
 * margin of a third for the target's libm and other parameter sets
 * (docs/c-interface.md, "Sizing the plan buffers"; a test keeps these at
 * least 1.25 times the dry run's).  A plan that needs more returns
 * CC_MAX_STEPS. */
#define FW_KNOTS 2560       /* trajectory knots (16 bytes each in float)   */
#define FW_WORK  4096       /* integrator scratch                          */
#define FW_PERIOD 1e-3f     /* control period (s)                          */

static cc_knot traj[FW_KNOTS], work[FW_WORK];   /* static: not on the stack */

/* the 5-line adaptor from the generated bounds to the integrator's callback:
 * the parameters checked once (paper_pr_f32_prepare; the results are bitwise
 * those of paper_pr_f32_bounds, docs/c-interface.md) */
typedef struct { const paper_pr_f32_prepared *pp; int mode; } fw_ctx;
static int fw_bounds(const void *ctx, cc_real s, cc_real sd, cc_real lohi[][2], int *n)
{
    const fw_ctx *c = (const fw_ctx *)ctx;
    paper_pr_f32_interval iv[PAPER_PR_F32_MAX_INTERVALS]; int i, st;
    st = paper_pr_f32_bounds_prepared(c->pp, c->mode, (float)s, (float)sd, iv, n);
    for (i = 0; st == 0 && i < *n; ++i) { lohi[i][0] = (cc_real)iv[i].lo; lohi[i][1] = (cc_real)iv[i].hi; }
    return st;
}

/* board stand-ins */
static volatile float fw_out[3 * PAPER_PR_F32_NQ_R];
static void wait_for_tick(void) { }
static void send_command(const float qr[], const float dqr[], const float ddqr[])
{
    int i;
    for (i = 0; i < PAPER_PR_F32_NQ_R; ++i) {
        fw_out[3 * i] = qr[i]; fw_out[3 * i + 1] = dqr[i]; fw_out[3 * i + 2] = ddqr[i];
    }
}

int main(void)
{
    paper_pr_f32_params p;
    paper_pr_f32_prepared pp;
    float start[2], goal[2], s_min, s_max;
    fw_ctx ctx;
    cc_config cfg;
    cc_result res;
    cc_knot k;
    float qr[PAPER_PR_F32_NQ_R], dqr[PAPER_PR_F32_NQ_R], ddqr[PAPER_PR_F32_NQ_R];
    int st, tick;

    /* parameters: the defaults, or case i of the scene file; change fields
     * (p.m, p.alpha, ...) here, then check them */
    st = paper_pr_f32_case(0, &p, start, goal);
    if (st == 0) st = paper_pr_f32_check_params(&p);
    if (st == 0) st = paper_pr_f32_range(&p, &s_min, &s_max);
    if (st == 0) st = paper_pr_f32_prepare(&p, &pp);
    if (st != 0) return 100 + st;
    ctx.pp = &pp;
    ctx.mode = PAPER_PR_F32_MODE_PAPER;

    st = cc_config_default(&cfg, (cc_real)s_min, (cc_real)s_max, (cc_real)FW_PERIOD);
    if (st == CC_OK)
        st = cc_plan(&cfg, fw_bounds, &ctx, (cc_real)start[0], (cc_real)start[1],
                     (cc_real)goal[0], (cc_real)goal[1], traj, FW_KNOTS, work, FW_WORK, &res);
    if (st != CC_OK) return st;

    /* the control loop: one command per period until the end of the plan */
    for (tick = 0; (cc_real)tick * (cc_real)FW_PERIOD <= res.duration; ++tick) {
        wait_for_tick();
        st = cc_eval(traj, res.n_knots, (cc_real)tick * (cc_real)FW_PERIOD, &k);
        if (st == CC_OK)
            st = paper_pr_f32_controls(&p, (float)k.s, (float)k.sd, (float)k.sdd, qr, dqr, ddqr);
        if (st != CC_OK) return 50 + st;   /* a real loop would stop the arm here */
        send_command(qr, dqr, ddqr);
    }
    return 0;
}
