"""Warm-started replanning (cc_replan, issue 23 item 1) against cold plans
(cc_plan) from the same measured states, host double build through cffi.

The states are those of bench/bench_plan.c: 20 places at equal times along
fig4's plan (scene paper_pr, both modes), s moved by +-2 % of the domain and
s_dot by +-5 % (the four sign combinations in turn).  A warm plan must have
the cold plan's status and its duration within 1e-4 relative; its knots
(many of them copied from the previous plan and not checked again by the
runtime) must lie in the scene's admissible set, read here from
NAME_bounds directly.  The optimality of a few warm plans is checked against
the independent minimum-time dynamic program (tests/mintime_reference.py)."""

import math

import numpy as np
import pytest

import cload
import mintime_reference as mr

SCENE = "paper_pr"
REL = 1e-4  # the aim: the cold plan's duration within 1e-4
NPERT = 20
SIGNS = [(1, 1), (-1, -1), (1, -1), (-1, 1)]
CAP = 8192


class Planner:
    """cc_plan / cc_replan on paper_pr with buffers kept as cffi arrays."""

    def __init__(self, mode):
        from ccplan_scene import ScenePlanner

        self.sp = ScenePlanner(SCENE)
        self.ffi, self.lib = self.sp.ffi, self.sp.lib
        self.sc = cload.require(SCENE)
        st, self.p_cl, start, goal = self.sc.case(1)
        assert st == 0
        self.start, self.goal = start, goal
        _, self.smin, self.smax = self.sc.range(self.p_cl)
        self.mode = mode
        self.p = self.sp.params(self.p_cl)
        self.ctx = self.ffi.new(f"{SCENE}_cc_ctx *")
        self.ctx.p = self.p
        self.ctx.mode = self.sc.modes[mode]
        self.calls = self.ffi.new("long *")
        self.cctx = self.ffi.new(f"{SCENE}_count_ctx *")
        self.cctx.inner = self.ctx
        self.cctx.calls = self.calls
        self.cfg = self.ffi.new("cc_config *")
        assert self.lib.cc_config_default(self.cfg, self.smin, self.smax, 1e-3) == 0
        self.bf = getattr(self.lib, f"{SCENE}_count_bounds")
        self.work = self.ffi.new("cc_knot[]", 2 * CAP)

    def plan(self, s, sd, goal=None, prev=None):
        """(status, result, traj, calls); prev = (traj, result) warm-starts."""
        g = self.goal if goal is None else goal
        traj = self.ffi.new("cc_knot[]", CAP)
        res = self.ffi.new("cc_result *")
        self.calls[0] = 0
        if prev is None:
            st = self.lib.cc_plan(self.cfg, self.bf, self.cctx, s, sd, g[0], g[1], traj, CAP, self.work, 2 * CAP, res)
        else:
            st = self.lib.cc_replan(
                self.cfg,
                self.bf,
                self.cctx,
                prev[0],
                prev[1].n_knots,
                prev[1],
                s,
                sd,
                g[0],
                g[1],
                traj,
                CAP,
                self.work,
                2 * CAP,
                res,
            )
        return st, res, traj, self.calls[0]

    def knots(self, traj, res):
        return np.array([[traj[i].t, traj[i].s, traj[i].sd, traj[i].sdd] for i in range(res.n_knots)])

    def perturbed(self, traj, res, j):
        k = self.ffi.new("cc_knot *")
        assert self.lib.cc_eval(traj, res.n_knots, res.duration * (j + 0.5) / NPERT, k) == 0
        a, b = SIGNS[j % 4]
        return k.s + 0.02 * (self.smax - self.smin) * a, k.sd * (1 + 0.05 * b)


_PLANNERS = {}


def planner(mode):
    if mode not in _PLANNERS:
        P = Planner(mode)
        st, res, traj, _ = P.plan(P.start[0], P.start[1])
        assert st == 0 and res.sw[0].kind == 4  # fig4: a retreat
        P.prev = (traj, res)
        _PLANNERS[mode] = P
    return _PLANNERS[mode]


def assert_admissible(P, K):
    """Every knot's s_ddot in the scene's set, away from rest (a one-sided
    limit there).  A knot pair (a jump of the bounds or a switch: one time,
    one state) needs one of its two values admissible at the state: which one
    depends on the side of the jump the state was rounded to (cc_phase.h,
    CC_KNOT_RTOL)."""
    for i in range(len(K)):
        t, s, sd, sdd = K[i]
        if i + 1 < len(K) and not K[i + 1][0] > t:
            continue  # checked with its partner
        if abs(sd) < 1e-6:
            continue
        st, ivs = P.sc.bounds(P.p_cl, P.mode, s, sd)
        assert st == 0, (i, s, sd, st)
        vals = [sdd] + ([K[i - 1][3]] if i > 0 and not t > K[i - 1][0] else [])
        ok = [any(lo - 1e-9 * (1 + abs(v)) <= v <= hi + 1e-9 * (1 + abs(v)) for lo, hi in ivs) for v in vals]
        assert any(ok), (i, s, sd, vals, ivs)


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_warm_plans_are_the_cold_plans(mode):
    """At the 20 perturbed states: the cold plan's status and duration (1e-4
    relative), admissible knots, far fewer bounds calls where the start moves
    backward (the retreat search the cold plan runs)."""
    P = planner(mode)
    worst, back_c, back_w, kept = 0.0, 0, 0, 0
    r0 = P.prev[1]
    for j in range(NPERT):
        s, sd = P.perturbed(*P.prev, j)
        stc, rc, tc, cc = P.plan(s, sd)
        stw, rw, tw, cw = P.plan(s, sd, prev=P.prev)
        assert stw == stc, (mode, j, s, sd, stc, stw)
        if stc != 0:
            continue
        rel = abs(rw.duration - rc.duration) / rc.duration
        worst = max(worst, rel)
        assert rel <= REL, (mode, j, s, sd, rc.duration, rw.duration)
        assert_admissible(P, P.knots(tw, rw))
        if sd < 0:
            back_c += cc
            back_w += cw
            # the previous plan's rest point kept (its knots reused from there)
            kept += rw.n_switch >= 2 and rw.sw[1].kind == 5 and rw.sw[1].s == r0.sw[1].s and rw.opt_gap == -1
    print(
        mode,
        "worst relative duration gap",
        worst,
        "calls (backward starts) cold",
        back_c,
        "warm",
        back_w,
        "rest point kept",
        kept,
    )
    assert back_w <= 0.4 * back_c
    assert kept >= 3


def test_replanning_in_place_is_the_same_plan():
    """prev = traj and prev_res = res (a firmware with one plan buffer): the
    same knots as with separate buffers."""
    P = planner("paper")
    for j in (1, 9, 14):
        s, sd = P.perturbed(*P.prev, j)
        st, rw, tw, _ = P.plan(s, sd, prev=P.prev)
        traj = P.ffi.new("cc_knot[]", CAP)
        res = P.ffi.new("cc_result *")
        n = P.prev[1].n_knots
        P.ffi.memmove(traj, P.prev[0], n * P.ffi.sizeof("cc_knot"))
        P.ffi.memmove(res, P.prev[1], P.ffi.sizeof("cc_result"))
        st2 = P.lib.cc_replan(
            P.cfg, P.bf, P.cctx, traj, n, res, s, sd, P.goal[0], P.goal[1], traj, CAP, P.work, 2 * CAP, res
        )
        assert st2 == st == 0
        assert res.n_knots == rw.n_knots and res.duration == rw.duration
        assert np.array_equal(P.knots(traj, res), P.knots(tw, rw))


@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_far_or_unusable_previous_plans_give_the_cold_plan(mode):
    """A state far from the previous plan's backward part searches as cc_plan
    does (the cold duration to 1e-9, the same status); a previous plan to
    another goal, or one that failed, is not used at all (the cold knots to
    the bit)."""
    P = planner(mode)
    for s, sd in ((1.35, -0.3), (0.6, -1.5), (0.9, 0.4)):
        stc, rc, tc, _ = P.plan(s, sd)
        stw, rw, tw, _ = P.plan(s, sd, prev=P.prev)
        assert stw == stc, (s, sd)
        if stc == 0:
            assert rw.duration == pytest.approx(rc.duration, rel=1e-9), (s, sd)
    s, sd = P.perturbed(*P.prev, 2)
    goal = (P.goal[0] - 0.05, 0.0)
    stc, rc, tc, _ = P.plan(s, sd, goal=goal)
    stw, rw, tw, _ = P.plan(s, sd, goal=goal, prev=P.prev)  # prev goes elsewhere
    assert stw == stc
    if stc == 0:
        assert np.array_equal(P.knots(tw, rw), P.knots(tc, rc))
    bad = P.ffi.new("cc_knot[]", CAP)  # a NaN in its goal curve
    P.ffi.memmove(bad, P.prev[0], P.prev[1].n_knots * P.ffi.sizeof("cc_knot"))
    bad[P.prev[1].n_knots - 3].sd = float("nan")
    stw, rw, tw, _ = P.plan(s, sd, prev=(bad, P.prev[1]))
    stc, rc, tc, _ = P.plan(s, sd)
    assert stw == stc == 0 and np.array_equal(P.knots(tw, rw), P.knots(tc, rc))
    failed = P.ffi.new("cc_result *")
    P.ffi.memmove(failed, P.prev[1], P.ffi.sizeof("cc_result"))
    failed.status = 12
    stw, rw, tw, _ = P.plan(s, sd, prev=(P.prev[0], failed))
    stc, rc, tc, _ = P.plan(s, sd)
    assert stw == stc == 0 and np.array_equal(P.knots(tw, rw), P.knots(tc, rc))


@pytest.mark.parametrize("mode,j", [("paper", 1), ("paper", 5), ("paper", 12), ("consistent", 4)])
def test_warm_plans_are_the_reference_optimum(mode, j):
    """The minimum-time dynamic program (tests/mintime_reference.py, grid of
    2000 intervals, every rest point; it does not use runtime/cc_phase) from
    the perturbed state: within its 0.1 % of the warm plan, and no plan
    faster than the warm one by more than that."""
    P = planner(mode)
    s, sd = P.perturbed(*P.prev, j)
    st, rw, tw, _ = P.plan(s, sd, prev=P.prev)
    assert st == 0
    r = mr.min_time(mr.SceneBounds(SCENE, P.p_cl, mode), s, P.goal[0], P.smin + 1e-6, 2000, sd_start=sd)
    print(mode, j, s, sd, "warm", rw.duration, "reference", r["T"])
    assert math.isfinite(r["T"])
    assert r["T"] == pytest.approx(rw.duration, rel=1e-3)
    assert r["T"] >= rw.duration * (1 - 1e-3)


def test_goal_below_the_start_is_replanned_in_minus_s():
    """A plan down the path (fig4's scene from 1.2 to 0.7 rad, direct): the
    previous plan is used in -s as cc_plan plans it; at 8 perturbed states the
    cold status and duration (1e-4), admissible knots."""
    P = planner("paper")
    goal = (0.7, 0.0)
    st, r0, t0, _ = P.plan(1.2, 0.0, goal=goal)
    assert st == 0 and r0.sw[0].kind == 1
    n_ok = 0
    for j in range(0, NPERT, 3):
        k = P.ffi.new("cc_knot *")
        assert P.lib.cc_eval(t0, r0.n_knots, r0.duration * (j + 0.5) / NPERT, k) == 0
        a, b = SIGNS[j % 4]
        s, sd = k.s + 0.02 * (P.smax - P.smin) * a, k.sd * (1 + 0.05 * b)
        stc, rc, tc, cc = P.plan(s, sd, goal=goal)
        stw, rw, tw, cw = P.plan(s, sd, goal=goal, prev=(t0, r0))
        assert stw == stc, (j, s, sd)
        if stc == 0:
            n_ok += 1
            assert rw.duration == pytest.approx(rc.duration, rel=REL), (j, s, sd)
            assert_admissible(P, P.knots(tw, rw))
            assert cw < cc, (j, cw, cc)  # the goal curve is not integrated again
    assert n_ok >= 4
