/*
 * example_loop.c - a controller loop consuming the phase-plane integrator.
 *
 * Plans the time-scaling of the generated paper_pr scene (fig3 and fig4
 * cases), resamples it at a fixed control period, and runs a (simulated)
 * 1 kHz loop that sends the arm's commands q_r, q_r_dot, q_r_ddot.
 *
 * Build (from the repository root):
 *   gcc -std=c99 -Wall -Wextra -pedantic -Werror -Iruntime -Igenerated/paper_pr \
 *       runtime/example_loop.c runtime/cc_*.c generated/paper_pr/paper_pr.c \
 *       -o build/example_loop -lm
 *
 * The plan's buffers are sized by a dry run (cc_plan_size) in the room
 * below (static storage), and each plan runs in exactly the capacities it
 * reports; on a small target use static buffers of the sizes a dry run on
 * the host gave, plus a margin (docs/c-interface.md).
 */
#include <stdio.h>

#include "cc_phase.h"
#include "paper_pr.h"

#define EX_ROOM    16384  /* the dry run's room, knots per buffer */
#define EX_SAMPLES 2048   /* control samples (2 s at 1 kHz)    */
#define EX_PERIOD  1e-3   /* control period (s)                */
#define EX_DT      1e-3   /* integration step (s)              */

/* ---- the 5-line adaptor from a generated scene to cc_bounds_fn ---------- */
/* the callbacks are the generated adaptors paper_pr_cc_bounds / paper_pr_cc_controls */

/* stand-in for the servo interface */
static int send_command(int k, double t, const double qr[PAPER_PR_NQ_R],
                        const double dqr[PAPER_PR_NQ_R], const double ddqr[PAPER_PR_NQ_R])
{
    if (k % 100 == 0)
        printf("  t=%.3f  q=(%+.5f, %+.5f)  qd=(%+.4f, %+.4f)  qdd=(%+.3f, %+.3f)\n",
               t, qr[0], qr[1], dqr[0], dqr[1], ddqr[0], ddqr[1]);
    return 0;
}

static const char *sw_name(int kind)
{
    switch (kind) {
    case CC_SW_ACC_TO_DEC: return "forward -> goal curve";
    case CC_SW_MVC_TOUCH: return "forward -> MVC backward curve";
    case CC_SW_MVC_POINT: return "MVC switch point";
    case CC_SW_RETREAT_BRAKE: return "backward accel -> braking";
    case CC_SW_REST: return "rest -> forward";
    default: return "?";
    }
}

typedef struct {
    cc_knot traj[EX_ROOM], work[EX_ROOM], smp[EX_SAMPLES];
    double qr[EX_SAMPLES * PAPER_PR_NQ_R], dqr[EX_SAMPLES * PAPER_PR_NQ_R], ddqr[EX_SAMPLES * PAPER_PR_NQ_R];
} buffers;

static int run_case(int icase, int mode, const char *name, buffers *B)
{
    paper_pr_params p;
    paper_pr_cc_ctx ctx;
    double start[2], goal[2], smin, smax;
    cc_config cfg;
    cc_result res;
    cc_problem pb;
    cc_knot *traj = B->traj, *smp = B->smp;
    double *qr = B->qr, *dqr = B->dqr, *ddqr = B->ddqr;
    int st, i, ns = 0, traj_need = 0, work_need = 0;

    st = paper_pr_case(icase, &p, start, goal);
    if (st == 0) st = paper_pr_range(&p, &smin, &smax);
    if (st != 0) { printf("%s: scene error %d\n", name, st); return st; }
    ctx.p = &p;
    ctx.mode = mode;
    st = cc_config_default(&cfg, smin, smax, EX_DT);
    if (st != CC_OK) return st;

    pb.cfg = &cfg; pb.bf = paper_pr_cc_bounds; pb.ctx = &ctx;
    pb.s_start = start[0]; pb.sd_start = start[1]; pb.s_goal = goal[0]; pb.sd_goal = goal[1];
    st = cc_plan_size(&pb, traj, EX_ROOM, B->work, EX_ROOM, &traj_need, &work_need);
    if (st == CC_OK)
        st = cc_plan(&cfg, paper_pr_cc_bounds, &ctx, start[0], start[1], goal[0], goal[1],
                     traj, traj_need, B->work, work_need, &res);
    printf("%s (mode %s): %s\n", name, mode ? "consistent" : "paper", cc_status_str(st));
    if (st != CC_OK) {
        printf("  no trajectory: status %d at (s, s_dot) = (%.5f, %.5f), phase %d, "
               "closing status %d, braking candidates %d\n",
               st, res.fail_s, res.fail_sd, res.phase, res.cb_status, res.retreat_candidates);
        return st;
    }
    printf("  duration %.6f s, %d knots, %d switch(es); buffers %d + %d knots (cc_plan_size)\n",
           res.duration, res.n_knots, res.n_switch, traj_need, work_need);
    for (i = 0; i < res.n_switch; ++i)
        printf("  switch %d: t=%.6f s=%.6f s_dot=%.6f  (%s)\n", i, res.sw[i].t,
               res.sw[i].s, res.sw[i].sd, sw_name(res.sw[i].kind));

    st = cc_resample(traj, res.n_knots, EX_PERIOD, paper_pr_cc_controls, &ctx, PAPER_PR_NQ_R,
                     smp, qr, dqr, ddqr, EX_SAMPLES, &ns);
    if (st != CC_OK) { printf("  resample: %s\n", cc_status_str(st)); return st; }

    /* the control loop: one command per period (a real loop would wait for
     * the period's tick here) */
    for (i = 0; i < ns; ++i) {
        st = send_command(i, smp[i].t, &qr[i * PAPER_PR_NQ_R], &dqr[i * PAPER_PR_NQ_R],
                          &ddqr[i * PAPER_PR_NQ_R]);
        if (st != 0) return st;
    }
    printf("  sent %d commands; final s=%.6f s_dot=%.2e\n", ns, smp[ns - 1].s, smp[ns - 1].sd);
    return CC_OK;
}

int main(void)
{
    static buffers B;   /* one set, reused: static storage, not on the stack */
    int st3 = run_case(0, PAPER_PR_MODE_PAPER, "fig3", &B);
    int st3c = run_case(0, PAPER_PR_MODE_CONSISTENT, "fig3", &B);
    int st4 = run_case(1, PAPER_PR_MODE_PAPER, "fig4", &B);
    int st4c = run_case(1, PAPER_PR_MODE_CONSISTENT, "fig4", &B);
    return (st3 == CC_OK && st3c == CC_OK && st4 == CC_OK && st4c == CC_OK) ? 0 : 1;
}
