/*
 * cc_track_act.c - the response policy of cc_track.h (docs/tracking.md,
 * "When to act"): counts consecutive violating ticks, outside the tick; and
 * cc_track_take_filter, the filter kept across a replan.
 */
#include <stddef.h>

#include "cc_track.h"

/* every bit the tick can set (CC_TRACK_DONE .. CC_TRACK_MEAS_OUT) */
#define CC_TRACK_TICK_BITS (CC_TRACK_ACT - 1)

int cc_track_act_default(cc_track_act *a)
{
    if (a == NULL) return CC_BAD_ARG;
    a->mask = CC_TRACK_OFF_PLAN | CC_TRACK_MVC | CC_TRACK_UNCTRL;
    a->ticks = 20;
    a->run = 0;
    a->seen = 0;
    a->fired = 0;
    return CC_OK;
}

int cc_track_act_update(cc_track_act *a, int tick_status, const cc_track_out *o, int *act)
{
    int bits;
    if (act == NULL) return CC_BAD_ARG;
    *act = 0;
    if (a == NULL || o == NULL || a->ticks < 1 || a->mask == 0 || (a->mask & ~CC_TRACK_TICK_BITS) != 0 ||
        a->run < 0 || a->fired < 0)
        return CC_BAD_ARG;
    bits = tick_status != CC_OK ? CC_TRACK_HOLD : (o->flags & a->mask);
    if (bits == 0) {
        a->run = 0;
        a->seen = 0;
        return CC_OK;
    }
    a->run++;
    a->seen |= bits;
    if (a->run >= a->ticks) {
        *act = CC_TRACK_ACT | a->seen;
        a->fired++;
        a->run = 0;
        a->seen = 0;
    }
    return CC_OK;
}

int cc_track_take_filter(cc_track_state *ts, const cc_track_state *from)
{
    if (ts == NULL || from == NULL || ts->magic != CC_TRACK_MAGIC || from->magic != CC_TRACK_MAGIC ||
        ts->cfg.period != from->cfg.period)
        return CC_BAD_ARG;
    if (ts == from) return CC_OK;
    ts->started = from->started;
    ts->ticks = from->ticks;
    ts->now = from->now;
    ts->t_meas = from->t_meas;
    ts->x = from->x;
    ts->v = from->v;
    ts->a_cmd = from->a_cmd;
    return CC_OK;
}
