"""More of the phase plane (issue 11, item 4): starts with s_dot != 0 (of
either sign), goals with s_dot != 0, goals below the start, and a plan that
needs two reversals, each against the independent minimum-time reference
(tests/mintime_reference.py, which does not use cc_phase).

Run:  .venv/bin/python -m pytest -q tests/test_phase_plane.py
"""

import math

import numpy as np
import pytest

import cload
import mintime_reference as mr
from contactgen.api import api
from contactgen import resources
from test_mintime import _case

REL = 1e-3  # the 0.1 %; the reference at n = 2000 converges from below (2e-4 .. 3e-4 here)
SW_BRAKE, SW_REST, SW_REVERSE = 4, 5, 6
STUCK, TWO_REVERSALS = 9, 14


@pytest.fixture(scope="module")
def P():
    from ccplan_scene import ScenePlanner

    return ScenePlanner("paper_pr")


def _kinds(res):
    return [res.sw[i].kind for i in range(res.n_switch)]


def _admissible_knots(P, p, mode, arr):
    """every knot's s'' lies in the generated set at its state (the set at
    s_dot = 0 taken on the side the plan moves on), within 1e-6"""
    sc = cload.require("paper_pr")
    for i in range(arr.shape[0]):
        t, s, sd, sdd = arr[i]
        if i + 1 < arr.shape[0] and arr[i + 1, 0] == t:
            continue  # a left limit
        side = np.sign(sd) or np.sign(arr[min(i + 1, arr.shape[0] - 1), 2]) or np.sign(arr[max(i - 1, 0), 2]) or 1
        st, iv = sc.bounds(p, mode, s, sd if sd != 0 else side * 1e-9)
        # the right limit of a pair, or (its state on the left limit's side of
        # the jump: a curve integrated backward in time) the left limit
        vals = [sdd] + ([arr[i - 1, 3]] if i > 0 and arr[i - 1, 0] == t else [])
        assert st == 0 and any(
            lo - 1e-6 * (1 + abs(lo)) <= v <= hi + 1e-6 * (1 + abs(hi)) for lo, hi in iv for v in vals
        ), (i, s, sd, sdd, iv)


# --------------------------------------------------- a start moving backward
@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_start_moving_backward_is_the_reference_optimum(P, mode):
    """fig4 with theta_dot = -0.5 at the start: no direct plan (it must brake
    first); cc_plan's fastest braking point (braking at once or retreating
    deeper, the same golden-section family) against the reference's optimum
    over every rest point below the start (backward piece arriving at the
    start with |s_dot| = 0.5 in reversed time): 0.1 %, rest points 5 mrad."""
    sc, p, s0, sg, smin = _case("paper_pr", 1, {}, None)
    st, res, arr = P.plan(p, mode, s0, sg, dt=1e-3, sd0=-0.5)
    assert st == 0 and res.direct_status == STUCK and _kinds(res)[:2] == [SW_BRAKE, SW_REST], _kinds(res)
    assert arr[0, 2] == -0.5 and np.all(np.diff(arr[:, 0]) >= 0)
    r = mr.min_time(mr.SceneBounds("paper_pr", p, mode), s0, sg, smin + 1e-6, 2000, sd_start=-0.5)
    print(
        mode, "cc_plan %.6f s (rest %.5f), reference %.6f s (rest %.5f)" % (res.duration, res.sw[1].s, r["T"], r["r"])
    )
    assert math.isinf(r["T_direct"])
    assert r["T"] == pytest.approx(res.duration, rel=REL) and r["T"] >= res.duration * (1 - REL)
    assert abs(res.sw[1].s - r["r"]) < 5e-3
    _admissible_knots(P, p, mode, arr)


def test_start_moving_backward_never_brakes_at_once(P):
    """CC_RETREAT_NEVER with a start moving backward: brake at once (the
    least retreat), never faster than the searched plan; the brake switch is
    at t = 0 and the rest point is where the greatest s'' stops the object
    (scipy's solve_ivp on the generated bounds, an event at s_dot = 0).
    fig3 from theta_dot = -0.5; in fig4 braking at once stops above
    theta_crit, where nothing moves forward from rest (NO_RETREAT, one
    candidate tried, the last one STUCK)."""
    from scipy.integrate import solve_ivp

    sc, p, s0, sg, smin = _case("paper_pr", 0, {}, None)
    st0, res0, arr0 = P.plan(p, "paper", s0, sg, dt=1e-3, sd0=-0.5, allow_retreat=0)
    st2, res2, arr2 = P.plan(p, "paper", s0, sg, dt=1e-3, sd0=-0.5)
    assert st0 == 0 and st2 == 0
    assert res0.sw[0].kind == SW_BRAKE and res0.sw[0].t == 0.0 and res0.retreat_candidates == 1
    assert res0.duration >= res2.duration

    def f(t, y):
        st, iv = sc.bounds(p, "paper", y[0], y[1] if y[1] != 0 else -1e-9)
        return [y[1], iv[-1][1]]

    ev = lambda t, y: y[1]
    ev.terminal, ev.direction = True, 1
    o = solve_ivp(f, (0, 1), [s0, -0.5], events=ev, rtol=1e-10, atol=1e-12, max_step=1e-3)
    assert res0.sw[1].s == pytest.approx(o.y_events[0][0][0], abs=1e-6), (res0.sw[1].s, o.y_events[0][0][0])
    sc, p, s0, sg, smin = _case("paper_pr", 1, {}, None)
    st0, res0, _ = P.plan(p, "paper", s0, sg, dt=1e-3, sd0=-0.5, allow_retreat=0)
    assert st0 == 12 and res0.retreat_candidates == 1 and res0.retreat_last == STUCK


# --------------------------------------------------- a start moving forward
@pytest.mark.parametrize("mode", ["paper", "consistent"])
def test_start_moving_forward_direct_is_the_reference(P, mode):
    """fig3 with theta_dot = 1 at the start (and at the goal: fig3's last
    approach to rest at pi/2, where the least s'' tends to 0, is where the
    first-order reference is 1.6 % off at n = 2000, at rest or moving): the
    direct plan (no retreat is faster), against the reference's forward pass
    from w = 1."""
    sc, p, s0, sg, smin = _case("paper_pr", 0, {}, None)
    st, res, arr = P.plan(p, mode, s0, sg, dt=1e-3, sd0=1.0, sdg=1.0)
    assert st == 0 and res.direct_status == 0 and _kinds(res) == [1]
    r = mr.min_time(mr.SceneBounds("paper_pr", p, mode), s0, sg, smin + 1e-6, 2000, sd_start=1.0, sd_goal=1.0)
    print(mode, "cc_plan %.6f s, reference %.6f s" % (res.duration, r["T"]))
    assert r["T"] == pytest.approx(res.duration, rel=REL) and r["T"] >= res.duration * (1 - REL)
    st0, res0, _ = P.plan(p, mode, s0, sg, dt=1e-3, sdg=1.0)
    assert res.duration < res0.duration  # a running start is faster


@pytest.mark.parametrize("mode", ["paper", pytest.param("consistent", marks=pytest.mark.slow)])
def test_start_moving_forward_then_retreat(P, mode):
    """fig4 with theta_dot = +0.3 at the start: the direct curve stalls; the
    plan brakes to rest with the least s'' (turn, CC_SW_REVERSE), retreats,
    brakes and goes forward.  A plan of this class turns at some rest point
    r >= r1 (r1: the hardest braking's, the nearest any motion can turn at)
    and then is the one-reversal optimum from rest at r, so the optimum over
    the class is min over r of T_first(r) + T*(r) by the reference (the first
    leg from (s0, 0.3) to rest at r, the rest with its own retreat).  Every
    turning point the first leg can reach is scanned (r1 ... r1 + 1.8e-3:
    beyond, even braking least cannot stop the block before the at-rest set
    closes, and the reference finds no first leg): the hardest braking is the
    fastest, and cc_plan's duration is its total.  Measured (paper): totals
    0.731261, 0.732345, 0.733695, 0.735017 ... 0.741567 s at r1 + 0, 3e-4,
    6e-4, 9e-4 ... 1.8e-3; cc_plan 0.731373 s (consistent: 1.070731 ...
    1.082629 s, cc_plan 1.070943 s)."""
    sc, p, s0, sg, smin = _case("paper_pr", 1, {}, None)
    st, res, arr = P.plan(p, mode, s0, sg, dt=1e-3, sd0=0.3)
    assert st == 0 and res.direct_status != 0 and _kinds(res)[:3] == [SW_REVERSE, SW_BRAKE, SW_REST], (
        res.direct_status,
        _kinds(res),
    )
    r1, t1 = res.sw[0].s, res.sw[0].t
    assert r1 > s0 and np.all(arr[arr[:, 0] < t1, 2] >= 0)
    B = mr.SceneBounds("paper_pr", p, mode)
    n1 = 200
    # cc_plan's own first leg, against the reference's
    fwd = mr.min_time(B, s0, r1 + 1e-4, s0, n1, retreat=False, sd_start=0.3)["T"]
    assert fwd == pytest.approx(t1, abs=1e-3), (fwd, t1)
    tots = []
    drs = [0.0, 3e-4, 6e-4, 9e-4, 1.2e-3, 1.5e-3, 1.8e-3]
    for dr in drs:
        a = t1 if dr == 0.0 else mr.min_time(B, s0, r1 + dr, s0, n1, retreat=False, sd_start=0.3)["T"]
        tots.append(a + mr.min_time(B, r1 + dr, sg, smin + 1e-6, 2000)["T"] if math.isfinite(a) else math.inf)
    beyond = mr.min_time(B, s0, r1 + 2.5e-3, s0, n1, retreat=False, sd_start=0.3)["T"]
    print(mode, "turning at r1 +", drs, ":", tots, "cc_plan", res.duration, "beyond:", beyond)
    assert tots[0] == pytest.approx(res.duration, rel=REL)
    assert all(math.isfinite(x) for x in tots[:5]), tots  # the scan covers reachable turning points
    assert not math.isfinite(beyond)  # ... and ends where they end
    assert min(tots[1:]) >= res.duration * (1 - REL), tots
    fin = [x for x in tots if math.isfinite(x)]
    assert np.all(np.diff(fin) > 0), fin  # turning later is ever slower


# --------------------------------------------------- a goal moving forward
@pytest.mark.parametrize("ci,mode", [(0, "paper"), (0, "consistent"), (1, "paper")])
def test_goal_moving_forward_is_the_reference_optimum(P, ci, mode):
    """goals with theta_dot = 1 (fig3 direct, fig4 with a retreat): the goal
    curve starts at (s_goal, 1); the reference's controllable sets end at w = 1."""
    sc, p, s0, sg, smin = _case("paper_pr", ci, {}, None)
    st, res, arr = P.plan(p, mode, s0, sg, dt=1e-3, sdg=1.0)
    assert st == 0 and arr[-1, 1] == sg and arr[-1, 2] == 1.0
    r = mr.min_time(mr.SceneBounds("paper_pr", p, mode), s0, sg, smin + 1e-6, 2000, sd_goal=1.0)
    print(ci, mode, "cc_plan %.6f s, reference %.6f s (rest %.5f)" % (res.duration, r["T"], r["r"]))
    assert r["T"] == pytest.approx(res.duration, rel=REL) and r["T"] >= res.duration * (1 - REL)
    assert (res.direct_status == 0) == (r["r"] == s0)


# --------------------------------------------------- a goal below the start
@pytest.mark.parametrize(
    "ci,mode,sdg",
    [(0, "paper", 0.0), (1, "paper", 0.0), (1, "consistent", 0.0), (1, "consistent", -1.0), (0, "consistent", 0.0)],
)
def test_goal_below_the_start_is_the_reference_optimum(P, ci, mode, sdg):
    """The path the other way, 1.5 -> 0.7 (goal at rest or moving backward):
    s_dot <= 0 all the way, against the reference on the mirrored bounds
    (s'' admissible at (-s, -s_dot), negated: not assumed symmetric; in
    consistent mode they are not).  fig4 paper: the goal curve crosses
    theta_crit (a jump pair reversed in time); fig4 consistent: switch points
    on the MVC; fig3 consistent: no plan, for both."""
    sc, p, _, _, smin = _case("paper_pr", ci, {}, None)
    s0, sg = 1.5, 0.7
    _, smin_, smax = sc.range(p)
    st, res, arr = P.plan(p, mode, s0, sg, dt=1e-3, sdg=sdg)
    r = mr.min_time(mr.mirrored(mr.SceneBounds("paper_pr", p, mode)), -s0, -sg, -smax + 1e-6, 2000, sd_goal=-sdg)
    print(ci, mode, sdg, "cc_plan", st, "%.6f s, reference %.6f s" % (res.duration, r["T"]))
    if ci == 0 and mode == "consistent":
        assert st != 0 and math.isinf(r["T"]), (st, r["T"])
        return
    assert st == 0 and arr[0, 1] == s0 and arr[-1, 1] == sg and arr[-1, 2] == sdg
    assert np.all(arr[:, 2] <= 0) and np.all(np.diff(arr[:, 1]) <= 1e-12)
    assert r["T"] == pytest.approx(res.duration, rel=REL) and r["T"] >= res.duration * (1 - REL)
    _admissible_knots(P, p, mode, arr)


def test_mirrored_bounds_are_not_symmetric():
    """in consistent mode the set at (s, -s_dot) is not the set at (s, s_dot)
    negated: a plain mirror s -> -s of the callback would be wrong there"""
    sc, p, s0, sg, smin = _case("paper_pr", 0, {}, None)
    B = mr.SceneBounds("paper_pr", p, "consistent")
    s = np.linspace(0.8, 1.5, 50)
    ok1, lo1, hi1 = B(s, 1.0)
    ok2, lo2, hi2 = B(s, -1.0)
    both = ok1 & ok2
    assert both.sum() > 10 and np.max(np.abs(lo1[both] - lo2[both]) + np.abs(hi1[both] - hi2[both])) > 1e-2


# --------------------------------------------------- two reversals
TOY2_C = r"""
/* The two-reversal toy (tests/test_phase_plane.py).  Forward motion
 * (s_dot > 0): s'' in [-A, hi], hi = A behind s1 and in the kick zone
 * [s0, s0 + d), -c elsewhere (the object slows down by itself).  Backward
 * motion: s'' in [lo, hi], lo = +c in the zone [s0 - e, s0 + d) (it cannot
 * start or speed up backward there), -A elsewhere; hi = -c beyond the zone
 * (as forward: the set does not jump where a curve comes to rest there),
 * A elsewhere (braking the backward motion). */
#include "cc_phase.h"
typedef struct { double A, c, s1, s0, d, e; } toy2;
int toy2_bounds(const void *ctx, double s, double sd, double lohi[][2], int *n)
{
    const toy2 *p = (const toy2 *)ctx;
    *n = 1;
    if (sd > 0.0) {
        lohi[0][0] = -p->A;
        lohi[0][1] = (s < p->s1 || (s >= p->s0 && s < p->s0 + p->d)) ? p->A : -p->c;
    } else {
        lohi[0][0] = (s >= p->s0 - p->e && s < p->s0 + p->d) ? p->c : -p->A;
        lohi[0][1] = (s >= p->s0 + p->d) ? -p->c : p->A;
    }
    return 0;
}
"""
TOY2 = dict(A=2.0, c=1.0, s1=0.0, s0=0.5, d=0.2, e=0.1)


def _toy2_py(s, sd):
    """the same bounds, vectorised, for the reference"""
    T = TOY2
    s = np.asarray(s, float)
    sd = np.broadcast_to(np.asarray(sd, float), s.shape)
    fwd = sd > 0
    hi_f = np.where((s < T["s1"]) | ((s >= T["s0"]) & (s < T["s0"] + T["d"])), T["A"], -T["c"])
    lo_b = np.where((s >= T["s0"] - T["e"]) & (s < T["s0"] + T["d"]), T["c"], -T["A"])
    lo = np.where(fwd, -T["A"], lo_b)
    hi = np.where(fwd, hi_f, np.where(s >= T["s0"] + T["d"], -T["c"], T["A"]))
    return np.ones(s.shape, bool), lo, hi


@pytest.fixture(scope="module")
def toy2lib():
    out = cload.BUILD / "toy2"
    src = cload.source_file(out, "toy2", TOY2_C)
    so = api.compile_shared([src] + resources.runtime_sources(), [resources.runtime_dir()], out_dir=out, stem="libtoy2")
    return api.Library(
        so,
        api.header_cdef(resources.runtime_headers())
        + """
typedef struct { double A, c, s1, s0, d, e; } toy2;
int toy2_bounds(const void *ctx, double s, double sd, double (*lohi)[2], int *n);""",
    )


def test_two_reversals_is_a_named_status(toy2lib):
    """From rest at s0 = 0.5 the object can only go forward, and forward it
    slows down and stops at s = 1.1 (short of the goal 2.0); backward it
    cannot start at s0.  cc_plan: CC_TWO_REVERSALS with the stall point as
    fail_s.  The reference: no plan with at most one reversal (every rest
    point infinite), but plans that go forward to a rest point r1, back below
    s1 and forward again (two reversals) reach the goal."""
    ffi, lib = toy2lib.ffi, toy2lib.lib
    p = ffi.new("toy2 *", TOY2)
    cfg = ffi.new("cc_config *")
    assert lib.cc_config_default(cfg, -3.0, 3.0, 1e-3) == 0
    traj, work, res = ffi.new("cc_knot[]", 100000), ffi.new("cc_knot[]", 400000), ffi.new("cc_result *")
    st = lib.cc_plan(cfg, lib.toy2_bounds, p, 0.5, 0.0, 2.0, 0.0, traj, 100000, work, 400000, res)
    assert st == TWO_REVERSALS and res.direct_status == STUCK, (st, res.direct_status)
    assert res.fail_s == pytest.approx(1.1, abs=1e-6) and res.fail_sd == 0.0
    assert ffi.string(lib.cc_status_str(st)).decode().startswith("only a plan with two reversals")
    one = mr.min_time(_toy2_py, 0.5, 2.0, -3.0, 600)
    assert math.isinf(one["T"]) and math.isinf(one["T_direct"]), one["T"]
    T2, r1, rows = mr.min_time2(_toy2_py, 0.5, 2.0, -3.0, 1.1, 2.5e-3, [0.8, 0.95, 1.1])
    print("two reversals: T %.4f s turning at r1 = %.2f; rows %s" % (T2, r1, rows))
    assert math.isfinite(T2)
    # with the kick zone behind the start (no forward start at all) the plan
    # would need a retreat first; with the backward zone gone it is one reversal
    p.e, p.d = -0.3, 0.2
    st = lib.cc_plan(cfg, lib.toy2_bounds, p, 0.5, 0.0, 2.0, 0.0, traj, 100000, work, 400000, res)
    assert st == 0 and [res.sw[i].kind for i in range(res.n_switch)][:2] == [SW_BRAKE, SW_REST], st


def test_new_names_reach_the_api():
    """the new status and switch kind are read from cc_phase.h by the API"""
    assert api.STATUS_NAMES[TWO_REVERSALS] == "TWO_REVERSALS" and api.status_name(TWO_REVERSALS) == "TWO_REVERSALS"
    assert api.SWITCH_NAMES[SW_REVERSE] == "REVERSE"


@pytest.mark.parametrize(
    "ci,mode,s0,sd0,sg",
    [(1, "consistent", 1.5, 0.0, 0.7), (1, "paper", None, -0.5, None), (1, "paper", None, 0.3, None)],
)
def test_the_plan_does_not_depend_on_the_buffers(P, ci, mode, s0, sd0, sg):
    """the new problems keep cc_plan's contract: cc_plan_size's least buffers
    give the same plan (bytes), one knot less in either gives CC_MAX_STEPS"""
    ffi, lib = P.ffi, P.lib
    sc, p, start, goal, smin = _case("paper_pr", ci, {}, None)
    s0 = start if s0 is None else s0
    sg = goal if sg is None else sg
    pp = P.params(p)
    ctx = ffi.new("paper_pr_cc_ctx *", {"p": pp, "mode": sc.modes[mode]})
    _, a, b = sc.range(p)
    cfg = ffi.new("cc_config *")
    assert lib.cc_config_default(cfg, a, b, 1e-3) == 0
    pb = ffi.new(
        "cc_problem *",
        {
            "cfg": cfg,
            "bf": lib.paper_pr_cc_bounds,
            "ctx": ctx,
            "s_start": s0,
            "sd_start": sd0,
            "s_goal": sg,
            "sd_goal": 0.0,
        },
    )
    big = 200000
    traj, work = ffi.new("cc_knot[]", big), ffi.new("cc_knot[]", 2 * big)
    tn, wn = ffi.new("int *"), ffi.new("int *")
    assert lib.cc_plan_size(pb, traj, big, work, 2 * big, tn, wn) == 0
    res = ffi.new("cc_result *")

    def run(nt, nw):
        t, w = ffi.new("cc_knot[]", nt), ffi.new("cc_knot[]", nw)
        st = lib.cc_plan(cfg, lib.paper_pr_cc_bounds, ctx, s0, sd0, sg, 0.0, t, nt, w, nw, res)
        return st, bytes(ffi.buffer(t, res.n_knots * ffi.sizeof("cc_knot"))) if st == 0 else b""

    st_big, k_big = run(big, 2 * big)
    st_least, k_least = run(tn[0], wn[0])
    assert st_big == 0 and st_least == 0 and k_big == k_least
    assert run(tn[0] - 1, wn[0])[0] == 8 and run(tn[0], wn[0] - 1)[0] == 8
