/*
 * paper_plan.c - the paper's two cases (Fig 3 and Fig 4) planned with the
 * phase-plane integrator, in both sliding-direction modes.  Prints for each:
 * the status, the duration, every switch point and the extreme robot
 * accelerations (resampled at 1 kHz).
 *
 * Build (from the repository root):
 *   gcc -std=c99 -O2 -Wall -Wextra -pedantic -Werror -Iruntime -Igenerated/paper_pr \
 *       examples/paper_plan.c runtime/cc_*.c generated/paper_pr/paper_pr.c \
 *       -o build/paper_plan -lm
 * Exit status: 0 when all four plans succeed.
 */
#include <math.h>
#include <stdio.h>

#include "cc_phase.h"
#include "paper_pr.h"

/* The dry run's room (cc_plan_size): what this host affords.  Each plan then
 * runs in exactly the capacities the dry run reports. */
#define PP_ROOM    65536
#define PP_SAMPLES 8192
#define PP_DT      1e-3
#define PP_PERIOD  1e-3

/* the callbacks are the generated adaptors paper_pr_cc_bounds_prepared (the bounds on a
 * prepared parameter set: checked once, the results bitwise those of paper_pr_cc_bounds)
 * and paper_pr_cc_controls */

static const char *sw_name(int kind)
{
    switch (kind) {
    case CC_SW_ACC_TO_DEC: return "forward -> goal curve";
    case CC_SW_MVC_TOUCH: return "forward -> MVC backward curve";
    case CC_SW_MVC_POINT: return "switch point on the MVC";
    case CC_SW_RETREAT_BRAKE: return "backward acceleration -> braking";
    case CC_SW_REST: return "at rest -> forward";
    default: return "?";
    }
}

/* buffers: static storage would do on a target; here one set, reused */
typedef struct {
    cc_knot traj[PP_ROOM], work[PP_ROOM], smp[PP_SAMPLES];
    double qr[PP_SAMPLES * PAPER_PR_NQ_R], dqr[PP_SAMPLES * PAPER_PR_NQ_R],
        ddqr[PP_SAMPLES * PAPER_PR_NQ_R];
} buffers;

static int run(int icase, int mode, const char *name, buffers *B)
{
    paper_pr_params p;
    paper_pr_prepared pp;
    paper_pr_cc_ctx ctx;
    paper_pr_cc_pctx bctx;
    double start[2], goal[2], smin, smax, amax[PAPER_PR_NQ_R], vmax[PAPER_PR_NQ_R], smin_t;
    cc_config cfg;
    cc_result res;
    cc_problem pb;
    int st, i, j, ns = 0, traj_need = 0, work_need = 0;

    st = paper_pr_case(icase, &p, start, goal);
    if (st == 0) st = paper_pr_range(&p, &smin, &smax);
    if (st == 0) st = paper_pr_prepare(&p, &pp);
    if (st != 0) { printf("%s: scene error %d\n", name, st); return st; }
    ctx.p = &p;
    ctx.mode = mode;
    bctx.pp = &pp;
    bctx.mode = mode;
    st = cc_config_default(&cfg, smin, smax, PP_DT);
    /* the buffer sizes this plan needs (a dry run), then the plan in exactly those */
    pb.cfg = &cfg; pb.bf = paper_pr_cc_bounds_prepared; pb.ctx = &bctx;
    pb.s_start = start[0]; pb.sd_start = start[1]; pb.s_goal = goal[0]; pb.sd_goal = goal[1];
    if (st == CC_OK) st = cc_plan_size(&pb, B->traj, PP_ROOM, B->work, PP_ROOM, &traj_need, &work_need);
    if (st == CC_OK)
        st = cc_plan(&cfg, paper_pr_cc_bounds_prepared, &bctx, start[0], start[1], goal[0], goal[1],
                     B->traj, traj_need, B->work, work_need, &res);
    printf("%s, h = %.2f l, %s mode: theta %.5f -> %.5f at rest: %s\n", name, p.h / p.l,
           mode == PAPER_PR_MODE_PAPER ? "paper" : "consistent", start[0], goal[0],
           cc_status_str(st));
    if (st != CC_OK) {
        printf("  no trajectory: phase %d, at (theta, theta_dot) = (%.5f, %.5f), closing status %d\n",
               res.phase, res.fail_s, res.fail_sd, res.cb_status);
        return st;
    }
    smin_t = start[0];
    for (i = 0; i < res.n_knots; ++i)
        if (B->traj[i].s < smin_t) smin_t = B->traj[i].s;
    printf("  duration %.6f s; %s (lowest theta %.5f)\n", res.duration,
           smin_t < start[0] ? "moves backward first" : "never moves backward", smin_t);
    printf("  buffers (cc_plan_size): %d trajectory knots, %d work knots\n", traj_need, work_need);
    for (i = 0; i < res.n_switch; ++i)
        printf("  switch %d at t = %.6f s: theta = %.6f, theta_dot = %+.6f  (%s)\n", i + 1,
               res.sw[i].t, res.sw[i].s, res.sw[i].sd, sw_name(res.sw[i].kind));
    st = cc_resample(B->traj, res.n_knots, PP_PERIOD, paper_pr_cc_controls, &ctx, PAPER_PR_NQ_R,
                     B->smp, B->qr, B->dqr, B->ddqr, PP_SAMPLES, &ns);
    if (st != CC_OK) { printf("  resample: %s\n", cc_status_str(st)); return st; }
    for (j = 0; j < PAPER_PR_NQ_R; ++j) { amax[j] = 0.0; vmax[j] = 0.0; }
    for (i = 0; i < ns; ++i)
        for (j = 0; j < PAPER_PR_NQ_R; ++j) {
            double a = B->ddqr[i * PAPER_PR_NQ_R + j], v = B->dqr[i * PAPER_PR_NQ_R + j];
            if (fabs(a) > fabs(amax[j])) amax[j] = a;
            if (fabs(v) > fabs(vmax[j])) vmax[j] = v;
        }
    printf("  robot (%d samples at %.0f Hz): extreme q1_ddot %+.4f m/s^2, q2_ddot %+.4f rad/s^2;"
           " extreme q1_dot %+.4f m/s, q2_dot %+.4f rad/s\n",
           ns, 1.0 / PP_PERIOD, amax[0], amax[1], vmax[0], vmax[1]);
    return CC_OK;
}

int main(void)
{
    static buffers B;   /* one set of buffers (static storage, not a mutable global's state) */
    int bad = 0;
    bad |= run(0, PAPER_PR_MODE_PAPER, "fig3", &B) != CC_OK;
    bad |= run(0, PAPER_PR_MODE_CONSISTENT, "fig3", &B) != CC_OK;
    bad |= run(1, PAPER_PR_MODE_PAPER, "fig4", &B) != CC_OK;
    bad |= run(1, PAPER_PR_MODE_CONSISTENT, "fig4", &B) != CC_OK;
    return bad;
}
