/*
 * cc_phase_size.c - the buffer sizes a plan needs (a dry run, as CasADi's
 * work-size queries): cc_plan_size.
 * C99, no heap, no recursion, no VLAs, no mutable globals.
 */
#include "cc_phase_int.h"

/* CC_NO_PLANNER (runtime/cc_profile.h): no dry run without the planner */
#if !CC_NO_PLANNER

static int plan_with(const cc_problem *pb, cc_knot *traj, int traj_cap, cc_knot *work, int work_cap)
{
    cc_result r;
    return cc_plan(pb->cfg, pb->bf, pb->ctx, pb->s_start, pb->sd_start, pb->s_goal, pb->sd_goal,
                   traj, traj_cap, work, work_cap, &r);
}

/* The least capacity of traj (which = 0) or work (which = 1) with which pb
 * plans, the other one as given: bisection between CCP_MIN_CAP - 1 (too
 * small) and the given capacity (enough).  A plan does not depend on the
 * capacities, so the outcome is monotone: CC_OK from the least one up,
 * CC_MAX_STEPS below. */
static int least_cap(const cc_problem *pb, cc_knot *traj, int traj_cap, cc_knot *work, int work_cap, int which)
{
    int lo = CCP_MIN_CAP - 1, hi = which ? work_cap : traj_cap;
    while (hi - lo > 1) {
        int mid = lo + (hi - lo) / 2;
        int st = which ? plan_with(pb, traj, traj_cap, work, mid) : plan_with(pb, traj, mid, work, work_cap);
        if (st == CC_OK) hi = mid; else lo = mid;
    }
    return hi;
}

int cc_plan_size(const cc_problem *pb, cc_knot *traj, int traj_cap, cc_knot *work, int work_cap,
                 int *traj_need, int *work_need)
{
    int st, t;
    if (pb == NULL || traj_need == NULL || work_need == NULL) return CC_BAD_ARG;
    *traj_need = 0;
    *work_need = 0;
    st = plan_with(pb, traj, traj_cap, work, work_cap);
    if (st != CC_OK) return st;
    t = least_cap(pb, traj, traj_cap, work, work_cap, 0);
    *work_need = least_cap(pb, traj, t, work, work_cap, 1);
    *traj_need = t;
    return CC_OK;
}
#else
typedef int cc_phase_size_is_left_out; /* (ISO C wants a declaration in every file) */
#endif /* !CC_NO_PLANNER */
