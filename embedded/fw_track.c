/*
 * fw_track.c - a minimal tracking firmware in float (no stdio, no heap, no
 * planner): it follows a plan computed elsewhere with the feedback controller
 * cc_track, which checks each command against the scene's bounds.  Built with
 * the tracking profile (-DCC_PROFILE_TRACK, docs/embedded.md "Firmware
 * profiles"; CMake: CONTACTGEN_PROFILE=track, cmake/example).
 *
 * The plan would come from the host (a planning run, sent over the board's
 * link or kept in flash); this example writes a stand-in into RAM: a
 * half-cosine rise of s from case 0's start to its goal in 2 s, one knot per
 * millisecond.  The measurement stand-in is the plan itself, 2 ms late.
 * Exit status: 0 when every tick returns CC_OK and the plan's end is reached.
 */
#include <math.h>

#include "cc_phase.h"
#include "cc_track.h"
#include "paper_pr_f32.h"

#define FT_N 2001           /* knots of the plan (every millisecond) */
#define FT_T 2.0f           /* its duration (s)                      */
#define FT_PERIOD 1e-3f     /* control period (s)                    */

static cc_knot plan[FT_N];   /* static: not on the stack */

/* board stand-ins */
static volatile float fw_out[3 * PAPER_PR_F32_NQ_R];
static void wait_for_tick(void) { }
static void send_command(const cc_track_out *o)
{
    int i;
    for (i = 0; i < PAPER_PR_F32_NQ_R; ++i) {
        fw_out[3 * i] = o->qr[i]; fw_out[3 * i + 1] = o->dqr[i]; fw_out[3 * i + 2] = o->ddqr[i];
    }
}

static void receive_plan(float s0, float s1)
{
    const float w = 3.14159265f / FT_T, a = 0.5f * (s1 - s0);
    int k;
    for (k = 0; k < FT_N; ++k) {
        const float t = (float)k * 1e-3f;
        plan[k].t = t;
        plan[k].s = s0 + a * (1.0f - cosf(w * t));
        plan[k].sd = a * w * sinf(w * t);
        plan[k].sdd = a * w * w * cosf(w * t);
    }
    plan[FT_N - 1].s = s1;
    plan[FT_N - 1].sd = 0.0f;
}

int main(void)
{
    paper_pr_f32_params p;
    paper_pr_f32_prepared pp;
    paper_pr_f32_cc_pctx bctx;
    paper_pr_f32_cc_ctx cctx;
    cc_track_config cfg;
    cc_track_state ts;
    cc_track_meas m;
    cc_track_out o;
    cc_knot at;
    float start[2], goal[2];
    int st, k;

    st = paper_pr_f32_case(0, &p, start, goal);
    if (st == 0) st = paper_pr_f32_check_params(&p);
    if (st == 0) st = paper_pr_f32_prepare(&p, &pp);
    if (st != 0) return 100 + st;
    bctx.pp = &pp; bctx.mode = PAPER_PR_F32_MODE_PAPER;
    cctx.p = &p; cctx.mode = PAPER_PR_F32_MODE_PAPER;
    receive_plan(start[0], goal[0]);

    st = cc_track_config_default(&cfg, FT_PERIOD);
    if (st == CC_OK)
        st = cc_track_init(&ts, &cfg, plan, FT_N, paper_pr_f32_cc_bounds_prepared, &bctx,
                           paper_pr_f32_cc_controls, &cctx, PAPER_PR_F32_NQ_R);
    if (st != CC_OK) return st;
    o.flags = 0;
    for (k = 1; st == CC_OK && !(o.flags & CC_TRACK_DONE) && k < 2 * FT_N; ++k) {
        const float now = (float)k * FT_PERIOD, tm = now > 2e-3f ? now - 2e-3f : 0.0f;
        wait_for_tick();
        st = cc_eval(plan, FT_N, tm < FT_T ? tm : FT_T, &at);   /* the sensor stand-in */
        m.s = at.s; m.sd = 0.0f; m.t = tm; m.has_sd = 0;
        if (st == CC_OK) st = cc_track_tick(&ts, &m, now, &o);
        if (st == CC_OK) send_command(&o);
    }
    return st != CC_OK ? 50 + st : (o.flags & CC_TRACK_DONE) ? 0 : 99;
}
